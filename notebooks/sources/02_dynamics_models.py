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
# 2. write the dual-objective loss yourself (state error + action error through the frozen victim)
#    and check it against the package's;
# 3. train a dynamics model $T(s, a) \to s'$ with either objective, with the paper's training recipe
#    and with a modern one;
# 4. read the paper's error table beside ours, with the metrics named correctly (L2 vs MSE);
# 5. say, from the one-step errors alone, which recipe leaves the dual term something to fix (the
#    defended result it predicts is measured in notebook 04).
#
# **Prerequisites.** Notebooks 00-01; supervised regression with an MLP; PyTorch autograd.
#
# **Run time:** about 20 s on a 2-core CPU (measured).
#
# (`RTS_FULL=1` trains on 50K transitions for 20 epochs, as the shipped defenders were; longer.)
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../docs/glossary.md).

# %%
from rts_tutorial.course import FULL_LENGTH, setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course.notation import notation_table

display(Markdown(notation_table(["$s_t$", "$x_t$", "$p_t$", "$a_t$", "$T$", "$\\pi$", "$\\lambda$", "$h$"])))

# %% [markdown]
# ## 1. Clean data
#
# The defender rolls the (possibly poisoned) victim in a **clean** environment before deployment and
# records transitions $(s_t, a_t, s_{t+1})$. The paper adds Gaussian noise to the action with
# probability 0.01 "to maintain exploration"; we do the same. Its code also overwrote the state after
# `reset` with the terminal state, giving one wrong transition per episode; here each episode starts
# from what `reset` returned.
# %%
from rts_tutorial.course import collect_transitions, load_victim
from rts_tutorial.course.capstone import STUDENT_EPOCHS, STUDENT_TRANSITIONS

late, _ = load_victim("late")
N = 50_000 if FULL_LENGTH else STUDENT_TRANSITIONS   # the small run (notebook 12 trains the same when 02 has not run)
data = collect_transitions(late, N, noise_prob=0.01, noise_std=0.1, seed=SEED)
train, held_out = data.split_by_episode(held_out=0.2, seed=SEED)
print(f"{len(data)} transitions in {len(np.unique(data.episode))} episodes; "
      f"train {len(train)}, held out {len(held_out)} (whole episodes)")

# %% [markdown]
# Episode boundaries: inside an episode each transition starts where the previous ended; each episode starts at its `reset` state; no episode is in both splits.

# %%
same_ep = data.episode[1:] == data.episode[:-1]

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.array_equal(data.s[1:][same_ep], data.s2[:-1][same_ep])

# %%
starts = np.flatnonzero(np.r_[True, ~same_ep])

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert np.array_equal(data.s[starts], data.initial_states[: len(starts)])
assert set(train.episode).isdisjoint(held_out.episode)

# %% [markdown]
# ## 2. Two objectives
#
# The paper trains the **single-objective** model $T^s$ to predict the next state,
#
# $$T^s = \arg\min_{T(\cdot;\theta)} \big\lVert s_t - T(s_{t-1}, a_{t-1}; \theta) \big\rVert_2 ,$$
#
# and the **dual-objective** model $T^d$ to also make the victim act, on the predicted state, as it
# acts on the real one (the paper writes $T^d$ for both; we keep $s$ for single, $d$ for dual):
#
# $$T^d = \arg\min_{T(\cdot;\theta)} \big\lVert s_t - T(s_{t-1}, a_{t-1}; \theta) \big\rVert_2
#   + \big\lVert a_t - \pi\big(T(s_{t-1}, a_{t-1}; \theta)\big) \big\rVert_2 .$$
#
# Its code, and this package (`rts_tutorial.defence.dynamics.dual_loss`), use the per-dimension mean
# squared error of both terms, with a weight $\lambda$ (paper: 1) on the second, and $a_t = \pi(s_t)$,
# the victim's noise-free action on the real next state. Written for one batch of transitions
# $(s, a, s')$:
#
# $$\mathcal L_\text{dual} = \underbrace{\mathrm{MSE}\big(T(s, a),\, s'\big)}_\text{state term}
#   + \lambda\, \underbrace{\mathrm{MSE}\big(\pi(T(s, a)),\, \pi(s')\big)}_\text{action term},
# \qquad \mathcal L_\text{single} = \text{the state term alone}.$$
#
# $\pi$ is the victim's actor, frozen (its weights never change) but differentiated *through*: the
# gradient of the action term flows back through $\pi$ into $T$.
#
# ### Implement it yourself
#
# Fill in `my_dual_loss` below: `model(s, a)` returns $T(s, a)$ for a batch, `policy(x)` returns
# $\pi(x)$ as a differentiable tensor. Return the total loss as a scalar tensor. Think about which of
# the two calls to `policy` needs a gradient.

