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
# # Solutions to notebook 05
#
# Run time: about 10 s.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.attack import AttackSchedule, in_range_trigger
from rts_tutorial.defence import defender_wrapper, load_defender
from rts_tutorial.experiments import record_episodes, run_episodes
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")

# %% [markdown]
# **Exercise 1.** The in-range trigger (dims 5-7 +1.5, every 20 steps), `late`, 8 episodes: clean,
# undefended, and with the dual defender (modern recipe, default operating point):

# %%
N = 8
clean = np.mean([e.ret for e in run_episodes(late, N, seed=SEED)])
und = run_episodes(late, N, seed=SEED, trigger=in_range_trigger(), schedule=AttackSchedule(20, 1))
eps = run_episodes(late, N, seed=SEED, trigger=in_range_trigger(), schedule=AttackSchedule(20, 1),
                   wrap=defender_wrapper(load_defender("late", "dual", 0)))
tpr = sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps)
ret = {"undefended": float(np.mean([e.ret for e in und]) / clean), "dual RTS": float(np.mean([e.ret for e in eps]) / clean)}
bundle = load_defender("late", "dual", 0)
size = float(np.sum(np.asarray(in_range_trigger().values) ** 2))
print(f"share of in-range triggered steps flagged: {tpr:.3f}; retention {({k: round(v, 2) for k, v in ret.items()})}")
print(f"squared size of the perturbation {size:.2f}; default threshold {bundle.threshold:.2f}")
assert tpr < 0.05 and size < bundle.threshold
assert abs(ret["dual RTS"] - ret["undefended"]) < 0.05

# %% [markdown]
# Almost none of the in-range triggered steps is flagged (under 5% here; 0.1% in the full run): the
# perturbation's squared size is below the default threshold, so even against a perfect prediction
# it would not be flagged; only where the prediction error happens to add to it does a flag fire. With and without the defender the agent keeps nearly the same return: the defender
# changes nothing, because it sees nothing. Here that is harmless, because this agent's backdoor was
# planted with the paper's trigger and an in-range nudge barely moves it; a backdoor planted with
# an in-range trigger would reach the agent just as unhindered.

# %% [markdown]
# **Exercise 2.** State error by position in a 5-step burst, dual defender, both recipes (3 episodes each):

# %%
growth, returns = {}, {}
for recipe in ("modern", "paper"):
    eps = record_episodes("late", "single", "dual", n=3, seed=SEED, burst=5, recipe=recipe)
    by_k = {k: [] for k in range(5)}
    for e in eps:
        trig = np.array(e.trace["triggered"]); err = np.linalg.norm(np.array(e.trace["obs"]) - np.array(e.trace["clean_obs"]), axis=1)
        starts = [t for t in range(len(trig)) if trig[t] and (t == 0 or not trig[t - 1])]
        for t0 in starts:
            for k in range(5):
                if t0 + k < len(trig) and trig[t0 + k]:
                    by_k[k].append(err[t0 + k])
    growth[recipe] = np.array([np.mean(by_k[k]) for k in range(5)])
    returns[recipe] = [e.ret for e in eps]
    print(f"{recipe}: mean state error on step k of a burst", {k + 1: round(float(v), 2) for k, v in enumerate(growth[recipe])},
          f"(returns {[round(e.ret) for e in eps]})")
for recipe, g in growth.items():
    print(f"{recipe}: added per step {np.round(np.diff(g), 2)}, step 5 / step 1 = {g[-1] / g[0]:.1f}")
    assert np.all(np.diff(g) > 0) and np.diff(g).max() < 2.5 * np.diff(g).min()
assert growth["modern"][-1] < growth["paper"][0]
assert max(returns["paper"]) < 0.5 * min(returns["modern"])

# %% [markdown]
# The error grows on every step of the burst, for both recipes, by a roughly constant amount per
# step (the largest step-to-step increase is under 2.5 times the smallest): about linear growth
# over five steps, not an explosion. The modern recipe's error is lower
# at every position (even its fifth step is below the paper recipe's first); the paper recipe's
# starts high, and its hopper falls in these episodes (returns under half the modern recipe's). With the modern recipe the agent survives
# five-step bursts (the full run: 99% of the clean return, notebook 05 section 6).
