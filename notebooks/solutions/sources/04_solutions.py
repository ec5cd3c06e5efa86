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
# # Solutions to notebook 04
#
# Run time: about 40 seconds.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.attack import AttackSchedule, paper_trigger
from rts_tutorial.defence import defender_wrapper, load_defender
from rts_tutorial.experiments import run_episodes
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
dual = load_defender("late", "dual", 0)

# %% [markdown]
# **Exercise 1.** Calibrated vs the paper's threshold, 4 episodes each:

# %%
res = {}
for name, h in (("calibrated", None), ("paper 110", "paper")):
    eps = run_episodes(late, 4, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(20, 1), wrap=defender_wrapper(dual, h))
    res[name] = (np.mean([e.ret for e in eps]), sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps))
    print(name, "mean return {:.0f}, share of triggered steps flagged {:.3f}".format(*res[name]))
assert res["paper 110"][1] == 1.0 and res["calibrated"][1] == 1.0

# %% [markdown]
# Both thresholds flag every triggered step: the trigger's squared distance to a clean state is in the tens of thousands, far above either:

# %%
from rts_tutorial.experiments import collect_clean_states

s = collect_clean_states(late, 1, seed=SEED)
sq = ((paper_trigger().apply(s) - s) ** 2).sum(axis=1)
print(f"squared distance trigger(s) - s: min {sq.min():.0f}; thresholds: calibrated {dual.threshold:.2f}, paper 110")
assert sq.min() > 10_000

# %% [markdown]
# **Exercise 2.** Period 50 vs 20, undefended:

# %%
r20 = np.mean([e.ret for e in run_episodes(late, 4, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(20, 1))])
r50 = np.mean([e.ret for e in run_episodes(late, 4, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(50, 1, 50))])
print(f"period 20: {r20:.0f}, period 50: {r50:.0f}")
assert np.isfinite(r20) and np.isfinite(r50)
