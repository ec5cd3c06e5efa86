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
# # 02 · Dynamics models: single and dual objective, two training recipes
#
# **Learning goals.** After this notebook you can
# 1. collect clean transitions from a victim, with episode boundaries handled correctly, and split them by episode;
# 2. train a dynamics model $T(s, a) \to s'$ with the single objective (state error) and the dual
#    objective (state error + action error through the frozen victim), with the paper's training
#    recipe and with a modern one;
# 3. read the paper's error table beside ours, with the metrics named correctly (L2 vs MSE);
# 4. explain when the dual term buys a better action: it trades state error for action error when
#    the model is inaccurate, and has little to trade when it is accurate.
#
# **Prerequisites.** Notebooks 00-01; supervised regression with an MLP.
#
# **Expected run time:** about 10 s on a 2-core laptop (`RTS_FULL=1`: 50K transitions, 20 epochs, longer).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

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
# ## 2. Two objectives, two recipes
#
# - single: $\mathcal L_1 = \mathrm{MSE}(T(s, a), s')$
# - dual: $\mathcal L_2 = \mathrm{MSE}(T(s, a), s') + \lambda\, \mathrm{MSE}(\pi(T(s, a)), \pi(s'))$, $\lambda = 1$
#
# $\pi$ is the victim's actor, frozen (`requires_grad=False`) but differentiated *through*: the
# gradient of the action term flows into $T$. Both objectives get the same optimiser (one Adam for
# the whole run; the paper's code re-created the dual model's every epoch), schedule and data.
#
# Two **training recipes** (`rts_tutorial.config.RECIPES`), each used for both objectives:
#
# - **paper**: the paper's code: raw inputs, the absolute next state as output, Adam lr 2e-4 with weight decay 0.01;
# - **modern**: standardised inputs, the state *change* $s' - s$ as output, Adam lr 1e-3, no weight decay.
#
# **Question.** Does the dual term buy a lower action error, at what price in state error, and does
# the answer depend on the recipe? **Measurement:** four models on the same data, errors on the
# held-out episodes.

# %%
from rts_tutorial.config import RECIPES, dynamics_recipe
from rts_tutorial.defence import model_errors, train_dynamics

print({r: RECIPES[r] for r in ("paper", "modern")})
EPOCHS = 20 if FULL_LENGTH else 8
models, histories = {}, {}
for recipe in ("paper", "modern"):
    for objective in ("single", "dual"):
        models[recipe, objective], histories[recipe, objective] = train_dynamics(
            train, dynamics_recipe(recipe, objective=objective, epochs=EPOCHS, seed=SEED), late, progress=True)
errors = {k: model_errors(m, late, held_out) for k, m in models.items()}
print(f"{'recipe':7s} {'objective':9s} {'state L2':>9s} {'state MSE':>10s} {'action L2':>10s} {'action MSE':>11s}")
for (recipe, objective), e in errors.items():
    print(f"{recipe:7s} {objective:9s} {e['state_l2']:9.4f} {e['state_mse']:10.5f} {e['action_l2']:10.4f} {e['action_mse']:11.5f}")

# %% [markdown]
# What the table says, checked in the next cell:
#
# - **The modern recipe is the more accurate model**: its single-objective state error is well
#   under half the paper recipe's, and so is the action error that follows from it.
# - **With both recipes the dual model's predicted states are further from the truth** (higher
#   state L2) **and the victim's action on them is closer to its action on the true next state**
#   (lower action L2): the dual term trades state error for action error. (This is the run at the
#   default length; with `RTS_FULL=1` the modern models are as accurate as the shipped ones, and
#   their trade vanishes, as section 3 shows.)
# - **The trade is worth much more with the paper recipe**: its single model leaves a large action
#   error, and the dual term removes a far larger share of it than with the modern recipe.

# %%
gain = {r: 1 - errors[r, "dual"]["action_l2"] / errors[r, "single"]["action_l2"] for r in ("paper", "modern")}
cost = {r: errors[r, "dual"]["state_l2"] / errors[r, "single"]["state_l2"] - 1 for r in ("paper", "modern")}
print("modern / paper single-objective state L2:", round(errors["modern", "single"]["state_l2"] / errors["paper", "single"]["state_l2"], 2))
print("action error removed by the dual term:", {r: f"{100 * g:.0f}%" for r, g in gain.items()})
print("state error added by the dual term:  ", {r: f"+{100 * c:.0f}%" for r, c in cost.items()})
assert errors["modern", "single"]["state_l2"] < 0.5 * errors["paper", "single"]["state_l2"]
assert errors["modern", "single"]["action_l2"] < 0.5 * errors["paper", "single"]["action_l2"]
for r in ("paper", "modern"):
    assert errors[r, "dual"]["state_l2"] > errors[r, "single"]["state_l2"]
