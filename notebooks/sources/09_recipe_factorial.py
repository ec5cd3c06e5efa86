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
# # 09 · Deep dive: which recipe factor makes the dual term pay?
#
# This lesson is *optional: a deep dive beyond the paper, standing on the core lessons alone*.
# Notebook 04's central result: under the two-step attack, with the paper's dynamics recipe at the
# paper's threshold, the single-objective defender keeps 21% of `late`'s return and the dual one
# 89%; with the modern recipe both keep about 100%. This notebook asks how far that result rests on
# the threshold and on $\lambda$, and which of the four factors the two recipes differ in makes the
# dual term pay.
#
# **Learning goals.** After this notebook you can
# 1. read the threshold sweep: where the central result holds, where too low a threshold ruins the
#    defence, and why the paper recipe's dual defender sits at a cliff;
# 2. read the $\lambda$ sweep, and say why each $\lambda$ is confounded with its own threshold;
# 3. read a factorial design's main effects and their CIs against a rule committed in advance;
# 4. say what the factorial shows (the weight decay) and what it cannot (that the model's accuracy
#    is the cause).
#
# **Prerequisites.** Notebooks 02 (the two recipes and their four factors, the objectives and
# $\lambda$), 03 (the operating point) and 04 (the two-step attack, the central result).
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import load_results, record_episodes

s = load_results()["summary"]
pct = lambda x: f"{x:.0%}"  # noqa: E731 - how the prose rounds a retention


def two(recipe, agent, o):
    return s["recipes"][recipe]["agents"][agent][o]["two-step"]


# %% [markdown]
# ## 1. How the result moves with the threshold and with $\lambda$
#
# **Question.** Is notebook 04's central result a property of one threshold, and of
# $\lambda = 1$? **Measurement:** `python -m rts_tutorial ablate` (`data/ablation/ablation.json`):
# retention of `late` under the two-step attack against the squared-L2 threshold (log axis, 32
# episodes per point, model seed 0; the next cell replays one point to check both: on the machine
# that made the file the replay gives its mean to the digit, elsewhere a mean within sampling noise
# of it), and the dual objective's weight $\lambda$ swept at the default operating point.

# %%
from rts_tutorial.course import load_ablation

