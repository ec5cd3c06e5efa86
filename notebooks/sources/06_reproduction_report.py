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
# # 06 · The reproduction report: what reproduces, what does not, and why
#
# **Learning goals.** After this notebook you can
# 1. say how each verdict of the claims table is decided, and check that none is typed in by hand;
# 2. give every claim's verdict *and its cause* (recipe, operating point, false alarms, too few
#    episodes, the trigger itself);
# 3. list the departures from the paper and its code that could move a verdict;
# 4. say what the reproduction leaves open.
#
# **Prerequisites.** Notebooks 00-05, above all 02-04. Nothing is run here: every number comes from
# the shipped full run (`python -m rts_tutorial reproduce`: `data/results/summary.json`) and sweeps
# (`data/ablation/ablation.json`).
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

from rts_tutorial.course import load_results
from rts_tutorial.course.notation import notation_table

s = load_results()["summary"]
display(Markdown(notation_table(["$s_t$", "$o_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$\\pi$", "$h$", "$\\lambda$"])))

# %% [markdown]
# ## 1. How a verdict is made
#
# **Question.** When the table says "reproduces", who decided that? **Answer:** a rule stated with
# each claim (`rts_tutorial.experiments.claims.CLAIMS`), applied by code to the full run's numbers:
# 50 episodes per condition, paired by episode seed across conditions, 5 seeds of each dynamics
# model pooled. Values are *retentions*: mean return over the agent's clean mean return.

# %%
from rts_tutorial.course import CLAIMS, checks, claims

display(Markdown("| claim | verdict rule |\n|---|---|\n" + "\n".join(f"| {st} | {rule} |" for st, rule in CLAIMS.values())))
print("episodes per cell:", s["config"]["episodes_per_cell"], "| model seeds:", s["config"]["model_seeds"])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert s["config"]["episodes_per_cell"] == 50 and s["config"]["model_seeds"] == [0, 1, 2, 3, 4]
assert claims(s) == s["claims"] and checks(s) == s["checks"]  # recomputed from the numbers: nothing typed in

# %% [markdown]
# The last line recomputes every verdict and check from the numbers and finds the stored ones.
#
# ## 2. The claims table, at a glance
#
# Each row is one claim of the paper for one agent (`late`, clean return about 3,200; `early`, about
# 1,370) and, for defence claims, one operating point: the paper's threshold $h = 110$ on
# $\lVert o_t - p_t \rVert_2^2$, or the default $h$, calibrated for a per-step false-positive rate of
# $10^{-4}$ on clean episodes. Two dynamics recipes (notebook 02): *paper* (the paper's code's) and
# *modern* (standardised inputs, the state change, no weight decay).

# %%
from rts_tutorial.course import claims_table
from rts_tutorial.course.verdicts import plot_verdict_grid, verdict_counts

display(Markdown(claims_table(s)))
plot_verdict_grid(s); plt.show()
ag = s["agents"]
print("clean return:", {a: round(ag[a]["clean"]["mean"]) for a in ag})
counts = verdict_counts(s)
print(counts)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert round(ag["late"]["clean"]["mean"], -2) == 3200 and round(ag["early"]["clean"]["mean"], -1) == 1370  # shipped: data/results/summary.json
assert counts["paper"] == {"reproduces": 5, "partly": 1, "does not": 0, "inconclusive": 6}  # shipped: data/results/summary.json
assert counts["modern"] == {"reproduces": 4, "partly": 2, "does not": 0, "inconclusive": 6}  # shipped: data/results/summary.json

# %% [markdown]
# A verdict is read off a 95% CI: the rule's region that holds the whole CI, else **inconclusive**
# (defended CIs resample the five model seeds, then their episodes). Of 12 rows, the paper recipe
# reproduces 5, is *partly* there on 1 and leaves 6 open; the modern recipe: 4, 2 and 6. No row
# "does not": where a claim looked absent, its CI also reaches the rule's other side. The modern
# recipe makes the *more accurate* model and agrees *less* with the paper (section 3.3).
#
# **Question.** Where do our numbers and the paper's part? **Measurement:** every retention the
# table quotes at the paper's threshold, ours against the paper's (model errors aside, section 5).

# %%
from rts_tutorial.course.verdicts import paper_vs_ours, plot_paper_vs_ours

