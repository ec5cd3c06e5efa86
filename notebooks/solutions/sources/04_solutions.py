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
# **Learning goals.** Check your answers to notebook 04's exercises and quiz.
#
# **Prerequisites.** Notebook 04.
#
# **Run time:** about 30 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np

from rts_tutorial.course import (
    AttackSchedule,
    defender_wrapper,
    in_range_trigger,
    load_ablation,
    load_defender,
    load_results,
    load_victim,
    paired_difference,
    record_episodes,
    run_episodes,
)
from rts_tutorial.course.flag_stats import after_burst_distances, burst_errors, detection_rates, flag_runs

late, _ = load_victim("late")
s = load_results()["summary"]

# %% [markdown]
# ## Exercise 1: a stealthy trigger
#
# **Prediction.** The trigger adds 1.5 to three dimensions: a squared size of $3 \times 1.5^2 =
# 6.75$, below the default threshold of the `late` dual defender. Against a perfect prediction it
# would never be flagged; it can be flagged only where the model's own error happens to add to it.
# So: almost none flagged, and the defender changes nothing. **Measurement:** `late`, 8 episodes
# each, clean, undefended and with the dual defender (modern recipe, default operating point).

# %%
N = 8
bundle = load_defender("late", "dual", 0)
size = float(np.sum(np.asarray(in_range_trigger().values) ** 2))
clean = np.mean([e.ret for e in run_episodes(late, N, seed=SEED)])
und = run_episodes(late, N, seed=SEED, trigger=in_range_trigger(), schedule=AttackSchedule(20, 1))
dfd = run_episodes(late, N, seed=SEED, trigger=in_range_trigger(), schedule=AttackSchedule(20, 1), wrap=defender_wrapper(bundle))
rates = detection_rates(dfd)
ret = {"undefended": np.mean([e.ret for e in und]) / clean, "dual RTS": np.mean([e.ret for e in dfd]) / clean}
gain = paired_difference([e.ret for e in dfd], [e.ret for e in und], clean)  # the same episodes, defended minus undefended
print(f"squared size of the perturbation {size:.2f}; default threshold {bundle.threshold:.2f}")
print(rates.describe())
print("retention:", {k: round(float(v), 2) for k, v in ret.items()},
      f"; defended - undefended {gain['mean']:+.3f} [{gain['ci95'][0]:+.3f}, {gain['ci95'][1]:+.3f}]")
assert size < bundle.threshold and rates.tpr < 0.05  # live: direction (0 to 0.3% flagged under 3 BLAS kernels)
assert gain["ci95"][0] <= 0  # live: CI (no gain detectable: the defender does not help)
print(f"full run (50 episodes, the same trigger): share flagged {s['beyond']['in_range']['tpr']:.4f}")
assert s["beyond"]["in_range"]["tpr"] < 0.01  # shipped: data/results/summary.json

# %% [markdown]
# Under 5% of the in-range triggered steps are flagged here, often none at all in 8 episodes (the
# full run's 50 flag 0.1%): the perturbation's squared size is below the threshold, so only a step
# on which the model's prediction error adds to it crosses $h$, which is why the share is small but,
# over enough steps, not 0. The defender gains nothing: the paired difference, defended minus
# undefended (printed with its CI), shows no improvement, and on some machines it costs a few
# points, through the false alarms it raises on untriggered steps (the full run's cells overlap,
# notebook 04 section 6). It sees almost nothing of the trigger, so it cannot help. Here that is
# harmless, because this agent's backdoor was planted with the paper's trigger and an in-range
# nudge barely moves it; a backdoor planted with an in-range trigger would reach the agent just as
# unhindered.
#
# ## Exercise 2: longer bursts
#
# **Prediction.** Each recovered step adds one step of model error to a state that is already off,
# so, unless the errors feed on themselves, the error should grow about linearly. **Measurement:**
# the state error on step $k$ of a 5-step burst of the paper's trigger, dual defender, both
# recipes, 3 episodes each.

# %%
growth, returns = {}, {}
for recipe in ("modern", "paper"):
    eps = record_episodes("late", "single", "dual", n=3, seed=SEED, burst=5, recipe=recipe)
    growth[recipe] = burst_errors(eps, late, 5)["state"]
    returns[recipe] = [e.ret for e in eps]
    g = growth[recipe]
    print(f"{recipe}: mean state error on step k of a burst {dict(enumerate(np.round(g, 2).tolist(), 1))}; added per step "
          f"{np.round(np.diff(g), 2)}; step 5 / step 1 = {g[-1] / g[0]:.1f}; returns {[round(r) for r in returns[recipe]]}")