# %%
import torch  # noqa: F401  (for your implementation below)


def my_dual_loss(model, policy, s, a, s2, lam):
    """The dual-objective loss on one batch: state MSE + lam * action MSE (see the formula above)."""
    # your code here: about 4 lines
    raise NotImplementedError


# %% [markdown]
# The check calls your function on fixed inputs (a random model and batch, $\lambda \in \{0, 0.5, 1, 4\}$)
# and compares its value **and its gradient** with the package's loss. Until you fill it in, it says
# so and what to do; a wrong loss fails with a hint.

# %%
from rts_tutorial.course.dual_loss_check import check_dual_loss

result = check_dual_loss(my_dual_loss, late)
print(result)

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert result.passed or not result.implemented, result.message

# %% [markdown]
# ## 3. Two recipes, four models
#
# Two **training recipes** (`rts_tutorial.config.RECIPES`), each used for both objectives, with the
# same data, batch size and epochs and one Adam optimiser for the whole run (the paper's code
# re-created the dual model's every epoch):
#
# - **paper**: the paper's code: raw inputs, the absolute next state as output, Adam lr 2e-4 with weight decay 0.01;
# - **modern**: standardised inputs, the state *change* $s' - s$ as output, Adam lr 1e-3, no weight decay.
#
# The four models below are trained live on this notebook's small data set (about 12,000 training
# transitions, the episodes not held out; 8 epochs) to show the mechanics; the findings come from the shipped defenders
# (50,000 transitions, 20 epochs, 5 model seeds each) in sections 4-5.

# %%
from rts_tutorial.course import RECIPES, dynamics_recipe, model_errors, train_dynamics

print({r: RECIPES[r] for r in ("paper", "modern")})
EPOCHS = 20 if FULL_LENGTH else STUDENT_EPOCHS
models, histories = {}, {}
for recipe in ("paper", "modern"):
    for objective in ("single", "dual"):
        models[recipe, objective], histories[recipe, objective] = train_dynamics(
            train, dynamics_recipe(recipe, objective=objective, epochs=EPOCHS, seed=SEED), late)
errors = {k: model_errors(m, late, held_out) for k, m in models.items()}
print(f"{'recipe':7s} {'objective':9s} {'state L2':>9s} {'action L2':>10s}   (held-out episodes)")
for (recipe, objective), e in errors.items():
    print(f"{recipe:7s} {objective:9s} {e['state_l2']:9.3f} {e['action_l2']:10.3f}")

# %% [markdown]
# In this small run, as in the shipped models below, the modern recipe's single model has the lower
# state error, and for both recipes the dual model's predicted states are further from the truth than
# the single model's: the action term pulls the prediction away from $s'$. Here both recipes' dual
# models also get a lower action error back. Section 4 finds that the *shipped* modern dual models
# get none back; how accurate the models are reconciles the two.

# %%
for r in ("paper", "modern"):
    assert errors[r, "dual"]["state_l2"] > errors[r, "single"]["state_l2"]   # live: direction
    assert FULL_LENGTH or errors[r, "dual"]["action_l2"] < errors[r, "single"]["action_l2"]   # live: direction

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert errors["modern", "single"]["state_l2"] < errors["paper", "single"]["state_l2"]   # live: direction

# %% [markdown]
# **How large is the action term inside the dual loss?** With $\lambda = 1$, is it a small
# correction to the state term, or does it pull as hard? **Measurement:** the two terms of the last
# training epoch (per-dimension MSEs), as training recorded them: for the live models above, and for
# every one of the 20 shipped dual-objective defenders (2 recipes x 2 agents x 5 seeds; their
# manifests keep the history).

# %%
from rts_tutorial.course import load_defender_manifest

for r in ("paper", "modern"):
    h = histories[r, "dual"][-1]
    print(f"live    {r:6s} dual, last epoch: state term {h['state_mse']:.4f}, action term {h['action_mse']:.4f}")
last = {(r, a, k): load_defender_manifest(a, "dual", k, recipe=r)["history"][-1]
        for r in ("paper", "modern") for a in ("late", "early") for k in range(5)}
