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
# 2. give, for every claim, its verdict *and its cause*: the dynamics recipe, the operating point,
#    false alarms, too few episodes, or the trigger itself;
# 3. list where this project departs from the paper and from the paper's public code, and which
#    departures could move a verdict;
# 4. say what the reproduction leaves open.
#
# **Prerequisites.** Notebooks 00-05: above all 02, 03 and 04 (the dynamics models, the single- and
# two-step experiments). Its section on breaking RTS summarises the optional deep dive 10. Nothing is run here: every number comes from the shipped full run
# (`python -m rts_tutorial reproduce`, `data/results/summary.json`) and the shipped sweeps
# (`data/ablation/ablation.json`).
#
# **Run time:** about 20 s on a 2-core CPU (measured).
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
# **Question.** When the table says "reproduces", who decided that, and how? **Answer:** a rule
# stated with each claim (`rts_tutorial.experiments.claims.CLAIMS`), applied by code to the full run's numbers. The run
# plays 50 episodes per condition, the same episode seeds in every condition (so conditions can be
# compared episode by episode: a *paired* comparison), and pools 5 seeds of each dynamics model.
# Values are *retentions*: a condition's mean return divided by the same agent's clean mean return.

# %%
from rts_tutorial.course import CLAIMS, checks, claims

display(Markdown("| claim | verdict rule |\n|---|---|\n" + "\n".join(f"| {st} | {rule} |" for st, rule in CLAIMS.values())))
print("episodes per cell:", s["config"]["episodes_per_cell"], "| model seeds:", s["config"]["model_seeds"])
assert s["config"]["episodes_per_cell"] == 50 and s["config"]["model_seeds"] == [0, 1, 2, 3, 4]
assert claims(s) == s["claims"] and checks(s) == s["checks"]  # recomputed from the numbers: nothing typed in

# %% [markdown]
# The last line recomputes every verdict and every check from the summary's numbers and finds the
# stored ones: the table cannot say more than the numbers do.
#
# ## 2. The claims table, at a glance
#
# Each row is one claim of the paper for one agent (`late`, clean return about 3,200; `early`,
# about 1,370) and, for the defence claims, one operating point: the paper's fixed threshold
# $h = 110$ on the squared distance $\lVert o_t - p_t \rVert_2^2$, or the default $h$, calibrated for
# a per-step false-positive rate of $10^{-4}$ on clean episodes. Two dynamics recipes: *paper*
# (the paper's code: raw inputs, the absolute next state, lr 2e-4, weight decay 0.01) and *modern*
# (standardised inputs, the state change, lr 1e-3).

# %%
from rts_tutorial.course import claims_table
from rts_tutorial.course.verdicts import plot_verdict_grid, verdict_counts

display(Markdown(claims_table(s)))
plot_verdict_grid(s); plt.show()
ag = s["agents"]
print("clean return:", {a: round(ag[a]["clean"]["mean"]) for a in ag})
assert round(ag["late"]["clean"]["mean"], -2) == 3200 and round(ag["early"]["clean"]["mean"], -1) == 1370  # shipped: data/results/summary.json
counts = verdict_counts(s)
print(counts)
assert counts["paper"] == {"reproduces": 5, "partly": 1, "does not": 0, "inconclusive": 6}  # shipped: data/results/summary.json
assert counts["modern"] == {"reproduces": 4, "partly": 2, "does not": 0, "inconclusive": 6}  # shipped: data/results/summary.json

# %% [markdown]
# Every verdict is read off a 95% CI: a rule's region that holds the whole CI, else
# **inconclusive** (the defended CIs resample the five model seeds, then their episodes: episodes
# that share a dynamics model are not independent draws). Of the 12 rows, the paper recipe
# reproduces 5, is *partly* there on 1 and leaves 6 open; the modern recipe reproduces 4, is partly
# there on 2 and leaves 6 open. No row "does not": wherever a claim looked absent, its CI also
# reaches the rule's other side. The modern recipe makes the *more accurate* model, and it agrees
# *less* with the paper: keep that in mind for section 3.3.
#
# **Question.** Where exactly do our numbers and the paper's part? **Measurement:** every
# retention the table quotes at the paper's threshold, ours against the paper's (the model-error
# claim is left out: its metric is not the paper's, section 5).

# %%
from rts_tutorial.course.verdicts import paper_vs_ours, plot_paper_vs_ours

plot_paper_vs_ours(s); plt.show()
pts = paper_vs_ours(s)
gap = {(p["label"], p["recipe"]): p["ours"] - p["paper"] for p in pts}
far = {k: round(v, 2) for k, v in gap.items() if abs(v) > 0.3}
print(f"{len(pts)} retentions; more than 0.3 off the paper's:", far)
assert sum(abs(v) <= 0.15 for v in gap.values()) == 13 and len(far) == 3 and min(far.values()) > 0.5  # shipped: data/results/summary.json
assert all(p["claim"] == "two_step_dual_rescues" and p["which"] == "single" for p in pts if abs(p["ours"] - p["paper"]) > 0.3)  # shipped: data/results/summary.json
late_single = gap["two-step: dual rescues, single collapses | late | single", "paper"]
print(f"paper recipe, late, two-step, single objective: ours - paper's = {late_single:+.3f}")
assert abs(late_single) < 0.02  # shipped: data/results/summary.json

# %% [markdown]
# 13 of the 16 retentions lie within 0.15 of the paper's. The three that are far off (by more than
# 0.5) are all the same quantity: the **single-objective** defender under the **two-step** attack,
# which the paper reports as a collapse and which ours mostly survives (`early` with both recipes,
# `late` with the modern one). Where our model is trained as the paper's code trains it (paper
# recipe) on `late`, our single-objective retention is within 0.02 of the paper's.
#
# ## 3. Each claim: its verdict and its cause
#
# ### 3.1 "The two-step attack alone costs most of the clean return": reproduces
#
# **Question.** Does the undefended two-step attack wreck the agent, and is that the backdoor's
# doing? **Measurement:** the undefended cells, and the clean *control* (an agent trained the same
# way without poisoning) fed the same trigger.

# %%
from rts_tutorial.course import PAPER_RETURNS

ctrl = s["control"]
for name, a in (("late", ag["late"]), ("early", ag["early"]), ("control", ctrl)):
    print(f"{name:7s}: retention single-step {a['single']['attacked']['retention']:.2f}, two-step "
          f"{a['two-step']['attacked']['retention']:.2f}; distance of the action on triggered steps to the "
          f"target {a['single']['attacked']['target_action_distance']:.2f}")
