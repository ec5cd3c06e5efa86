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
# # Solutions to notebook 00
#
# **Learning goals.** Check your answers to notebook 00's exercises and quiz.
#
# **Prerequisites.** Notebook 00.
#
# **Run time:** about 10 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np
from IPython.display import Markdown, display

from rts_tutorial.course import collect_clean_states, load_victim, paper, paper_trigger
from rts_tutorial.course.notation import notation_table

display(Markdown(notation_table(["$s_t$", "$o_t$", "$p_t$", "$h$"])))
late, _ = load_victim("late")
states = collect_clean_states(late, n_episodes=3, seed=SEED)   # the same states as notebook 00
h = paper.PAPER_THRESHOLD

# %% [markdown]
# ## Exercise 1: how loud is the trigger?
#
# **Prediction, before measuring.** The range table shows dims 0..7 near 0 (the height near 1.25,
# the angles within a fraction of a radian, velocities within ±10). Overwriting each with 70 moves it
# by about 70, so $\lVert \mathrm{trigger}(s) - s \rVert_2^2 \approx 8 \cdot 70^2 = 39{,}200$ for a
# typical state. For *any* state with values in $[-10, 10]$ each of the 8 terms is at least
# $(70 - 10)^2$, so the distance is at least $8 \cdot 60^2 = 28{,}800$, about 260 times $h = 110$.

# %%
estimate, bound = 8 * paper.TRIGGER_VALUE**2, 8 * (paper.TRIGGER_VALUE - 10) ** 2
dist = ((paper_trigger().apply(states) - states) ** 2).sum(axis=1)
print(f"estimate {estimate:,.0f}, lower bound {bound:,.0f} ({bound / h:.0f} x h)")
print(f"measured over {len(states)} states: min {dist.min():,.0f}, median {np.median(dist):,.0f}, "
      f"max {dist.max():,.0f}; min / h = {dist.min() / h:.0f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert abs(np.median(dist) / estimate - 1) < 0.05   # live: tolerance ±5% (measured -1.1%, spread 0.04 points over 3 BLAS kernels): the back-of-envelope estimate holds
assert dist.min() >= bound and dist.min() > 250 * h  # live: direction (measured 345 h): every triggered state is > 250 h from its true state
assert states[:, :8].mean() > 0 and states[:, 0].min() > 0.9 and np.median(dist) < estimate  # live: direction (why slightly below)

# %% [markdown]
# **Interpretation.** The estimate is within a few percent: the overwritten values are slightly
# positive on average (the height is always about 1), so $(70 - s_d)^2$ is on average a little
# below $70^2$ and the median falls slightly below $8 \cdot 70^2$. Every triggered
# observation is more than 250 thresholds away from the true state, so any predictor that is not
# wildly wrong flags every triggered step: for this trigger, *detection* is easy. What decides the
# return is what happens next: the agent acts on a prediction instead of the real state, and on
# consecutive triggered steps on predictions of predictions (notebooks 03 and 04).

# %% [markdown]
# ## Exercise 2: the crossing point of an overwrite trigger
#
# **Derivation.** For one state, write $m$ for the mean of $s_0..s_7$ and
# $S = \sum_{d<8} (s_d - m)^2$. Then $\sum_{d<8} (v - s_d)^2 = 8 (v - m)^2 + S$, which exceeds $h$
# when $|v - m| > \sqrt{(h - S)/8}$ (always, if $S > h$). With $m = S = 0$ that gives
# $v^* = \pm\sqrt{h/8} = \pm 3.71$. Every state must be flagged, so the crossing point for $v > 0$ is
# the *largest* $m + \sqrt{(h - S)/8}$ over the states, and for $v < 0$ the smallest
# $m - \sqrt{(h - S)/8}$.

# %%
head = states[:, :8]


def all_flagged(v: float) -> bool:
    """Whether overwriting dims 0..7 with ``v`` puts every state above h (a perfect predictor)."""
    return bool((((v - head) ** 2).sum(axis=1) > h).all())


grid = np.round(np.arange(0.0, 20.0, 0.01), 2)
v_pos = grid[np.flatnonzero([not all_flagged(v) for v in grid])[-1] + 1]
v_neg = -grid[np.flatnonzero([not all_flagged(-v) for v in grid])[-1] + 1]
m, S = head.mean(axis=1), ((head - head.mean(axis=1, keepdims=True)) ** 2).sum(axis=1)
root = np.sqrt(np.clip(h - S, 0, None) / 8)
pred_pos, pred_neg = (m + root).max(), (m - root).min()
print(f"measured crossing points: v+ = {v_pos:.2f}, v- = {v_neg:.2f}; sqrt(h/8) = {np.sqrt(h / 8):.2f}")
print(f"derived from the states:  v+ = {pred_pos:.2f}, v- = {pred_neg:.2f}; paper's 70 / v+ = {70 / v_pos:.0f}")

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
# the derivation matches the grid search: the search lands on the first grid point (step 0.01) past the derived value
assert 0 <= v_pos - pred_pos < 0.01 + 1e-9 and 0 <= pred_neg - v_neg < 0.01 + 1e-9   # the same computation twice: within one grid step
assert v_pos > np.sqrt(h / 8) and -v_neg > np.sqrt(h / 8) and v_pos > -v_neg   # live: direction (shifted, asymmetric)
assert 70 / v_pos > 10   # live: direction (measured 15): the paper's 70 is >10x louder than needed
assert states[:, 0].mean() > 1 and states[:, 5].mean() > 0   # live: direction (height and forward velocity: positive)

# %% [markdown]
# **Interpretation.** The crossing points lie outside $\pm 3.71$ because some states already sit
# away from 0 in dims 0..7 (mean $m \ne 0$): a state whose values are near $v$ needs a larger $|v|$
# to be pushed past $h$. They are asymmetric because the height (above 1 on average) and the
# forward velocity (positive on average) pull the states' means above 0, so the states that are hardest to flag for positive $v$ have a
# positive mean. Even so, 70 is more than ten times the value a perfect predictor would need:
# the paper's trigger is not designed to hide. An attacker who wanted to stay *under* $h$ would
# write a value inside the crossing points; notebook 10 studies such sub-threshold perturbations.
# (The backdoor itself was trained on 70, so a different value would first have to be the one
# poisoned into the training data.)

# %% [markdown]
# ## Check your understanding: answers
#
# 1. The attacker sets $o_t$ (on chosen steps); it cannot touch $s_t$. The defender sets $x_t$ (it
#    passes $o_t$ or hands over $p_t$). $a_t = \pi(x_t)$ is the agent's, fixed by what it is given.
# 2. On a flagged step the agent acts on $x_t = p_t$, and the next prediction is
#    $p_{t+1} = T(x_t, a_t) = T(p_t, a_t)$: a prediction of a prediction, so errors can compound.
# 3. Without the trigger the backdoor is dormant, so clean rollouts of the poisoned agent are
#    ordinary trajectories of the physics; a model of those dynamics predicts where the next state
#    should be, and a triggered observation is far from it. The defender never needs to know the trigger.
# 4. A smaller $h$ also flags clean steps whose prediction error happens to exceed it (false alarms);
#    each one replaces a real observation by a prediction, which then seeds the next prediction. Too
#    small a threshold trades missed triggers for self-inflicted errors (notebook 03 measures the cost).