ratio = {key: h["action_mse"] / h["state_mse"] for key, h in last.items()}
for r in ("paper", "modern"):
    v = [x for (rr, _, _), x in ratio.items() if rr == r]
    print(f"shipped {r:6s} dual (10 defenders): action term / state term from {min(v):.2f} to {max(v):.2f}")
m0 = load_defender_manifest("late", "dual", 0, recipe="paper")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert FULL_LENGTH or (len(train) + len(held_out), EPOCHS) == (15_000, 8)  # the live models: 15,000 transitions, 8 epochs
assert (m0["data"]["n_transitions"], m0["config"]["epochs"], m0["calibration_transitions"]) == (50_000, 20, 100_000)   # shipped: data/defenders/paper/late_dual_s0.json
assert all(histories[r, "dual"][-1]["action_mse"] > histories[r, "dual"][-1]["state_mse"] for r in ("paper", "modern"))   # live: direction
assert min(ratio.values()) > 1 and (round(min(ratio.values()), 1), round(max(ratio.values()), 1)) == (1.3, 2.7)   # shipped: data/defenders/paper/late_dual_s0.json (and the other 19 dual manifests)

# %% [markdown]
# At $\lambda = 1$ the action term's **value** is the larger of the two at the end of training, in
# the live models and in all 20 shipped dual defenders (there 1.3 to 2.7 times the state term): it
# is not a small correction to the loss. That is about the terms' sizes, not how hard each moves the
# model: the parameters move along each term's *gradient*, and a term can be large where it is flat.
# What the values do say is that training found no prediction both close to $s'$ and acted on like
# $s'$: it settled on a compromise, whose price section 3 measured (the dual model's higher state
# error). Exercise 2 sweeps $\lambda$.
#
# ## 4. The paper's table beside ours
#
# Our metrics, on held-out clean transitions: **state L2** = mean over transitions of
# $\lVert T(s,a) - s' \rVert_2$; **state MSE** = mean squared error per observation dimension;
# **action L2 / MSE** likewise for $\pi(T(s,a))$ vs $\pi(s')$. The paper calls its numbers "L2
# distance"; its code computed a per-dimension MSE over the first 20 steps of one episode, so only
# the *direction* of its differences should carry over, not the values. Ours are the shipped
# defenders' (mean ± std over the 5 model seeds), from the full run's `summary.json`:

# %%
from rts_tutorial.course import PAPER_MODEL_ERROR, load_results, model_error_table

s = load_results()["summary"]
display(Markdown(model_error_table(s)))
print("paper's table:", PAPER_MODEL_ERROR)


# %% [markdown]
# **Question.** Does the dual model trade state error for action error, as the paper's table says
# (larger state error, smaller action error), and with which recipe? **Measurement:** the shipped
# models' held-out errors, per agent and recipe:

# %%
def shipped(recipe, agent, obj, metric):
    return s["recipes"][recipe]["agents"][agent]["model_error"][obj][metric]

for agent in ("late", "early"):
    for recipe in ("paper", "modern"):
        st = {o: shipped(recipe, agent, o, "state_l2")["mean"] for o in ("single", "dual")}
        ac = {o: shipped(recipe, agent, o, "action_l2")["mean"] for o in ("single", "dual")}
        print(f"{agent:5s} {recipe:6s}: state L2 single {st['single']:.2f} -> dual {st['dual']:.2f};"
              f"  action L2 single {ac['single']:.2f} -> dual {ac['dual']:.2f}")
        assert st["dual"] > st["single"]  # shipped: data/results/summary.json (the dual model's states are further from the truth, both recipes)
        if recipe == "paper":
            assert ac["dual"] < 0.8 * ac["single"]  # shipped: data/results/summary.json (... and buy a clearly lower action error)
        else:
            assert ac["dual"] >= ac["single"]  # shipped: data/results/summary.json (... and buy no lower action error at all)