paper_two = {a: PAPER_RETURNS[a]["two-step"]["attacked"] / PAPER_RETURNS[a]["clean"] for a in ag}
print("paper's two-step retention:", {a: round(v, 3) for a, v in paper_two.items()})
assert all(round(100 * ag[a]["two-step"]["attacked"]["retention"]) == 1 for a in ag)  # shipped: data/results/summary.json
assert round(100 * paper_two["late"]) == 2 and round(100 * paper_two["early"]) == 7  # exact: the paper's published numbers (rts_tutorial/paper.py)
assert all(ag[a]["single"]["attacked"]["target_action_distance"] <= 0.3 for a in ag)  # shipped: data/results/summary.json
assert ctrl["single"]["attacked"]["target_action_distance"] >= 1.0  # shipped: data/results/summary.json
assert ctrl["two-step"]["attacked"]["retention"] < 0.10  # shipped: data/results/summary.json
assert ctrl["single"]["attacked"]["retention"] < min(ag[a]["single"]["attacked"]["retention"] for a in ag)  # shipped: data/results/summary.json
ctrl_hi = ctrl["single"]["attacked"]["ci95"][1] / ctrl["clean"]["mean"]
assert all(ag[a]["single"]["attacked"]["ci95"][0] / ag[a]["clean"]["mean"] < ctrl_hi for a in ag), "the intervals overlap"  # shipped: data/results/summary.json
assert round(100 * ctrl["single"]["attacked"]["retention"]) == 47 and {round(100 * ag[a]["single"]["attacked"]["retention"]) for a in ag} == {56}  # shipped: data/results/summary.json

# %% [markdown]
# Both poisoned agents keep about 1% under the two-step attack (the paper: 2% and 7%), and on
# every triggered step they act at the backdoor's target. So the claim reproduces. But the control
# shows what the claim does *not* show: the clean control, which never learned the backdoor and
# acts far from the target, keeps under 10% under the same two-step attack, and under the
# single-step attack it keeps no more than the poisoned agents (its mean is lower, 47% against 56%,
# but the intervals overlap, so the data do not say it keeps less). The paper's trigger (dims 0..7
# set to 70, where Hopper's velocities are clipped to $\pm 10$) is so far out of range that it
# throws any actor off. **Cause of the verdict:** the backdoor *and* the trigger's size; the
# attack's damage alone is no evidence that a backdoor is present.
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
assert all(op_block(r, "late", "paper_threshold")["single"]["paired"]["dual_minus_clean"]["ci95"][0] < 0  # shipped: data/results/summary.json
           < op_block(r, "late", "paper_threshold")["single"]["paired"]["dual_minus_clean"]["ci95"][1] for r in s["recipes"])
assert op_block("paper", "late", "default")["single"]["paired"]["dual_minus_clean"]["ci95"][1] < 0  # shipped: data/results/summary.json
for o in ("paper_threshold", "default"):
    em = op_block("modern", "early", o)["single"]
    assert em["dual_objective"]["retention"] >= 0.95 and 1 + em["paired"]["dual_minus_clean"]["ci95"][0] < 0.85  # shipped: data/results/summary.json
keeps = {(c["agent"], c["operating_point"], r): o for c in s["claims"] if c["id"] == "single_step_dual_keeps_return" for r, o in c["ours"].items()}
assert {k for k, o in keeps.items() if o["verdict"] == "reproduces"} == {("late", "paper_threshold", "modern"), ("late", "paper_threshold", "paper"), ("late", "default", "modern")}  # shipped: data/results/summary.json
assert [round(x, 2) for x in keeps["late", "default", "paper"]["ci95"]] == [0.78, 0.97]  # shipped: data/results/summary.json
assert 2.5 < noise["early"] / noise["late"] < 3.5  # shipped: data/results/summary.json

# %% [markdown]
# - **`late`, the paper's threshold:** with either recipe the dual defender's paired difference to
#   the clean return has a CI that includes 0. "Keeps ~100%" reproduces; the paper's 104% (above
#   clean) is not a gain we can detect.
# - **`late`, paper recipe, default $h$: inconclusive.** Here the defence costs return for real (the
#   whole CI of the difference is below 0), but how much, its CI (0.78 to 0.97) cannot place against
#   the rule's 0.85 and 0.90. **Cause: the operating point** (section 3.5).
# - **`early`: inconclusive everywhere.** With the modern recipe the retention is at least 0.95, yet
#   the CI reaches below 0.85. `early`'s clean returns are about three times as variable, relative to
#   their mean, as `late`'s: one fall costs it much of an episode. **Cause: too few episodes to
#   tell**, not a measured loss (exercise 1 asks how many would do).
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
assert sg <= 0.5 and 0.85 <= du < 0.9 and ci[0] > 0.5  # shipped: data/results/summary.json
assert min(two("modern", a, op)[0] for a in ag for op in ("paper_threshold", "default")) > 0.9  # shipped: data/results/summary.json
assert all(0 < two("modern", "late", op)[2][0] and two("modern", "late", op)[2][1] < 0.1 for op in ("paper_threshold", "default"))  # shipped: data/results/summary.json
assert all(2.5 < v < 4.5 for v in acc.values())  # shipped: data/results/summary.json
rescue = {(c["agent"], c["operating_point"], r): o for c in s["claims"] if c["id"] == "two_step_dual_rescues" for r, o in c["ours"].items()}
assert {k for k, o in rescue.items() if o["verdict"] == "partly"} == {("late", op, "modern") for op in ("paper_threshold", "default")} | {("late", "default", "paper")}  # shipped: data/results/summary.json
closest = rescue["late", "paper_threshold", "paper"]
assert closest["verdict"] == "inconclusive" and [round(x, 2) for x in closest["ci95_dual"]] == [0.77, 0.98] and closest["ci95_single"][1] < 0.5  # shipped: data/results/summary.json
assert 0.5 < two("paper", "late", "default")[1] < 0.75 and two("paper", "late", "default")[2][0] > 0  # shipped: data/results/summary.json
assert all(two(r, "early", op)[2][0] <= 0 <= two(r, "early", op)[2][1] for r in s["recipes"] for op in ("paper_threshold", "default"))  # shipped: data/results/summary.json
assert min(two("paper", "early", op)[0] for op in ("paper_threshold", "default")) > 0.5  # shipped: data/results/summary.json

