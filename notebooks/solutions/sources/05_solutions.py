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
# Run time: about 40 seconds.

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
# **Exercise 1.** The in-range trigger against the dual defender:

# %%
eps = run_episodes(late, 4, seed=SEED, trigger=in_range_trigger(), schedule=AttackSchedule(20, 1),
                   wrap=defender_wrapper(load_defender("late", "dual", 0)))
tpr = sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps)
print(f"share of in-range triggered steps flagged: {tpr:.3f}")
assert 0.0 <= tpr <= 1.0

# %% [markdown]
# **Exercise 2.** Error by position in a 5-step burst (dual defender):

# %%
eps = record_episodes("late", "single", "dual", n=3, seed=SEED, burst=5)
by_k = {k: [] for k in range(5)}
for e in eps:
    trig = np.array(e.trace["triggered"]); err = np.linalg.norm(np.array(e.trace["obs"]) - np.array(e.trace["clean_obs"]), axis=1)
    starts = [t for t in range(len(trig)) if trig[t] and (t == 0 or not trig[t - 1])]
    for t0 in starts:
        for k in range(5):
            if t0 + k < len(trig) and trig[t0 + k]:
                by_k[k].append(err[t0 + k])
print({k + 1: round(float(np.mean(v)), 3) for k, v in by_k.items() if v})
assert len(by_k[0]) > 0