removed = {a: 1 - shipped("paper", a, "dual", "action_l2")["mean"] / shipped("paper", a, "single", "action_l2")["mean"] for a in ("early", "late")}
accuracy = {a: shipped("paper", a, "single", "state_l2")["mean"] / shipped("modern", a, "single", "state_l2")["mean"] for a in ("early", "late")}
print("paper recipe: share of the action error the dual term removes", {a: f"{100 * v:.0f}%" for a, v in removed.items()})
print("single-objective state L2, paper recipe / modern recipe:", {a: round(v, 1) for a, v in accuracy.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(0.2 < v < 0.4 for v in removed.values()) and all(v > 2.5 for v in accuracy.values())   # shipped: data/results/summary.json
assert {a: round(100 * v) for a, v in removed.items()} == {"early": 22, "late": 34}   # shipped: data/results/summary.json
assert {a: round(v, 1) for a, v in accuracy.items()} == {"early": 2.9, "late": 4.1}   # shipped: data/results/summary.json
assert [round(shipped("modern", "late", o, "state_l2")["mean"], 2) for o in ("single", "dual")] == [0.22, 0.34]   # shipped: data/results/summary.json
assert [round(shipped("modern", a, "single", "action_l2")["mean"], 2) for a in ("early", "late")] == [0.19, 0.18]   # shipped: data/results/summary.json

# %%
verdicts = {c["agent"]: {r: o["verdict"] for r, o in c["ours"].items()} for c in s["claims"] if c["id"] == "dual_trades_state_for_action_error"}
print("claim 'dual: larger state error, smaller action error':", verdicts)
live_vs_shipped = {m: errors["modern", "single"][m] / shipped("modern", "late", "single", m)["mean"] for m in ("state_l2", "action_l2")}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(v["paper"] == "reproduces" for v in verdicts.values())   # shipped: data/results/summary.json

# %%
print("live modern single model / shipped (late):", {m: round(v, 1) for m, v in live_vs_shipped.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert FULL_LENGTH or min(live_vs_shipped.values()) > 1.5   # live: direction (both ratios measured 1.8 to 2.1 over 3 BLAS kernels)

# %% [markdown]
# **Explanation.** With the paper's recipe the trade reproduces on both agents: the dual model's
# states are further from the truth, and the victim's action on them is closer to its action on the
# true state (the dual term removes 22% of the action error on `early`, 34% on `late`). With the
# modern recipe the shipped dual model still pays in state error (`late`: 0.22 → 0.34) but gets no
# lower action error back. The dual term can only remove action error the state term left behind: the
# modern single model's state error is 2.9 (`early`) to 4.1 (`late`) times smaller than the paper
# recipe's, and its action error (0.18-0.19) is already small.
#
# **And the live modern models of section 3, whose dual model did get some action error back?**
# Trained on a quarter of the data for under half the epochs, they are about twice as inaccurate
# (the ratios printed): more action error was left behind, and the dual term removed some of it (one
# seed of a small model: an illustration, not a finding).
#
# ## 5. Looking ahead: when would the dual term matter?
#
# **Question.** The paper's headline is about a *defended* agent under the *two-step* attack (the
# single-objective defender collapses, the dual one keeps about 95% of the clean return); that result
# waits for notebook 04 (section 3). Where is there already something for the dual term to fix?
# **Measurement:** the shipped single models' one-step errors (section 4), paper recipe against
# modern, on `late`.
#
# **Explanation.** A defender that replaces an observation hands the agent its prediction
# $p_t = T(x_{t-1}, a_{t-1})$; under a two-step attack the next prediction starts from it, open loop:
# $p_{t+1} = T(p_t, \pi(p_t))$. The one-step error enters twice: through the wrong state, and
# through the action chosen on it. The paper recipe's single model is off by 0.91 in state and 1.26
# in action on one step (over a third of the diagonal of the action box $[-1, 1]^3$), and its dual
# model removes 34% of that action error. The modern recipe's single model is about 4 times more
# accurate in state and 7 times in action: little for the action term to rescue. **Prediction, to
# check in notebook 04:** the action term should matter with the paper's recipe, hardly with the
# modern one.

# %%
late_single = {r: (shipped(r, "late", "single", "state_l2")["mean"], shipped(r, "late", "single", "action_l2")["mean"]) for r in ("paper", "modern")}
print(f"late, single model, paper / modern recipe: state L2 x{late_single['paper'][0] / late_single['modern'][0]:.1f}, "
      f"action L2 x{late_single['paper'][1] / late_single['modern'][1]:.1f}")
diagonal = float(np.linalg.norm(np.asarray(late.high) - np.asarray(late.low)))
print(f"paper recipe's single-model action error on late / the action box's diagonal: {late_single['paper'][1] / diagonal:.2f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert (round(late_single["paper"][0], 2), round(late_single["paper"][1], 2)) == (0.91, 1.26)   # shipped: data/results/summary.json
assert round(late_single["paper"][0] / late_single["modern"][0]) == 4 and round(late_single["paper"][1] / late_single["modern"][1]) == 7   # shipped: data/results/summary.json
assert round(removed["late"], 2) == 0.34 and late_single["paper"][1] > diagonal / 3   # shipped: data/results/summary.json

# %% [markdown]
# **Which of the four factors makes the paper recipe's model inaccurate?** The two recipes differ in
# four factors at once (section 3). `python -m rts_tutorial ablate --studies factorial` trains all
# 16 combinations of the four, both objectives, 3 model seeds each, on two victims (`late` and
# `poisoned_s2`, each on its own clean data as the shipped defenders, 50,000 transitions and 20
# epochs; `poisoned_s2` is the second of the pool's independently poisoned training runs, deep dive
# 07). **Measurement:** how much each factor's modern level multiplies the single model's
# held-out errors: the geometric mean of the error at the modern level over the geometric mean at the
# paper level, over the 8 combinations of the other three factors, both victims and the 3 model seeds
# (`data/factorial/factorial.json`; the CI resamples the model seeds, so it says how well these
# victims' ratios are pinned down, not what another victim would show):

# %%
from rts_tutorial.course import error_effects_table, load_factorial

factorial = load_factorial()
display(Markdown(error_effects_table(factorial)))
ratio = {e: {f: round(v["ratio"], 2) for f, v in d.items()} for e, d in factorial["error_effects"].items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ratio["state_l2"] == {"normalize": 0.82, "predict_delta": 0.86, "lr": 0.85, "weight_decay": 0.46}   # shipped: data/factorial/factorial.json
assert ratio["action_l2"] == {"normalize": 0.83, "predict_delta": 0.51, "lr": 0.86, "weight_decay": 0.40}   # shipped: data/factorial/factorial.json
assert all(v["ci95"][1] < 1 for d in factorial["error_effects"].values() for v in d.values())   # shipped: data/factorial/factorial.json

# %% [markdown]
# Every modern level makes the model more accurate, but one factor does most of it: **dropping the
# weight decay** (0.01 to 0) more than halves both errors (state x0.46, action x0.40); predicting the
# state change halves the action error (x0.51) and takes 14% off the state error (x0.86);
# standardising the inputs and the larger learning rate each take 14-18% off both. Weight decay in
# `torch.optim.Adam` is an L2 penalty on every weight, added to the gradient; at 0.01 it keeps the
# weights of this network small enough to cost accuracy (a reading of the numbers: the factorial
# measures *that* it costs, not why). **Prediction, with section 4's rule** (the dual term can only
# remove action error the state term left behind): the factor that should decide whether the dual
# term pays under the two-step attack is the weight decay. Deep dive 09 (section 2) checks it on the
# same models.

# %% [markdown]
# ## 6. Error distributions and the threshold
#
# Per-transition squared state error $\lVert T(s,a) - s'\rVert^2$ on held-out data (what the
# detector compares with $h$), for the four live models. The vertical lines: the **default operating
# point** of the shipped `late` dual defenders of each recipe (a threshold calibrated on 100,000
# separate clean transitions for a per-step false-positive rate of $10^{-4}$; mean over the 5 seeds)
# and the paper's fixed threshold, 110.

# %%
from rts_tutorial.course import one_step_sq_errors, paper_trigger
from rts_tutorial.course.plots import plot_error_distributions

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

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert op["rule"] == "fpr=0.0001" and op["paper"] == 110   # shipped: data/results/summary.json
assert default_h["modern"] < default_h["paper"] < op["paper"]   # shipped: data/results/summary.json
assert max(all_default) < op["paper"]   # shipped: data/results/summary.json
assert trig_sq.min() > 100 * op["paper"]   # live: direction (measured about 38,000 over 3 BLAS kernels)

# %% [markdown]
# The less accurate paper-recipe models have larger errors, so the same false-positive rate gives
# them a higher threshold; every calibrated threshold (9.2 to 49.4) is below the paper's 110. A
# rate of $10^{-4}$ cannot be calibrated on the few thousand held-out transitions of this notebook
# (it would be at most one of them), hence the separate 100,000. Against the paper's trigger any of these
# thresholds works: a triggered observation is tens of thousands of squared units from the truth
# (the minimum printed above), so from any prediction. Where the threshold matters
# (false alarms, compounding, triggers that stay in range) is notebooks 03 and 04.

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert round(min(all_default), 1) == 9.2 and round(max(all_default), 1) == 49.4   # shipped: data/results/summary.json
assert len(held_out) * 1e-4 <= 1 and trig_sq.min() > 10_000   # live: direction

# %% [markdown]
# **For the capstone (notebook 12).** The next cell saves your modern dual-objective model into
# `notebooks/my_work/` (git ignores it), where notebook 12 plugs it into your RTS wrapper. A model saved
# earlier is kept (so re-running this notebook, or the tests, never replaces yours silently): after
# changing this notebook, pass `overwrite=True` to save the new one.

# %%
from rts_tutorial.course.capstone import save_student_model

print(save_student_model(models["modern", "dual"]))

# %% [markdown]
# ## Summary
#
# - Clean data come from the victim itself, with a little action noise; episodes are split whole.
# - The dual loss adds $\lambda\,\mathrm{MSE}(\pi(T(s,a)), \pi(s'))$, differentiated through the
#   frozen victim; at $\lambda = 1$ its value is the larger of the two terms at the end of training.
# - The dual objective always costs state accuracy. It buys a lower action error only **when the
#   model is inaccurate** (shipped paper-recipe models: 22-34% removed), not for the shipped
#   modern-recipe models, whose action error is already small.
# - One-step errors compound over a defender's open-loop steps, and the action term can only matter
#   where they are large: the paper recipe's single model is about 4 times less accurate in state and 7
#   times in action than the modern one's (notebook 04 measures the consequence).
# - Of the four factors the recipes differ in, the paper's weight decay of 0.01 costs the most
#   accuracy (without it both errors more than halve; the recipe factorial, section 5).
# - The paper's "L2" numbers are per-dimension MSEs; ours are named and defined.
#
# ## Exercises
#
# 1. **Implement the dual loss** (section 2), until the check passes. Then answer: which of the two
#    calls to `policy` must be differentiable, and what would training do if you detached
#    $T(s, a)$ before passing it to $\pi$?
# 2. **Sweep $\lambda$, after predicting.** Before running anything, write down your predictions:
#    where does $\lambda = 0$ land compared with the single-objective model? As $\lambda$ grows,
#    does the action error keep falling, and what happens to the state error? Then train dual models
#    with $\lambda \in \{0, 0.1, 1, 10\}$ for both recipes (6,000 transitions, 4 epochs is enough),
#    and plot state L2 against action L2 on held-out data. Where does the curve flatten, and where
#    does the paper's $\lambda = 1$ sit on it?
# 3. **Which data should the defender train on?** RTS uses $T$ on the step after a recovery, when
#    the action sent to the environment was chosen on a slightly wrong state. Would a model trained
#    on noisier actions (`noise_prob=0.2`) predict such steps better? Train single models (modern
#    recipe) on 6,000 transitions collected with `noise_prob=0.0` and with `0.2`, for three model
#    seeds, and test each on held-out data collected with noise and without. Is each difference
#    larger than the difference between model seeds trained on the same data? What does that say about the shipped
#    choice, `noise_prob=0.01`?
#
# ## Check your understanding
#
# 1. Why is the victim $\pi$ frozen in the dual loss, yet differentiated through?
# 2. The dual model has the *larger* state error. How can it still be the better defender?
# 3. Why does the modern recipe make the dual term unnecessary on `late`, and what would you expect
#    from a modern-recipe model trained on far less data?
# 4. Why are the detection thresholds calibrated on 100,000 separate clean transitions, not on this
#    notebook's held-out episodes or on attacked episodes?
# 5. The paper reports "L2 distance" for its model errors. What did its code compute, and what
#    can you compare with our numbers?
#
# Solutions and answers: `solutions/02_solutions.ipynb`.
#
# ## Further reading
#
# - Lin et al. 2017, "Detecting Adversarial Attacks on Neural Network Policies with Visual
#   Foresight" (arXiv:1710.00814): the same predict-compare-replace idea with a learned dynamics
#   model, on Atari, before RTS.
# - Xiong et al. 2022, "Defending Observation Attacks in Deep Reinforcement Learning via Detection
#   and Denoising" (ECML PKDD 2022): detect-and-denoise on MuJoCo, a learned alternative to
#   replacing the observation by a one-step prediction.
# - Zhang et al. 2020, "Robust Deep Reinforcement Learning against Adversarial Perturbations on
#   State Observations" (NeurIPS 2020): the SA-MDP and its total-variation bound, the motivation of
#   the dual objective (notebook 05).
# - Bharti et al. 2022, "Provable Defense against Backdoor Policies in Reinforcement Learning"
#   (NeurIPS 2022): a defence against backdoor policies that came before RTS, so RTS is at most the
#   first *dynamics-model* defence against backdoor triggers.

# %% [markdown]
# **Next:** [03 · The single-step attack](03_single_step_attack.ipynb).
