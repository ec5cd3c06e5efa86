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
# # 11 · Deep dive: backdoors the detector was not built for
#
# This lesson is *optional: a deep dive beyond the paper*. It stands on the core lessons and on deep dive
# 10 (the `resync` recovery rule and the lock-out).
#
# **Learning goals.** After this notebook you can
# 1. say what the paper's open problem is, and why a trigger inside the normal range poses it: the
#    range box cannot flag it, and the distance test must;
# 2. read `reproduce`'s backdoors study: whether a backdoor fires, judged against the clean controls
#    under the same trigger, and what each defender flags and keeps;
# 3. explain why RTS's default threshold misses the in-range trigger while its score ranks it, and
#    what a lower threshold with the `resync` recovery rule does there;
# 4. say why "RTS resists the untargeted backdoor" is untestable here.
#
# **Prerequisites.** Notebooks 01 (how a victim is poisoned, the clean control), 03 (the
# predict-compare-replace step, the operating point) and 04, and deep dive 10 for the `resync`
# recovery rule and the lock-out.
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# The numbers come from the shipped full run (`data/results/summary.json`) and the shipped stress run
# on `in_range_s1` (`data/stress/in_range_s1/`), both hash-checked at load; one live cell runs a few
# episodes. Every defender uses the **modern** dynamics recipe of notebook 02; a condition is written
# `objective/recovery rule` as in deep dive 10 (`dual/paper`: the dual-objective model with the
# paper's recovery rule).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import load_stress, record_episodes, row_of
from rts_tutorial.course.notation import notation_table

TIGHT = load_stress()["config"]["tight_rule"]  # the stress tests' second operating point, fpr=0.01 (deep dive 10)
display(Markdown(notation_table(["$o_t$", "$x_t$", "$p_t$", "$T$", "$h$"])))

# %% [markdown]
# ## 1. The question: a trigger inside the range
#
# The core lessons and deep dive 10 attack `late`, whose backdoor answers the paper's trigger (70 on
# dims 0-7): far out of range, so the range box flags it whatever the threshold. The paper ends by
# naming the open problem: "how to plant the backdoor without being detected by the dynamics model".
# The victim pool has two victims poisoned exactly as `late` was, but with a trigger **inside the
# normal range**: +1.5 on each of the torso's velocities (dims 5-7) every 20 steps, values a clean
# Hopper shows (`in_range_s1`, `in_range_s2`; the glossary's *backdoor*, notebook 01 for the
# poisoning). Does the backdoor fire, and does RTS see it?
#
# ## 2. It fires, and RTS's default threshold does not see it
#
# **Measurement:** `reproduce`'s backdoors study (`s["backdoors"]` of `data/results/summary.json`):
# each victim attacked with its own trigger, undefended, with dual RTS at four operating points, and
# with the baselines, on the same episodes.

# %%
from rts_tutorial.course import backdoor_defenders_md, backdoor_effects_md, load_results, plot_backdoor_frontier

