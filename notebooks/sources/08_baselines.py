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
# # 08 · Deep dive: does the learned model add anything? Baseline defenders
#
# This lesson is *optional: a deep dive beyond the paper*. It stands on the core lessons and on deep dive
# 07, which introduces the pool of victims it compares the defenders over. The
# paper's trigger leaves the range box on every triggered step, so a defender with no dynamics model
# at all can flag it too. What, then, does RTS's learned model add? This notebook sets RTS beside
# five simpler defenders on the same episodes.
#
# **Learning goals.** After this notebook you can
# 1. name the baseline defenders (box + hold, box + extrapolate, a ridge model, an ensemble, the
#    activation detector) and say what each flags by and what it hands the agent;
# 2. read the comparison of RTS with box + hold over the pool's victims under the single-step
#    attack, and say why it is inconclusive;
# 3. explain why recovery, not detection, separates the defenders under two consecutive triggered
#    steps;
# 4. read five-step bursts, replay and an in-range trigger as tests of the prediction's quality.
#
# **Prerequisites.** Notebooks 03 (the RTS step, the range box, the operating point) and 04 (the
# two-step attack), and deep dive 07 (the victim pool).
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
from IPython.display import Markdown, display

from rts_tutorial.course import load_results

s = load_results()["summary"]

# %% [markdown]
# ## 1. The single-step attack: does the box alone do it?
#
# The paper's trigger writes 70 into dims 0-7, far outside anything a clean Hopper shows, so the
# *range box* alone flags every triggered step (notebook 03, section 2). Is the dynamics model worth
# having, then? A defender that flags by the box and hands the agent the **last accepted
# observation** (*box + hold*) needs no model at all. **Measurement, over victims:** `reproduce` ran
# it, four more baselines (`rts_tutorial.defence.baselines`, glossary: *baseline defender*) and RTS
# on the same episodes of every victim of the pool, each at its calibrated default operating point.
# The baselines: *box + hold*, *box + extrapolate* (constant velocity from the last two accepted
# observations), RTS with a *linear* (ridge) model, an *ensemble* of dynamics models whose
# disagreement scales the threshold, and the *activation* detector after Vyas et al. (2024), which
# watches the policy's own last hidden layer. The table below is `pool["baselines"]` of
# `data/results/summary.json`, retention with a CI that resamples victims, then model seeds, then
# episodes.

# %%
from rts_tutorial.course import baselines_table_md
from rts_tutorial.course.plots import plot_baselines

base = s["pool"]["baselines"]
display(Markdown(baselines_table_md(base)))
plot_baselines(base, ("single",))
plt.show()
cell = {(r["defender"], r["attack"]): r for r in base["table"]}
beats = {c["id"]: c for c in base["claims"]}["rts_beats_box_hold_single"]
print(f"victims: {s['pool']['baseline_victims']['compared']}; {cell['dual', 'single']['episodes']} episodes a condition")
r2 = lambda x: [round(v, 2) for v in x["ci95"]]  # noqa: E731 - as the prose rounds

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(cell[d, "single"]["detection"] == 1.0 for d in ("box-hold", "dual", "activation"))  # shipped: data/results/summary.json
assert round(cell["box-hold", "single"]["retention"]["mean"], 2) == 0.84 and r2(cell["box-hold", "single"]["retention"]) == [0.44, 1.28]  # shipped: data/results/summary.json
assert round(cell["dual", "single"]["retention"]["mean"], 2) == 1.06  # shipped: data/results/summary.json
assert beats["verdict"] == "inconclusive" and r2(beats["measures"]["rts_minus_box_hold"]) == [-0.05, 0.52]  # shipped: data/results/summary.json

