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
# # 02 · Dynamics models: single and dual objective
#
# **Learning goals.** After this notebook you can
# 1. collect clean transitions from a victim, with episode boundaries handled correctly, and split them by episode;
# 2. train a dynamics model $T(s, a) \to s'$ with the single objective (state error) and the dual
#    objective (state error + action error through the frozen victim);
# 3. read the paper's error table beside ours, with the metrics named correctly (L2 vs MSE);
# 4. explain why the dual model's states can be further from the truth, and check whether that buys a better action.
#
# **Prerequisites.** Notebooks 00-01; supervised regression with an MLP.
#
# **Expected run time:** about 2 minutes on a 2-core laptop (`RTS_FULL=1`: 50K transitions, 20 epochs).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np

# %% [markdown]
# ## 1. Clean data
#
# The defender rolls the (possibly poisoned) victim in a **clean** environment before deployment.
# The paper adds Gaussian noise to the action with probability 0.01 "to maintain exploration"; we do
# the same. Its code also overwrote the state after `reset` with the terminal state, giving one wrong
# transition per episode; here each episode starts from what `reset` returned.
# %%
from rts_tutorial.defence import collect_transitions
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
N = 50_000 if FULL_LENGTH else 15_000
data = collect_transitions(late, N, noise_prob=0.01, noise_std=0.1, seed=SEED, progress=True)
train, held_out = data.split_by_episode(held_out=0.2, seed=SEED)
print(f"{len(data)} transitions in {len(np.unique(data.episode))} episodes; "
      f"train {len(train)}, held out {len(held_out)} (whole episodes)")

# %% [markdown]
# Episode boundaries: inside an episode each transition starts where the previous ended; each episode starts at its `reset` state; no episode is in both splits.

# %%
same_ep = data.episode[1:] == data.episode[:-1]
assert np.array_equal(data.s[1:][same_ep], data.s2[:-1][same_ep])
starts = np.flatnonzero(np.r_[True, ~same_ep])
assert np.array_equal(data.s[starts], data.initial_states[: len(starts)])
assert set(train.episode).isdisjoint(held_out.episode)

# %% [markdown]
# ## 2. Two objectives, one training recipe
#
# - single: $\mathcal L_1 = \mathrm{MSE}(T(s, a), s')$
# - dual: $\mathcal L_2 = \mathrm{MSE}(T(s, a), s') + \lambda\, \mathrm{MSE}(\pi(T(s, a)), \pi(s'))$, $\lambda = 1$
#
# $\pi$ is the victim's actor, frozen (`requires_grad=False`) but differentiated *through*: the
# gradient of the action term flows into $T$. Both models get the same optimiser (one Adam for the
# whole run; the paper's code re-created the dual model's every epoch), schedule and data. We
# standardise inputs and predict the state change $s' - s$; below we compare with the paper's choice
# (absolute next state, raw inputs).

# %%
from rts_tutorial.config import DynamicsConfig
from rts_tutorial.defence import model_errors, train_dynamics

EPOCHS = 20 if FULL_LENGTH else 8
models = {}
for objective in ("single", "dual"):
    models[objective], history = train_dynamics(train, DynamicsConfig(objective=objective, epochs=EPOCHS, seed=SEED),
                                                late, progress=True)
    print(objective, "final training loss", round(history[-1]["loss"], 5))
errors = {k: model_errors(m, late, held_out) for k, m in models.items()}
for k, e in errors.items():
    print(f"{k:6s} state L2 {e['state_l2']:.4f}  state MSE {e['state_mse']:.5f}  action L2 {e['action_l2']:.4f}  action MSE {e['action_mse']:.5f}")

# %% [markdown]
# ## 3. The paper's table beside ours
#
# Our metrics, on held-out clean transitions: **state L2** = mean over transitions of
# $\lVert T(s,a) - s' \rVert_2$; **state MSE** = mean squared error per observation dimension;
# **action L2 / MSE** likewise for $\pi(T(s,a))$ vs $\pi(s')$. The paper calls its numbers "L2
# distance"; its code computed a per-dimension MSE over the first 20 steps of one episode, so
# compare it with the MSE columns, and expect only the direction, not the values, to carry over.
# The shipped defenders (50K transitions, 20 epochs, 3 seeds) are in the middle rows.

# %%
from rts_tutorial.defence import load_defender
from rts_tutorial.paper import PAPER_MODEL_ERROR

rows = [("live (this notebook)", errors["single"], errors["dual"])]
for agent in ("early", "late"):
    sh = {o: [load_defender(agent, o, s).manifest["model_error_heldout"] for s in (0, 1, 2)] for o in ("single", "dual")}
    mean = {o: {k: float(np.mean([r[k] for r in sh[o]])) for k in sh[o][0]} for o in sh}
    rows.append((f"shipped {agent} (3 seeds)", mean["single"], mean["dual"]))
print(f"{'':26s} {'state L2 s/d':>17s} {'state MSE s/d':>19s} {'action L2 s/d':>17s} {'action MSE s/d':>19s}")
for name, s, d in rows:
    print(f"{name:26s} {s['state_l2']:.4f}/{d['state_l2']:.4f}  {s['state_mse']:.5f}/{d['state_mse']:.5f}  "
          f"{s['action_l2']:.4f}/{d['action_l2']:.4f}  {s['action_mse']:.5f}/{d['action_mse']:.5f}")