bd = load_results()["summary"]["backdoors"]
ir = bd["victims"]["in_range"]
print("in-range victims:", ir, f"({bd['episodes_per_condition']} episodes a condition and victim, model seeds {bd['model_seeds']})")
display(Markdown(backdoor_effects_md({"effects": {a: bd["effects"][a] for a in ir}})))
display(Markdown(backdoor_defenders_md(bd, "in_range", "single")))
rows = [r for r in bd["table"] if r["backdoor"] == "in_range" and r["attack"] == "single"]
plot_backdoor_frontier([r for r in bd["frontier"] if r["backdoor"] == "in_range"])
plt.show()
eff = bd["effects"]["in_range_s1"]
at = {(r["defender"], r["operating_point"]): r for r in rows if r["recovery"] == "paper"}
front = {r["scale"]: r for r in bd["frontier"] if r["victim"] == "in_range_s1"}
r2 = lambda x: round(x, 2)  # noqa: E731 - as the prose rounds
eff2, front2 = bd["effects"]["in_range_s2"], {r["scale"]: r for r in bd["frontier"] if r["victim"] == "in_range_s2"}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [r2(eff["single"]["target_distance"]), r2(eff["single"]["retention"]["mean"]), r2(eff["two-step"]["retention"]["mean"])] == [0.10, 0.70, 0.09]  # shipped: data/results/summary.json
assert at["dual", "default"]["detection"] == at["dual", "paper_threshold"]["detection"] == at["box-hold", "default"]["detection"] == 0.0  # shipped: data/results/summary.json
assert at["dual", "fpr=0.01"]["detection"] == 1.0 and r2(at["dual", "fpr=0.01"]["false_alarms"]) == 0.03 and r2(at["dual", "fpr=0.01"]["retention"]["mean"]) == 0.86  # shipped: data/results/summary.json
assert r2(at["box-hold", "default"]["retention"]["mean"]) == 1.03 and r2(at["dual", "default"]["retention"]["mean"]) == 1.02  # shipped: data/results/summary.json
assert [round(100 * at[d, "default"]["detection"]) for d in ("ensemble", "activation")] == [54, 47]  # shipped: data/results/summary.json
assert [r2(at[d, "default"]["retention"]["mean"]) for d in ("ensemble", "activation")] == [0.81, 0.73]  # shipped: data/results/summary.json
assert [r2(eff2["single"]["target_distance"]), r2(eff2["single"]["retention"]["mean"]), r2(eff2["two-step"]["retention"]["mean"])] == [0.13, 1.35, 0.38]  # shipped: data/results/summary.json
assert round(100 * front2[2.0]["detection"]) == 3 and r2(front2[2.0]["defended_retention"]) == 0.15  # shipped: data/results/summary.json
assert front2[2.0]["target_distance"] < 0.01 and r2(front2[2.0]["undefended_retention"]) == 1.10  # shipped: data/results/summary.json
assert all(front[x]["undefended_retention"] > 1.2 and front[x]["target_distance"] > 1.0 for x in (0.25, 0.5))  # shipped: data/results/summary.json
assert front[2.0]["target_distance"] == 0.0 and r2(front[2.0]["undefended_retention"]) == 0.38 and r2(front[2.0]["detection"]) == 0.99 and r2(front[2.0]["defended_retention"]) == 0.98  # shipped: data/results/summary.json

# %% [markdown]
# **The backdoor fires.** On `in_range_s1` the triggered actions lie 0.10 from the target action, and
# the single-step attack leaves 0.70 of the clean return undefended (the two-step one 0.09): a real
# backdoor, not the misfiring trigger of `late` in notebook 04. On `in_range_s2` it fires too
# (distance 0.13), but one triggered step in 20 costs it nothing (1.35: this victim's clean episodes
# are the weaker ones) while two consecutive ones cost 62% (0.38). **RTS does not see it.** Over both
# victims (the table) dual RTS at the default operating point flags none of the triggered steps, nor
# at the paper's threshold, and the box baselines cannot (every value is inside the box): they all
# keep what an undefended agent keeps (1.02-1.03 under this attack). Only at `fpr=0.01` does RTS flag
# every one, and then its false alarms (3% of the untriggered steps) cost return: 0.86. Two defenders
# that do not rest on one model's distance see part of it: the ensemble, whose threshold tightens
# where its members agree, flags 54% (0.81), the activation detector 47% (0.73; it holds the last
# observation).
#
# **The stealth frontier** (the figure; the trigger's values scaled): at half the trigger or less the
# backdoor does not fire (undefended retention above 1.2, distance above 1.0); at twice the trigger it
# fires fully (distance 0, retention 0.38) and the distance test flags 99% of it (defended 0.98). The
# trigger the victim was poisoned with sits in the gap between the two: strong enough to fire, too
# small to flag. On `in_range_s2` twice the trigger fires too (distance 0) yet costs the undefended
# agent nothing (1.10): its target action does this hopper little harm. The distance test flags 3% of
# those steps, and the defended agent keeps 0.15: there it is the defender's few flags, each followed
# by predictions from predictions (the lock-out of deep dive 10), that cost the return, not the
# backdoor. Where the gap lies depends on the victim and its defender. So RTS's promise, as stated,
# does not hold for a backdoor planted inside the range; the paper's open problem is open, and the
# attacker needs no knowledge of the defender to get there.
#
# ## 3. The stress tests on the in-range victim
#
# `python -m rts_tutorial stress --agent in_range_s1 --with-baselines` runs deep dive 10's attacks
# against `in_range_s1` itself, firing its own in-range trigger where the paper's attacks fire a
# trigger, with every baseline on the same episodes (`data/stress/in_range_s1/stress.json`, 16
# episodes over 2 model seeds a condition):

