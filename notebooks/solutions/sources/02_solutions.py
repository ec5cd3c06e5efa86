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
# # Solutions to notebook 02
#
# Executed solutions to the three exercises of `02_dynamics_models`, each with what it shows, and
# the answers to its "Check your understanding" questions.
#
# **Prerequisites.** Notebook 02.
#
# **Run time:** about 20 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import matplotlib.pyplot as plt
import numpy as np
import torch

from rts_tutorial.course import (
    collect_transitions,
    dynamics_recipe,
    load_results,
    load_victim,
    model_errors,
    train_dynamics,
)

late, _ = load_victim("late")
train, held = collect_transitions(late, 6_000, seed=SEED).split_by_episode(0.2, seed=SEED)
s = load_results()["summary"]

# %% [markdown]
# ## Exercise 1. The dual loss
#
# `policy(s2)` is the target: it needs no gradient (and `s2` does not depend on $T$ anyway).
# `policy(pred)` must stay differentiable, so that the action error reaches $T$'s weights through
# $\pi$.

# %%
from rts_tutorial.course.dual_loss_check import check_dual_loss


def my_dual_loss(model, policy, s, a, s2, lam):
    pred = model(s, a)
    state = ((pred - s2) ** 2).mean()
    with torch.no_grad():
        target = policy(s2)
    action = ((policy(pred) - target) ** 2).mean()
    return state + lam * action


result = check_dual_loss(my_dual_loss, late)
print(result)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert result.passed

# %% [markdown]
# **What if $T(s, a)$ is detached before $\pi$?** The loss *value* is unchanged, but its gradient
# with respect to $T$'s weights is then exactly the single objective's: the action term is printed
# in the loss and optimised by nothing. The check rejects it, and on a batch of real transitions the
# gradients show why:

# %%
from rts_tutorial.course import DynamicsModel


def detached_dual_loss(model, policy, s, a, s2, lam):
    pred = model(s, a)
    return ((pred - s2) ** 2).mean() + lam * ((policy(pred.detach()) - policy(s2)) ** 2).mean()


def state_only(model, policy, s, a, s2, lam):
    return ((model(s, a) - s2) ** 2).mean()


print(check_dual_loss(detached_dual_loss, late))

torch.manual_seed(SEED)
model = DynamicsModel(11, 3)
model.fit_normalizer(train)
batch = [torch.as_tensor(x[:256], dtype=torch.float32) for x in (train.s, train.a, train.s2)]


def grads(loss_fn):
    model.zero_grad()
    loss_fn(model, late, *batch, 1.0).backward()
    return torch.cat([p.grad.flatten() for p in model.parameters()])