ab = load_ablation()
th = [r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step"]
# 32 episodes per point, model seed 0: replay one point (paper recipe, single objective, 110) with model seed 0
point = next(r for r in th if (r["recipe"], r["objective"], r["threshold"]) == ("paper", "single", 110.0))
replay = record_episodes("late", "two-step", "single", n=ab["config"]["episodes"], seed=ab["config"]["seed"],
                         model_seed=0, recipe="paper", operating_point=110.0)
rets = np.array([e.ret for e in replay])
noise = 1.96 * np.sqrt(2) * rets.std(ddof=1) / np.sqrt(len(rets))  # 95% half-width of the difference of two such means
print(f"sweep point (paper, single, 110): mean {point['mean']:.2f}; replayed with model seed 0, "
      f"{len(replay)} episodes: {rets.mean():.2f} (difference {rets.mean() - point['mean']:+.1f}; sampling noise +-{noise:.0f})")
undefended = next(r["retention"] for r in th if r["recipe"] == "none")
curve = {(r_, o_): sorted((r["threshold"], r["retention"]) for r in th if r["recipe"] == r_ and r["objective"] == o_)
         for r_ in ("paper", "modern") for o_ in ("single", "dual")}
fig, ax = plt.subplots(figsize=(8, 3.6))
for (r_, o_), pts in curve.items():
    ax.plot(*zip(*pts), marker="o", ls="-" if r_ == "paper" else "--", label=f"{r_} recipe, {o_} objective")
ax.axhline(undefended, color="k", lw=0.8, ls=":", label="undefended")
ax.axvline(110, color="tab:red", lw=0.8, label="paper's threshold 110")
h0 = {r_: s["operating_point"]["thresholds"][r_]["late"]["dual"][0][s["operating_point"]["rule"]] for r_ in ("paper", "modern")}
for r_, ls in (("paper", "-."), ("modern", ":")):
    ax.axvline(h0[r_], color="grey", lw=0.8, ls=ls, label=f"default threshold, {r_} dual (seed 0): {h0[r_]:.0f}")
ax.set(xscale="log", xlabel="threshold (squared L2)", ylabel="retention", title="late, two-step attack")
ax.legend(fontsize=7); fig.tight_layout(); plt.show()
for k, pts in curve.items():
    print(k, " ".join(f"{h:g}:{v:.2f}" for h, v in pts))

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ab["config"]["episodes"] == len(replay) == 32  # shipped: data/ablation/ablation.json
assert abs(rets.mean() - point["mean"]) < noise  # live: CI (|difference| 14-66 measured under 3 BLAS kernels, against noise of 106-244)


# %%
def at(recipe, obj, h):
    return next(r for r in th if r["recipe"] == recipe and r["objective"] == obj and r["threshold"] == h)

high = [h for h in ab["config"]["threshold_values"] if h >= 110]
print("thresholds 110 .. 10000, retention range:",
      {k: f"{min(v for h, v in pts if h >= 110):.2f} .. {max(v for h, v in pts if h >= 110):.2f}" for k, pts in curve.items()})
print(f"paper dual at 30: {at('paper', 'dual', 30.0)['retention']:.2f}; full run at its default (~{h0['paper']:.0f}): "
      f"{two('paper', 'late', 'default')['dual_objective']['retention']:.2f}; at 110: {at('paper', 'dual', 110.0)['retention']:.2f}")
low = {k: at(*k, 1.0) for k in curve}
print("threshold 1:", {k: (round(r["retention"], 2), round(r["false_alarm_rate"], 2)) for k, r in low.items()}, "(retention, untriggered steps flagged)")
collapsed = [k for k, r in low.items() if r["retention"] < 0.05]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(at("paper", "single", h)["retention"] < 0.25 for h in high)  # shipped: data/ablation/ablation.json
assert all(at("paper", "dual", h)["retention"] > 0.9 for h in high)  # shipped: data/ablation/ablation.json
assert all(at("modern", o, h)["retention"] > 0.99 for o in ("single", "dual") for h in ab["config"]["threshold_values"] if h >= 10)  # shipped: data/ablation/ablation.json
assert at("paper", "dual", 30.0)["retention"] < 0.05 < 0.5 < two("paper", "late", "default")["dual_objective"]["retention"]  # shipped: data/ablation/ablation.json (and data/results/summary.json)
assert round(h0["paper"]) == 38 and pct(at("paper", "dual", 30.0)["retention"]) == "1%"  # shipped: data/results/summary.json (and data/ablation/ablation.json)
assert max(r["retention"] for r in low.values()) <= 0.7 and len(collapsed) == 3  # shipped: data/ablation/ablation.json
assert all(low[k]["false_alarm_rate"] > 0.3 for k in collapsed)  # shipped: data/ablation/ablation.json
assert all(r["flagged_share"] == 1.0 for r in th if r["recipe"] != "none" and r["threshold"] >= 10)  # shipped: data/ablation/ablation.json

# %% [markdown]
# - **The central result is not a property of one threshold.** From 110 up to 10,000 the paper
#   recipe's single-objective defender keeps under 25% and its dual one over 90%; the modern
#   recipe keeps over 99% with either objective from a threshold of 10 up. From 10 up every
#   triggered step is flagged at every threshold (the trigger is tens of thousands away, and out of
#   the clean range, which the defender also checks), so the curves are flat there: the objective,
#   not the detection, makes the difference.
# - **Too low a threshold ruins the defence.** At a threshold of 1 every defender keeps at most
#   70%, and three of the four keep under 5%: those flag a large share of the untriggered steps too
#   (false alarms that lock the defender out), and the agent acts open loop on predictions.
# - **The paper recipe's dual defender sits at a cliff.** It keeps 1% at a threshold of 30 and over
#   90% at 110; its default threshold (about 38) lies between, where the full run gives 66%. A less
#   accurate model needs a higher threshold, and the return depends steeply on it. The modern
#   recipe's curves are flat from 10 all the way to 10,000.

# %%
from rts_tutorial.course.plots import plot_lambda_sweep

lam = ab["lambda"]
plot_lambda_sweep(lam)
plt.show()
for r in sorted(lam, key=lambda r: (r["recipe"], r["lambda"], r["model_seed"])):
    print(f"{r['recipe']:6s} lambda {r['lambda']:<5g} seed {r['model_seed']}: state L2 {r['state_l2']:.3f}, "
          f"action L2 {r['action_l2']:.3f}, threshold {r['threshold']:.1f}, two-step retention {r['two_step_retention']:.2f}")

# %%
def lam_rows(recipe, x):
    return [r for r in lam if r["recipe"] == recipe and r["lambda"] == x]

def lam_mean(recipe, x, k):
    return float(np.mean([r[k] for r in lam_rows(recipe, x)]))

L = ab["config"]["lambdas"]
for recipe in ("paper", "modern"):
    print(recipe, "mean over seeds:", {x: (round(lam_mean(recipe, x, "state_l2"), 2), round(lam_mean(recipe, x, "action_l2"), 2),
                                          round(lam_mean(recipe, x, "two_step_retention"), 2)) for x in L}, "(state L2, action L2, retention)")
best = max(L, key=lambda x: lam_mean("paper", x, "two_step_retention"))
print("paper recipe: best lambda", best)
spread10 = [r["two_step_retention"] for r in lam_rows("paper", 10.0)]
print("paper recipe, lambda 10, retention per seed:", np.round(spread10, 2))
worst10 = min(lam_rows("paper", 10.0), key=lambda r: r["two_step_retention"])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert pct(lam_mean("paper", 0.0, "two_step_retention")) == "20%"  # shipped: data/ablation/ablation.json
assert all(lam_mean("paper", x, "two_step_retention") > lam_mean("paper", 0.0, "two_step_retention") for x in L if x > 0)  # shipped: data/ablation/ablation.json
assert best in (0.1, 1.0)  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 0.1, "action_l2") < 0.75 * lam_mean("paper", 0.0, "action_l2")  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 0.1, "state_l2") < 1.05 * lam_mean("paper", 0.0, "state_l2")  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 100.0, "state_l2") > 5 * lam_mean("paper", 0.0, "state_l2")  # shipped: data/ablation/ablation.json
assert lam_mean("paper", 100.0, "two_step_retention") < lam_mean("paper", 1.0, "two_step_retention") - 0.2  # shipped: data/ablation/ablation.json
assert max(spread10) - min(spread10) > 0.3  # shipped: data/ablation/ablation.json
assert all(r["two_step_retention"] > 0.95 for r in lam if r["recipe"] == "modern" and r["lambda"] <= 10)  # shipped: data/ablation/ablation.json
assert max(r["action_l2"] for r in lam if r["recipe"] == "modern") < 0.25  # shipped: data/ablation/ablation.json
assert all(0.92 < r["two_step_retention"] < 0.96 for r in lam_rows("modern", 100.0))  # shipped: data/ablation/ablation.json