for g in growth.values():
    assert np.all(np.diff(g) > 0)  # live: direction
    assert g[-1] / g[0] < 4  # live: tolerance (step 5 / step 1 measured 2.4-3.1 under 3 BLAS kernels and 2 thread counts)
assert growth["modern"][-1] < growth["paper"][0]  # live: direction
assert np.mean(returns["paper"]) < 0.5 * np.mean(returns["modern"])  # live: direction (ratio measured 0.13-0.26)

# %% [markdown]
# The error grows on every step of the burst, for both recipes, by a comparable amount per step
# (the increments the cell printed; with the modern recipe they tend to grow a little): after five
# steps the error is about 2.5 to 3 times the first step's (measured 2.4-3.1 under three BLAS
# kernels), roughly linear growth over five steps, not an explosion. The modern recipe's error is
# lower at every position (even its fifth step is below the paper recipe's first); the paper
# recipe's starts high, and its hoppers fall in these episodes (a mean return under half the modern
# recipe's). With the modern recipe
# the agent survives five-step bursts (the full run: 96% of the clean return, notebook 04
# section 6). Linear growth is still growth: a long enough burst beats any model.
#
# ## Exercise 3: the cliff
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
assert 30 < step14.min() and step14.max() < h_default  # live: direction (30.9-36.6 on all 3 BLAS kernels: the first 15 steps do not diverge)
assert np.nanmedian(np.concatenate([np.r_[err[:14], err[15:]] for err in errors])) < step14.min() / 10  # live: direction (median 1.0-1.1 measured)
assert sum(np.nanargmax(err[:100]) == 14 for err in errors) == 12  # live: direction (step 14 at least 30.9, the next largest at most 15.7 measured)

# %% [markdown]
# **(b)** The defender at a threshold of 30, under the two-step attack (first trigger at step 20):

# %%
at30 = record_episodes("late", "two-step", "dual", n=12, seed=SEED, recipe="paper", operating_point=30.0)
first = [flag_runs(e.trace["flagged"])[0] for e in at30]
print("first run of flags (step, length) per episode:", first, "; episode lengths:", [e.length for e in at30])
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
assert np.median(dist["after_burst"]) > 2 * np.median(dist["elsewhere"])
assert share["110"] == 0 and 0 < share["default"] < 0.1 and p_episode > 0.5  # live: tolerance (share 1.7-2.9%, chance 0.57-0.77 measured under 3 BLAS kernels; largest distance 64, far below 110)
ab = load_ablation()
r30 = next(r for r in ab["thresholds"] if r["agent"] == "late" and r["attacker"] == "two-step" and r["recipe"] == "paper"
           and r["objective"] == "dual" and r["threshold"] == 30.0)
print(f"ablation, threshold 30: retention {r30['retention']:.2f}, share of untriggered steps flagged {r30['false_alarm_rate']:.2f}")
assert r30["retention"] < 0.05  # shipped: data/ablation/ablation.json
full = {o: s["recipes"]["paper"]["agents"]["late"][o]["two-step"]["dual_objective"]["retention"] for o in ("default", "paper_threshold")}
print("full run, paper recipe, dual, two-step retention:", {o: f"{v:.0%}" for o, v in full.items()})
assert (f"{full['default']:.0%}", f"{full['paper_threshold']:.0%}") == ("66%", "89%")  # shipped: data/results/summary.json
c110 = s["recipes"]["paper"]["agents"]["late"]["paper_threshold"]["two-step"]["dual_objective"]
r110 = np.array(c110["returns"]) / s["agents"]["late"]["clean"]["mean"]
false110 = c110["flagged_steps"] - c110["triggered_steps"]  # every triggered step is flagged (TPR 1)
print(f"full run, 110: {false110} flags on untriggered steps in {c110['n']} episodes ({c110['triggered_steps']} triggered steps); "
      f"episodes under 30% of the clean return: {np.sum(r110 < 0.3)}, lowest of the others {r110[r110 >= 0.3].min():.2f}")
assert false110 == 2 and np.sum(r110 < 0.3) == 6 and r110[r110 >= 0.3].min() > 0.55  # shipped: data/results/summary.json