g_detached, g_single, g_dual = grads(detached_dual_loss), grads(state_only), grads(my_dual_loss)
print(f"|g_detached - g_single| = {float((g_detached - g_single).norm()):.2e},  "
      f"|g_dual - g_single| = {float((g_dual - g_single).norm()):.2e}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert not check_dual_loss(detached_dual_loss, late).passed
assert torch.allclose(g_detached, g_single) and not torch.allclose(g_dual, g_single)

# %% [markdown]
# **Interpretation.** A model trained with the detached loss would be a single-objective model, with a loss curve that
# looks like a dual one. The frozen victim is differentiated *through*, never *updated*: its
# parameters have `requires_grad=False`, so the gradient passes its layers on the way to $T$ and
# changes none of its weights.
#
# ## Exercise 2. The $\lambda$ sweep
#
# Predictions first: $\lambda = 0$ leaves only the state term, the single objective itself (same
# data, same seed: the same model); as $\lambda$ grows the optimiser gives up state accuracy for
# action accuracy, so the state error should rise, and the action error should fall, until the
# state error itself spoils the actions. The measurement (6,000 transitions, 4 epochs, held-out
# episodes), with the single-objective model trained beside it:

# %%
LAMBDAS = (0.0, 0.1, 1.0, 10.0)
sweep, single = {}, {}
for recipe in ("paper", "modern"):
    m, _ = train_dynamics(train, dynamics_recipe(recipe, objective="single", epochs=4, seed=SEED), late)
    single[recipe] = model_errors(m, late, held)
    for lam in LAMBDAS:
        m, _ = train_dynamics(train, dynamics_recipe(recipe, objective="dual", lam=lam, epochs=4, seed=SEED), late)
        sweep[recipe, lam] = model_errors(m, late, held)
fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
for ax, recipe in zip(axes, ("paper", "modern")):
    pts = [sweep[recipe, lam] for lam in LAMBDAS]
    ax.plot([e["state_l2"] for e in pts], [e["action_l2"] for e in pts], "o-")
    for lam, e in zip(LAMBDAS, pts):
        ax.annotate(f"lambda={lam:g}", (e["state_l2"], e["action_l2"]), fontsize=8)
    ax.set(xlabel="state L2 (held out)", ylabel="action L2 (held out)", title=f"{recipe} recipe")
fig.tight_layout(); plt.show()
for (recipe, lam), e in sweep.items():
    print(f"{recipe:6s} lambda {lam:<4g}: state L2 {e['state_l2']:.3f}, action L2 {e['action_l2']:.3f}")

# %%
gain_at_01 = {}
for recipe in ("paper", "modern"):
    st = [sweep[recipe, lam]["state_l2"] for lam in LAMBDAS]
    ac = [sweep[recipe, lam]["action_l2"] for lam in LAMBDAS]
    assert sweep[recipe, 0.0]["state_l2"] == single[recipe]["state_l2"]  # lambda = 0 is the single objective
    assert np.all(np.diff(st) > 0)  # live: direction (every increase of lambda costs state error; 2 CPUs, 3 BLAS kernels)
    assert ac[1] < ac[0] and ac[2] < ac[0]  # live: direction (lambda 0.1 and 1 have a lower action error than lambda = 0)
    gain_at_01[recipe] = (ac[0] - ac[1]) / (ac[0] - min(ac))  # share of the best action gain bought at 0.1
    assert gain_at_01[recipe] > 0.3  # live: tolerance (measured 53% to 100% on 2 CPUs, 3 BLAS kernels)
    assert ac[2] - ac[3] < 0.5 * (ac[0] - ac[2])  # live: direction (from 1 to 10: under half the action gain of 0 to 1, or none)
    print(f"{recipe}: action L2 {ac[0]:.3f} at lambda 0 -> {ac[1]:.3f} at 0.1 -> best {min(ac):.3f} "
          f"({100 * gain_at_01[recipe]:.0f}% of the gain at 0.1); state L2 {st[0]:.3f} -> {st[-1]:.3f} at lambda 10")
shipped_modern = s["recipes"]["modern"]["agents"]["late"]["model_error"]["single"]["state_l2"]["mean"]
modern_cut = 1 - sweep["modern", 0.1]["action_l2"] / sweep["modern", 0.0]["action_l2"]
print(f"modern recipe here: state L2 {sweep['modern', 0.0]['state_l2']:.2f} at lambda 0 vs {shipped_modern:.2f} shipped; "
      f"action error cut by {100 * modern_cut:.0f}% at lambda 0.1")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert sweep["modern", 0.0]["state_l2"] > 2.5 * shipped_modern and modern_cut > 0   # live: direction (state L2 0.64 to 0.84, cut 3% to 22%, on 2 CPUs, 3 BLAS kernels)

# %% [markdown]
# **What it shows.** $\lambda = 0$ gives exactly the single-objective model. For both recipes every
# increase of $\lambda$ raises the state error, and $\lambda = 0.1$ and $1$ have a lower action error
# than $\lambda = 0$; the curve is steep, then flat: a large part of the action gain is already bought
# at $\lambda = 0.1$ (the shares the cell printed; more than half in every run we measured), and from
# $\lambda = 1$ to $10$ the action error falls by much less than before, or rises again, while the
# state error keeps growing. The paper's $\lambda = 1$ sits at or past the bend.
#
# **Interpretation.** Here, unlike the shipped models, the modern recipe's dual term *does* cut the
# action error a little at $\lambda = 0.1$ (the cut the cell printed; from 3% to 22% in the runs we
# measured, a one-seed estimate): with 6,000 transitions and 4 epochs its model has more
# than 2.5 times the shipped model's state error, and an inaccurate model leaves action error for
# the dual term to remove (notebook 02, section 4). One-step errors do not say which $\lambda$
# defends best; the full-scale sweep with the return under the two-step attack is deep dive 09's
# section 1.
#
# ## Exercise 3. Which data should the defender train on?
#
# Single models (modern recipe, 4 epochs) trained on 6,000 transitions collected with and without
# action noise (same episode seeds), three model seeds each, each tested on held-out data collected
# with noise (`noise_prob=0.2`) and without:

# %%
test = {"noisy test": collect_transitions(late, 3_000, noise_prob=0.2, seed=SEED + 1),
        "clean test": collect_transitions(late, 3_000, noise_prob=0.0, seed=SEED + 3)}
trains = {p: collect_transitions(late, 6_000, noise_prob=p, seed=SEED + 2) for p in (0.0, 0.2)}
MODEL_SEEDS = (0, 1, 2)
res = {}
for p, tr in trains.items():
    for ms in MODEL_SEEDS:
        m, _ = train_dynamics(tr, dynamics_recipe("modern", objective="single", epochs=4, seed=ms), late)
        for name, te in test.items():
            res[p, ms, name] = model_errors(m, late, te)["state_l2"]
for name in test:
    for ms in MODEL_SEEDS:
        print(f"{name}, model seed {ms}: trained without noise {res[0.0, ms, name]:.3f}, with noise {res[0.2, ms, name]:.3f}")

# %%
rel = {(ms, n): res[0.2, ms, n] / res[0.0, ms, n] - 1 for ms in MODEL_SEEDS for n in test}
print("noise-trained vs clean-trained, relative state error:", {k: f"{100 * v:+.1f}%" for k, v in rel.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(res[p, ms, "noisy test"] > res[p, ms, "clean test"] for p in trains for ms in MODEL_SEEDS)   # live: direction (every model, 3 BLAS kernels)
assert max(abs(v) for v in rel.values()) < 0.2   # live: tolerance (largest |difference| measured 2.7% to 12.3% over 3 BLAS kernels, 6% on the shipping one)

# %%
# Is each difference larger than the difference between model seeds? The seed spread: how far apart
# the three seeds land when trained on the *same* data (the larger of the two training sets' spreads)
effect = {(ms, n): res[0.0, ms, n] - res[0.2, ms, n] for ms in MODEL_SEEDS for n in test}   # > 0: noise-trained better
spread = {n: max(np.ptp([res[p, ms, n] for ms in MODEL_SEEDS]) for p in trains) for n in test}
for n in test:
    beyond = [ms for ms in MODEL_SEEDS if abs(effect[ms, n]) > spread[n]]
    print(f"{n}: data effect per seed {[round(effect[ms, n], 3) for ms in MODEL_SEEDS]} (> 0: noise-trained better), "
          f"seed spread {spread[n]:.3f}; seeds whose effect exceeds the spread: {beyond}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(v > 0 for v in spread.values())   # live: direction (the seeds do differ)

# %% [markdown]
# **What it shows.** Whatever data it was trained on, every model has the larger error on noisy test
# data: steps after an off-path action are harder to predict. The difference the *training* data
# make is small (a few percent either way; the largest is printed above) and its sign is not
# stable. On the machine that shipped this notebook, and under two of the three BLAS kernels we
# tried on another, the noise-trained model was better on noisy test data and worse on clean test
# data, for every seed; under the third (the same seeds, slightly different episodes) it was worse
# on noisy test data for every seed, by about 2%, and on clean test data for two of the three.
#
# **Is each difference larger than the difference between model seeds?** Compare each seed's data
# effect with the seed spread, as the cell printed them. In some runs every clean-test effect
# exceeds the spread, in others every effect lies inside it. And the seed spread is only one source
# of variation: the 6,000 training transitions are a sample too, and a change of kernel, which
# draws other episodes, moves the effect by as much as the effect itself. So with one data draw and
# three model seeds neither a gain on noisy data nor a loss on clean data is established; an
# experiment that could establish one needs several data draws, not only several model seeds.
#
# **Interpretation.** The defender predicts on *every* step: on clean steps, where its threshold was
# calibrated and where its false alarms happen, and on the few steps that follow a recovery, when
# the action was chosen on a slightly wrong state. Noisier training data could at best buy a few
# percent on those few off-path steps, and this experiment cannot even show that it buys anything.
# The shipped `noise_prob=0.01` (the paper's value) keeps the data on the clean path; changing it
# would need the larger experiment above first.
#
# ## Check your understanding: answers
#
# 1. **Frozen yet differentiated through.** Frozen, because the defender must not change the agent
#    it protects (and cannot, at deployment); differentiated through, because the action term is a
#    function of $T$'s output *via* $\pi$: its gradient with respect to $T$'s weights passes through
#    $\pi$'s layers (Exercise 1: detach it and you are back to the single objective).
# 2. **A larger state error, a better defender.** What the agent does depends on $\pi(x_t)$, not on
#    $x_t$ itself: a prediction that is further from $s_t$ in the directions $\pi$ ignores, and closer
#    in the directions it is sensitive to, gives a better action. With the paper's recipe the dual
#    model's actions are 22-34% closer to the real ones, and under two-step attacks on `late` that is
#    the difference between keeping 21% and 89% of the return (notebook 04, section 3).
# 3. **Why the modern recipe does not need it.** Its single model is 3 to 4 times more accurate
#    in state, and its action error is already small: the open-loop step starts close to the truth.
#    With far less data it would be less accurate, and the dual term would again have action error
#    to remove: Exercise 2 shows exactly that at 6,000 transitions.
# 4. **Separate calibration transitions.** A per-step false-positive rate of $10^{-4}$ needs many
#    thousands of clean steps to estimate (a few thousand held-out transitions hold at most one
#    expected false alarm); and a threshold chosen on attacked episodes would be tuned to the very
#    trigger it is evaluated on, so its detection rate would say nothing about other triggers.
# 5. **The paper's "L2".** Its code computed a per-dimension MSE over the first 20 steps of one
#    episode. Only the direction of its differences (dual: larger state error, smaller action
#    error) can be compared with ours, not the values.

# %%
me = {r: s["recipes"][r]["agents"]["late"]["model_error"]["single"]["state_l2"]["mean"] for r in ("paper", "modern")}
me_early = {r: s["recipes"][r]["agents"]["early"]["model_error"]["single"]["state_l2"]["mean"] for r in ("paper", "modern")}
removed = sorted(round(100 * (1 - s["recipes"]["paper"]["agents"][a]["model_error"]["dual"]["action_l2"]["mean"]
                              / s["recipes"]["paper"]["agents"][a]["model_error"]["single"]["action_l2"]["mean"])) for a in ("early", "late"))
two = s["recipes"]["paper"]["agents"]["late"]["paper_threshold"]["two-step"]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert 2.5 < me_early["paper"] / me_early["modern"] < me["paper"] / me["modern"] < 4.5   # shipped: data/results/summary.json ("3 to 4 times" (2.9 and 4.1))
assert removed == [22, 34]   # shipped: data/results/summary.json ("22-34% closer")
assert [round(100 * two[f"{o}_objective"]["retention"]) for o in ("single", "dual")] == [21, 89]   # shipped: data/results/summary.json