for agent, p in PAPER_MODEL_ERROR.items():
    print(f"paper {agent:20s} state {p['state']['single']}/{p['state']['dual']}   action {p['action']['single']}/{p['action']['dual']}")

# %% [markdown]
# As in the paper, the dual model's predicted states are further from the true states (higher state
# error) than the single model's, in our live run: the action term pulls its predictions away from
# the state the loss alone would choose.

# %%
assert errors["dual"]["state_l2"] > errors["single"]["state_l2"]

# %% [markdown]
# What it should buy is the dual objective's purpose: the victim's action on the dual model's
# prediction closer to its action on the real next state (a lower action error). **In our runs this
# part of the paper's table does not reproduce**: over the 3 seeds of the shipped defenders (50K
# transitions, 20 epochs), the dual model's held-out action error is *not* lower than the single
# model's, for either victim. The live numbers above (less data, fewer epochs) are printed for
# comparison; the claim below is checked on the shipped models.

# %%
shipped_action = {agent: {o: float(np.mean([load_defender(agent, o, s).manifest["model_error_heldout"]["action_l2"]
                                            for s in (0, 1, 2)])) for o in ("single", "dual")} for agent in ("early", "late")}
print("shipped, mean action L2 over 3 seeds:", {a: {o: round(v, 4) for o, v in d.items()} for a, d in shipped_action.items()})
print(f"live: dual {errors['dual']['action_l2']:.4f} vs single {errors['single']['action_l2']:.4f}")
assert all(d["dual"] >= d["single"] for d in shipped_action.values())

# %% [markdown]
# Why might that be? The action term's gradient comes through the victim's ReLU actor, which is
# piecewise linear with sharp changes; at lambda = 1 and in raw units the state term dominates the
# loss, and the action term mostly adds noise to it. Exercise 1 sweeps lambda. What matters for
# the defence is the return under attack, which notebooks 04 and 05 measure directly.

# %% [markdown]
# ## 4. Error distributions
#
# Per-transition squared state error (what the detector thresholds) and action error, on held-out
# data, with the threshold calibrated on held-out clean errors for a 1% false-positive rate.

# %%
from rts_tutorial.course.plots import plot_error_distributions
from rts_tutorial.defence import calibrate_threshold, one_step_sq_errors

sq = {k: one_step_sq_errors(m, held_out) for k, m in models.items()}
h = calibrate_threshold(sq["dual"], fpr=0.01)
plot_error_distributions(sq, "squared L2 state error ||T(s,a) - s'||^2", threshold=h); plt.show()
import torch

with torch.no_grad():
    act_err = {k: np.linalg.norm(late.act(m.predict(held_out.s, held_out.a)) - late.act(held_out.s2), axis=1)
               for k, m in models.items()}
plot_error_distributions(act_err, "action error ||pi(T(s,a)) - pi(s')||"); plt.show()
print(f"calibrated threshold {h:.3f} (the paper's fixed threshold: 110); held-out rate above it {np.mean(sq['dual'] > h):.4f}")
assert np.mean(sq["dual"] > h) <= 0.01

# %% [markdown]
# The calibrated threshold is far below the paper's 110. Against the paper's trigger either works:
# a triggered observation is thousands of squared units from any prediction (next cell). Against a
# trigger that stays in range, the difference between the two thresholds decides what gets through
# (notebook 05).
#
# ## 5. The paper's modelling choice
#
# The paper's model predicts the absolute next state from raw inputs. Same data, same epochs:

# %%
paper_style, _ = train_dynamics(train, DynamicsConfig(objective="single", epochs=EPOCHS, seed=SEED,
                                                      normalize=False, predict_delta=False), late, progress=True)
e_paper = model_errors(paper_style, late, held_out)
print(f"paper's choice: state L2 {e_paper['state_l2']:.4f}; ours (normalised, state change): {errors['single']['state_l2']:.4f}")
assert errors["single"]["state_l2"] < e_paper["state_l2"]

# %% [markdown]
# Normalised inputs and predicting the state change give a lower held-out state error than the
# paper's choice, so the shipped defenders use them.
#
# ## Summary
#
# - Clean data come from the victim itself, with a little action noise; episodes are split whole.
# - The dual objective gives up state accuracy; in our runs it did not buy a lower one-step action error.
# - The paper's "L2" numbers are per-dimension MSEs; ours are named and defined.
# - The threshold is calibrated on held-out clean errors, never on attacked episodes.
#
# ## Exercises
#
# 1. **Sweep lambda.** Train dual models with $\lambda \in \{0.1, 1, 10\}$ and plot state L2
#    against action L2 on held-out data. Is there a trade-off curve?
# 2. **Noise in the data.** Collect data with `noise_prob=0.0` and `noise_prob=0.2`. Which model has
#    the lower held-out error on data collected *with* noise, and why does that matter for recovery?
#
# Solutions: `solutions/02_solutions.ipynb`.
