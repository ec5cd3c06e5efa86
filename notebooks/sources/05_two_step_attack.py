# ---
# jupyter:
#   jupytext:
#     formats: ipynb,sources//py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 05 · The two-step attack: consecutive triggers and compounding errors
#
# **Learning goals.** After this notebook you can
# 1. explain why two consecutive triggered steps are harder for RTS than one;
# 2. see compounding on one trajectory: the real state, the prediction, what the agent acted on;
# 3. read the two-step table beside the paper's, and say where the dual objective helps;
# 4. state the limits of the defence plainly.
#
# **Prerequisites.** Notebooks 02 and 04.
#
# **Expected run time:** about 2.5 minutes on a 2-core laptop (`RTS_FULL=1`: 51 episodes a cell).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

# %% [markdown]
# ## 1. Why two steps are harder
#
# On the first triggered step RTS hands the agent $x_t = T(x_{t-1}, a_{t-1})$, a prediction from a
# *real* state. On the second it must predict from $x_t$, its own prediction, with the action the
# agent took on it: $x_{t+1} = T(x_t, \pi(x_t))$. Errors compound; if $\pi(x_t)$ is off, the next
# prediction starts from the wrong place *and* the wrong action. The dual objective aims at exactly
# this: make $\pi(x_t) \approx \pi(s_t)$.
#
# ## 2. One trajectory
#
# The `late` victim, two-step attack (steps 20-21, 40-41, ...), single-objective and dual-objective
# RTS. Black: the real state; green: what the agent acted on; red bands: triggered steps.
# %%
from rts_tutorial.course.plots import plot_trajectory
from rts_tutorial.experiments import record_episodes

traces = {d: record_episodes("late", "two-step", d, n=6, seed=SEED) for d in ("single", "dual")}
for d in ("single", "dual"):
    fig = plot_trajectory(traces[d][0].trace, dims=(0, 1, 5), max_steps=110)
    fig.suptitle(f"{d}-objective RTS, two-step attack", y=1.02); plt.show()


# %% [markdown]
# The error of the state the agent acted on, $\lVert x_t - s_t \rVert_2$, on the first and the
# second step of each burst, over 6 episodes per defender:

# %%
def burst_errors(eps):
    first, second = [], []
    for e in eps:
        trig = np.array(e.trace["triggered"]); err = np.linalg.norm(np.array(e.trace["obs"]) - np.array(e.trace["clean_obs"]), axis=1)
        for t in np.flatnonzero(trig[:-1] & trig[1:]):
            first.append(err[t]); second.append(err[t + 1])
    return np.array(first), np.array(second)

compounding = {}
for d, eps in traces.items():
    f, s = burst_errors(eps)
    compounding[d] = (f.mean(), s.mean())
    print(f"{d:6s}: mean error on the 1st triggered step {f.mean():.3f}, on the 2nd {s.mean():.3f} ({len(f)} bursts)")

# %% [markdown]
# For both defenders the second recovered step is further from the truth than the first: the error compounds.

# %%
assert all(second > first for first, second in compounding.values())


# %% [markdown]
# **Lock-in.** Look at the dual-objective trajectory from step 60 on: the recovered state drifts
# away from the real one, and once the gap exceeds the threshold *every* true observation is flagged
# as well; the defender then runs open loop on its own predictions until the episode ends. The
# longest run of consecutive flagged steps in each episode, per defender:

# %%
def longest_flag_run(trace):
    best = cur = 0
    for f in trace["flagged"]:
        cur = cur + 1 if f else 0
        best = max(best, cur)
    return best

runs = {d: [longest_flag_run(e.trace) for e in eps] for d, eps in traces.items()}
print(runs, "(a two-step burst alone flags 2 in a row)")
assert max(runs["dual"]) >= 10

# %% [markdown]
# ## 3. The table

# %%
from rts_tutorial.experiments import attack_table, table_beside_paper

EPISODES = 51 if FULL_LENGTH else 12
MODEL_SEEDS = (0, 1, 2) if FULL_LENGTH else (0,)
two = attack_table("two-step", episodes=EPISODES, seed=SEED, model_seeds=MODEL_SEEDS)
display(Markdown(table_beside_paper(two, "two-step")))

# %% [markdown]
# Two-step bursts hurt the undefended `late` agent more than the dual defender lets them:

# %%
late = two["late"]
print({k: round(late[k]["retention"], 3) for k in ("attacked", "single_objective", "dual_objective")})
assert late["dual_objective"]["mean"] > late["attacked"]["mean"]

# %%
from rts_tutorial.course.plots import plot_returns_per_episode

t = two["late"]
plot_returns_per_episode({"clean": t["clean"], "attacked": t["attacked"], "single-obj. RTS": t["single_objective"],
                          "dual-obj. RTS": t["dual_objective"]}, title="late: two-step attack every 20 steps"); plt.show()

# %% [markdown]
# ## 4. The limits of the defence, said plainly
#
# - **Detection is the whole game.** RTS only acts on flagged steps. The paper's trigger is 60 units
#   out of range; a trigger inside the normal range of each dimension, small enough to stay under
#   the calibrated threshold, reaches the agent unchanged (exercise 1).
# - **An attacker who knows the threshold** can scale a trigger to sit just below it.
# - **Long bursts**: each recovered step predicts from the previous prediction; the error grows with
#   the burst length (exercise 2), and so does the action error the dual objective tries to contain.
# - **False alarms cost return**: each one replaces a true state by a prediction; `reproduce`
#   reports the clean return with the defender on and the false-positive rate.
# - **Lock-in** (section 2): the recovery rule the paper specifies never re-synchronises with reality
#   once its prediction has drifted past the threshold; an attacker who perturbs *just below* the
#   threshold exploits this (`reproduce`'s `threshold_aware` attacker: harmless undefended, ruinous
#   defended).
#
# ## Summary
#
# - Consecutive recoveries compound: the second step's state error exceeds the first's.
# - The two-step table, with CIs, beside the paper's numbers, is the honest comparison of single and dual.
#
# ## Exercises
#
# 1. **A stealthy trigger.** Attack with `in_range_trigger()` (velocities +1.5) and the dual defender.
#    What share of triggered steps is flagged?
# 2. **Longer bursts.** Measure the mean state error on step $k$ of a burst for $k = 1..5$
#    (`record_episodes(..., burst=5)`). How fast does it grow?
#
# Solutions: `solutions/05_solutions.ipynb`.