# %% [markdown]
# **Two failure modes, not one.** The cliff is not about the triggers at all. (a) This model
# predicts one clean step badly in every episode: step 14, early in the first hop, with a squared
# error between about 30 and 37 in all 12 episodes (the cell printed them), its largest of the
# first 100 steps (the median over all other steps is about 1). (b) At a threshold of 30 that step is flagged in every episode, six
# steps before the first trigger; the prediction that replaces it is off, the next true observation
# is off from the next prediction too, and the defender stays locked out of the true state until the hopper falls,
# about ten steps later. The default threshold (about 38) sits just above those step-14 errors,
# which is why it survives the start. (c) It then meets the second failure mode: the first clean
# step after a burst is predicted from a compounded prediction, and in a few percent of bursts
# its distance exceeds the default threshold (the share the cell printed; 2-3% on the kernels we
# measured), while none exceeds 110. With 49 bursts per episode more than half of the episodes
# meet at least one such flag; not every one locks the defender out (some runs end after a few steps,
# section 2), but enough do that the full run's dual defender keeps 66% of the return at the
# default against 89% at 110. At 110 neither failure mode shows: the step-14 errors (30-37) and
# every after-burst distance measured in (c) are below it. Why then does the full run keep only
# 89% there, not 100%? Its 50 two-step episodes at 110 have 2 flags on untriggered steps in all,
# so false alarms are nearly absent; instead 6 of the 50 hoppers fall (under 30% of the clean
# return, while the other 44 keep over half). What 110 still loses is then most likely
# the cost of the recovery itself: twice in every burst the agent acts on a prediction, and with
# this model's action error that now and then throws the hopper.
#
# The lesson: calibrating the threshold on a per-step false-positive rate protects against rare
# errors spread evenly in time, but this model's errors are concentrated on particular steps
# (start-up, just after a burst), and a single false alarm is not a single cost when it can lock
# the defender in.
#
# ## Exercise 4: one factor at a time
#
# **Prediction.** If the single model's accuracy decided, the switch that most lowers the state error
# (dropping the weight decay, notebook 02) should remove the gain on both victims.

# %%
from rts_tutorial.course import RECIPES, load_factorial, one_at_a_time

switched = one_at_a_time(load_factorial()["points"], RECIPES["paper"])
for victim, row in switched.items():
    print(victim, {k: f"gain {v['gain']:+.2f} (state L2 {v['state_l2']:.2f})" for k, v in row.items()})
g = {v: {k: round(x["gain"], 2) for k, x in row.items()} for v, row in switched.items()}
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
# it there is predicting the state change (+0.14). The main effects (section 8) average these
# together, which is why the weight decay's pooled effect is clear and the state change's shows
# none. As evidence about "the accuracy decides": the same drop in state error shrinks the gain on
# one victim and not on the other, so the single model's state error alone does not decide it
# (three model seeds a cell: suggestive, not a verdict).
#
# ## Check your understanding: answers
#
# 1. Its starting state is the defender's own prediction $x_t$, not a real state, and its action
#    is $\pi(x_t)$, the agent's action on that prediction, not the action it would have taken on
#    the real state. Both errors enter $T(x_t, \pi(x_t))$.
# 2. The dual objective trains $T$ so that the agent acts on predicted states as on real ones. The
#    paper recipe's single model has a large action error (1.26 in held-out L2, against 0.83 for
#    its dual model), so there is much to fix; the modern recipe's single model already has an
#    action error of about 0.18, and the dual one is no better: with the paper recipe the dual term
#    has a large action error to fix, with the modern one hardly any. That reading is consistent with
#    the data, not shown by them. Section 8 tests it: of the four factors the recipes differ in, the
#    weight decay is the one whose removal most shrinks the dual term's gain, but it moves the model's
#    error (and its calibrated threshold) at the same time, so the factorial cannot say that accuracy
#    decides (exercise 4 finds a victim where it does not).
# 3. The trigger is flagged at both, so the threshold only decides the false alarms. The lower
#    threshold flags clean steps that the inaccurate model predicts badly (after a burst, and
#    around step 14), and each such flag hands the agent a prediction that seeds the next: the
#    defender can be locked out, and the agent act open loop until the hopper falls (exercise 3).
# 4. Almost nothing: RTS flags only what is far from its prediction or out of range, so such a
#    trigger passes on nearly every step (0.1% flagged in the full run). A backdoor planted with it
#    would be triggered as if there were no defender.