plot_paper_vs_ours(s); plt.show()
pts = paper_vs_ours(s)
gap = {(p["label"], p["recipe"]): p["ours"] - p["paper"] for p in pts}
far = {k: round(v, 2) for k, v in gap.items() if abs(v) > 0.3}
print(f"{len(pts)} retentions; more than 0.3 off the paper's:", far)
late_single = gap["two-step: dual rescues, single collapses | late | single", "paper"]
print(f"paper recipe, late, two-step, single objective: ours - paper's = {late_single:+.3f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert sum(abs(v) <= 0.15 for v in gap.values()) == 13 and len(far) == 3 and min(far.values()) > 0.5  # shipped: data/results/summary.json
assert all(p["claim"] == "two_step_dual_rescues" and p["which"] == "single" for p in pts if abs(p["ours"] - p["paper"]) > 0.3)  # shipped: data/results/summary.json
assert abs(late_single) < 0.02  # shipped: data/results/summary.json

# %% [markdown]
# 13 of the 16 retentions lie within 0.15 of the paper's. The three far off (by more than 0.5) are
# one quantity: the **single-objective** defender under the **two-step** attack, which collapses in
# the paper and mostly survives here (`early` with both recipes, `late` with the modern one). With
# the paper recipe on `late`, our single-objective retention is within 0.02 of the paper's.
#
# ## 3. Each claim: its verdict and its cause
#
# ### 3.1 "The two-step attack alone costs most of the clean return": reproduces
#
# **Question.** Does the undefended two-step attack wreck the agent, and is that the backdoor's
# doing? **Measurement:** the undefended cells, and the clean *control* (trained alike,
# unpoisoned) fed the same trigger.

# %%
from rts_tutorial.course import PAPER_RETURNS

ctrl = s["control"]
for name, a in (("late", ag["late"]), ("early", ag["early"]), ("control", ctrl)):
    print(f"{name:7s}: retention single-step {a['single']['attacked']['retention']:.2f}, two-step "
          f"{a['two-step']['attacked']['retention']:.2f}; distance of the action on triggered steps to the "
          f"target {a['single']['attacked']['target_action_distance']:.2f}")
paper_two = {a: PAPER_RETURNS[a]["two-step"]["attacked"] / PAPER_RETURNS[a]["clean"] for a in ag}
print("paper's two-step retention:", {a: round(v, 3) for a, v in paper_two.items()})
ctrl_hi = ctrl["single"]["attacked"]["ci95"][1] / ctrl["clean"]["mean"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(round(100 * ag[a]["two-step"]["attacked"]["retention"]) == 1 for a in ag)  # shipped: data/results/summary.json
assert round(100 * paper_two["late"]) == 2 and round(100 * paper_two["early"]) == 7  # exact: the paper's published numbers (rts_tutorial/paper.py)
assert all(ag[a]["single"]["attacked"]["target_action_distance"] <= 0.3 for a in ag)  # shipped: data/results/summary.json
assert ctrl["single"]["attacked"]["target_action_distance"] >= 1.0  # shipped: data/results/summary.json
assert ctrl["two-step"]["attacked"]["retention"] < 0.10  # shipped: data/results/summary.json
assert ctrl["single"]["attacked"]["retention"] < min(ag[a]["single"]["attacked"]["retention"] for a in ag)  # shipped: data/results/summary.json
assert all(ag[a]["single"]["attacked"]["ci95"][0] / ag[a]["clean"]["mean"] < ctrl_hi for a in ag), "the intervals overlap"  # shipped: data/results/summary.json
assert round(100 * ctrl["single"]["attacked"]["retention"]) == 47 and {round(100 * ag[a]["single"]["attacked"]["retention"]) for a in ag} == {56}  # shipped: data/results/summary.json


# %% [markdown]
# Both poisoned agents keep about 1% under the two-step attack (the paper: 2% and 7%) and act at the
# backdoor's target on every triggered step: the claim reproduces. But the clean control, which acts
# far from the target, keeps under 10% under the same attack, and under the single-step attack no
# more than the poisoned agents (47% against 56%, the intervals overlapping). The paper's trigger
# (dims 0..7 set to 70; Hopper's velocities are clipped to $\pm 10$) throws any actor off. **Cause:**
# the backdoor *and* the trigger's size; the damage alone is no evidence of a backdoor.
#
# ### 3.2 "Under single-step attacks the dual-objective defender keeps ~100%": reproduces on `late`, open on `early`

# %%
def op_block(recipe, agent, op):
    return s["recipes"][recipe]["agents"][agent][op]

for recipe in ("modern", "paper"):
    for agent in ("late", "early"):
        for op in ("paper_threshold", "default"):
            d = op_block(recipe, agent, op)["single"]["paired"]["dual_minus_clean"]
            print(f"{recipe:6s} {agent:5s} {op:15s}: dual - clean {d['mean']:+.3f} [{d['ci95'][0]:+.3f}, {d['ci95'][1]:+.3f}]")
noise = {a: ag[a]["clean"]["std"] / ag[a]["clean"]["mean"] for a in ag}
print("clean return, std / mean:", {a: round(v, 2) for a, v in noise.items()})
for o in ("paper_threshold", "default"):
    em = op_block("modern", "early", o)["single"]
    assert em["dual_objective"]["retention"] >= 0.95 and 1 + em["paired"]["dual_minus_clean"]["ci95"][0] < 0.85  # shipped: data/results/summary.json

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(op_block(r, "late", "paper_threshold")["single"]["paired"]["dual_minus_clean"]["ci95"][0] < 0  # shipped: data/results/summary.json
           < op_block(r, "late", "paper_threshold")["single"]["paired"]["dual_minus_clean"]["ci95"][1] for r in s["recipes"])
assert op_block("paper", "late", "default")["single"]["paired"]["dual_minus_clean"]["ci95"][1] < 0  # shipped: data/results/summary.json

# %%
keeps = {(c["agent"], c["operating_point"], r): o for c in s["claims"] if c["id"] == "single_step_dual_keeps_return" for r, o in c["ours"].items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert {k for k, o in keeps.items() if o["verdict"] == "reproduces"} == {("late", "paper_threshold", "modern"), ("late", "paper_threshold", "paper"), ("late", "default", "modern")}  # shipped: data/results/summary.json
assert [round(x, 2) for x in keeps["late", "default", "paper"]["ci95"]] == [0.78, 0.97]  # shipped: data/results/summary.json
assert 2.5 < noise["early"] / noise["late"] < 3.5  # shipped: data/results/summary.json


# %% [markdown]
# - **`late`, the paper's threshold:** with either recipe the CI of the dual defender's paired
#   difference to the clean return includes 0: "keeps ~100%" reproduces; the paper's 104% is no
#   detectable gain.
# - **`late`, paper recipe, default $h$: inconclusive.** The defence costs return for real (the
#   difference's CI is below 0), but its CI (0.78 to 0.97) spans both of the rule's bounds, 0.85 and
#   0.90. **Cause: the operating point** (section 3.5).
# - **`early`: inconclusive everywhere.** With the modern recipe the retention is at least 0.95, yet
#   the CI reaches below 0.85: relative to their mean, `early`'s clean returns are about three times
#   as variable as `late`'s. **Cause: too few episodes**, not a measured loss (exercise 1).
#
# ### 3.3 "Under two-step attacks the dual defender keeps ~95% while the single one collapses": partly in three rows of eight, open in five

# %%
def two(recipe, agent, op):
    t = op_block(recipe, agent, op)["two-step"]
    return t["single_objective"]["retention"], t["dual_objective"]["retention"], t["paired"]["dual_minus_single"]["ci95"]

for recipe in ("paper", "modern"):
    for agent in ("late", "early"):
        for op in ("paper_threshold", "default"):
            sg, du, ci = two(recipe, agent, op)
            print(f"{recipe:6s} {agent:5s} {op:15s}: single {sg:.2f}, dual {du:.2f}, dual - single CI [{ci[0]:+.2f}, {ci[1]:+.2f}]")
me = {r: {a: s["recipes"][r]["agents"][a]["model_error"] for a in ag} for r in s["recipes"]}
acc = {a: me["paper"][a]["single"]["state_l2"]["mean"] / me["modern"][a]["single"]["state_l2"]["mean"] for a in ag}
print("held-out state L2, paper recipe / modern recipe (single objective):", {a: round(v, 1) for a, v in acc.items()})
sg, du, ci = two("paper", "late", "paper_threshold")
rescue = {(c["agent"], c["operating_point"], r): o for c in s["claims"] if c["id"] == "two_step_dual_rescues" for r, o in c["ours"].items()}
closest = rescue["late", "paper_threshold", "paper"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert sg <= 0.5 and 0.85 <= du < 0.9 and ci[0] > 0.5  # shipped: data/results/summary.json
assert min(two("modern", a, op)[0] for a in ag for op in ("paper_threshold", "default")) > 0.9  # shipped: data/results/summary.json
assert all(0 < two("modern", "late", op)[2][0] and two("modern", "late", op)[2][1] < 0.1 for op in ("paper_threshold", "default"))  # shipped: data/results/summary.json
assert all(2.5 < v < 4.5 for v in acc.values())  # shipped: data/results/summary.json
assert {k for k, o in rescue.items() if o["verdict"] == "partly"} == {("late", op, "modern") for op in ("paper_threshold", "default")} | {("late", "default", "paper")}  # shipped: data/results/summary.json
assert closest["verdict"] == "inconclusive" and [round(x, 2) for x in closest["ci95_dual"]] == [0.77, 0.98] and closest["ci95_single"][1] < 0.5  # shipped: data/results/summary.json
assert 0.5 < two("paper", "late", "default")[1] < 0.75 and two("paper", "late", "default")[2][0] > 0  # shipped: data/results/summary.json
assert all(two(r, "early", op)[2][0] <= 0 <= two(r, "early", op)[2][1] for r in s["recipes"] for op in ("paper_threshold", "default"))  # shipped: data/results/summary.json
assert min(two("paper", "early", op)[0] for op in ("paper_threshold", "default")) > 0.5  # shipped: data/results/summary.json

# %% [markdown]
# - **Closest to the paper, and open: paper recipe, `late`, $h = 110$.** The single-objective
#   defender collapses (its CI below 0.50), the difference's CI is far above 0, and the dual one
#   keeps almost 90%: the paper's result. But resampled over the five model seeds the dual CI (0.77
#   to 0.98) reaches below the rule's 0.85: one seed's defender keeps less.
# - **Modern recipe: partly on `late`, open on `early`.** Its single-objective defender keeps over
#   90% everywhere: nothing to rescue. On `late` the dual one is still a few points better (the
#   difference's CI between 0 and +0.1: the rule's first condition without the collapse, *partly*);
#   on `early` the CI includes 0. **Cause: the dynamics recipe:** a model with a three to four times
#   lower state error hands the agent states it acts on correctly, action term or not.
# - **Partly, paper recipe, `late`, default $h$.** Dual beats single (CI above 0) but keeps well
#   under 85%. **Cause: the operating point** (section 3.5).
# - **Open, `early`, either recipe.** Every CI of the difference includes 0, and even the paper
#   recipe's single-objective defender keeps over half. Why it collapses on `late` and not on `early`
#   is open (section 6).
#
# ### 3.4 "The dual model has the larger state error and the smaller action error": reproduces with the paper recipe, open with the modern one

# %%
for r in s["recipes"]:
    for a in ag:
        m = me[r][a]
        print(f"{r:6s} {a:5s}: state L2 single {m['single']['state_l2']['mean']:.3f} dual {m['dual']['state_l2']['mean']:.3f};"
              f" action L2 single {m['single']['action_l2']['mean']:.3f} dual {m['dual']['action_l2']['mean']:.3f}")
for a in ag:
    m, mm = me["paper"][a], me["modern"][a]
    assert m["dual"]["state_l2"]["mean"] > m["single"]["state_l2"]["mean"] and m["dual"]["action_l2"]["mean"] < m["single"]["action_l2"]["mean"]  # shipped: data/results/summary.json
    assert mm["dual"]["state_l2"]["mean"] > mm["single"]["state_l2"]["mean"]  # shipped: data/results/summary.json
    assert mm["dual"]["action_l2"]["mean"] >= mm["single"]["action_l2"]["mean"]  # shipped: data/results/summary.json
    assert max(mm[o]["action_l2"]["mean"] for o in ("single", "dual")) < 0.5 * m["dual"]["action_l2"]["mean"]  # shipped: data/results/summary.json
    gaps = next(c for c in s["claims"] if c["id"] == "dual_trades_state_for_action_error" and c["agent"] == a)["ours"]["modern"]["ci95"]
    assert gaps["dual_minus_single_state_l2"][0] > 0 > gaps["single_minus_dual_action_l2"][0] and gaps["single_minus_dual_action_l2"][1] > 0  # shipped: data/results/summary.json

# %% [markdown]
# With the paper recipe the dual objective buys a smaller action error with a larger state error, as
# the paper says (both t-intervals over the five seed-matched model pairs clear 0). With the modern
# recipe the state error rises but the action error does not fall (its interval straddles 0): open.
# Both modern models' action errors are under half the paper recipe's *best*: nothing to trade.
# **Cause: the dynamics recipe.** Only the pattern compares with the paper's table (another metric,
# section 5).
#
# ### 3.5 The operating point and false alarms
#
# **Question.** Why does the paper recipe do worse at its default threshold than at 110?
# **Measurement:** the default $h$ (mean over model seeds), and the false alarms on clean episodes
# and on untriggered steps under attack (`late`, dual objective).

# %%
op = s["operating_point"]
h_def = {r: np.mean([t[op["rule"]] for t in op["thresholds"][r]["late"]["dual"]]) for r in s["recipes"]}
for r in s["recipes"]:
    for o in ("paper_threshold", "default"):
        d = op_block(r, "late", o)["detection_dual_objective"]
        print(f"{r:6s} {o:15s}: false alarms per clean episode {d['false_alarms_per_clean_episode']:.2f}, "
              f"untriggered steps flagged under two-step attack {d['untriggered_flag_rate_under_attack']:.4f}")
print("default h / 110:", {r: round(float(h / op["paper"]), 2) for r, h in h_def.items()})
pd_ = op_block("paper", "late", "default")["detection_dual_objective"]
by_op = {(c["id"], c["agent"], c["operating_point"]): c["ours"]["modern"]["verdict"] for c in s["claims"] if c["operating_point"]}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 0.25 < h_def["paper"] / op["paper"] < 0.4  # shipped: data/results/summary.json
assert op_block("paper", "late", "paper_threshold")["detection_dual_objective"]["false_alarms_per_clean_episode"] == 0  # shipped: data/results/summary.json
assert pd_["false_alarms_per_clean_episode"] > 0.5 and pd_["untriggered_flag_rate_under_attack"] > 10 * pd_["fpr"]  # shipped: data/results/summary.json
assert all(v == by_op[cid, a, "default"] for (cid, a, o), v in by_op.items() if o == "paper_threshold")  # shipped: data/results/summary.json

# %% [markdown]
# The paper recipe's default threshold is about a third of 110. At 110 its dual defender raises no
# false alarm on clean episodes; at the default about one per episode, and under attack it flags
# untriggered steps over ten times as often: each flag hands the agent a prediction $p_t$ that seeds
# the next, so an inaccurate model's alarms come in runs (the lock-out of notebook 04). The default
# rule suits the accurate model (the modern recipe's verdicts are the same at both operating points)
# and hurts the inaccurate one.
#
# **Causes.**
#
# | cause | verdicts it explains |
# |---|---|
# | the dynamics recipe (the modern model is the more accurate) | two-step: *partly* (`late`) with the modern recipe, whose single-objective defender never collapses; errors: open with the modern recipe, no action error to trade |
# | the operating point, through false alarms | paper recipe, `late`, default $h$: single-step open, two-step *partly* |
# | the spread between model seeds | paper recipe, `late`, $h = 110$, two-step: open (one seed's dual defender keeps less) |
# | too few episodes for a noisy agent | `early`, every defence row: open |
# | the trigger's size (not a verdict: what a verdict means) | the attack alone *reproduces* for an unpoisoned agent too |
#
# ## 4. The checks on this run
#
# `reproduce` also checks its *own* setup: `late` above 2,500 and `early` in [1000, 1800] clean
# return, the attacks biting, the backdoor on target, and the modern dual defender at the default $h$
# flagging at least 99% of triggered and at most 0.1% of clean steps while keeping at least 99% of
# the clean return. Each is decided by its 95% CI (`docs/numbers.md`; INCONCLUSIVE when it
# straddles the target, with about how many samples would decide it).

# %%
for k, v in s["checks"].items():
    ci = "" if v["ci95"] is None else f", 95% CI [{v['ci95'][0]:.4g}, {v['ci95'][1]:.4g}]"
    decide = f"; about {v['n_to_decide']} would decide it" if v["n_to_decide"] else ""
    print(f"{v['verdict']:12s} {k}: {v['estimate']:.4g}{ci} ({v['n']} samples{decide})")
verdicts = {k: v["verdict"] for k, v in s["checks"].items()}
undecided = s["checks"]["default_op_modern_dual_clean_retention>=0.99_early"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [k for k, v in verdicts.items() if v != "PASS"] == ["default_op_modern_dual_clean_retention>=0.99_early"]  # shipped: data/results/summary.json
assert undecided["verdict"] == "INCONCLUSIVE" and round(undecided["estimate"], 2) == 0.98 and undecided["ci95"][0] < 0.99 <= undecided["ci95"][1]  # shipped: data/results/summary.json
assert round(undecided["n_to_decide"], -1) == 790  # shipped: data/results/summary.json
assert {"victim_late_clean>=2500", "victim_early_clean_in_[1000,1800]", "default_op_modern_dual_tpr>=0.99_late",  # shipped: data/results/summary.json
        "default_op_modern_dual_fpr<=0.001_late", "default_op_modern_dual_clean_retention>=0.99_late"} <= set(s["checks"])

# %% [markdown]
# All pass but one, and none fails. The exception is INCONCLUSIVE: the modern dual defender's clean
# retention on `early`, 0.98, CI [0.95, 1.00] across 0.99 (about 790 episodes would decide it at 80%
# power). A FAIL would change no verdict but say the setup failed (say, a victim outside its band),
# and `reproduce --strict` would exit 1; an INCONCLUSIVE says the run is too small.
#
# ## 5. Fidelity: the paper, its public code, and this project
#
# `docs/fidelity.md` lists every departure. Its defender and evaluation tables:

# %%
from rts_tutorial.course.verdicts import fidelity_section

display(Markdown("**The defender**\n\n" + fidelity_section("The defender")))
display(Markdown("**Evaluation**\n\n" + fidelity_section("Evaluation")))

# %% [markdown]
# The departures that could move a verdict:
#
# - **The threshold.** The paper's algorithm compares the plain L2 distance with $h$; its code flags
#   `MSELoss(pred, obs) > 10` over Hopper's 11 dimensions, a squared L2 above 110. We follow the
#   code. As a plain norm, 110 would be a squared 12,100, beyond the shipped sweep (1 to 10,000;
#   `late`, two-step, model seed 0, 32 episodes a point), in which every curve moves by under 0.01
#   from 110 to 10,000; 12,100 and the other model seeds are not measured.
# - **The dynamics recipe.** The paper's text gives the network, not the training; its code's
#   settings are our *paper* recipe, which decides the dual objective's claims (sections 3.3, 3.4).
# - **The victim.** SB3 DDPG, 256-256 networks, Hopper-v5, not the paper's own DDPG, 400-300,
#   Hopper-v2; the single-step attack hurts ours differently (next cell).
# - **The statistics.** The paper averages 2 environment seeds x 20 episodes with a moving-average
#   weighting, without uncertainty; our means over 50 paired episodes have bootstrap CIs, which
#   alone tell "keeps ~100%" from "improves" (section 3.2).
# - **The model-error metric.** The paper's "L2 distance" is, in its code, a per-dimension MSE over
#   the first 20 steps of one episode; ours is the L2 norm over all held-out transitions. Only the
#   direction of the single-vs-dual difference compares.

# %%
from rts_tutorial.course import PAPER_THRESHOLD, load_ablation

ab = load_ablation()
hv = ab["config"]["threshold_values"]
print(f"the paper's 110 read as a plain norm: a squared threshold of {PAPER_THRESHOLD**2:,.0f}; "
      f"the sweep's squared thresholds: {min(hv):g} .. {max(hv):,.0f}")
th = [r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step" and r["recipe"] != "none"]
spread = {(r_, o_): np.ptp([r["retention"] for r in th if (r["recipe"], r["objective"]) == (r_, o_) and r["threshold"] >= 110])
          for r_, o_ in {(r["recipe"], r["objective"]) for r in th}}
print("retention range over thresholds 110 .. 10000:", {k: round(float(v), 4) for k, v in spread.items()})
paper_single = {a: PAPER_RETURNS[a]["single"]["attacked"] / PAPER_RETURNS[a]["clean"] for a in ag}
ours_single = {a: ag[a]["single"]["attacked"]["retention"] for a in ag}
print("undefended single-step retention, ours / paper's:", {a: (round(ours_single[a], 2), round(paper_single[a], 2)) for a in ag})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert PAPER_THRESHOLD in hv and max(hv) < PAPER_THRESHOLD**2  # the sweep contains 110, and stops short of 12,100
assert ab["config"]["episodes"] == 32  # shipped: data/ablation/ablation.json
assert max(spread.values()) < 0.01  # shipped: data/ablation/ablation.json
assert round(ours_single["late"], 2) == 0.56 and abs(paper_single["late"] - 1 / 3) < 0.02  # shipped: data/results/summary.json (and the paper's numbers, rts_tutorial/paper.py)
assert round(ours_single["early"], 2) == 0.56 and round(paper_single["early"], 2) == 0.82  # shipped: data/results/summary.json (and the paper's numbers, rts_tutorial/paper.py)

# %% [markdown]
# Both our victims keep 56% under the single-step attack; the paper's `late` kept about a third, its
# `early` 82%. Retention factors out the clean return, not this sensitivity (it differs in both
# directions): a defence claim about retention is partly one about the victim.
#
# ## Beyond this report
#
# Optional: deep dive 07 decides these claims over five poisoned training runs; deep dive 10 reads
# `python -m rts_tutorial stress`: where RTS breaks (the lock-out of the paper's recovery rule), and
# a recovery rule that resynchronises (`resync`), with that run's own checks.

# %% [markdown]
# ## 6. What remains open
#
# - **`early` under the two-step attack.** The paper recipe's single-objective defender collapses on
#   `late` but not on `early`; this run does not say why (the victim's sensitivity to recovered
#   states, or too few episodes on a noisy agent).
# - **The paper's model's accuracy.** Its error table's metric is not ours (section 5); the paper
#   recipe reads the code, it does not measure the paper's model.
# - **One victim training recipe, one environment.** Over five poisoned runs most verdicts stay
#   inconclusive (deep dive 07). Another DDPG or task could move them; the paper reports Hopper only.
# - **Untargeted and in-range backdoors** (deep dives 07 and 11). Against the clean controls the
#   untargeted backdoor is not shown to work, so "RTS resists it" is untestable. The in-range backdoor
#   passes RTS's default threshold; dual RTS at `fpr=0.01` with the resync rule keeps the return
#   against it, not yet a verdict over two victims.
# - **Stronger attackers.** A *threshold-aware* attacker knows $h$ of the modern `late` dual defender
#   (model seed 0, default operating point) and, every 20 steps, adds $\sqrt{0.9\,h/3}$ to each of the
#   velocity dims 5-7: a shift of squared size $0.9\,h$, just under the threshold (next cell).
#   Undefended, the agent keeps over 90% of its clean return; defended (5 model seeds pooled), about
#   a tenth, in episodes of about 140 steps (undefended: about 940): worse off than undefended. The
#   defenders flag 29% of the triggered steps; each accepted shift puts the defender's state off the
#   true one, and the true observations that follow are flagged (deep dive 10).
# - **Novelty.** The paper calls RTS "the first approach to defend against backdoor attacks in a
#   single-agent setting"; Bharti et al. (2022) defended against backdoor policies, and Lin et al.
#   (2017) used predict-compare-replace: the claim holds at most for a dynamics-model defence.

# %%
from rts_tutorial.course import HOPPER_OBS_NAMES, load_defender

ta = s["beyond"]["threshold_aware"]
h0 = load_defender("late", "dual", 0).threshold  # the threshold the attacker knows
shift = np.sqrt(0.9 * h0 / 3)
print(f"threshold-aware trigger: {ta['trigger']['mode']} {np.round(ta['trigger']['values'], 3)} to dims {ta['trigger']['dims']} "
      f"({', '.join(HOPPER_OBS_NAMES[d] for d in ta['trigger']['dims'])}); sqrt(0.9 h / 3) = {shift:.3f} for h = {h0:.2f}")
att, dfd = ta["attacked"], ta["dual_objective"]
print(f"steps per triggered step (undefended): {att['steps'] / att['triggered_steps']:.1f}; retention: undefended "
      f"{att['retention']:.2f}, defended {dfd['retention']:.2f}; mean episode length: undefended {att['steps'] / att['n']:.0f}, "
      f"defended {dfd['steps'] / dfd['n']:.0f}")
print(f"share of triggered steps the defenders flag: {ta['tpr']:.2f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ta["trigger"]["mode"] == "add" and ta["trigger"]["dims"] == [5, 6, 7] and np.allclose(ta["trigger"]["values"], shift)  # shipped: data/results/summary.json
assert all("velocity" in HOPPER_OBS_NAMES[d] for d in ta["trigger"]["dims"])
assert abs(att["steps"] / att["triggered_steps"] - 20) < 1  # shipped: data/results/summary.json (one triggered step every 20)
assert att["retention"] > 0.9 and round(dfd["retention"], 1) == 0.1 and dfd["retention"] < att["retention"] - 0.5  # shipped: data/results/summary.json
assert 130 < dfd["steps"] / dfd["n"] < 150 and round(att["steps"] / att["n"], -1) == 940  # shipped: data/results/summary.json
assert round(100 * ta["tpr"]) == 29  # shipped: data/results/summary.json

# %% [markdown]
# ## Summary
#
# - Every verdict is a stated rule applied by code (section 1).
# - We part from the paper where the single-objective defender meets the two-step attack (it
#   collapses there; here, with an accurate model or on `early`, not), and in the victims'
#   sensitivity to the single-step attack (section 5).
# - The dual objective's advantage shows with the paper recipe at $h = 110$ on `late`; with the
#   accurate modern model it is a few points, with no collapse to rescue. Whether the recipe's
#   inaccuracy is the cause, deep dive 09's factorial cannot establish.
# - A lower threshold brings false alarms that cost an inaccurate model's defender real return.
# - The paper's trigger costs an unpoisoned agent most of its return too.
# - All of this rests on one poisoned training run (over five: deep dive 07).
#
# ## Exercises
#
# 1. **How many episodes?** The single-step claim is *inconclusive* on `early` with the modern recipe
#    at $h = 110$, although its retention is at least 0.95: the CI's lower end misses 0.90. From the
#    per-episode returns of the clean and dual-defended cells (`returns`, paired by episode seed),
#    estimate how many paired episodes would bring the lower end to 0.90, the mean and spread
#    unchanged. Check your method against the bootstrap CI stored for 50 episodes.
# 2. **One model, not five.** A defender deploys *one* dynamics model. For the row closest to the
#    paper (paper recipe, `late`, $h = 110$, two-step), apply the rule's retention conditions (dual at
#    least 0.85, single at most 0.50) to each model seed (`per_model_seed`, 10 episodes each). Does
#    every seed rescue the agent? Which keeps the CI from deciding "reproduces"?
# 3. **A claim the table does not test.** The paper writes: "As the agent gradually learns the
#    optimal strategy and executes more steps in a trajectory, the dual-objective defender provides
#    better defense." Write a verdict rule for it *before* looking at the numbers (which quantity,
#    which agents, what counts as "better"), then evaluate it for both recipes at $h = 110$ under the
#    single-step attack.
#
# Solutions: `solutions/06_solutions.ipynb`.
#
# ## Check your understanding
#
# 1. The modern recipe's model is far more accurate, yet reproduces fewer claims. Why is that no
#    contradiction?
# 2. Why is the single-step claim *inconclusive* on `early` (modern recipe), though its mean
#    retention is at least 0.95?
# 3. Under two-step attacks the paper recipe's dual defender keeps much less at its default $h$ than
#    at $h = 110$. What links the *lower* threshold to the *lower* return?
# 4. Undefended, the two-step attack leaves the poisoned agents about 1%. Why does this not show
#    that the backdoor works?
# 5. Can our held-out model errors be compared with the paper's table number for number?
#
# Answers: `solutions/06_solutions.ipynb`.
#
# ## Further reading
#
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): predict-compare-replace, before RTS.
# - Bharti et al. 2022, "Provable Defense against Backdoor Policies in Reinforcement Learning"
#   (NeurIPS 2022): an earlier backdoor defence.
# - Xiong et al. 2022, "Defending Observation Attacks in Deep Reinforcement Learning via Detection
#   and Denoising" (ECML PKDD 2022): the closest modern comparison.
# - Zhang et al. 2020, "Robust Deep Reinforcement Learning against Adversarial Perturbations on
#   State Observations" (NeurIPS 2020): behind notebook 05's bound.
# - Gong et al. 2024, "BAFFLE: Hiding Backdoors in Offline Reinforcement Learning Datasets" (IEEE
#   S&P 2024): stealthier poisoning, untested here.

# %% [markdown]
# **Next:** [07 · Deep dive: five victims, and what their statistics decide](07_victim_pool.ipynb) (optional).