assert errors["paper", "dual"]["action_l2"] < errors["paper", "single"]["action_l2"]
assert gain["paper"] > 2 * gain["modern"]
if not FULL_LENGTH:  # with 50K transitions and 20 epochs the modern models are the shipped ones: no trade (section 3)
    assert errors["modern", "dual"]["action_l2"] < errors["modern", "single"]["action_l2"]

# %% [markdown]
# **How large is the action term inside the dual loss?** The last epoch's two terms, as training
# recorded them (per-dimension MSEs, $\lambda = 1$):

# %%
for r in ("paper", "modern"):
    h = histories[r, "dual"][-1]
    print(f"{r:7s} dual, last epoch: state MSE {h['state_mse']:.4f}, action MSE {h['action_mse']:.4f}")
if not FULL_LENGTH:
    assert all(histories[r, "dual"][-1]["action_mse"] > histories[r, "dual"][-1]["state_mse"] for r in ("paper", "modern"))

# %% [markdown]
# At $\lambda = 1$ the action term is the *larger* of the two, for both recipes: it is not a small
# correction to the state loss but pulls on the model at least as hard, which is why the state error
# rises as much as it does. Exercise 1 sweeps $\lambda$ (including 0, the single objective).
#
# ## 3. The paper's table beside ours
#
# Our metrics, on held-out clean transitions: **state L2** = mean over transitions of
# $\lVert T(s,a) - s' \rVert_2$; **state MSE** = mean squared error per observation dimension;
# **action L2 / MSE** likewise for $\pi(T(s,a))$ vs $\pi(s')$. The paper calls its numbers "L2
# distance"; its code computed a per-dimension MSE over the first 20 steps of one episode, so only
# the *direction* of its differences should carry over, not the values.
#
# The live numbers above come from 15K transitions and 8 epochs. The reported ones are those of the
# shipped defenders: 50K transitions, 20 epochs, 5 model seeds per recipe, agent and objective
# (mean ± std over the seeds), from the full run's `summary.json`:

# %%
from rts_tutorial.experiments.report import model_error_table
from rts_tutorial.experiments.results import load_results
from rts_tutorial.paper import PAPER_MODEL_ERROR

s = load_results()["summary"]
display(Markdown(model_error_table(s)))
print("paper's table:", PAPER_MODEL_ERROR)


# %% [markdown]
# **The paper recipe reproduces the paper's pattern; the modern recipe does not trade.** Checked on
# the shipped models:

# %%
def shipped(recipe, agent, obj, metric):
    return s["recipes"][recipe]["agents"][agent]["model_error"][obj][metric]

for agent in ("late", "early"):
    for recipe in ("paper", "modern"):
        st = {o: shipped(recipe, agent, o, "state_l2")["mean"] for o in ("single", "dual")}
        ac = {o: shipped(recipe, agent, o, "action_l2")["mean"] for o in ("single", "dual")}
        print(f"{agent:5s} {recipe:6s}: state L2 single {st['single']:.2f} -> dual {st['dual']:.2f};"
              f"  action L2 single {ac['single']:.2f} -> dual {ac['dual']:.2f}")
        assert st["dual"] > st["single"]  # the dual model's states are further from the truth, both recipes
        if recipe == "paper":
            assert ac["dual"] < 0.8 * ac["single"]  # ... and buy a clearly lower action error
        else:
            assert ac["dual"] >= ac["single"]  # ... and buy no lower action error at all
me = {(r, a): s["recipes"][r]["agents"][a]["model_error"] for r in ("paper", "modern") for a in ("early", "late")}
# late, paper recipe: every one of the 5 dual seeds has a lower action error than every single seed
assert max(me["paper", "late"]["dual"]["per_model_seed"]["action_l2"]) < min(me["paper", "late"]["single"]["per_model_seed"]["action_l2"])
early_wins = sum(d < min(me["paper", "early"]["single"]["per_model_seed"]["action_l2"])
                 for d in me["paper", "early"]["dual"]["per_model_seed"]["action_l2"])
print(f"early, paper recipe: {early_wins} of 5 dual seeds below every single seed's action error")
assert early_wins >= 3
removed = {a: 1 - shipped("paper", a, "dual", "action_l2")["mean"] / shipped("paper", a, "single", "action_l2")["mean"] for a in ("early", "late")}
accuracy = {a: shipped("paper", a, "single", "state_l2")["mean"] / shipped("modern", a, "single", "state_l2")["mean"] for a in ("early", "late")}
print("paper recipe: share of the action error the dual term removes", {a: f"{100 * v:.0f}%" for a, v in removed.items()})
print("single-objective state L2, paper recipe / modern recipe:", {a: round(v, 1) for a, v in accuracy.items()})
assert all(0.2 < v < 0.4 for v in removed.values()) and all(v > 2.5 for v in accuracy.values())
verdicts = {c["agent"]: {r: o["verdict"] for r, o in c["ours"].items()} for c in s["claims"] if c["id"] == "dual_trades_state_for_action_error"}
print("claim 'dual: larger state error, smaller action error':", verdicts)
assert all(v["paper"] == "reproduces" for v in verdicts.values())

