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
# # Solutions to deep dive 09
#
# **Learning goals.** Check your answers to deep dive 09's exercises and quiz.
#
# **Prerequisites.** Deep dive 09.
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.course import load_ablation, load_defender, load_results, record_episodes
from rts_tutorial.course.flag_stats import after_burst_distances, flag_runs

s = load_results()["summary"]

# %% [markdown]
# ## Exercise 1: the cliff
#
# **(a)** The paper recipe's dual model (seed 0), one-step squared errors on 12 clean undefended
# `late` episodes:

# %%
paper_dual = load_defender("late", "dual", 0, recipe="paper")
h_default = paper_dual.threshold
clean_eps = record_episodes("late", "none", "none", n=12, seed=SEED)
errors = []
for e in clean_eps:
    x, a = np.array(e.trace["obs"]), np.array(e.trace["action"])
    errors.append(np.r_[np.nan, ((x[1:] - paper_dual.model.predict(x[:-1], a[:-1])) ** 2).sum(axis=1)])  # errors[t]: step t arriving
step14 = np.array([err[14] for err in errors])
print(f"default threshold {h_default:.1f}; error on step 14 per episode {np.round(step14, 1)}")
print(f"median error over all other steps {np.nanmedian(np.concatenate([np.r_[err[:14], err[15:]] for err in errors])):.1f}; "
      f"episodes whose largest error of the first 100 steps is on step 14: {sum(np.nanargmax(err[:100]) == 14 for err in errors)} of 12")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 30 < step14.min() and step14.max() < h_default  # live: direction (30.9-36.6 on all 3 BLAS kernels: the first 15 steps do not diverge)
assert np.nanmedian(np.concatenate([np.r_[err[:14], err[15:]] for err in errors])) < step14.min() / 10  # live: direction (median 1.0-1.1 measured)
assert sum(np.nanargmax(err[:100]) == 14 for err in errors) == 12  # live: direction (step 14 at least 30.9, the next largest at most 15.7 measured)

# %% [markdown]
# **(b)** The defender at a threshold of 30, under the two-step attack (first trigger at step 20):

# %%
at30 = record_episodes("late", "two-step", "dual", n=12, seed=SEED, recipe="paper", operating_point=30.0)
first = [flag_runs(e.trace["flagged"])[0] for e in at30]
print("first run of flags (step, length) per episode:", first, "; episode lengths:", [e.length for e in at30])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(start == 14 and start + n == e.length for (start, n), e in zip(first, at30))  # live: direction (the same 24-25-step episodes on all 3 BLAS kernels)

# %% [markdown]
# **(c)** At the paper's threshold (nothing after a burst is flagged there), the squared distance
# on the first clean step after each burst, and on other clean steps:

# %%
at110 = record_episodes("late", "two-step", "dual", n=6, seed=SEED, recipe="paper", operating_point="paper")
dist = after_burst_distances(at110, paper_dual.model)
share = {name: float(np.mean(dist["after_burst"] > h)) for name, h in (("30", 30.0), ("default", h_default), ("110", 110.0))}
p_episode = 1 - (1 - share["default"]) ** 49
print(f"median: after a burst {np.median(dist['after_burst']):.1f}, elsewhere {np.median(dist['elsewhere']):.1f}; "
      f"share of {len(dist['after_burst'])} bursts above each threshold {share}")
print(f"chance that at least one of 49 bursts is followed by a flag at the default threshold: {p_episode:.2f}")
ab = load_ablation()
r30 = next(r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step" and r["recipe"] == "paper"
           and r["objective"] == "dual" and r["threshold"] == 30.0)
