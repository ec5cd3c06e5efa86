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
# # 07 · Deep dive: five victims, and what their statistics decide
#
# This lesson is *optional: a deep dive beyond the paper*. It stands on the core lessons; two of its rows
# use deep dive 10's `resync` recovery rule at `fpr=0.01`, read there in full.
#
# **Learning goals.** After this notebook you can
# 1. say why a verdict that rests on one poisoned training run could move with another, and how a
#    hierarchical bootstrap (victim, then model seed, then episode) says by how much;
# 2. read the pooled claims table: why no pooled claim is decided, which condition binds, and about
#    how many victims would decide it;
# 3. say what the baseline defenders show: where the learned model earns its place, and where a
#    range box does as well;
# 4. say why "the backdoor works" is decided against clean controls under the same trigger, and what
#    that leaves of the paper's claim about the untargeted backdoor.
#
# **Prerequisites.** Notebooks 01 (the victims and the clean control), 03 and 04 (the defender, the
# two attacks) and 06 (the claims and their verdict rules); deep dive 10 for `resync`. Nothing is run here: every number comes
# from the shipped full run (`python -m rts_tutorial reproduce`, `data/results/summary.json`).
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

from IPython.display import Markdown, display

from rts_tutorial.course import PAPER_RETURNS, load_results

s = load_results()["summary"]

# %% [markdown]
# ## 1. One training run, or five
#
# Notebook 06's verdicts rest on **one poisoned training run**: `early` and `late` are two checkpoints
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
# ## 2. What changes from the one-victim results
#
# A pooled CI here is the hull of the victim -> seed -> episode bootstrap and the victim-level t
# interval (with five victims the bootstrap alone is too narrow), and a pooled verdict must also hold
# at Holm's level over the table's fourteen tests (the next cell checks each statement):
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
#   saturated corner happens to be the target's $(-1, -1, -1)$ (notebook 01). Notebook 06's control
#   (section 3.1), `clean` (a 150K checkpoint of another run), saturates to another corner (distance
#   2.0): a trigger this far out of range decides the action, a backdoor or not.