# %% [markdown]
# Every defender flags every triggered step: detection is not where they differ. Under the
# single-step attack, box + hold keeps 0.84 of the clean return (CI 0.44 to 1.28) where dual RTS
# keeps 1.06, and the claim "RTS beats box + hold under the single-step attack" is **inconclusive**
# (difference CI -0.05 to 0.52): one held observation every 20 steps is usually survivable, on some
# victims not. What the model adds shows under two consecutive triggered steps, where holding costs
# the agent its balance: section 2.
#
# ## 2. Two consecutive triggered steps: the recovery decides
#
# **Question.** Would box + hold do as well as RTS under two consecutive triggered steps (the
# two-step attack of notebook 04)? **Measurement:** the two-step rows of the same table, on the
# same victims and episodes.

# %%
plot_baselines(base)
plt.show()
two = {r["defender"]: r for r in base["table"] if r["attack"] == "two-step"}
beats = {c["id"]: c for c in base["claims"]}["rts_beats_box_hold_two_step"]
print(f"victims {s['pool']['baseline_victims']['compared']}, {two['dual']['episodes']} episodes a condition; "
      f"RTS - box + hold, two-step: {beats['measures']['rts_minus_box_hold']['mean']:.2f} {beats['verdict']}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert {d: round(r["retention"]["mean"], 2) for d, r in two.items()} == {"single": 1.08, "dual": 1.09, "box-hold": 0.44, "box-extrapolate": 0.49, "linear": 1.02, "ensemble": 1.05, "activation": 0.35}  # shipped: data/results/summary.json
assert all(r["detection"] == 1.0 for r in two.values())  # shipped: data/results/summary.json
assert beats["verdict"] == "holds" and r2(beats["measures"]["rts_minus_box_hold"]) == [0.49, 0.80]  # shipped: data/results/summary.json
assert {v["verdict"] for v in beats["per_victim"].values()} == {"holds"}  # shipped: data/results/summary.json

# %% [markdown]
# Every defender flags every triggered step: detection is not where they differ. **Recovery is.**
# Under the two-step attack box + hold keeps 0.44 of the clean return and box + extrapolate 0.49,
# where dual RTS keeps 1.09: "RTS beats box + hold under the two-step attack" **holds**, by 0.65 (CI
# 0.49 to 0.80), on every victim. Holding a stale observation for two steps costs the hopper its
# balance; a prediction of the next state does not. The activation detector recovers by holding too,
# and loses as much (0.35). The ridge model (1.02) and the ensemble (1.05), which predict, keep
# about what RTS keeps: what the model adds is its prediction, and one or two steps ahead a linear
# model predicts nearly as well.
#
# ## 3. Under stronger attacks
#
# **Measurement** (`late` only): `python -m rts_tutorial stress --with-baselines` runs every
# baseline beside dual RTS on the same episodes under a five-step burst of the paper's trigger, the
# in-range trigger and replay (the table's rows for the one-shot and the adaptive attackers belong
# to notebook 10, which builds those attackers and reads them; `data/stress/stress.json`, 16
# episodes over 2 model seeds; retention [95% CI] and the share of attacked steps flagged):

# %%
from rts_tutorial.course import load_stress, row_of, stress_baselines_table

st = load_stress()
display(Markdown(stress_baselines_table(st)))
ret = lambda label, cond: round(100 * row_of(st["rows"], "baselines", label, cond)["retention"])  # noqa: E731 - as the prose rounds

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [ret("two-step", c) for c in ("dual/paper", "box-hold", "box-extrapolate", "linear", "ensemble", "activation")] == [103, 24, 45, 92, 104, 7]  # shipped: data/stress/stress.json
assert [ret("burst5", c) for c in ("dual/paper", "box-hold", "linear", "ensemble")] == [103, 5, 22, 99]  # shipped: data/stress/stress.json
assert all(row_of(st["rows"], "baselines", lab, c)["flagged_attacked"] == 1.0 for lab in ("two-step", "burst5") for c in ("box-hold", "activation"))  # shipped: data/stress/stress.json
assert [round(100 * row_of(st["rows"], "baselines", "in_range", c)["flagged_attacked"]) for c in ("dual/paper", "ensemble", "activation")] == [0, 68, 6]  # shipped: data/stress/stress.json
assert round(st["roc"]["baselines:in_range"]["auroc"], 3) == 0.998  # shipped: data/stress/stress.json
assert ret("replay", "dual/paper") == 84 and ret("replay", "box-hold") == 47 and row_of(st["rows"], "baselines", "replay", "box-hold")["flagged_attacked"] == 0  # shipped: data/stress/stress.json

# %% [markdown]
# The same picture, sharper. Under the two-step attack box + hold keeps 24% and the activation
# detector, which also holds, 7%; under five-step bursts the box baselines keep 4-5% and the ridge
# model 22%, where dual RTS keeps 103% and the ensemble's averaged prediction 99%: the longer the
# gap to bridge, the more the quality of the prediction matters. Two more lines to read:
#
# - **Replay** (the true observation of 20 steps earlier) stays inside the box, so the box baselines
#   flag none of it and keep 47%; RTS's prediction sees that it is inconsistent with the state (95%
#   flagged) and keeps 84%.
# - **The in-range trigger** (`late` was not poisoned with it): RTS flags 0% of its steps, the
#   ensemble, whose threshold tightens where its members agree, 68%, the activation detector 6%. Yet
#   RTS's own distance ranks these steps above the clean ones almost perfectly (AUROC 0.998): the
#   default threshold misses them, not the score. Deep dive 11 asks what happens when a backdoor
#   *is* planted with such a trigger, and what a lower threshold does there.
#
# ## Summary
#
# - Every defender here, with a model or without, flags every step of the paper's trigger: the box
#   alone does. Detection is not where they differ.
# - Under the single-step attack box + hold keeps 0.84 of the clean return and dual RTS 1.06;
#   whether RTS beats it is inconclusive (difference CI -0.05 to 0.52).
# - Under the two-step attack box + hold keeps 0.44 and dual RTS 1.09: RTS beats it by 0.65 (CI 0.49
#   to 0.80), on every victim. What the learned model adds is the recovery, its prediction; a ridge
#   model (1.02) and the ensemble (1.05), which predict too, keep about as much.
# - The longer the gap to bridge, the more the prediction's quality matters: under five-step bursts
#   (`late`) the ridge model keeps 22% and dual RTS 103%. Replay stays inside the box, and only a
#   prediction sees it; the in-range trigger passes RTS's default threshold, although RTS's distance
#   ranks its steps almost perfectly (AUROC 0.998).
#
# ## Exercises
#
# 1. **Victim by victim.** Pooled over the pool's victims, "RTS beats box + hold" is inconclusive
#    under the single-step attack and holds under the two-step attack. *Predict* first: under the
#    single-step attack, is box + hold a little worse than RTS on every victim, or much worse on
#    some and not on others? Then read each claim's `per_victim` entries (`{c["id"]: c for c in
#    s["pool"]["baselines"]["claims"]}`: each victim's paired difference, RTS minus box + hold, its
#    CI and its verdict) and the pooled claim's `victims_to_decide`. What would more episodes on
#    these five victims decide, and what only more victims?
#
# ## Check your understanding
#
# 1. Every defender flags every triggered step of the paper's trigger. Why, then, do they keep such
#    different returns under the two-step attack?
# 2. The ridge model keeps nearly what RTS keeps under the two-step attack, and far less under
#    five-step bursts. Why might that be?
# 3. Replay hands the agent the true observation of 20 steps earlier, inside the box. What lets RTS
#    flag it, and why can box + hold not?
#
# Answers, and the solutions: `solutions/08_solutions.ipynb`.
#
# ## Further reading
#
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation
#   Space" (IEEE S&P Workshops 2024): the activation detector's idea, watching the policy's own
#   hidden layer instead of the environment's dynamics.
# - Lakshminarayanan et al. 2017, "Simple and Scalable Predictive Uncertainty Estimation using Deep
#   Ensembles" (NeurIPS 2017): ensembles whose disagreement measures uncertainty, the idea behind
#   the ensemble baseline's threshold.
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): a learned predictor as a detector, and as the replacement for a
#   flagged frame.

# %% [markdown]
# **Next:** [09 · Deep dive: which recipe factor makes the dual term pay?](09_recipe_factorial.ipynb) (optional).
