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
# Run time: about 20 s.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.attack import AttackSchedule, paper_trigger
from rts_tutorial.defence import defender_wrapper, load_defender
from rts_tutorial.experiments import run_episodes
from rts_tutorial.experiments.results import load_results
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
dual = load_defender("late", "dual", 0)
s = load_results()["summary"]

# %% [markdown]
# **Exercise 1.** The default (calibrated) vs the paper's threshold, `late` dual defender (modern
# recipe), single-step attack, 6 episodes each:

# %%
res = {}
for name, h in (("default", None), ("paper 110", "paper")):
    eps = run_episodes(late, 6, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(20, 1), wrap=defender_wrapper(dual, h))
    res[name] = {"mean": np.mean([e.ret for e in eps]), "tpr": sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps)}
    print(f"{name} (threshold {dual.resolve_threshold(h):.1f}): mean return {res[name]['mean']:.0f}, "
          f"share of triggered steps flagged {res[name]['tpr']:.3f}")
assert res["paper 110"]["tpr"] == 1.0 and res["default"]["tpr"] == 1.0
assert abs(res["paper 110"]["mean"] / res["default"]["mean"] - 1) < 0.05

# %% [markdown]
# Both thresholds flag every triggered step, and the returns agree within 5%. The trigger's
# squared distance to a clean state is in the tens of thousands, far above either threshold:

# %%
from rts_tutorial.experiments import collect_clean_states

states = collect_clean_states(late, 1, seed=SEED)
sq = ((paper_trigger().apply(states) - states) ** 2).sum(axis=1)
print(f"squared distance trigger(s) - s: min {sq.min():.0f}; thresholds: default {dual.threshold:.2f}, paper 110")
assert sq.min() > 10_000 and sq.min() > 100 * max(dual.threshold, 110)

# %% [markdown]
# The full run agrees (50 episodes, 5 seeds): for the modern recipe's `late` dual defender the two
# operating points keep the same share of the return. For this trigger the threshold only decides
# how many *clean* steps are flagged; with an accurate model both thresholds flag almost none.

# %%
r = {o: s["recipes"]["modern"]["agents"]["late"][o]["single"]["dual_objective"]["retention"] for o in ("default", "paper_threshold")}
print({o: round(v, 3) for o, v in r.items()})
assert abs(r["default"] - r["paper_threshold"]) < 0.02

# %% [markdown]
# **Exercise 2.** Period 50 vs 20, undefended, 24 episodes each (the first trigger comes at step
# `offset` = the period):

# %%
eps = {P: run_episodes(late, 24, seed=SEED, trigger=paper_trigger(), schedule=AttackSchedule(P, 1, P)) for P in (20, 50)}
clean = np.mean([e.ret for e in run_episodes(late, 24, seed=SEED)])
mean = {P: np.mean([e.ret for e in es]) for P, es in eps.items()}
survived = {P: sum(e.length == 1000 for e in es) for P, es in eps.items()}
at_first = {P: sum(e.length <= P + 5 for e in es) for P, es in eps.items()}  # fell within 5 steps of the first trigger
for P in eps:
    print(f"period {P}: mean {mean[P]:.0f} (retention {mean[P] / clean:.2f}); {survived[P]} of 24 episodes last 1000 steps, "
          f"{at_first[P]} fall within 5 steps of the first trigger")
assert mean[50] > mean[20] and mean[50] / clean > 0.9 and survived[50] > survived[20]
assert at_first[20] > at_first[50] == 0

# %% [markdown]
# The undefended return recovers most of the way with a period of 50, and it does so because fewer
# episodes fall, not because each fall costs less: an episode either survives with most of its
# return or the hopper falls and the return stays small. With a period of 20 a good share of the
# episodes fall within a few steps of the *first* trigger, at step 20, while the hopper is still
# getting into its gait; with a period of 50 the first trigger comes at step 50, none falls there,
# and there are 2.5 times fewer triggered steps in all.