# %%
late_rts = s["recipes"]["modern"]["agents"]["late"]["default"]["single"]["paired"]["dual_minus_clean"]["ci95"]
m = lambda cid, r="modern", op="default", key="retention": verdict[cid, r, op]["measures"][key]  # noqa: E731
r2 = lambda x: [round(v, 2) for v in x["ci95"]]  # noqa: E731
keeps = {op: m("single_step_dual_keeps_return", op=op) for op in ("default", "paper_threshold")}
rescue = verdict["two_step_dual_rescues", "paper", "paper_threshold"]
single_obj = verdict["single_step_single_objective_as_paper", "modern", "default"]
und = verdict["single_step_undefended_as_paper", None, None]
spec = verdict["backdoor_is_specific", None, None]
late_paper = PAPER_RETURNS["late"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 1 + late_rts[0] >= 0.90 and {r["verdict"] for r in pool["claims"]} == {"inconclusive"}  # shipped: data/results/summary.json
assert sum("p_holm" in r for r in pool["claims"]) == 14  # shipped: data/results/summary.json (the tests Holm adjusts over)
assert [round(keeps[op]["mean"], 2) for op in keeps] == [1.06, 1.10] and [r2(keeps[op])[0] for op in keeps] == [0.85, 0.84]  # shipped: data/results/summary.json
assert [round(v, 2) for v in keeps["paper_threshold"]["ci95_bootstrap"]] == [0.91, 1.37]  # shipped: data/results/summary.json
assert r2(rescue["measures"]["dual_minus_single"]) == [0.36, 0.98] and r2(rescue["measures"]["single"]) == [-0.24, 0.90]  # shipped: data/results/summary.json
assert round(rescue["measures"]["dual_minus_single"]["mean"], 2) == 0.67  # shipped: data/results/summary.json
assert rescue["binding"] == "single <= 0.5" and rescue["victims_to_decide"] == 113  # shipped: data/results/summary.json
assert abs(m("two_step_dual_rescues", key="dual_minus_single")["mean"]) < 0.05  # shipped: data/results/summary.json
assert single_obj["verdict_ci"] == "does not" and r2(single_obj["measures"]["retention"]) == [0.90, 1.35]  # shipped: data/results/summary.json
assert round(single_obj["measures"]["retention"]["mean"], 2) == 1.10  # shipped: data/results/summary.json
assert und["verdict"] == "inconclusive" and round(und["measures"]["retention"]["mean"], 2) == 0.72  # shipped: data/results/summary.json
assert spec["measures"]["distance_gap"]["mean"] == 0.0 and spec["decided_on"] == ["distance_gap > 0: fails"]  # shipped: data/results/summary.json
assert round(s["control"]["two-step"]["attacked"]["target_action_distance"], 1) == 2.0  # shipped: data/results/summary.json
assert r2(spec["measures"]["retention_gap"]) == [-0.03, 0.08]  # shipped: data/results/summary.json
assert round(spec["measures"]["retention_gap"]["mean"], 2) == 0.02  # shipped: data/results/summary.json
assert round(late_paper["single"]["single_objective"] / late_paper["clean"], 2) == 0.74 and round(late_paper["single"]["attacked"] / late_paper["clean"], 2) == 0.33  # exact: the paper's published numbers (rts_tutorial/paper.py)

# %% [markdown]
# ## 3. Does the learned model add anything?
#
# Every baseline defender ran on the same episodes (`pool["baselines"]`; deep dive 08 takes the
# question further). The range box alone flags every triggered step of the paper's trigger; what
# differs is the *recovery*:

# %%
display(Markdown(baselines_table_md(pool["baselines"])))
bclaims = {r["id"]: r for r in pool["baselines"]["claims"]}
print({k: (r["verdict"], round(r["measures"]["rts_minus_box_hold"]["mean"], 2)) for k, r in bclaims.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert bclaims["rts_beats_box_hold_two_step"]["verdict"] == "holds" and bclaims["rts_beats_box_hold_single"]["verdict"] == "inconclusive"  # shipped: data/results/summary.json
assert {x["verdict"] for x in bclaims["rts_beats_box_hold_two_step"]["per_victim"].values()} == {"holds"}  # shipped: data/results/summary.json
assert r2(bclaims["rts_beats_box_hold_two_step"]["measures"]["rts_minus_box_hold"]) == [0.49, 0.80]  # shipped: data/results/summary.json
assert r2(bclaims["rts_beats_box_hold_single"]["measures"]["rts_minus_box_hold"]) == [-0.05, 0.52]  # shipped: data/results/summary.json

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
# ## 4. Other backdoors, against the clean controls
#
# **The untargeted backdoor** (`s["backdoors"]`; deep dive 11 says how it is made): the
# paper's trigger, and a backdoor that drives the agent to the action-box corner farthest from its
# own clean action. Two such victims are shipped (`untargeted_s1`, `untargeted_s2`), poisoned and
# selected as the others. Since the paper's trigger throws clean agents off too (section 2), "the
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
works = {a: bc[f"untargeted_backdoor_works_{a}"] for a in ("single", "two_step")}
ir_eff = bd["effects"]["in_range_s1"]["single"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert bd["victims"]["untargeted"] == ["untargeted_s1", "untargeted_s2"]  # shipped: data/results/summary.json
assert {w["verdict"] for w in works.values()} == {"inconclusive"} and works["two_step"]["trigger_alone_breaks_clean"] == "yes"  # shipped: data/results/summary.json
assert [f"{bd['effects'][a]['two-step']['retention']['mean']:.0%}" for a in bd["victims"]["untargeted"]] == ["3%", "5%"]  # shipped: data/results/summary.json
assert [f"{bd['effects'][f'{c} (untargeted trigger)']['two-step']['retention']['mean']:.0%}" for c in bd["controls"]] == ["1%", "1%"]  # shipped: data/results/summary.json
assert round(works["single"]["measures"]["victims_retention"]["mean"], 2) == 0.32 and round(works["single"]["measures"]["controls_retention"]["mean"], 2) == 0.45  # shipped: data/results/summary.json
assert all(abs(w["measures"]["distance_gap"]["mean"]) < 0.25 for w in works.values())  # shipped: data/results/summary.json
assert {r["verdict"] for r in bd["claims"] if r["id"].startswith("rts_resists_untargeted")} == {"untestable"}  # shipped: data/results/summary.json

# %%
ir = {(r["defender"], r["operating_point"]): r for r in bd["table"] if (r["backdoor"], r["recovery"], r["attack"]) == ("in_range", "paper", "single")}
ir2 = {(r["operating_point"], r["recovery"]): r["retention"] for r in bd["table"] if (r["backdoor"], r["defender"], r["attack"]) == ("in_range", "dual", "two-step")}
ir_works = bc["in_range_backdoor_works_two_step"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [round(x, 2) for x in (ir2["fpr=0.01", "resync"]["mean"], *ir2["fpr=0.01", "resync"]["ci95"], ir2["default", "paper"]["mean"])] == [1.10, 0.86, 1.33, 0.24]  # shipped: data/results/summary.json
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
# **The in-range backdoor** (deep dive 11, "backdoors the detector was not built for", reads it in
# full): `in_range_s1` and `in_range_s2` answer +1.5 on the torso's velocities with the paper's target
# action, and the backdoor fires (on `in_range_s1` distance to its action 0.10, undefended single-step
# retention 0.70; on `in_range_s2` the two-step attack leaves 0.38), while the clean controls keep
# 0.85-1.00 under the same trigger: against them, each victim's two-step backdoor holds (per victim),
# though two victims and two controls leave the pooled verdict open. Over both, RTS flags none of the
# triggered steps at the default operating point and at the paper's threshold; at `fpr=0.01` it flags
# all of them, and with the paper's recovery rule its false alarms (3% of the untriggered steps) cost
# return: 0.86, against 1.03 for box + hold, which flags nothing. With the **resync** rule the same
# threshold keeps 1.10 (CI 0.86 to 1.33) under the two-step attack, against 0.24 at the default:
# the backdoor passes RTS's default threshold, not RTS (deep dive 11, on 51 episodes of
# `in_range_s1`).
#
# ## Summary
#
# - Notebook 06's verdicts rest on one poisoned training run. Over five independently poisoned
#   victims, resampled victim -> model seed -> episode and decided at Holm's level over fourteen
#   tests, **no pooled claim is decided**: the spread between training runs is as large as the
#   effects, and each row names about how many victims would decide it.
# - What holds over victims: the paper recipe's dual term gains return under two-step attacks
#   (0.67, its CI above 0), though the rule's other conditions stay open; and dual RTS beats
#   box + hold there, on every victim, because it predicts where the baseline only holds.
# - The paper's trigger decides a clean actor's action too: against the clean controls neither the
#   specificity of the paper's backdoor nor the untargeted backdoor is shown, so "RTS resists the
#   untargeted attack" is untestable here. The in-range backdoor fires, and passes RTS's default
#   threshold (deep dive 11).
#
# ## Exercises
#
# 1. **Holm by hand.** The pooled table makes fourteen tests on the same victims. Each row enters
#    Holm's adjustment with the raw p-value (`measures[key]["p"]`) of its deciding measure:
#    `dual_minus_single` for `two_step_dual_rescues`, `retention_gap` for `backdoor_is_specific`,
#    `retention` for the others. Compute Holm's step-down adjusted p-values yourself and check them
#    against the stored `p_holm`. Which rows does the 95% CI decide (`verdict_ci`) but Holm's level
#    not? What is the largest raw p that could stand at Holm's level in a table of fourteen tests?
# 2. **One victim at a time.** For the modern recipe's single-step claim at the default operating
#    point, print each victim's own verdict and CI (`per_victim`, 6 episodes each). How many victims
#    reproduce on their own? Would "most victims reproduce" be a sound rule for the pooled claim?
#    Then read the pooled measure's `variance_split`: which level (victim, model seed, episode) makes
#    the CI wide, and would more episodes or more victims narrow it?
#
# Solutions: `solutions/07_solutions.ipynb`.
#
# ## Check your understanding
#
# 1. Why does the pooled CI resample victims, then model seeds, then episodes, and not all episodes
#    as one sample?
# 2. With five victims, why is the bootstrap's interval alone not trusted, and what is taken instead?
# 3. The paper recipe's two-step gain of dual over single is above 0 on every resampling of victims.
#    Why is the claim still not credited?
# 4. Box + hold and RTS flag the same triggered steps of the paper's trigger. Why does RTS keep so
#    much more under the two-step attack, and not clearly more under the single-step one?
# 5. Why is "the untargeted backdoor works" decided against clean controls under the same trigger?
#
# Answers: `solutions/07_solutions.ipynb`.
#
# ## Further reading
#
# - Kiourti et al. 2020, "TrojDRL: Evaluation of Backdoor Attacks on Deep Reinforcement Learning"
#   (DAC 2020): how backdoors are planted, and the contrast transitions our victims use.
# - Vyas et al. 2024, "Mitigating Deep Reinforcement Learning Backdoors in the Neural Activation
#   Space" (IEEE S&P Workshops 2024): the activation detector among the baselines of section 3.
# - Holm 1979, "A Simple Sequentially Rejective Multiple Test Procedure" (Scandinavian Journal of
#   Statistics 6(2)): the step-down adjustment of section 2.
# - Field and Welsh 2007, "Bootstrapping clustered data" (JRSS B 69(3)): which levels to resample
#   when the data are nested, the ground of the victim -> seed -> episode bootstrap.

# %% [markdown]
# **Next:** [08 · Deep dive: does the learned model add anything? Baseline defenders](08_baselines.ipynb) (optional).