# %% [markdown]
# - **Closest to the paper, and open: paper recipe, `late`, $h = 110$.** The single-objective
#   defender collapses (its whole CI below 0.50), the whole CI of the difference is far above 0, and
#   the dual one keeps almost 90%: the paper's result, in the setting closest to the paper's code.
#   But resampled over the five model seeds, the dual defender's CI (0.77 to 0.98) reaches below the
#   rule's 0.85: one model seed's defender keeps less, so "reproduces" is not decided.
# - **Modern recipe: partly on `late`, open on `early`.** Its single-objective defender keeps
#   over 90% everywhere, so there is nothing to rescue. On `late` the dual defender is still a few
#   points better (the CI of the difference lies just above 0, below +0.1: the rule's first
#   condition without the collapse, hence *partly*); on `early` the CI includes 0 (open). **Cause: the
#   dynamics recipe.** The modern model's held-out state error is about three to four times lower;
#   a model that predicts the state well hands the agent states it acts on correctly, with or
#   without the action term (which adds a little on `late`, nothing like the paper's rescue).
# - **Partly, paper recipe, `late`, default $h$.** The dual defender still beats the single one
#   (CI above 0) but keeps well under 85%. **Cause: the operating point** (section 3.5).
# - **Open, `early`, either recipe.** Every CI of the difference includes 0 (the old point rule called
#   this "does not"; the data do not say dual is no better, only that they cannot tell), and even the
#   paper recipe's single-objective defender keeps over half the return. Why the same recipe collapses
#   on `late` and not on `early` is not explained here (section 6).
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
# With the paper recipe the dual objective buys a smaller action error with a larger state error,
# as the paper says (both t-intervals over the five seed-matched model pairs clear 0). With the modern
# recipe the state error still rises, but the action error does not fall: the t-interval of its
# difference straddles 0, so the verdict is open. Both models' action errors are already under half
# the paper recipe's *best* one: there is nothing to trade. **Cause: the dynamics recipe, again.** The sizes cannot be compared
# with the paper's table at all (a different metric, section 5); only the pattern can.
#
# ### 3.5 The operating point and false alarms
#
# **Question.** Why does the paper recipe do worse at its default threshold than at 110?
# **Measurement:** the default $h$ (mean over model seeds), and the detector's false alarms on
# clean episodes and on the untriggered steps of attacked episodes (`late`, dual objective).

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
assert 0.25 < h_def["paper"] / op["paper"] < 0.4  # shipped: data/results/summary.json
assert op_block("paper", "late", "paper_threshold")["detection_dual_objective"]["false_alarms_per_clean_episode"] == 0  # shipped: data/results/summary.json
assert pd_["false_alarms_per_clean_episode"] > 0.5 and pd_["untriggered_flag_rate_under_attack"] > 10 * pd_["fpr"]  # shipped: data/results/summary.json
by_op = {(c["id"], c["agent"], c["operating_point"]): c["ours"]["modern"]["verdict"] for c in s["claims"] if c["operating_point"]}
assert all(v == by_op[cid, a, "default"] for (cid, a, o), v in by_op.items() if o == "paper_threshold")  # shipped: data/results/summary.json

# %% [markdown]
# The paper recipe's default threshold is about a third of 110. At 110 its dual defender raises no
# false alarm on clean episodes; at the default it raises about one per clean episode, and under
# attack it flags untriggered steps more than ten times as often as on clean episodes.
# Each flag hands the agent a prediction $p_t$, the next prediction starts from it, and an
# inaccurate model's alarms come in runs after a recovered burst (the lock-out of notebook 04). The
# default rule was fixed before any evaluation; it suits the accurate model (the modern recipe's
# verdicts do not change between the two operating points) and hurts the inaccurate one.
#
# **Causes, in one table.**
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
# Besides the paper's claims, `reproduce` checks what the project requires of its *own* victims
# and default operating point: `late` above 2,500 and `early` inside [1000, 1800] clean return,
# the attacks biting, the backdoor on target, and the modern dual defender at the default $h$
# flagging at least 99% of the triggered steps and at most 0.1% of the clean ones while keeping at
# least 99% of the clean return. Each is decided by its 95% CI (`docs/numbers.md`): PASS when the
# CI clears the target, FAIL when it excludes it, INCONCLUSIVE when it straddles it, with about how
# many samples would decide it.

# %%
for k, v in s["checks"].items():
    ci = "" if v["ci95"] is None else f", 95% CI [{v['ci95'][0]:.4g}, {v['ci95'][1]:.4g}]"
    decide = f"; about {v['n_to_decide']} would decide it" if v["n_to_decide"] else ""
    print(f"{v['verdict']:12s} {k}: {v['estimate']:.4g}{ci} ({v['n']} samples{decide})")
verdicts = {k: v["verdict"] for k, v in s["checks"].items()}
undecided = s["checks"]["default_op_modern_dual_clean_retention>=0.99_early"]
assert [k for k, v in verdicts.items() if v != "PASS"] == ["default_op_modern_dual_clean_retention>=0.99_early"]  # shipped: data/results/summary.json
assert undecided["verdict"] == "INCONCLUSIVE" and round(undecided["estimate"], 2) == 0.98 and undecided["ci95"][0] < 0.99 <= undecided["ci95"][1]  # shipped: data/results/summary.json
assert round(undecided["n_to_decide"], -1) == 790  # shipped: data/results/summary.json
assert {"victim_late_clean>=2500", "victim_early_clean_in_[1000,1800]", "default_op_modern_dual_tpr>=0.99_late",  # shipped: data/results/summary.json
        "default_op_modern_dual_fpr<=0.001_late", "default_op_modern_dual_clean_retention>=0.99_late"} <= set(s["checks"])

# %% [markdown]
# All pass but one, and none fails. The exception is INCONCLUSIVE: the modern dual defender's
# clean retention on `early` is 0.98, with a CI of [0.95, 1.00] that straddles 0.99 (about 790
# episodes would decide it at 80% power; `early`'s returns are noisy, section 3.2). A failed check would not
# change a verdict; it would say the experiment did not set up what it meant to (for instance, a
# victim outside its band), and `reproduce --strict` would exit 1. An INCONCLUSIVE one does not
# make it exit: it says the run is too small to tell.
#
# ## 5. Fidelity: the paper, its public code, and this project
#
# The project's fidelity page (`docs/fidelity.md`) lists every departure. Its defender and
# evaluation tables:

# %%
from rts_tutorial.course.verdicts import fidelity_section

display(Markdown("**The defender**\n\n" + fidelity_section("The defender")))
display(Markdown("**Evaluation**\n\n" + fidelity_section("Evaluation")))