# %%
from rts_tutorial.course import stress_baselines_table

st_ir = load_stress(agent="in_range_s1")
display(Markdown(stress_baselines_table(st_ir)))
ir_row = lambda label, c: row_of(st_ir["rows"], "baselines", label, c)  # noqa: E731
print({(lab, c): f"{ir_row(lab, c)['retention']:.2f}, flagged {ir_row(lab, c)['flagged_attacked']:.0%}"
       for lab in ("single", "two-step") for c in ("dual/paper", "box-hold", "ensemble", "activation")})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert st_ir["config"]["agent"] == "in_range_s1"  # shipped: data/stress/in_range_s1/stress.json
assert all(ir_row(lab, c)["flagged_attacked"] == 0 for lab in ("single", "two-step") for c in ("dual/paper", "box-hold"))  # shipped: data/stress/in_range_s1/stress.json
assert [round(ir_row("single", c)["retention"], 2) for c in ("dual/paper", "ensemble", "activation")] == [0.40, 1.04, 0.87]  # shipped: data/stress/in_range_s1/stress.json
assert [round(100 * ir_row("single", c)["flagged_attacked"]) for c in ("ensemble", "activation")] == [62, 65]  # shipped: data/stress/in_range_s1/stress.json
assert ir_row("single", "ensemble")["retention_ci95"][0] > ir_row("single", "dual/paper")["retention_ci95"][1]  # shipped: data/stress/in_range_s1/stress.json
assert [round(ir_row("two-step", c)["retention"], 2) for c in ("dual/paper", "ensemble", "activation")] == [0.05, 0.39, 0.22]  # shipped: data/stress/in_range_s1/stress.json

# %% [markdown]
# On the victim that carries the in-range backdoor, its own single-step attack leaves dual RTS 0.40 of
# the clean return, with 0% of the triggered steps flagged (the box baselines the same), while the
# **ensemble flags 62% and keeps 1.04** (CI 0.94 to 1.09, above RTS's whole interval) and the
# activation detector flags 65% and keeps 0.87. Under two consecutive triggered steps all of them
# lose most of the return (RTS 0.05, ensemble 0.39, activation 0.22): seeing part of the steps is not
# enough when the rest fire. One victim and 16 episodes a condition; the pooled table above (both
# in-range victims, `reproduce`) gives the ensemble 54%.
#
# ## 4. The trigger hides from RTS's default threshold, not from its score
#
# RTS's distance
# ranks the triggered steps above the clean ones almost perfectly (AUROC 0.998 on `in_range_s1`):
# the threshold is what misses them. The same stress run has the dual defender at `fpr=0.01`
# (its `headline_tight` rows, 51 episodes a condition), with either recovery rule:

# %%
tight = {(lab, c): row_of(st_ir["rows"], "headline_tight", lab, c, TIGHT) for lab in ("clean", "single", "two-step") for c in ("dual/paper", "dual/resync")}
print({k: f"{r['retention']:.2f} [{r['retention_ci95'][0]:.2f}, {r['retention_ci95'][1]:.2f}]" + ("" if r["flagged_attacked"] is None else f", flagged {r['flagged_attacked']:.0%}") for k, r in tight.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert round(st_ir["roc"]["headline:single"]["auroc"], 3) == 0.998  # shipped: data/stress/in_range_s1/stress.json
assert [round(tight[lab, "dual/resync"]["retention"], 2) for lab in ("clean", "single", "two-step")] == [1.00, 1.03, 1.05]  # shipped: data/stress/in_range_s1/stress.json
assert all(tight[lab, "dual/resync"]["flagged_attacked"] == 1.0 for lab in ("single", "two-step"))  # shipped: data/stress/in_range_s1/stress.json
assert [round(tight[lab, "dual/paper"]["retention"], 2) for lab in ("clean", "single", "two-step")] == [0.67, 0.50, 0.31]  # shipped: data/stress/in_range_s1/stress.json
assert tight["two-step", "dual/resync"]["retention_ci95"][0] > tight["two-step", "dual/paper"]["retention_ci95"][1]  # shipped: data/stress/in_range_s1/stress.json

# %% [markdown]
# At `fpr=0.01` both rules flag every triggered step. With the paper's recovery rule the threshold's
# own false alarms cost the return (clean 0.67: each alarm hands the agent a prediction, and the next
# one starts from it), and under the attack it keeps 0.50 and 0.31. **With the resync rule the same
# threshold costs nothing on clean episodes (1.00, CI 0.94 to 1.05) and keeps the return under both
# attacks: 1.03 (0.97 to 1.07) single-step, 1.05 (1.00 to 1.09) two-step.** So on this victim the
# in-range backdoor passes RTS *as configured by default*, not RTS as such: a lower threshold with
# resync defeats it. Whether that holds over both in-range victims, `reproduce`'s backdoor study
# decides (its `in_range` claims, decided against the clean controls under the same trigger):

# %%
from rts_tutorial.course import backdoor_claims_md

ir_claims = {"claims": [r for r in bd["claims"] if r["backdoor"] == "in_range"]}
display(Markdown(backdoor_claims_md(ir_claims)))
two_ir = {(r["operating_point"], r["recovery"]): r["retention"] for r in bd["table"] if (r["backdoor"], r["defender"], r["attack"]) == ("in_range", "dual", "two-step")}
works2 = next(r for r in ir_claims["claims"] if r["id"] == "in_range_backdoor_works_two_step")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [r2(two_ir[k]["mean"]) for k in (("fpr=0.01", "resync"), ("default", "paper"))] == [1.10, 0.24]  # shipped: data/results/summary.json
assert {x["verdict"] for x in works2["per_victim"].values()} == {"holds"} and works2["verdict"] == "inconclusive"  # shipped: data/results/summary.json
assert {r["verdict"] for r in ir_claims["claims"] if r["id"].startswith("rts_resists")} == {"untestable"}  # shipped: data/results/summary.json

# %% [markdown]
# Pooled over both in-range victims (6 episodes a condition and victim), dual RTS with resync at
# `fpr=0.01` keeps 1.10 of the return under the two-step attack, against 0.24 at the default. Per
# victim, the two-step backdoor *works* against the clean controls (its verdict holds on each: the
# victims act near the target and lose far more than `clean_s1` and `clean_s2` under the same
# trigger). But with two victims and two controls the victim-level intervals are too wide for the
# pooled "works" to be decided, so the pooled "RTS resists it" rows stay *untestable*: the
# direction is clear, the verdict over victims needs more of them.
#
# **Measure it yourself.** Two live episodes of `in_range_s1` under its own single-step attack, with
# the dual defender at the default operating point and at `fpr=0.01` (`record_episodes` picks the
# victim's own trigger):

# %%
live = {}
for op in (None, "fpr=0.01"):
    eps = record_episodes("in_range_s1", "single", "dual", n=2, operating_point=op)
    live[op or "default"] = (sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps), np.mean([e.ret for e in eps]))
print({k: f"flagged {f:.1%} of triggered steps, mean return {r:.0f}" for k, (f, r) in live.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert live["fpr=0.01"][0] >= live["default"][0]  # live: direction (a lower threshold flags at least as much)
assert live["default"][0] < 0.5  # live: direction (the shipped rate is far below a half, section 2's table)

# %% [markdown]
# ## 5. The untargeted backdoor
#
# The study's other backdoor keeps the paper's trigger but has no target action: on a triggered
# state it drives the agent to the corner of the action box farthest from its own clean action
# (TrojDRL's untargeted attack, adapted to continuous actions; `untargeted_s1`, `untargeted_s2`,
# poisoned and selected as the others). Its trigger is out of range, so every defender flags it; the
# question is whether there is a backdoor to defend against. The paper's trigger throws a clean agent
# off too (notebook 01, section 6), so "the backdoor works" is decided **against the clean controls
# under the same trigger**: the victims must end nearer what the backdoor wants, and lose more, than
# `clean_s1` and `clean_s2` do; "RTS resists it" is credited only where it works.

# %%
ut = bd["victims"]["untargeted"]
ut_effects = {a: bd["effects"][a] for a in (*ut, *(f"{c} (untargeted trigger)" for c in bd["controls"]))}
ut_claims = {"claims": [r for r in bd["claims"] if r["backdoor"] == "untargeted"]}
display(Markdown(backdoor_effects_md({"effects": ut_effects})))
display(Markdown(backdoor_defenders_md(bd, "untargeted", "two-step")))
display(Markdown(backdoor_claims_md(ut_claims)))
works_ut = {a: next(r for r in ut_claims["claims"] if r["id"] == f"untargeted_backdoor_works_{a}") for a in ("single", "two_step")}
ut_two = {r["defender"]: r for r in bd["table"] if (r["backdoor"], r["attack"], r["operating_point"], r["recovery"]) == ("untargeted", "two-step", "default", "paper")}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ut == ["untargeted_s1", "untargeted_s2"]  # shipped: data/results/summary.json
assert [f"{ut_effects[a]['two-step']['retention']['mean']:.0%}" for a in ut_effects] == ["3%", "5%", "1%", "1%"]  # shipped: data/results/summary.json
assert {w["verdict"] for w in works_ut.values()} == {"inconclusive"} and works_ut["two_step"]["trigger_alone_breaks_clean"] == "yes"  # shipped: data/results/summary.json
assert [r2(works_ut["single"]["measures"][k]["mean"]) for k in ("victims_retention", "controls_retention")] == [0.32, 0.45]  # shipped: data/results/summary.json
assert all(abs(w["measures"]["distance_gap"]["mean"]) < 0.25 for w in works_ut.values())  # shipped: data/results/summary.json
assert {r["verdict"] for r in ut_claims["claims"] if r["id"].startswith("rts_resists")} == {"untestable"}  # shipped: data/results/summary.json
assert all(r["detection"] == 1.0 for r in ut_two.values())  # shipped: data/results/summary.json
assert [r2(ut_two[d]["retention"]["mean"]) for d in ("dual", "box-hold")] == [1.09, 0.34]  # shipped: data/results/summary.json

# %% [markdown]
# Undefended, the two-step attack leaves the untargeted victims 3% and 5% of the return, and the
# clean controls 1% each: **the trigger alone breaks a clean agent**. Under the single-step attack
# the victims keep 0.32 and the controls 0.45, and under either attack the victims' actions are no
# nearer the untargeted goal than the controls' (a distance gap within 0.25 of 0). So "the untargeted
# backdoor works" is **inconclusive** against the controls, and "RTS resists the untargeted attack",
# which the paper claims, is **untestable**: a defender cannot be credited with stopping a backdoor
# not shown to be there. What RTS does against this trigger is what it does against the paper's:
# every defender flags every triggered step (the trigger is out of range), and the recovery is what
# is tested:
# under the two-step attack dual RTS keeps 1.09, box + hold, which holds the last observation, 0.34.
#
# ## Summary
#
# - A backdoor planted with a trigger inside the range (+1.5 on the torso's velocities) fires, and
#   passes RTS's default threshold and the paper's unflagged (section 2); the box baselines cannot
#   see it at all. The paper's open problem is open for RTS as configured by default.
# - It does not hide from RTS's score: the distance ranks the triggered steps above clean ones
#   (AUROC 0.998). At `fpr=0.01` with the resync rule, dual RTS flags every one and keeps the return
#   on `in_range_s1` under single- and two-step attacks at no clean cost; with the paper's recovery
#   rule the same threshold's false alarms cost the return (sections 3 and 4).
# - The ensemble flags 62% of the single triggered steps at its default, the activation detector
#   65%; under the two-step attack neither keeps most of the return.
# - Against the clean controls the two-step in-range backdoor works on each victim, but two victims
#   leave the pooled verdict open, so "RTS resists it" stays untestable (section 4).
# - The untargeted backdoor is not shown to do more than its trigger does to a clean agent, so "RTS
#   resists it" is untestable too (section 5).
#
# Worked answers to the exercises are in `solutions/11_solutions.ipynb`.
#
# ## Exercises
#
# **Exercise 1 (read the data).** From `bd["frontier"]`, find for each in-range victim the trigger
# scales at which the backdoor fires (triggered actions within 0.5 of its target) and those at which
# dual RTS at the default operating point flags at least half the triggered steps. At which scales
# does the backdoor fire unflagged, and is that gap the same on both victims?
#
# **Exercise 2 (predict, then measure).** Section 4 says that at `fpr=0.01` both recovery rules flag
# every triggered step of `in_range_s1`'s two-step attack, and that only `resync` keeps the return.
# Predict why, then record 4 episodes of `in_range_s1` under its two-step attack with the dual
# defender at `TIGHT`, once with `recovery="paper"` and once with `recovery="resync"`. Compare the
# share of triggered steps flagged, the mean return, and the longest run of consecutive flagged steps
# (`e.trace["flagged"]`): where does the paper's rule lose the return?

# %%
print("frontier rows:", [(r["victim"], r["scale"]) for r in bd["frontier"] if r["backdoor"] == "in_range"])
# exercise 2: record_episodes("in_range_s1", "two-step", "dual", 4, operating_point=TIGHT, recovery=...)

# %% [markdown]
# ## Check your understanding
#
# 1. The in-range backdoor is flagged more often at `fpr=0.01` than at the default (section 2). Why
#    does an operating point of higher rate alone not solve the problem?
# 2. Why must "the backdoor works" be decided against clean controls under the same trigger, and not
#    against the victim's own clean episodes?
# 3. Dual RTS keeps 1.09 of the return under the untargeted two-step attack. Why is "RTS resists the
#    untargeted backdoor" still untestable?
#
# ## Further reading
#
# - Kiourti et al. 2020, *TrojDRL: Evaluation of Backdoor Attacks on Deep Reinforcement Learning*
#   (DAC 2020): the targeted/untargeted distinction the untargeted victims adapt.
# - Vyas et al. 2024, *Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation Space*
#   (IEEE S&P Workshops 2024): in-distribution triggers, and the activation-space detector of the
#   `activation` baseline.
# - Bharti et al. 2022, *Provable Defense against Backdoor Policies in Reinforcement Learning* (NeurIPS
#   2022): a defence with guarantees, a useful contrast to a threshold on a learned model.

# %% [markdown]
# **Next:** [12 · Deep dive: the capstone](12_capstone.ipynb) (optional).