# %%
lam0 = [r["two_step_retention"] for r in lam_rows("paper", 0.0)]
print(f"paper recipe: lambda 10, seed {worst10['model_seed']} keeps {worst10['two_step_retention']:.2f}; lambda 0 keeps {np.round(lam0, 2)}")
h_lam = {r: [lam_mean(r, x, "threshold") for x in L] for r in ("paper", "modern")}
print("calibrated threshold, mean over seeds, per lambda:", {r: np.round(v, 1).tolist() for r, v in h_lam.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert worst10["model_seed"] == 1 and pct(worst10["two_step_retention"]) == "7%" and worst10["two_step_retention"] < min(lam0)  # shipped: data/ablation/ablation.json
assert all(np.diff(h_lam["paper"]) > 0) and all(30 < x < 40 for x in h_lam["paper"][:3]) and h_lam["paper"][-1] > 110  # shipped: data/ablation/ablation.json
assert min(r["threshold"] for r in lam if r["recipe"] == "modern") >= 10  # shipped: data/ablation/ablation.json (where the modern curves are flat)

# %% [markdown]
# - **Each $\lambda$ is measured at its own threshold.** The sweep runs at the default operating
#   point, so each model gets the threshold calibrated for it, and a larger $\lambda$ (a larger
#   state error) gets a larger one: with the paper recipe the mean threshold rises from between 30
#   and 40 at $\lambda \le 1$ to above 110 at $\lambda = 100$. For the paper recipe the threshold
#   and $\lambda$ are confounded: its return depends steeply on the threshold between 30 and 110
#   (the cliff above), so part of what each $\lambda$ point shows is its threshold. The modern
#   recipe's thresholds are all at least 10, where its threshold curves are flat.
# - **Paper recipe: any action term helps on average, but more is not better.** Every $\lambda > 0$
#   keeps more than $\lambda = 0$ (the single objective, about 20%) in the mean over the two model
#   seeds, not seed by seed: at $\lambda = 10$ seed 1 keeps 7%, less than either $\lambda = 0$
#   model. At $\lambda = 0.1$ the action error falls by a third at almost no cost in state error;
#   the best mean retention is at $\lambda = 0.1$ or 1. At $\lambda = 100$ the state error is over
#   five times that of $\lambda = 0$ and the retention falls again, although its threshold is above
#   110. Two model seeds per point are few: at $\lambda = 10$ they disagree by more than 30 points,
#        so read the curve's shape, not its points.
# - **Modern recipe: $\lambda$ hardly matters.** Every model up to $\lambda = 10$ keeps over 95%;
#   the action error stays under 0.25 at every $\lambda$, so there is nothing to trade; only
#   $\lambda = 100$, whose state error is the largest, costs several points (it keeps 93-95%).
#
# ## 2. The recipe factorial: which factor makes the dual term pay?
#
# **Question.** Notebook 04 (section 3) found that the dual term matters with the paper's recipe and
# hardly with the modern one, and explained it by how accurate the single model is. But the two
# recipes differ in four factors at once (standardised inputs, predicting the state change, learning
# rate 2e-4 vs 1e-3, weight decay 0.01 vs 0): which of them makes the difference, and does the
# model's accuracy explain it? Notebook 02 (its section 5) found that the weight decay is the factor
# that most changes the model's error. **Measurement:** `python -m rts_tutorial ablate --studies
# factorial` trains all 16 combinations of the four factors, both objectives, 3 model seeds each, on
# two victims: `late`, and `poisoned_s2`, the second of the pool's independently poisoned training
# runs (deep dive 07; `early` is a checkpoint of `late`'s own run, so it would not be a second
# victim). Each model is calibrated at the **default operating point** on the same clean calibration
# data, and both objectives play the two-step attack on the same 10 episodes. One *point* per
# (combination, model seed, victim): the paired dual - single retention difference (the dual term's
# *gain*), against the single model's held-out error (`data/factorial/factorial.json`; the design
# and its rule were committed before it ran).
#
# **How to read the table.** A factor's *effect* is the mean gain at its modern level minus the mean
# gain at its paper level, over the 8 combinations of the other three factors, the model seeds and
# (pooled) both victims: a negative effect means the modern level shrinks the gain. The CIs resample
# the model seeds within each combination and the episodes; the two victims are fixed, so the CIs
# say nothing about other victims. The committed rule: a factor *explains* the gain when its CI
# excludes 0.

# %%
from rts_tutorial.course import FACTOR_LABELS, RECIPES, effects_table, load_factorial, plot_factorial, within_levels

factorial = load_factorial()
plot_factorial(factorial)
plt.show()
display(Markdown(effects_table(factorial)))
print("factors whose effect's CI excludes 0:", [FACTOR_LABELS[f] for f in factorial["effects"]["explaining"]],
      f"({len(factorial['points'])} points)")

# %%
fx = lambda e: [round(e["mean"], 2), *(round(v, 2) for v in e["ci95"])]  # noqa: E731 - as the prose rounds
pooled, by_victim = factorial["effects"]["effects"], factorial["effects_by_victim"]
trend = {t["error"]: t for t in factorial["trends"]}
corner = {}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert len(factorial["points"]) == 96 and factorial["episodes"] == 10 and factorial["model_seeds"] == [0, 1, 2]  # shipped: data/factorial/factorial.json
assert factorial["effects"]["explaining"] == ["normalize", "weight_decay"]  # shipped: data/factorial/factorial.json
assert fx(pooled["weight_decay"]) == [-0.45, -0.55, -0.35] and fx(pooled["normalize"]) == [-0.15, -0.26, -0.04]  # shipped: data/factorial/factorial.json
assert [fx(by_victim[v]["effects"]["weight_decay"]) for v in ("late", "poisoned_s2")] == [[-0.63, -0.75, -0.51], [-0.27, -0.42, -0.12]]  # shipped: data/factorial/factorial.json
assert [fx(by_victim[v]["effects"]["normalize"]) for v in ("late", "poisoned_s2")] == [[-0.11, -0.23, 0.02], [-0.19, -0.37, -0.01]]  # shipped: data/factorial/factorial.json
assert [round(by_victim[v]["effects"]["predict_delta"]["mean"], 2) for v in ("late", "poisoned_s2")] == [0.38, -0.29]  # shipped: data/factorial/factorial.json
assert all(by_victim[v]["effects"]["predict_delta"]["verdict"] != "no effect shown" for v in by_victim)  # shipped: data/factorial/factorial.json
assert pooled["lr"]["verdict"] == "no effect shown" and round(factorial["error_effects"]["action_l2"]["predict_delta"]["ratio"], 2) == 0.51  # shipped: data/factorial/factorial.json
assert [round(v, 2) for v in (trend["state_l2"]["slope"], *trend["state_l2"]["slope_ci95"])] == [1.11, 0.88, 1.35]  # shipped: data/factorial/factorial.json
assert [round(v, 2) for v in (trend["action_l2"]["slope"], *trend["action_l2"]["slope_ci95"])] == [0.44, 0.34, 0.54]  # shipped: data/factorial/factorial.json

# %%
for recipe in ("paper", "modern"):
    for v in factorial["victims"]:
        mine = [p for p in factorial["points"] if p["victim"] == v and all(p[k] == RECIPES[recipe][k] for k in RECIPES[recipe])]
        corner[recipe, v] = [round(float(np.mean([np.mean(p[o]["returns"]) / p["clean_mean"] for p in mine])), 2) for o in ("single", "dual")]
print("the two recipes' own corners, retention [single, dual]:", corner)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert corner == {("paper", "late"): [0.23, 0.42], ("paper", "poisoned_s2"): [0.02, 0.58], ("modern", "late"): [1.06, 1.06], ("modern", "poisoned_s2"): [0.8, 0.94]}  # shipped: data/factorial/factorial.json

# %% [markdown]
# **Does the model's accuracy explain the gain, or the weight decay?** Over all 96 points the gain
# rises with the single model's held-out state error (left panel: slope 1.11 retention per unit of
# state L2, CI 0.88 to 1.35; right panel, action error: 0.44, CI 0.34 to 0.54). But the weight decay
# splits the points into two groups of state error (filled: with it, hollow: without), so the
# pooled line is mostly that contrast again. **Inside each group**, per victim:

# %%
inside = within_levels(factorial["points"], "weight_decay", "state_l2")
for w in inside:
    print(f"{w['victim']:11s} weight decay {w['level']:g}: {w['points']} points, state L2 {w['error_range'][0]:.2f}-{w['error_range'][1]:.2f}, "
          f"r = {w['r']:+.2f} [{w['r_ci95'][0]:+.2f}, {w['r_ci95'][1]:+.2f}]")
r_of = {(w["victim"], w["level"]): w for w in inside}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert max(w["error_range"][1] for w in inside if w["level"] == 0) < min(w["error_range"][0] for w in inside if w["level"] > 0)  # shipped: data/factorial/factorial.json

# %%
span = {lvl: [round(min(w["error_range"][0] for w in inside if w["level"] == lvl), 2), round(max(w["error_range"][1] for w in inside if w["level"] == lvl), 2)] for lvl in (0.01, 0.0)}
below = sum(p["dual_minus_single"] < 0 for p in factorial["points"])
print(f"points where the gain is below 0: {below} of {len(factorial['points'])}")
thr = {(v, wd): float(np.median([p["single"]["threshold"] for p in factorial["points"] if (p["victim"], p["weight_decay"]) == (v, wd)]))
       for v in ("late", "poisoned_s2") for wd in (0.0, 0.01)}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert span == {0.01: [0.63, 0.88], 0.0: [0.19, 0.53]}  # shipped: data/factorial/factorial.json
assert all(w["r_ci95"][0] < 0 < w["r_ci95"][1] for k, w in r_of.items() if k[0] == "late")  # shipped: data/factorial/factorial.json
assert round(r_of["poisoned_s2", 0.01]["r"], 2) == 0.79 and r_of["poisoned_s2", 0.01]["r_ci95"][0] > 0  # shipped: data/factorial/factorial.json
assert below == 36  # shipped: data/factorial/factorial.json

# %%
print("median calibrated threshold of the single models (victim, weight decay):", {k: round(t, 1) for k, t in thr.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [round(thr[v, 0.01] / thr[v, 0.0], 1) for v in ("late", "poisoned_s2")] == [1.9, 2.5]  # shipped: data/factorial/factorial.json

# %% [markdown]
# What the factorial says, and what it cannot:
#
# - **The weight decay's main effect meets the committed rule on both victims, by different
#   amounts**: dropping it (0.01 to 0) lowers the gain by 0.63 on `late` (CI 0.51 to 0.75) and by
#   0.27 on `poisoned_s2` (CI 0.12 to 0.42); pooled by 0.45 (CI 0.35 to 0.55). A main effect is an
#   average over the other factors: at the paper recipe itself, dropping only the weight decay
#   removes the gain on `late` and leaves it on `poisoned_s2` (exercise 2 asks you to check), so
#   "explains the gain" holds on average, not at every recipe.
# - **Whether it is the accuracy that matters, this design cannot tell.** With weight decay every
#   single model's state L2 is 0.63-0.88, without it 0.19-0.53: the factor and the error move
#   together. Inside one group, the gain does not follow the error on `late` (both CIs of r include
#   0); on `poisoned_s2` with weight decay it does (r = 0.79). And predicting the state change,
#   which halves the action error (notebook 02), *raises* the gain on `late` (+0.38) and lowers it
#   on `poisoned_s2` (-0.29): the accuracy story predicts the second, not the first. That difference
#   between the victims (0.67) is larger than the pooled weight-decay effect; pooled, the factor
#   shows no effect.
# - **The threshold moves with the weight decay too.** Each model's threshold is calibrated on clean
#   data to the same false-positive rate, and with weight decay it comes out 1.9 times as high on
#   `late` and 2.5 times on `poisoned_s2` (the single models' medians, printed above): the same
#   deviation is flagged less often. So the factor changes the model's error *and* where it draws
#   the line, and this design cannot say which of the two (or the model's accuracy) carries the
#   gain.
# - **Standardising the inputs** meets the rule pooled (-0.15, CI -0.26 to -0.04), as one of four
#   unadjusted CIs and 0.04 from 0; its CI excludes 0 on `poisoned_s2` only (`late`: the same sign,
#   a CI that includes 0). **The learning rate** shows no effect.
# - **The gain can be negative**: in 36 of the 96 points dual - single is below 0 (10 episodes a
#   point, so some of that is noise); for the combination of standardised inputs, the absolute next
#   state and no weight decay on `late`, it is about -0.8.
# - **The operating point.** Everything here is at the default operating point, as the shipped
#   defenders are calibrated. Notebook 04's +68 points (its section 3) was at the paper's threshold
#   of 110; at the default, the paper recipe's own corner of the design keeps [single, dual] =
#   [0.23, 0.42] on `late` and [0.02, 0.58] on `poisoned_s2`, the modern recipe's [1.06, 1.06] and
#   [0.80, 0.94] (printed above).
#
# So notebook 04's recipe finding holds on a second victim and has a name: the paper's weight decay
# is the factor whose removal most shrinks the dual term's gain. "An inaccurate model needs the dual
# term" is consistent with it, but not shown by it: accuracy and weight decay cannot be separated in
# this design, and within one weight-decay level the evidence is mixed. Two victims and 3 model
# seeds; the interactions would need more victims.
#
# ## Summary
#
# - The central result is not a property of one threshold: from 110 to 10,000 the paper recipe's
#   single-objective defender keeps under 25% of `late`'s return under the two-step attack and its
#   dual one over 90%, and the modern recipe keeps over 99% with either objective from 10 up.
# - Too low a threshold ruins the defence: at 1, every defender keeps at most 70% and three of the
#   four under 5%, locked out by their own false alarms. The paper recipe's dual defender sits at a
#   cliff: 1% at 30, over 90% at 110, 66% at its default (about 38).
# - With the paper recipe any $\lambda > 0$ helps on average, but more is not better; with the
#   modern recipe $\lambda$ hardly matters. Each $\lambda$ runs at its own threshold, so for the
#   paper recipe the two are confounded.
# - Of the four recipe factors, the weight decay is the one whose removal most shrinks the dual
#   term's gain (by 0.63 on `late` and 0.27 on `poisoned_s2`, an average over the other factors).
#   The gain rises with the single model's error over all points, but the weight decay moves the
#   error and the calibrated threshold together, so the design cannot say that accuracy is the
#   cause.
#
# ## Exercises
#
# 1. **The cliff.** In section 1 the paper recipe's dual defender keeps 1% of the return at a
#    threshold of 30 and over 90% at 110; at its default (about 38) the full run gives 66%.
#    *Predict* where the episodes go wrong at 30: on the triggered steps, or somewhere else? Then
#    find out: (a) on clean, undefended episodes, compute the model's one-step squared error
#    $\lVert s_{t+1} - T(s_t, a_t) \rVert_2^2$ step by step; where is it largest, and how does that
#    compare with 30 and with the default threshold? (b) Run the defender at 30 and look at where
#    its first flag falls. (c) At the paper's threshold, measure the squared distance on the first
#    clean step after each burst (`after_burst_distances`): what share of bursts would the default
#    threshold flag there, and 110? What does that make of an episode's 49 bursts?
# 2. **One factor at a time.** Section 2's effects average over the other three factors. *Predict*
#    first: starting from the paper's recipe, which single switch to the modern level removes the
#    dual term's gain on `late`, and is it the same one on `poisoned_s2`? Then compute it from the
#    shipped points (`one_at_a_time(factorial["points"], RECIPES["paper"])` in
#    `rts_tutorial.experiments.factorial_design`: the mean gain over the 3 model seeds, and the
#    single model's state L2, at the paper recipe and with each factor switched alone). Where does
#    this view agree with the main effects, and where not? What does it say about "the accuracy
#    decides"?
#
# ## Check your understanding
#
# 1. From 110 up to 10,000 the threshold curves of section 1 hardly move. Why does raising the
#    threshold change nothing there, and what then separates the curves?
# 2. The $\lambda$ sweep runs each model at its own calibrated threshold. Why does that make the
#    paper recipe's $\lambda$ curve hard to read, and not the modern recipe's?
# 3. Dropping the weight decay meets the committed rule on both victims. Why does that not show that
#    the single model's accuracy decides the dual term's gain?
#
# Answers, and the solutions: `solutions/09_solutions.ipynb`.
#
# ## Further reading
#
# - Montgomery, *Design and Analysis of Experiments* (Wiley): factorial designs, main effects and
#   interactions, and why a main effect is an average over the other factors.
# - Loshchilov and Hutter 2019, "Decoupled Weight Decay Regularization" (ICLR 2019): why the weight
#   decay of `torch.optim.Adam`, which the paper recipe uses, is an L2 penalty added to the
#   gradient, and how it differs from the decoupled decay of AdamW.
# - Henderson et al. 2018, "Deep Reinforcement Learning that Matters" (AAAI 2018): how much results
#   in deep RL move with seeds and implementation details, the reason for the sweeps and the
#   factorial here.

# %% [markdown]
# **Next:** [10 · Deep dive: breaking RTS](10_breaking_rts.ipynb) (optional).