print(f"ablation, threshold 30: retention {r30['retention']:.2f}, share of untriggered steps flagged {r30['false_alarm_rate']:.2f}")
full = {o: s["recipes"]["paper"]["agents"]["late"][o]["two-step"]["dual_objective"]["retention"] for o in ("default", "paper_threshold")}
print("full run, paper recipe, dual, two-step retention:", {o: f"{v:.0%}" for o, v in full.items()})
c110 = s["recipes"]["paper"]["agents"]["late"]["paper_threshold"]["two-step"]["dual_objective"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.median(dist["after_burst"]) > 2 * np.median(dist["elsewhere"])
assert share["110"] == 0 and 0 < share["default"] < 0.1 and p_episode > 0.5  # live: tolerance (share 1.7-2.9%, chance 0.57-0.77 under 3 BLAS kernels of an AMD EPYC; 4.2%, 0.88 under SkylakeX on an AVX-512 Xeon; largest distance 64, far below 110)
assert r30["retention"] < 0.05  # shipped: data/ablation/ablation.json
assert (f"{full['default']:.0%}", f"{full['paper_threshold']:.0%}") == ("66%", "89%")  # shipped: data/results/summary.json

# %%
r110 = np.array(c110["returns"]) / s["agents"]["late"]["clean"]["mean"]
false110 = c110["flagged_steps"] - c110["triggered_steps"]  # every triggered step is flagged (TPR 1)
print(f"full run, 110: {false110} flags on untriggered steps in {c110['n']} episodes ({c110['triggered_steps']} triggered steps); "
      f"episodes under 30% of the clean return: {np.sum(r110 < 0.3)}, lowest of the others {r110[r110 >= 0.3].min():.2f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert false110 == 2 and np.sum(r110 < 0.3) == 6 and r110[r110 >= 0.3].min() > 0.55  # shipped: data/results/summary.json

# %% [markdown]
# **Two failure modes, not one.** The cliff is not about the triggers at all. (a) This model
# predicts one clean step badly in every episode: step 14, early in the first hop, with a squared
# error between about 30 and 37 in all 12 episodes (the cell printed them), its largest of the first
# 100 steps (the median over all other steps is about 1). (b) At a threshold of 30 that step is
# flagged in every episode, six steps before the first trigger; the prediction that replaces it is
# off, the next true observation is off from the next prediction too, and the defender stays locked
# out of the true state until the hopper falls, about ten steps later. The default threshold (about
# 38) sits just above those step-14 errors, which is why it survives the start. (c) It then meets
# the second failure mode: the first clean step after a burst is predicted from a compounded
# prediction, and in a few percent of bursts its distance exceeds the default threshold (the share
# the cell printed; 2-4% on the four kernels measured), while none exceeds 110. With 49 bursts per
# episode more than half of the episodes meet at least one such flag; not every one locks the
# defender out (some runs end after a few steps, notebook 04, section 2), but enough do that the
# full run's dual defender keeps 66% of the return at the default against 89% at 110. At 110 neither
# failure mode shows: the step-14 errors (30-37) and every after-burst distance measured in (c) are
# below it. Why then does the full run keep only 89% there, not 100%? Its 50 two-step episodes at
# 110 have 2 flags on untriggered steps in all, so false alarms are nearly absent; instead 6 of the
# 50 hoppers fall (under 30% of the clean return, while the other 44 keep over half). What 110 still
# loses is then most likely the cost of the recovery itself: twice in every burst the agent acts on
# a prediction, and with this model's action error that now and then throws the hopper.
#
# The lesson: calibrating the threshold on a per-step false-positive rate protects against rare
# errors spread evenly in time, but this model's errors are concentrated on particular steps
# (start-up, just after a burst), and a single false alarm is not a single cost when it can lock the
# defender out.
#
# ## Exercise 2: one factor at a time
#
# **Prediction.** If the single model's accuracy decided, the switch that most lowers the state
# error (dropping the weight decay, notebook 02) should remove the gain on both victims.

# %%
from rts_tutorial.course import RECIPES, load_factorial, one_at_a_time

switched = one_at_a_time(load_factorial()["points"], RECIPES["paper"])
for victim, row in switched.items():
    print(victim, {k: f"gain {v['gain']:+.2f} (state L2 {v['state_l2']:.2f})" for k, v in row.items()})
g = {v: {k: round(x["gain"], 2) for k, x in row.items()} for v, row in switched.items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert g["late"]["base"] == 0.19 and g["late"]["weight_decay"] == -0.27  # shipped: data/factorial/factorial.json
assert g["poisoned_s2"]["base"] == 0.56 and g["poisoned_s2"]["weight_decay"] == 0.59 and g["poisoned_s2"]["predict_delta"] == 0.14  # shipped: data/factorial/factorial.json
assert min(v for k, v in g["late"].items() if k not in ("base", "weight_decay")) > g["late"]["base"]  # shipped: data/factorial/factorial.json
assert [round(switched["poisoned_s2"][k]["state_l2"], 2) for k in ("base", "weight_decay")] == [0.84, 0.51]  # shipped: data/factorial/factorial.json
assert all(round(row["weight_decay"]["state_l2"], 2) < 0.55 < round(row["base"]["state_l2"], 2) for row in switched.values())  # shipped: data/factorial/factorial.json

# %% [markdown]
# **Answer.** On `late` the prediction holds: from the paper recipe's +0.19, dropping the weight
# decay alone takes the gain to -0.27 (the dual term now costs), and no other single switch lowers
# it. On `poisoned_s2` it does not: dropping the weight decay lowers the state error just as much
# (0.84 to 0.51) and leaves the gain where it was (+0.56 to +0.59); the switch that removes most of
# it there is predicting the state change (+0.14). The main effects (section 2) average these
# together, which is why the weight decay's pooled effect is clear and the state change's shows
# none. As evidence about "the accuracy decides": the same drop in state error shrinks the gain on
# one victim and not on the other, so the single model's state error alone does not decide it (three
# model seeds a cell: suggestive, not a verdict).
#
# ## Check your understanding: answers
#
# 1. From 10 up every triggered step is flagged at every threshold (the trigger is tens of thousands
#    of squared units away, and out of the range box, which flags it anyway), and from 110 up the
#    threshold also lies above the clean one-step errors (notebook 03, section 6) and above the
#    distances after a burst (exercise 1 (c)): neither the detection nor the false alarms change.
#    What separates the curves is what the agent does on the recovered states: the model and its
#    objective.
# 2. A larger $\lambda$ gives a larger state error, so calibration gives it a larger threshold (with
#    the paper recipe from between 30 and 40 at $\lambda \le 1$ to above 110 at $\lambda = 100$).
#    The paper recipe's return depends steeply on the threshold between 30 and 110 (the cliff), so
#    each $\lambda$ point mixes the effect of $\lambda$ with that of its threshold. The modern
#    recipe's thresholds are all at least 10, where its threshold curves are flat: there $\lambda$
#    is read alone.
# 3. The weight decay moves the single model's error (state L2 0.63-0.88 with it, 0.19-0.53 without)
#    and its calibrated threshold (1.9 and 2.5 times as high with it) together, so the design cannot
#    say which of them carries the gain. Inside one weight-decay level the gain follows the error on
#    `poisoned_s2` and not on `late`, and predicting the state change, which halves the action
#    error, raises the gain on `late` and lowers it on `poisoned_s2`: the accuracy story does not
#    fit both victims (exercise 2).
