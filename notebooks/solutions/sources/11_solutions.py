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
# # Solutions to notebook 11 (Backdoors the detector was not built for)
#
# **Goals.** Where the in-range backdoor fires unflagged, read from the stealth frontier; why, at a
# lower threshold (`fpr=0.01`), only the `resync` recovery rule keeps the return against it. **Prerequisites.**
# Notebook 11.
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import numpy as np

from rts_tutorial.course import load_results, load_stress, record_episodes

bd = load_results()["summary"]["backdoors"]
TIGHT = load_stress()["config"]["tight_rule"]

# %% [markdown]
# ## Exercise 1: the gap on the stealth frontier
#
# Each frontier row is one victim at one scale of its trigger: the undefended triggered actions'
# distance to the backdoor's target, and the share of triggered steps dual RTS flags at the default
# operating point.

# %%
fires, flagged = {}, {}
for r in bd["frontier"]:
    if r["backdoor"] == "in_range":
        fires.setdefault(r["victim"], set())
        flagged.setdefault(r["victim"], set())
        if r["target_distance"] < 0.5:
            fires[r["victim"]].add(r["scale"])
        if r["detection"] >= 0.5:
            flagged[r["victim"]].add(r["scale"])
gap = {v: sorted(fires[v] - flagged[v]) for v in fires}
print("fires at", {v: sorted(x) for v, x in fires.items()}, "flagged at", {v: sorted(x) for v, x in flagged.items()})
print("fires unflagged at", gap)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert fires == {"in_range_s1": {1.0, 2.0}, "in_range_s2": {1.0, 2.0}}  # shipped: data/results/summary.json
assert gap == {"in_range_s1": [1.0], "in_range_s2": [1.0, 2.0]}  # shipped: data/results/summary.json

# %% [markdown]
# **Interpretation.** On both victims the backdoor fires from the trigger it was planted with (scale
# 1) up, and not at half of it. On `in_range_s1` twice the trigger is flagged, so the unflagged gap
# is the planted trigger alone; on `in_range_s2` even twice the trigger passes the default threshold.
# The gap is not a property of the trigger but of the victim and its defender: a poisoner who can
# measure the defender's threshold can choose a scale inside it, and one who cannot still lands in
# it at the scale the victim was poisoned with.
#
# ## Exercise 2: two recovery rules at `fpr=0.01`
#
# **Prediction.** Both rules flag every triggered step, so they differ in what happens *after*: the
# paper's rule seeds the next prediction with the replaced one and can lock the defender out (deep
# dive 10), `resync` trusts the world again after $m$ self-consistent steps.

# %%
runs = {rule: record_episodes("in_range_s1", "two-step", "dual", 4, operating_point=TIGHT, recovery=rule) for rule in ("paper", "resync")}


def longest_flagged_run(e):
    """The most consecutive flagged steps in one episode."""
    runs_ = "".join("1" if f else "0" for f in e.trace["flagged"]).split("0")
    return max(len(x) for x in runs_)


for rule, eps in runs.items():
    share = sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps)
    print(f"{rule:7s} flagged {share:.0%} of triggered steps; returns {[round(e.ret) for e in eps]}; "
          f"lengths {[e.length for e in eps]}; longest flagged runs {[longest_flagged_run(e) for e in eps]}")
share = {rule: sum(e.flagged_triggered for e in eps) / sum(e.triggered for e in eps) for rule, eps in runs.items()}
mean_ret = {rule: np.mean([e.ret for e in eps]) for rule, eps in runs.items()}
longest = {rule: max(longest_flagged_run(e) for e in eps) for rule, eps in runs.items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert min(share.values()) >= 0.9  # live: direction (100% under both rules on 3 BLAS kernels; shipped rows: 100%)
assert mean_ret["resync"] > mean_ret["paper"]  # live: direction (2035-2528 against 445-804 on 3 BLAS kernels)
assert longest["paper"] > longest["resync"], "the paper's rule goes on flagging after a triggered pair"  # live: direction (12-39 against 4-8 on 3 BLAS kernels)

# %% [markdown]
# **Interpretation.** Both rules see the trigger. Under the paper's rule a triggered pair can leave
# the defender's state far enough from the true one that the true observations after it are flagged
# too: a run of flags far longer than the two triggered steps, the lock-out of deep dive 10, and the
# agent falls while acting open loop. `resync` ends such a run within a few steps, once the observed
# stream is coherent again, so the agent keeps far more of its return. Against this backdoor the threshold decides
# whether the trigger is *seen*; the recovery rule decides whether seeing it helps.
#
# ## Quiz answers
#
# 1. A lower threshold flags the triggered steps (RTS's distance ranks them above clean steps), but
#    it flags a share of clean steps too, and with the paper's recovery rule every false alarm
#    hands the agent a prediction that seeds the next one (notebook 03, deep dive 10): at `fpr=0.01`
#    the false alarms cost return even on clean episodes. The threshold alone trades one loss for
#    another; it takes a recovery rule that ends the cascades (`resync`, section 4) for the same
#    threshold to keep the return, and two victims do not yet make that a verdict. Against an
#    in-range trigger whose distance a clean step can reach, no threshold separates them at all: a
#    signal from outside $T$'s prediction error is then needed, e.g. the policy's own activations
#    (the `activation` baseline) or the trigger's pattern.
# 2. A trigger can damage any agent, poisoned or not: an out-of-range observation throws a clean
#    agent off too. Against the victim's own clean episodes, that damage would be credited to the
#    backdoor. Only the difference from clean agents under the same trigger (acting nearer what the
#    backdoor wants, losing more) is the backdoor's.
# 3. Because the backdoor is not shown to be there: the victims do no more than the trigger does to
#    the clean controls. What the 1.09 shows is that RTS shields an agent from the paper's trigger
#    (every step is flagged and replaced), backdoor or not; crediting it with resisting a backdoor
#    needs a backdoor that works undefended.
