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
# Run time: about 10 s.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import matplotlib.pyplot as plt
import numpy as np

from rts_tutorial.config import dynamics_recipe
from rts_tutorial.defence import collect_transitions, model_errors, train_dynamics
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
train, held = collect_transitions(late, 6_000, seed=SEED).split_by_episode(0.2, seed=SEED)

# %% [markdown]
# **Exercise 1.** A lambda sweep for both recipes (small data, 4 epochs, for speed). $\lambda = 0$
# trains with the dual objective's code path but weight 0 on the action term: the single objective.

# %%
LAMBDAS = (0.0, 0.1, 1.0, 10.0)
sweep = {}
for recipe in ("paper", "modern"):
    for lam in LAMBDAS:
        m, _ = train_dynamics(train, dynamics_recipe(recipe, objective="dual", lam=lam, epochs=4, seed=SEED), late)
        sweep[recipe, lam] = model_errors(m, late, held)
fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
for ax, recipe in zip(axes, ("paper", "modern")):
    pts = [sweep[recipe, lam] for lam in LAMBDAS]
    ax.plot([e["state_l2"] for e in pts], [e["action_l2"] for e in pts], "o-")
    for lam, e in zip(LAMBDAS, pts):
        ax.annotate(f"lambda={lam:g}", (e["state_l2"], e["action_l2"]), fontsize=8)
    ax.set(xlabel="state L2", ylabel="action L2", title=f"{recipe} recipe")
fig.tight_layout(); plt.show()
for (recipe, lam), e in sweep.items():
    print(f"{recipe:6s} lambda {lam:<4g}: state L2 {e['state_l2']:.3f}, action L2 {e['action_l2']:.3f}")

# %%
for recipe in ("paper", "modern"):
    st = [sweep[recipe, lam]["state_l2"] for lam in LAMBDAS]
    ac = [sweep[recipe, lam]["action_l2"] for lam in LAMBDAS]
    assert np.all(np.diff(st) > 0)  # every increase of lambda costs state error
    assert all(a < ac[0] for a in ac[1:])  # every lambda > 0 has a lower action error than lambda = 0
    share = (ac[0] - ac[1]) / (ac[0] - min(ac))  # the share of the best action gain bought at lambda = 0.1
    assert share > 0.6
    assert ac[3] > ac[2] - 0.01  # from lambda 1 to 10 the action error falls no further
    print(f"{recipe}: action L2 {ac[0]:.3f} at lambda 0, {ac[1]:.3f} at 0.1, best {min(ac):.3f} "
          f"({100 * share:.0f}% of the gain at 0.1); state L2 {st[0]:.3f} -> {st[-1]:.3f} at lambda 10")

# %% [markdown]
# There is a trade-off curve, and it is steep and then flat. For both recipes every increase of
# $\lambda$ raises the state error, and every $\lambda > 0$ lowers the action error below
# $\lambda = 0$; but most of the action gain is already bought at $\lambda = 0.1$ (72% of it for the
# paper recipe, all of it for the modern one), and from $\lambda = 1$ to $10$ the action error falls
# no further while the state error keeps climbing. The paper's $\lambda = 1$ lies at or past the bend. The full-scale sweep
# (50K transitions, 20 epochs, with the return under the two-step attack) is in notebook 05.

# %% [markdown]
# **Exercise 2.** Training data with and without action noise (6,000 transitions each, the same
# episode seeds), each model tested on held-out data collected with noise (`noise_prob=0.2`) and
# without; two model seeds, the modern recipe:

# %%
test = {"noisy test": collect_transitions(late, 3_000, noise_prob=0.2, seed=SEED + 1),
        "clean test": collect_transitions(late, 3_000, noise_prob=0.0, seed=SEED + 3)}
trains = {p: collect_transitions(late, 6_000, noise_prob=p, seed=SEED + 2) for p in (0.0, 0.2)}
res = {}
for p, tr in trains.items():
    for ms in (0, 1):
        m, _ = train_dynamics(tr, dynamics_recipe("modern", objective="single", epochs=4, seed=ms), late)
        for name, te in test.items():
            res[p, ms, name] = model_errors(m, late, te)["state_l2"]
for name in test:
    for ms in (0, 1):
        print(f"{name}, model seed {ms}: trained without noise {res[0.0, ms, name]:.3f}, with noise {res[0.2, ms, name]:.3f}")

# %%
for ms in (0, 1):
    assert res[0.2, ms, "noisy test"] < res[0.0, ms, "noisy test"]  # the noise-trained model wins on noisy data
    assert res[0.0, ms, "clean test"] < res[0.2, ms, "clean test"]  # the clean-trained model wins on clean data
rel = max(abs(res[0.2, ms, n] / res[0.0, ms, n] - 1) for ms in (0, 1) for n in test)
print(f"largest relative difference: {100 * rel:.0f}%")
assert rel < 0.06

# %% [markdown]
# Each model is best on data like its own training data: the model trained with noisy actions has
# the lower error on noisy test data, the one trained without noise on clean test data, for both
# model seeds; the differences are small (at most 5%). Why it matters for recovery: once RTS has
# handed the agent a prediction, the action sent to the real environment was chosen for a slightly
# wrong state, so it is off the victim's usual path, and the next true observation comes from such
# an off-path state-action pair. A model that has seen perturbed actions predicts those steps a
# little better, at a small cost on the clean path: at `noise_prob=0.01` (what the shipped
# defenders use) the data stay close to the clean path.
