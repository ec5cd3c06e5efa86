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
# Run time: about 1 minute.

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import matplotlib.pyplot as plt

from rts_tutorial.config import DynamicsConfig
from rts_tutorial.defence import collect_transitions, model_errors, train_dynamics
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
train, held = collect_transitions(late, 6_000, seed=SEED).split_by_episode(0.2, seed=SEED)

# %% [markdown]
# **Exercise 1.** A lambda sweep (small data, 4 epochs, for speed):

# %%
sweep = {}
for lam in (0.1, 1.0, 10.0):
    m, _ = train_dynamics(train, DynamicsConfig(objective="dual", lam=lam, epochs=4, seed=SEED), late)
    sweep[lam] = model_errors(m, late, held)
plt.plot([e["state_l2"] for e in sweep.values()], [e["action_l2"] for e in sweep.values()], "o-")
for lam, e in sweep.items():
    plt.annotate(f"lambda={lam}", (e["state_l2"], e["action_l2"]))
plt.xlabel("state L2"); plt.ylabel("action L2"); plt.show()
assert len(sweep) == 3

# %% [markdown]
# **Exercise 2.** Data with and without noise, evaluated on noisy held-out data:

# %%
noisy_train, noisy_held = collect_transitions(late, 6_000, noise_prob=0.2, seed=SEED + 1).split_by_episode(0.2, seed=SEED)
res = {}
for name, tr in (("no noise", collect_transitions(late, 6_000, noise_prob=0.0, seed=SEED + 2)), ("noise 0.2", noisy_train)):
    m, _ = train_dynamics(tr, DynamicsConfig(objective="single", epochs=4, seed=SEED), late)
    res[name] = model_errors(m, late, noisy_held)["state_l2"]
print(res)
assert set(res) == {"no noise", "noise 0.2"}

# %% [markdown]
# After a recovery the agent acts on a predicted state, so its next action is off its usual path: a model that has seen perturbed actions predicts those steps better.