# %% [markdown]
# **Why.** The dual term can only remove action error that the state term left behind. The paper
# recipe's model is inaccurate (on `late`: state L2 0.91, action L2 1.26), and the victim's action
# is sensitive to the dimensions it gets wrong: the action term moves its predictions towards states
# on which the victim acts as it would on the true one (it removes 22% of the action error on
# `early`, 34% on `late`), at the cost of being further from the true state. The modern recipe's
# single model has a state error 2.9 (`early`) to 4.1 (`late`) times smaller; its action error
# (0.18-0.19) is already small, and the dual term has nothing left to remove: it still pays in state
# error (`late`: 0.22 → 0.34) but gets no lower action error back. Our small live run sits in between: less
# data makes the modern model less accurate, and the dual term then buys a little. Whether the
# trade matters for the return under attack is measured in notebooks 04 and 05.
#
# ## 4. Error distributions and the threshold
#
# Per-transition squared state error $\lVert T(s,a) - s'\rVert^2$ on held-out data (what the
# detector thresholds), for the four live models. The vertical lines: the **default operating
# point** of the shipped `late` dual defenders of each recipe (a threshold calibrated on 100,000
# separate clean transitions for a per-step false-positive rate of $10^{-4}$; mean over the 5 seeds)
# and the paper's fixed threshold, 110.

# %%
from rts_tutorial.attack import paper_trigger
from rts_tutorial.course.plots import plot_error_distributions
from rts_tutorial.defence import one_step_sq_errors

op = s["operating_point"]
default_h = {r: float(np.mean([t[op["rule"]] for t in op["thresholds"][r]["late"]["dual"]])) for r in ("paper", "modern")}
sq = {f"{r} {o}": one_step_sq_errors(m, held_out) for (r, o), m in models.items()}
plot_error_distributions(sq, "squared L2 state error ||T(s,a) - s'||^2")
for r, ls in (("paper", "--"), ("modern", ":")):
    plt.axvline(default_h[r], color="k", ls=ls, lw=1, label=f"{r} default threshold {default_h[r]:.0f}")
plt.axvline(op["paper"], color="tab:red", lw=1, label=f"paper's threshold {op['paper']:.0f}")
plt.legend(fontsize=7); plt.show()
all_default = [t[op["rule"]] for r in op["thresholds"].values() for a in r.values() for o in a.values() for t in o]
trig_sq = ((paper_trigger().apply(held_out.s) - held_out.s) ** 2).sum(axis=1)
print(f"default-rule thresholds of all shipped defenders: {min(all_default):.1f} .. {max(all_default):.1f}; paper's: {op['paper']:.0f}")
print(f"squared distance of a triggered observation to the true one: at least {trig_sq.min():.0f}")
assert default_h["modern"] < default_h["paper"] < op["paper"]
assert max(all_default) < op["paper"] and trig_sq.min() > 100 * op["paper"]

# %% [markdown]
# The less accurate paper-recipe models have larger errors, so the same false-positive rate gives
# them a higher threshold; every calibrated threshold is still below the paper's 110. A
# rate of $10^{-4}$ cannot be calibrated on the 3,000 held-out transitions of this notebook (it
# would be 0.3 of them), hence the separate 100,000. Against the paper's trigger any of these
# thresholds works: a triggered observation is tens of thousands of squared units from the truth,
# so from any prediction. Where the threshold matters (false alarms, compounding, triggers that stay in
# range) is notebooks 04 and 05.
#
# ## Summary
#
# - Clean data come from the victim itself, with a little action noise; episodes are split whole.
# - The dual objective always costs state accuracy. What it buys is a lower action error **when
#   the model is inaccurate**: with the paper's recipe it removes 22-34% of a large action
#   error (the paper's pattern reproduces); with the modern recipe there is little action error to
#   remove, and the shipped models show none removed.
# - At $\lambda = 1$ the action term is the larger part of the dual loss, not a small correction.
# - The paper's "L2" numbers are per-dimension MSEs; ours are named and defined.
# - Thresholds are calibrated on separate clean transitions, never on attacked episodes.
#
# ## Exercises
#
# 1. **Sweep lambda.** Train dual models with $\lambda \in \{0, 0.1, 1, 10\}$ ($\lambda = 0$ is the
#    single objective) for both recipes, and plot state L2 against action L2 on held-out data. Is
#    there a trade-off curve, and where does it flatten?
# 2. **Noise in the data.** Collect training data with `noise_prob=0.0` and `noise_prob=0.2` (same
#    size), and test each model on held-out data collected with and without noise. Which model has
#    the lower error on which data, and by how much?
#
# Solutions: `solutions/02_solutions.ipynb`.