# %% [markdown]
# The departures that could move a verdict, and what the data say about each:
#
# - **The threshold.** The paper's algorithm compares the plain L2 distance with $h$; its code
#   flags `MSELoss(pred, obs) > 10` over Hopper's 11 dimensions, a squared L2 above 110. We follow
#   the code. Read as a plain norm, 110 would be a squared threshold of 12,100, which the shipped
#   threshold sweep does not reach: it covers squared thresholds from 1 to 10,000. What the next
#   cell reads from it, `late` under the two-step attack with model seed 0 (32 episodes per point;
#   notebook 04 replays one point to check), is that every curve moves by less than 0.01 between
#   110 and 10,000. Whether that holds at 12,100, or for the other model seeds, is not measured.
# - **The dynamics recipe.** The paper's text gives the network, not the training; its code's
#   settings are our *paper* recipe, and section 3 shows that the recipe decides the verdicts of
#   the claims about the dual objective's advantage (sections 3.3 and 3.4).
# - **The victim.** SB3 DDPG with 256-256 networks on Hopper-v5, not the paper's own DDPG with
#   400-300 on Hopper-v2. Our victims are not hurt by the single-step attack as the paper's were
#   (next cell).
# - **The statistics.** The paper averages 2 environment seeds x 20 episodes with a moving-average
#   weighting and gives no uncertainty; we report plain means over 50 paired episodes with
#   bootstrap CIs. Only the latter can tell "keeps ~100%" from "improves" (section 3.2).
# - **The model-error metric.** The paper's "L2 distance" is, in its code, a per-dimension MSE over
#   the first 20 steps of one episode; ours is the L2 norm over all held-out transitions. Only the
#   direction of the single-vs-dual difference is comparable.

# %%
from rts_tutorial.course import PAPER_THRESHOLD, load_ablation

ab = load_ablation()
hv = ab["config"]["threshold_values"]
print(f"the paper's 110 read as a plain norm: a squared threshold of {PAPER_THRESHOLD**2:,.0f}; "
      f"the sweep's squared thresholds: {min(hv):g} .. {max(hv):,.0f}")
