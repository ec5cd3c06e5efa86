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
# **Run time:** about 20 s on a 2-core CPU (measured).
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
    load_defender,
    load_results,
    load_victim,
    paired_difference,
    record_episodes,
    run_episodes,
)
from rts_tutorial.course.flag_stats import burst_errors, detection_rates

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
print(f"full run (50 episodes, the same trigger): share flagged {s['beyond']['in_range']['tpr']:.4f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert size < bundle.threshold and rates.tpr < 0.05  # live: direction (0 to 0.3% flagged under 3 BLAS kernels)
assert gain["ci95"][0] <= 0  # live: CI (no gain detectable: the defender does not help)
assert s["beyond"]["in_range"]["tpr"] < 0.01  # shipped: data/results/summary.json

# %% [markdown]
# Under 5% of the in-range triggered steps are flagged here, often none at all in 8 episodes (the
# full run's 50 flag 0.1%): the perturbation's squared size is below the threshold, so only a step
# on which the model's prediction error adds to it crosses $h$, which is why the share is small but,
# over enough steps, not 0. The defender gains nothing: the paired difference, defended minus
# undefended (printed with its CI), shows no improvement, and on some machines it costs a few
# points, through the false alarms it raises on untriggered steps (the full run's cells overlap,
# notebook 04 section 5). It sees almost nothing of the trigger, so it cannot help. Here that is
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

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert growth["modern"][-1] < growth["paper"][0]  # live: direction
assert np.mean(returns["paper"]) < 0.5 * np.mean(returns["modern"])  # live: direction (ratio measured 0.13-0.26)

# %% [markdown]
# The error grows on every step of the burst, for both recipes, by a comparable amount per step (the
# increments the cell printed; with the modern recipe they tend to grow a little): after five steps
# the error is about 2.5 to 3 times the first step's (measured 2.4-3.1 under three BLAS kernels),
# roughly linear growth over five steps, not an explosion. The modern recipe's error is lower at
# every position (even its fifth step is below the paper recipe's first); the paper recipe's starts
# high, and its hoppers fall in these episodes (a mean return under half the modern recipe's). With
# the modern recipe the agent survives five-step bursts (the full run: 96% of the clean return,
# notebook 04 section 5). Linear growth is still growth: a long enough burst beats any model.
#
# ## Check your understanding: answers
#
# 1. Its starting state is the defender's own prediction $x_t$, not a real state, and its action is
#    $\pi(x_t)$, the agent's action on that prediction, not the action it would have taken on the
#    real state. Both errors enter $T(x_t, \pi(x_t))$.
# 2. The dual objective trains $T$ so that the agent acts on predicted states as on real ones. The
#    paper recipe's single model has a large action error (1.26 in held-out L2, against 0.83 for its
#    dual model), so there is much to fix; the modern recipe's single model already has an action
#    error of about 0.18, and the dual one is no better: with the paper recipe the dual term has a
#    large action error to fix, with the modern one hardly any. That reading is consistent with the
#    data, not shown by them. Deep dive 09 (section 2) tests it: of the four factors the recipes
#    differ in, the weight decay is the one whose removal most shrinks the dual term's gain, but it
#    moves the model's error (and its calibrated threshold) at the same time, so the factorial
#    cannot say that accuracy decides (its exercise 2 finds a victim where it does not).
# 3. The trigger is flagged at both, so the threshold only decides the false alarms. The lower
#    threshold flags clean steps that the inaccurate model predicts badly (after a burst, and around
#    step 14), and each such flag hands the agent a prediction that seeds the next: the defender can
#    be locked out, and the agent act open loop until the hopper falls (deep dive 09, exercise 1).
# 4. Almost nothing: RTS flags only what is far from its prediction or out of range, so such a
#    trigger passes on nearly every step (0.1% flagged in the full run). A backdoor planted with it
#    would be triggered as if there were no defender.
