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
# # Solutions to deep dive 08
#
# **Learning goals.** Check your answers to deep dive 08's exercise and quiz.
#
# **Prerequisites.** Deep dive 08.
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)

from rts_tutorial.course import load_results

s = load_results()["summary"]

# %% [markdown]
# ## Exercise 1: victim by victim
#
# **Prediction.** One held observation every 20 steps is usually survivable, so under the
# single-step attack box + hold should fall short of RTS on some victims, where the held step now
# and then throws the hopper, and match it on others; under the two-step attack it should fall
# short everywhere. **Measurement:** the per-victim rows of both claims (`reproduce`'s full run, the
# modern dual defender against box + hold on the same episodes, default operating point).

# %%
claims = {c["id"]: c for c in s["pool"]["baselines"]["claims"]}
for cid in ("rts_beats_box_hold_single", "rts_beats_box_hold_two_step"):
    c = claims[cid]
    d = c["measures"]["rts_minus_box_hold"]
    print(f"{cid}: pooled {d['mean']:+.2f} [{d['ci95'][0]:+.2f}, {d['ci95'][1]:+.2f}] {c['verdict']}")
    for victim, row in c["per_victim"].items():
        m = row["measures"]["rts_minus_box_hold"]
        print(f"  {victim:12s} {m['mean']:+.2f} [{m['ci95'][0]:+.2f}, {m['ci95'][1]:+.2f}] {row['verdict']}")
single = claims["rts_beats_box_hold_single"]
verdicts = {v: row["verdict"] for v, row in single["per_victim"].items()}
print("single-step attack: victims that would decide the pooled claim at 80% power:", single["victims_to_decide"])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert verdicts == {"late": "holds", "poisoned_s2": "holds", "poisoned_s3": "does not", "poisoned_s4": "inconclusive", "poisoned_s5": "inconclusive"}  # shipped: data/results/summary.json
assert round(single["per_victim"]["poisoned_s3"]["measures"]["rts_minus_box_hold"]["mean"], 2) == -0.17  # shipped: data/results/summary.json
assert abs(single["per_victim"]["poisoned_s5"]["measures"]["rts_minus_box_hold"]["mean"]) < 0.01  # shipped: data/results/summary.json
assert single["victims_to_decide"] == 15  # shipped: data/results/summary.json
assert [round(single["per_victim"][v]["measures"]["rts_minus_box_hold"]["mean"], 2) for v in ("late", "poisoned_s2")] == [0.25, 0.56]  # shipped: data/results/summary.json
assert {row["verdict"] for row in claims["rts_beats_box_hold_two_step"]["per_victim"].values()} == {"holds"}  # shipped: data/results/summary.json

# %% [markdown]
# **Answer.** Under the single-step attack the victims disagree: RTS beats box + hold on `late` and
# `poisoned_s2` (differences +0.25 and +0.56), box + hold beats RTS on `poisoned_s3` (-0.17, a CI
# just below 0), and on `poisoned_s4` and `poisoned_s5` neither is shown (on `poisoned_s5` the
# difference is about 0). Under the two-step attack RTS beats box + hold on every victim. So the
# pooled single-step verdict is inconclusive not because each victim's sample is small but because
# the victims differ: the pooled CI resamples victims, and five victims that disagree give a wide
# one. More episodes could decide `poisoned_s4` (and with many more, perhaps `poisoned_s5`), but not
# the pooled claim: that needs more victims, about 15 in all at 80% power if the pooled difference
# is what it is estimated to be now.
#
# ## Check your understanding: answers
#
# The numbers the answers quote, read from the shipped files:

# %%
from rts_tutorial.course import load_stress, row_of

two = {r["defender"]: r for r in s["pool"]["baselines"]["table"] if r["attack"] == "two-step"}
st = load_stress()
ret = lambda label, cond: round(100 * row_of(st["rows"], "baselines", label, cond)["retention"])  # noqa: E731 - as the prose rounds
flagged = lambda label, cond: round(100 * row_of(st["rows"], "baselines", label, cond)["flagged_attacked"])  # noqa: E731 - as the prose rounds
print("two-step, pooled retention:", {d: round(two[d]["retention"]["mean"], 2) for d in ("box-hold", "linear", "dual")})
print("late, stress run: burst5 retention", {c: ret("burst5", c) for c in ("linear", "dual/paper")},
      "; replay retention", {c: ret("replay", c) for c in ("box-hold", "dual/paper")},
      "and share flagged", {c: flagged("replay", c) for c in ("box-hold", "dual/paper")})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert [round(two[d]["retention"]["mean"], 2) for d in ("box-hold", "linear", "dual")] == [0.44, 1.02, 1.09]  # shipped: data/results/summary.json
assert [ret("burst5", c) for c in ("linear", "dual/paper")] == [22, 103]  # shipped: data/stress/stress.json
assert [ret("replay", c) for c in ("box-hold", "dual/paper")] == [47, 84] and [flagged("replay", c) for c in ("box-hold", "dual/paper")] == [0, 95]  # shipped: data/stress/stress.json

# %% [markdown]
# 1. They differ in what they hand the agent on a flagged step. Box + hold hands it the last
#    accepted observation, on the second step of a burst two steps stale, and acting twice on a
#    state the hopper has left costs it its balance (0.44 of the clean return, against dual RTS's
#    1.09). RTS hands it a prediction of the current state. Detection is the same for all: the box
#    alone flags the paper's trigger.
# 2. One or two steps ahead a linear (ridge) model's prediction is good enough to keep nearly what
#    RTS keeps (1.02 against 1.09 under the two-step attack, over the pool). Over a five-step burst
#    each prediction starts from the previous one, so one-step errors compound, and a model that is
#    a little worse per step ends far off: on `late` the ridge model keeps 22% and dual RTS 103%.
#    (That the compounding is the reason is a reading, consistent with the numbers, not a
#    measurement of it.)
# 3. RTS compares the observation with a prediction from the state it acted on. A true observation
#    of 20 steps earlier is a valid Hopper state, inside the box, but not one the current state can
#    reach in one step, so it lies far from the prediction (95% of the replayed steps flagged). Box
#    + hold checks only the range: it flags none of them, and keeps 47% against RTS's 84%.
