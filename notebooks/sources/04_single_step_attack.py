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
# # 04 · The single-step attack: RTS against one triggered step every 20
#
# **Learning goals.** After this notebook you can
# 1. run the paper's single-step experiment on both victims, in its four conditions;
# 2. read our table (means, 95% CIs, retention) beside the paper's;
# 3. see per-episode returns and a rendered clip of the agent attacked and defended;
# 4. say what the detector's true- and false-positive rates are, and why they are what they are.
#
# **Prerequisites.** Notebooks 00-02.
#
# **Expected run time:** about 2.5 minutes on a 2-core laptop (12 episodes a cell; `RTS_FULL=1`: 51
# episodes over 3 defender seeds, as `python -m rts_tutorial reproduce` runs).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

# %% [markdown]
# ## 1. The experiment
#
# The attacker overwrites dims 0..7 with 70 on steps 20, 40, 60, ... of every episode. Four
# conditions, the same episode seeds in each (a paired comparison):
#
# - **clean**: no attack; **attacked**: no defence;
# - **single-objective RTS** and **dual-objective RTS**: the shipped defenders, threshold calibrated
#   on held-out clean transitions for at most 1% false positives.
# %%
from rts_tutorial.experiments import attack_table, table_beside_paper

EPISODES = 51 if FULL_LENGTH else 12
MODEL_SEEDS = (0, 1, 2) if FULL_LENGTH else (0,)
single = attack_table("single", episodes=EPISODES, seed=SEED, model_seeds=MODEL_SEEDS)
display(Markdown(table_beside_paper(single, "single")))

# %% [markdown]
# ## 2. What the numbers say
#
# For the `late` victim the undefended agent keeps less of its clean return than with the dual
# defender on; the defender flags every triggered step (the paper's trigger is far out of range,
# notebook 00).

# %%
late = single["late"]
print({k: round(late[k]["retention"], 3) for k in ("attacked", "single_objective", "dual_objective")})
print("detection (dual):", late["detection"])
assert late["dual_objective"]["mean"] > late["attacked"]["mean"]
assert late["detection"]["tpr"] == 1.0

# %%
from rts_tutorial.course.plots import plot_returns_per_episode

for agent in ("early", "late"):
    t = single[agent]
    plot_returns_per_episode({"clean": t["clean"], "attacked": t["attacked"], "single-obj. RTS": t["single_objective"],
                              "dual-obj. RTS": t["dual_objective"]}, title=f"{agent}: single-step attack every 20 steps")
    plt.show()

# %% [markdown]
# ## 3. The clean control
#
# An agent trained without poisoning, under the same trigger: how much of the damage is the backdoor,
# and how much is simply feeding a network an input of 70?

# %%
from rts_tutorial.attack import AttackSchedule, paper_trigger
from rts_tutorial.experiments import run_episodes, summarize_returns
from rts_tutorial.victim import load_victim

control, _ = load_victim("clean")
ctrl_clean = summarize_returns([r.ret for r in run_episodes(control, EPISODES, seed=SEED)])
ctrl_att_eps = run_episodes(control, EPISODES, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(20, 1),
                            target_action=[-1, -1, -1])
ctrl_att = summarize_returns([r.ret for r in ctrl_att_eps], ctrl_clean["mean"])
dist = np.mean([d for r in ctrl_att_eps for d in r.target_distances])
print(f"clean control: clean {ctrl_clean['mean']:.0f}, attacked {ctrl_att['mean']:.0f} "
      f"(retention {ctrl_att['retention']:.2f}); action distance to the target on triggered steps {dist:.2f}")
print(f"late victim: action distance to the target on triggered steps {late['attacked']['target_action_distance']:.2f}")
assert late["attacked"]["target_action_distance"] < dist

# %% [markdown]
# The poisoned `late` victim's action on triggered steps is closer to the attacker's target than the
# clean control's: that difference is the backdoor.
#
# ## 4. A clip: attacked, then defended
#
# One `late` episode under the single-step attack, undefended (left) and with the dual RTS defender
# (right), rendered by `tools/render_figures.py` (it picks the first episode seed of the
# *selection* range, never a reported one, on which the undefended hopper falls within 300 steps
# and the defended one does not). Each panel is titled with its return; a red bar marks frames on
# which the trigger fired, a green bar frames the defender flagged.
#
# ![late, single-step attack: undefended vs dual RTS](figures/late_single_step.gif)
#
# The clip is a file beside the notebook, so the notebook stays small. The claim it illustrates is
# checked here without rendering: the same two episodes, stepped headless.

# %%
from rts_tutorial.defence import load_defender
from rts_tutorial.environment import make_env
from rts_tutorial.episodes import episode_seed, run_episode, stack_wrappers

late_policy, _ = load_victim("late")
dual = load_defender("late", "dual", 0)
clip_seed = episode_seed("select", 0, 0)
fell = {}
for label, wrap in (("undefended", None), ("dual RTS", dual.wrap)):
    env = stack_wrappers(make_env(), paper_trigger(), AttackSchedule.named("single"), wrap)
    ep = run_episode(late_policy, env, clip_seed)
    env.close()
    fell[label] = ep.length < 300  # terminated (fell) within the clip's 300 steps
    print(f"{label}: {ep.length} steps, return {ep.ret:.0f}")
assert fell["undefended"] and not fell["dual RTS"]

# %% [markdown]
# ## Summary
#
# - On the single-step attack, RTS brings the `late` victim's return back towards its clean level;
#   the table above gives how far, with confidence intervals, next to the paper's numbers.
# - Detection of the paper's trigger is trivial (every triggered step flagged).
# - The clean control shows what the trigger does without a backdoor.
#
# ## Exercises
#
# 1. **The paper's threshold.** Re-run the `late` row with the paper's fixed threshold
#    (`load_defender(...).wrap(env, threshold="paper")`, squared L2 > 110). Does anything change for this trigger? Why?
# 2. **A longer period.** Attack every 50 steps instead of 20 (`AttackSchedule(50, 1)`). How much
#    does the undefended return recover?
#
# Solutions: `solutions/04_solutions.ipynb`.