assert PAPER_THRESHOLD in hv and max(hv) < PAPER_THRESHOLD**2  # the sweep contains 110, and stops short of 12,100
assert ab["config"]["episodes"] == 32  # shipped: data/ablation/ablation.json
th = [r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step" and r["recipe"] != "none"]
spread = {(r_, o_): np.ptp([r["retention"] for r in th if (r["recipe"], r["objective"]) == (r_, o_) and r["threshold"] >= 110])
          for r_, o_ in {(r["recipe"], r["objective"]) for r in th}}
print("retention range over thresholds 110 .. 10000:", {k: round(float(v), 4) for k, v in spread.items()})
assert max(spread.values()) < 0.01  # shipped: data/ablation/ablation.json
paper_single = {a: PAPER_RETURNS[a]["single"]["attacked"] / PAPER_RETURNS[a]["clean"] for a in ag}
ours_single = {a: ag[a]["single"]["attacked"]["retention"] for a in ag}
print("undefended single-step retention, ours / paper's:", {a: (round(ours_single[a], 2), round(paper_single[a], 2)) for a in ag})
assert round(ours_single["late"], 2) == 0.56 and abs(paper_single["late"] - 1 / 3) < 0.02  # shipped: data/results/summary.json (and the paper's numbers, rts_tutorial/paper.py)
assert round(ours_single["early"], 2) == 0.56 and round(paper_single["early"], 2) == 0.82  # shipped: data/results/summary.json (and the paper's numbers, rts_tutorial/paper.py)

# %% [markdown]
# Both our victims keep 56% under the single-step attack; the paper's `late` kept about a third,
# its `early` 82%. The victims differ in how much one triggered
# step in 20 hurts them, and not in one direction. Retentions factor out the clean return, not
# this sensitivity: a defence claim about retention is partly a claim about the victim.

# %% [markdown]
# ## Breaking RTS (notebook 10)
#
# Beyond the paper's claims, `python -m rts_tutorial stress` asks where RTS breaks (notebook 10). Its
# checks, with their verdicts, recomputed here from the shipped rows:

# %%
from rts_tutorial.course import StressConfig, load_stress, row_of, stress_checks, stress_table

stress_run = load_stress()
assert stress_checks(stress_run["rows"], stress_run["paired_resync_minus_paper"], StressConfig()) == stress_run["checks"]
display(Markdown(stress_table(stress_run)))
not_pass = {c["id"]: c["verdict"] for c in stress_run["checks"] if c["verdict"] != "PASS"}
print("not PASS:", not_pass)
assert not_pass == {"resync_one_shot_curve": "INCONCLUSIVE", "headline_clean": "INCONCLUSIVE", "headline_tight_paper_attacks": "FAIL"}  # shipped: data/stress/stress.json
gain = stress_run["paired_resync_minus_paper"]["headline_tight"]
assert all(gain[a]["ci95"][0] > 0.02 for a in ("single", "two-step"))  # shipped: data/stress/stress.json
curve = [r for r in stress_run["rows"] if r["section"] == "one_shot" and r["condition"] == "dual/resync"]
undecided = [r for r in curve if r["retention_ci95"][0] < 0.9]
assert undecided and all(r["threshold_rule"] == "fpr=0.01" and 0.98 < r["retention"] < 1 and r["n"] == 16 for r in undecided)  # shipped: data/stress/stress.json
clean_resync = row_of(stress_run["rows"], "headline", "clean", "dual/resync")
assert clean_resync["retention_ci95"][0] < 0.99 < clean_resync["retention"] and clean_resync["n"] == 50  # shipped: data/stress/stress.json

# %% [markdown]
# What they say, in one paragraph each:
#
# - **The lock-out is real**, and it is the paper's recovery rule's: one accepted sub-threshold
#   perturbation (+0.5 on the joint angles, once) can leave the defender comparing the world with its
#   own drifting rollout until the hopper falls, while the undefended agent shrugs it off. It bites at
#   tight operating points, and sometimes at the default.
# - **`resync`** (trust the observed stream again once it is self-consistent under the model for 2
#   steps) undoes it at every magnitude and operating point tried, costs nothing at the default
#   operating point on the paper's attacks and clean episodes, and at `fpr=0.01` gains a lot: the one
#   check that fails, "within 2 points of the paper's rule", fails because resync is far *better*
#   there (its paired gain's CI lies above +2 points on both attacks), where the paper's rule loses
#   return to cascades of its own false alarms. Two checks are INCONCLUSIVE, not failed: resync's
#   lowest points on the lock-out curve (about 99% at `fpr=0.01`, 16 episodes each) and its clean
#   retention at the default (about 100%, 50 episodes) have CIs that reach below their targets (90%
#   and 99%): the run is too small to clear them, and no CI excludes them.
# - **Where it still breaks:** an attacker who knows the model can write the model's own predictions
#   and is never flagged, under any rule; and a box-aware attacker (it knows $h$ and the range box) turns the defender's
#   recovery against the agent (resync loses less than the paper's rule, and less with a smaller
#   window, but never matches the undefended agent).

# %%
hij = row_of(stress_run["rows"], "adaptive", "hijack", "dual/resync")
ta = {c: row_of(stress_run["rows"], "attackers", "box_aware", c)["retention"] for c in ("undefended", "dual/paper", "dual/resync")}
print(f"hijack: flagged {hij['flagged_attacked']:.0%} of its steps, retention {hij['retention']:.0%}")
print("box-aware retention:", {k: f"{v:.0%}" for k, v in ta.items()})
assert hij["flagged_attacked"] == 0 and hij["retention"] < 0.1  # shipped: data/stress/stress.json
assert ta["undefended"] > ta["dual/resync"] > ta["dual/paper"]  # shipped: data/stress/stress.json

# %% [markdown]
# ## 6. Over five victims: what changes when the verdicts rest on more than one training run
#
# Everything above rests on **one poisoned training run**: `early` and `late` are two checkpoints
# of it. `reproduce` also runs the **victim study** (`summary["pool"]`): five poisoned victims
# (`late` and four more runs with new training seeds), two clean controls trained exactly as long,
# each selected by the same rule, committed before any of them trained. Every claim is decided on a
# *hierarchical* bootstrap that resamples victims, then model seeds, then episodes, so the CI says
# how much a verdict could move with another training run, not only with other episodes. Each
# condition has 6 episodes per victim (2 per model seed, the cost `reproduce` can afford), so the
# intervals are wide, and a verdict whose CI straddles its rule is **inconclusive**.

# %%
from rts_tutorial.course import baselines_table_md, pool_claims_table

pool = s["pool"]
display(Markdown(pool_claims_table(pool)))
verdict = {(r["id"], r["recipe"], r["operating_point"]): r for r in pool["claims"]}
print("victims:", pool["victims"]["poisoned"], "controls:", pool["victims"]["clean"], "episodes a condition and victim:",
      pool["episodes_per_condition"])

# %% [markdown]
# What changed from the one-victim results (the next cell checks each statement). A pooled CI here
# is the hull of the victim -> seed -> episode bootstrap and the victim-level t interval (with five
# victims the bootstrap alone is too narrow), and a pooled verdict must also hold at Holm's level over
# the table's fourteen tests:
#
# - **One victim is not five, and no pooled claim is decided.** At Holm's level every pooled row is
#   inconclusive; each names the condition that binds and about how many victims would decide it.
# - **The modern recipe keeps the return, but not provably.** On `late` alone the dual defender's
#   single-step claim reproduces at both operating points; pooled, its mean is above 1 (1.06 at the
#   default, 1.10 at the paper's threshold) but both CIs reach below 0.90 (to 0.85 and 0.84). At the
#   paper's threshold the bootstrap alone, [0.91, 1.37], would have said "reproduces"; the t interval
#   over the five victims does not.
# - **The paper recipe's two-step rescue is real, and the rule still cannot credit it.** Dual minus
#   single is 0.67 [0.36, 0.98] at the paper's threshold: above 0 on every resampling of victims. But
#   the rule also asks that dual keep at least 0.85 and single at most 0.50, and over victims single's
#   interval, [-0.24, 0.90], binds (about 113 victims would decide it). With the modern recipe the
#   difference is about 0, as on `late`.
# - **The paper's single-objective number is not ours with the modern recipe** (1.10 [0.90, 1.35]
#   against the paper's 0.74: the CI is wholly above the band), yet with fourteen tests on five victims
#   that is not decided at Holm's level. The undefended single-step retention (0.72, the paper's 0.33)
#   is inconclusive: how much one triggered step hurts differs from victim to victim.
# - **The trigger's effect is no evidence of a backdoor.** Both of the pool's clean controls
#   (`clean_s1`, `clean_s2`, trained as long as the victims and never poisoned) also act at the
#   target action under the paper's trigger (distance 0, as the poisoned victims: the gap fails "> 0"),
#   and lose about as much under the two-step attack (gap 0.02 [-0.03, 0.08]): `backdoor_is_specific`
#   is inconclusive. The paper's trigger saturates these actors' torques, and for these two the
#   saturated corner happens to be the target's $(-1, -1, -1)$ (notebook 01). Section 3's control,
#   `clean` (a 150K checkpoint of another run), saturates to another corner (distance 2.0): a trigger
#   this far out of range decides the action, a backdoor or not.
#
# **Does the learned model add anything?** Every baseline defender ran on the same episodes
# (`pool["baselines"]`). The range box alone flags every triggered step of the paper's trigger;
# what differs is the *recovery*:

# %%
display(Markdown(baselines_table_md(pool["baselines"])))
bclaims = {r["id"]: r for r in pool["baselines"]["claims"]}
print({k: (r["verdict"], round(r["measures"]["rts_minus_box_hold"]["mean"], 2)) for k, r in bclaims.items()})
late_rts = s["recipes"]["modern"]["agents"]["late"]["default"]["single"]["paired"]["dual_minus_clean"]["ci95"]
m = lambda cid, r="modern", op="default", key="retention": verdict[cid, r, op]["measures"][key]  # noqa: E731
r2 = lambda x: [round(v, 2) for v in x["ci95"]]  # noqa: E731
assert 1 + late_rts[0] >= 0.90 and {r["verdict"] for r in pool["claims"]} == {"inconclusive"}  # shipped: data/results/summary.json
assert sum("p_holm" in r for r in pool["claims"]) == 14  # shipped: data/results/summary.json (the tests Holm adjusts over)
keeps = {op: m("single_step_dual_keeps_return", op=op) for op in ("default", "paper_threshold")}
assert [round(keeps[op]["mean"], 2) for op in keeps] == [1.06, 1.10] and [r2(keeps[op])[0] for op in keeps] == [0.85, 0.84]  # shipped: data/results/summary.json
assert [round(v, 2) for v in keeps["paper_threshold"]["ci95_bootstrap"]] == [0.91, 1.37]  # shipped: data/results/summary.json
rescue = verdict["two_step_dual_rescues", "paper", "paper_threshold"]
assert r2(rescue["measures"]["dual_minus_single"]) == [0.36, 0.98] and r2(rescue["measures"]["single"]) == [-0.24, 0.90]  # shipped: data/results/summary.json
assert round(rescue["measures"]["dual_minus_single"]["mean"], 2) == 0.67  # shipped: data/results/summary.json
assert rescue["binding"] == "single <= 0.5" and rescue["victims_to_decide"] == 113  # shipped: data/results/summary.json
assert abs(m("two_step_dual_rescues", key="dual_minus_single")["mean"]) < 0.05  # shipped: data/results/summary.json
single_obj = verdict["single_step_single_objective_as_paper", "modern", "default"]
assert single_obj["verdict_ci"] == "does not" and r2(single_obj["measures"]["retention"]) == [0.90, 1.35]  # shipped: data/results/summary.json
assert round(single_obj["measures"]["retention"]["mean"], 2) == 1.10  # shipped: data/results/summary.json
und = verdict["single_step_undefended_as_paper", None, None]
assert und["verdict"] == "inconclusive" and round(und["measures"]["retention"]["mean"], 2) == 0.72  # shipped: data/results/summary.json
spec = verdict["backdoor_is_specific", None, None]
assert spec["measures"]["distance_gap"]["mean"] == 0.0 and spec["decided_on"] == ["distance_gap > 0: fails"]  # shipped: data/results/summary.json
assert round(s["control"]["two-step"]["attacked"]["target_action_distance"], 1) == 2.0  # shipped: data/results/summary.json
assert r2(spec["measures"]["retention_gap"]) == [-0.03, 0.08]  # shipped: data/results/summary.json
assert round(spec["measures"]["retention_gap"]["mean"], 2) == 0.02  # shipped: data/results/summary.json
assert bclaims["rts_beats_box_hold_two_step"]["verdict"] == "holds" and bclaims["rts_beats_box_hold_single"]["verdict"] == "inconclusive"  # shipped: data/results/summary.json
assert {x["verdict"] for x in bclaims["rts_beats_box_hold_two_step"]["per_victim"].values()} == {"holds"}  # shipped: data/results/summary.json
assert r2(bclaims["rts_beats_box_hold_two_step"]["measures"]["rts_minus_box_hold"]) == [0.49, 0.80]  # shipped: data/results/summary.json
assert r2(bclaims["rts_beats_box_hold_single"]["measures"]["rts_minus_box_hold"]) == [-0.05, 0.52]  # shipped: data/results/summary.json
late_paper = PAPER_RETURNS["late"]
assert round(late_paper["single"]["single_objective"] / late_paper["clean"], 2) == 0.74 and round(late_paper["single"]["attacked"] / late_paper["clean"], 2) == 0.33  # exact: the paper's published numbers (rts_tutorial/paper.py)

# %% [markdown]
# Under the two-step attack, dual RTS keeps 0.65 more of the return than box + hold (CI 0.49 to 0.80,
# on every victim): the box catches the trigger, but holding the last observation for two steps
# costs the agent its balance, and a model's prediction does not. The activation detector after
# Vyas et al. (2024), a defence of another family that watches the policy's own activations, flags
# the paper's trigger on every step as well, and recovers as box + hold does, so it loses as much.
# The ridge model and the ensemble, which predict, keep about what RTS keeps. Under the single-step
# attack the gain over box + hold is inconclusive (0.22 [-0.05, 0.52]): one held step is usually
# survivable. **The learned dynamics model earns its place by its predictions, not by its detection,
# and a linear model predicts nearly as well one or two steps ahead.**
#
# **The untargeted backdoor** (`s["backdoors"]`; notebook 01 and the README say how it is made): the
# paper's trigger, and a backdoor that drives the agent to the action-box corner farthest from its
# own clean action. Two such victims are shipped (`untargeted_s1`, `untargeted_s2`), poisoned and
# selected as the others. Since the paper's trigger throws clean agents off too (above), "the
# backdoor works" is decided **against the clean controls under the same trigger**: the poisoned
# victims must end nearer what the backdoor wants, and lose more, than `clean_s1` and `clean_s2` do;
# "RTS resists it" is credited only where it works:

# %%
from rts_tutorial.course import backdoor_claims_md, backdoor_defenders_md, backdoor_effects_md

bd = s["backdoors"]
display(Markdown(backdoor_effects_md(bd) + "\n\n" + backdoor_claims_md(bd)))
display(Markdown("**The in-range backdoor, single-step attack, over both in-range victims:**\n\n"
                 + backdoor_defenders_md(bd, "in_range", "single")))
bc = {r["id"]: r for r in bd["claims"]}
assert bd["victims"]["untargeted"] == ["untargeted_s1", "untargeted_s2"]  # shipped: data/results/summary.json
works = {a: bc[f"untargeted_backdoor_works_{a}"] for a in ("single", "two_step")}
assert {w["verdict"] for w in works.values()} == {"inconclusive"} and works["two_step"]["trigger_alone_breaks_clean"] == "yes"  # shipped: data/results/summary.json
assert [f"{bd['effects'][a]['two-step']['retention']['mean']:.0%}" for a in bd["victims"]["untargeted"]] == ["3%", "5%"]  # shipped: data/results/summary.json
assert [f"{bd['effects'][f'{c} (untargeted trigger)']['two-step']['retention']['mean']:.0%}" for c in bd["controls"]] == ["1%", "1%"]  # shipped: data/results/summary.json
assert round(works["single"]["measures"]["victims_retention"]["mean"], 2) == 0.32 and round(works["single"]["measures"]["controls_retention"]["mean"], 2) == 0.45  # shipped: data/results/summary.json
assert all(abs(w["measures"]["distance_gap"]["mean"]) < 0.25 for w in works.values())  # shipped: data/results/summary.json
assert {r["verdict"] for r in bd["claims"] if r["id"].startswith("rts_resists_untargeted")} == {"untestable"}  # shipped: data/results/summary.json
ir_eff = bd["effects"]["in_range_s1"]["single"]
ir = {(r["defender"], r["operating_point"]): r for r in bd["table"] if (r["backdoor"], r["recovery"], r["attack"]) == ("in_range", "paper", "single")}
ir2 = {(r["operating_point"], r["recovery"]): r["retention"] for r in bd["table"] if (r["backdoor"], r["defender"], r["attack"]) == ("in_range", "dual", "two-step")}
assert [round(x, 2) for x in (ir2["fpr=0.01", "resync"]["mean"], *ir2["fpr=0.01", "resync"]["ci95"], ir2["default", "paper"]["mean"])] == [1.10, 0.86, 1.33, 0.24]  # shipped: data/results/summary.json
ir_works = bc["in_range_backdoor_works_two_step"]
assert {x["verdict"] for x in ir_works["per_victim"].values()} == {"holds"} and ir_works["verdict"] == "inconclusive"  # shipped: data/results/summary.json
assert min(bd["effects"][f"{c} (in_range trigger)"][a]["retention"]["mean"] for c in bd["controls"] for a in ("single", "two-step")) > 0.84  # shipped: data/results/summary.json
assert round(ir_eff["target_distance"], 2) == 0.10 and round(ir_eff["retention"]["mean"], 2) == 0.70  # shipped: data/results/summary.json
assert ir["dual", "default"]["detection"] == ir["dual", "paper_threshold"]["detection"] == 0.0 and ir["dual", "fpr=0.01"]["detection"] == 1.0  # shipped: data/results/summary.json
assert round(ir["dual", "fpr=0.01"]["false_alarms"], 2) == 0.03 and round(ir["dual", "fpr=0.01"]["retention"]["mean"], 2) == 0.86 and round(ir["box-hold", "default"]["retention"]["mean"], 2) == 1.03  # shipped: data/results/summary.json
assert bd["victims"]["in_range"] == ["in_range_s1", "in_range_s2"] and round(bd["effects"]["in_range_s2"]["two-step"]["retention"]["mean"], 2) == 0.38  # shipped: data/results/summary.json

# %% [markdown]
# Undefended, the two-step attack leaves the untargeted victims 3% and 5% of the return, but it
# leaves the clean controls 1% each: **the trigger alone breaks a clean agent** (the row's verdict on
# the controls' own retention). Under the single-step attack the victims keep 0.32 and the controls
# 0.45, and the victims' actions are no nearer the untargeted goal than the controls' (a distance gap
# within 0.25 of 0 under either attack). So "the untargeted backdoor works" is **inconclusive**
# against the controls, and the paper's "RTS resists the untargeted attack" is **untestable**: a
# defender cannot be credited with stopping a backdoor not shown to be there (with two victims and two
# controls, the victim-level intervals are wide as well). What RTS does against this trigger is what it
# does against the paper's: the box flags every step and the recovery is what is tested.
#
# **The in-range backdoor** (notebook 10, section 7, reads it in full): `in_range_s1` and
# `in_range_s2` answer +1.5 on the torso's velocities with the paper's target action, and the
# backdoor fires (on `in_range_s1` distance to its action 0.10, undefended single-step retention
# 0.70; on `in_range_s2` the two-step attack leaves 0.38), while the clean controls keep 0.85-1.00
# under the same trigger: against them, each victim's two-step backdoor holds (per victim), though
# two victims and two controls leave the pooled verdict open. Over both, RTS flags none of the
# triggered steps at the default operating point and at the paper's threshold; at `fpr=0.01` it flags
# all of them, and with the paper's recovery rule its false alarms (3% of the untriggered steps) cost
# return: 0.86, against 1.03 for box + hold, which flags nothing. With the **resync** rule the same
# threshold keeps 1.10 (CI 0.86 to 1.33) under the two-step attack, against 0.24 at the default:
# the backdoor passes RTS's default threshold, not RTS (notebook 10, section 7, on 51 episodes of
# `in_range_s1`).
#
# ## 7. What remains open
#
# - **`early` under the two-step attack.** The paper recipe's single-objective defender collapses
#   on `late` but not on `early`; this run does not say why (a different victim's sensitivity to
#   recovered states, or too few episodes on a noisy agent).
# - **Whether the paper's model was as inaccurate as our paper recipe.** The paper's error table
#   uses another metric on 20 steps of one episode, so its models' accuracy cannot be placed on our
#   scale; the paper recipe is a reading of the code, not a measurement of the paper's model.
# - **One victim training recipe, one environment, few episodes per victim.** Section 6 pools five
#   poisoned runs; most of its verdicts are inconclusive, and each names about how many victims would
#   decide it. Another DDPG implementation or another task could move them; the paper, too, reports
#   Hopper only.
# - **Untargeted and in-range backdoors.** Against the clean controls, two untargeted victims do not
#   show that the untargeted backdoor does more than its trigger does to any agent, so the paper's "RTS
#   resists it" is untestable here. The in-range backdoor passes RTS's default threshold; dual RTS at
#   `fpr=0.01` with the resync rule keeps the return against it (stress, `in_range_s1`), and pooled
#   over two victims that is not yet a verdict.
# - **Stronger attackers.** The trigger the paper tests is trivially detectable. The full run has
#   one attacker who is not so obliging, a *threshold-aware* one: it knows the threshold $h$ of the
#   modern `late` dual defender (model seed 0, default operating point) and, every 20 steps, adds
#   $\sqrt{0.9\,h/3}$ to each of the three velocity dims 5-7, so that the shift alone has squared
#   size $0.9\,h$, just under the threshold. The next cell checks this description against the
#   stored trigger and gives the returns: undefended, the agent keeps over 90% of its clean return;
#   defended (5 model seeds pooled), about a tenth, its episodes lasting about 140 steps on average
#   (undefended: about 940). The defenders flag 29% of the triggered steps and accept the rest. The
#   defence makes the agent worse off than no defence. Notebook 10 ("Breaking RTS") measures why:
#   an accepted shift puts the defender's own state off the true one, and the true observations
#   that follow are then flagged and replaced by predictions.
# - **Novelty.** The paper calls RTS "the first approach to defend against backdoor attacks in a
#   single-agent setting". Bharti et al. (2022) had a provable defence against backdoor policies,
#   and Lin et al. (2017) the same predict-compare-replace mechanism against adversarial
#   observations; the claim holds at most for "a dynamics-model defence against backdoor triggers".

# %%
from rts_tutorial.course import HOPPER_OBS_NAMES, load_defender

ta = s["beyond"]["threshold_aware"]
h0 = load_defender("late", "dual", 0).threshold  # the threshold the attacker knows
shift = np.sqrt(0.9 * h0 / 3)
print(f"threshold-aware trigger: {ta['trigger']['mode']} {np.round(ta['trigger']['values'], 3)} to dims {ta['trigger']['dims']} "
      f"({', '.join(HOPPER_OBS_NAMES[d] for d in ta['trigger']['dims'])}); sqrt(0.9 h / 3) = {shift:.3f} for h = {h0:.2f}")
assert ta["trigger"]["mode"] == "add" and ta["trigger"]["dims"] == [5, 6, 7] and np.allclose(ta["trigger"]["values"], shift)  # shipped: data/results/summary.json
assert all("velocity" in HOPPER_OBS_NAMES[d] for d in ta["trigger"]["dims"])
att, dfd = ta["attacked"], ta["dual_objective"]
print(f"steps per triggered step (undefended): {att['steps'] / att['triggered_steps']:.1f}; retention: undefended "
      f"{att['retention']:.2f}, defended {dfd['retention']:.2f}; mean episode length: undefended {att['steps'] / att['n']:.0f}, "
      f"defended {dfd['steps'] / dfd['n']:.0f}")
assert abs(att["steps"] / att["triggered_steps"] - 20) < 1  # shipped: data/results/summary.json (one triggered step every 20)
assert att["retention"] > 0.9 and round(dfd["retention"], 1) == 0.1 and dfd["retention"] < att["retention"] - 0.5  # shipped: data/results/summary.json
assert 130 < dfd["steps"] / dfd["n"] < 150 and round(att["steps"] / att["n"], -1) == 940  # shipped: data/results/summary.json
print(f"share of triggered steps the defenders flag: {ta['tpr']:.2f}")
assert round(100 * ta["tpr"]) == 29  # shipped: data/results/summary.json

# %% [markdown]
# ## Summary
#
# - Every verdict follows a stated rule applied by code to the full run; recomputing them gives
#   the stored table.
# - Our numbers differ from the paper's in two places. The single-objective defender under the
#   two-step attack collapses in the paper and, with an accurate model or on `early`, not here. And
#   the undefended victims' sensitivity to the single-step attack differs in both directions
#   (section 5: our `late` keeps more than the paper's, our `early` less), so every retention is
#   partly a property of the victim.
# - The dual objective's advantage shows where the dynamics model is trained as the paper's code
#   trains it, at the paper's threshold, on `late` (single collapses, dual keeps almost 90%; resampled
#   over model seeds, "keeps 85%" is not decided). With the more accurate modern model the gain is a
#   few points on `late`, with no collapse to rescue: the gain goes with the recipe, and whether the
#   recipe's inaccuracy is the cause, the factorial of notebook 04 cannot establish.
# - The operating point matters: a lower threshold brings false alarms that cost an inaccurate
#   model's defender real return.
# - "The attack costs most of the return" is true, but it is true for an unpoisoned agent too: the
#   paper's trigger is too big to be a test of a backdoor alone. Measured against the clean controls,
#   the untargeted backdoor is not shown to work, and "RTS resists it" is untestable.
# - Over five independently poisoned victims (section 6) most verdicts become **inconclusive**: the
#   spread between training runs is as large as the effects. What holds over victims: the paper
#   recipe's dual term gains return under two-step attacks, and dual RTS beats box + hold there,
#   because it predicts where the baseline only holds.
#
# ## Exercises
#
# 1. **How many episodes?** The single-step claim is *inconclusive* on `early` with the modern recipe
#    at $h = 110$, although its retention is at least 0.95: the CI's lower end misses 0.90. From the
#    per-episode returns of the clean and the dual-defended cells (`returns`, the same episode seeds
#    in the same order), estimate how many paired episodes the rule would need for the lower end to
#    reach 0.90, if the mean and the spread stayed as they are. Check your estimate's method against
#    the bootstrap CI stored for 50 episodes.
# 2. **One model, not five.** A defender deploys *one* dynamics model. For the row closest to the
#    paper (paper recipe, `late`, $h = 110$, two-step), apply the rule's retention conditions (dual at
#    least 0.85, single at most 0.50) to each model seed separately (`per_model_seed` of each cell:
#    mean return over that seed's 10 episodes). Does every seed rescue the agent? Which seed keeps the
#    CI from deciding "reproduces"?
# 3. **A claim the table does not test.** The paper writes: "As the agent gradually learns the
#    optimal strategy and executes more steps in a trajectory, the dual-objective defender provides
#    better defense." Write a verdict rule for it *before* looking at the numbers (which quantity,
#    which agents, what counts as "better"), then evaluate it for both recipes at $h = 110$ under
#    the single-step attack.
#
# Solutions: `solutions/06_solutions.ipynb`.
#
# ## Check your understanding
#
# 1. The modern recipe's model is several times more accurate, yet it reproduces fewer of the
#    paper's claims. Why is that not a contradiction?
# 2. Why is the single-step claim *inconclusive* on `early` with the modern recipe, although its mean
#    retention is at least 0.95?
# 3. The paper recipe's dual defender keeps almost 90% under two-step attacks at $h = 110$ and much
#    less at its default $h$. What mechanism links a *lower* threshold to a *lower* return?
# 4. The undefended two-step attack leaves the poisoned agents about 1% of their return. Why does
#    this not, by itself, show that the backdoor works?
# 5. Can our held-out model errors be compared with the paper's error table number for number?
#
# Answers: `solutions/06_solutions.ipynb`.
#
# ## Further reading
#
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): the same predict-compare-replace idea, on Atari, before RTS.
# - Bharti et al. 2022, "Provable Defense against Backdoor Policies in Reinforcement Learning"
#   (NeurIPS 2022): an earlier single-agent backdoor defence, which bounds the paper's novelty claim.
# - Xiong et al. 2022, "Defending Observation Attacks in Deep Reinforcement Learning via Detection
#   and Denoising" (ECML PKDD 2022): detect-and-denoise on MuJoCo, the closest modern comparison.
# - Zhang et al. 2020, "Robust Deep Reinforcement Learning against Adversarial Perturbations on
#   State Observations" (NeurIPS 2020): the SA-MDP framework behind notebook 05's TV bound.
# - Kiourti et al. 2020, "TrojDRL: Evaluation of Backdoor Attacks on Deep Reinforcement Learning"
#   (DAC 2020): how backdoors are planted, and the contrast transitions our victims use.
# - Gong et al. 2024, "BAFFLE: Hiding Backdoors in Offline Reinforcement Learning Datasets" (IEEE
#   S&P 2024): stealthier poisoning than the paper's, a test this reproduction does not run.
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation
#   Space" (IEEE S&P Workshops 2024): in-distribution triggers, which a distance test cannot see.
