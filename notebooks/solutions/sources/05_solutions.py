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
# # Solutions to notebook 05
#
# Executed solutions to the two exercises of `05_tv_distance_bound`, each with what it shows, and
# the answers to its "Check your understanding" questions.
#
# **Prerequisites.** Notebook 05.
#
# **Run time:** about 20 s on a 2-core CPU (measured).
#
# **Words.** Each term (recipe, objective, recovery rule, lock-out, operating point, ...) means one
# thing, defined in the [glossary](../../docs/glossary.md).

# %%
from rts_tutorial.course import setup

SEED = setup(0)
import numpy as np
from scipy.special import erfinv

from rts_tutorial.course import load_victim
from rts_tutorial.course.value_bound import (
    CONDITIONS,
    record_conditions,
    sa_mdp_alpha,
    triggered_action_distance,
    triggered_tv,
    value_range,
)

SIGMA, N = 0.1, 24
late, _ = load_victim("late")
defended = {k: v for k, v in CONDITIONS.items() if k != "attacked"}
eps = record_conditions("late", "single", N, seed=SEED, operating_point="paper", conditions=defended)
tv = {k: np.concatenate(triggered_tv(late, v, SIGMA)) for k, v in eps.items()}          # every recovered step
dist = {k: np.concatenate(triggered_action_distance(late, v)) for k, v in eps.items()}

# %% [markdown]
# ## Exercise 1. When would the bound say something?
#
# The bound binds when $\alpha\, D_{TV} < 2\max|R|/(1-\gamma)$, i.e.
#
# $$D_{TV} < D^\star = \frac{2\max|R|/(1-\gamma)}{2\,[1 + \gamma/(1-\gamma)^2]\max|R|}
#   = \frac{1-\gamma}{(1-\gamma)^2 + \gamma},$$
#
# and $\max|R|$ cancels. Inverting $D_{TV} = \operatorname{erf}(\Delta / 2\sqrt 2)$ gives the action
# deviation $\sigma\Delta^\star = 2\sqrt 2\,\sigma\operatorname{erfinv}(D^\star)$.

# %%
def tv_star(gamma, r_max=1.0):
    return value_range(r_max, gamma) / sa_mdp_alpha(r_max, gamma)

def action_star(gamma):
    return 2 * np.sqrt(2) * SIGMA * erfinv(tv_star(gamma))

for gamma in (0.99, 0.9):
    share = {k: float((v < tv_star(gamma)).mean()) for k, v in tv.items()}
    print(f"gamma {gamma}: TV* = {tv_star(gamma):.4f} (reward scale 1 or 6.5: {tv_star(gamma, 6.5):.4f}); "
          f"action deviation* = {action_star(gamma):.4f}")
    print("   share of recovered steps below it:", {k: f"{100 * v:.0f}%" for k, v in share.items()})

# %%
# TV* and the action deviation are formulas (printed above); the asserts test the answers about the live data
share99 = {k: float((v < tv_star(0.99)).mean()) for k, v in tv.items()}
share90 = {k: float((v < tv_star(0.9)).mean()) for k, v in tv.items()}

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert all(v < 0.2 for v in share99.values())                  # live: tolerance (largest share 14% on one CPU, under 20% on another)
assert min(share99["modern single"], share99["modern dual"]) > max(share99["paper single"], share99["paper dual"])  # live: direction
assert all(v.max() > 0.99 for v in tv.values())                # live: direction (steps far above it: no binding at 0.99)
assert all(share90[k] > share99[k] for k in tv) and all(v < 0.5 for v in share90.values())   # live: tolerance (largest share 32% on one CPU)
assert all(v.max() > tv_star(0.9) for v in tv.values())        # live: direction (the max TV exceeds TV*: vacuous at 0.9 too)

# %% [markdown]
# **What it shows.** At $\gamma = 0.99$ the bound says something only if the TV is below
# $D^\star \approx 0.0101$ on *every* state, whatever the reward scale: an action within 0.0025 of
# the real one, at $\sigma = 0.1$. Fewer than one recovered step in five meets it in any condition
# (more with the modern recipe than with the paper's), and every condition has steps at TV near 1:
# the bound cannot bind. At $\gamma = 0.9$, $D^\star \approx 0.11$, ten times looser: more
# recovered steps meet it, still a minority in every condition, and since the bound takes the
# *maximum* TV, which is near 1 everywhere, it stays vacuous at $\gamma = 0.9$ too.
#
# **Interpretation.** $D^\star \approx 1 - \gamma$ for $\gamma$ near 1: the bound asks for a per-step
# TV of the order of one over the effective horizon $1/(1-\gamma)$. At $\gamma = 0.99$ that asks for
# a recovery so exact that the agent's action moves by less than a fortieth of $\sigma$, on every
# step: no learned model of Hopper comes near it. The bound is a design principle, not a
# certificate.
#
# ## Exercise 2. Why does the TV hide the dual model's improvement?

# %%
ratio_dist = dist["paper dual"].mean() / dist["paper single"].mean()
ratio_tv = tv["paper dual"].mean() / tv["paper single"].mean()
saturated = {k: float((v > 0.99).mean()) for k, v in tv.items()}
print(f"paper recipe, recovered steps: action distance single {dist['paper single'].mean():.2f} -> dual "
      f"{dist['paper dual'].mean():.2f} (x{ratio_dist:.2f}); TV {tv['paper single'].mean():.2f} -> "
      f"{tv['paper dual'].mean():.2f} (x{ratio_tv:.2f})")
print("share of recovered steps with TV > 0.99:", {k: f"{100 * v:.0f}%" for k, v in saturated.items()})

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert ratio_dist < 0.7 and ratio_tv > 0.8                      # live: tolerance (x0.55 and x0.89 on one CPU, x0.53 and x0.89 on another)
assert saturated["paper single"] > saturated["paper dual"] > max(saturated["modern single"], saturated["modern dual"])  # live: direction
assert saturated["paper single"] > 0.6 and saturated["paper dual"] > 0.3   # live: tolerance (76% and 52% on one CPU, over 70% and 40% on another)

# %% [markdown]
# **What it shows.** With the paper recipe the dual defender roughly halves the action distance on
# recovered steps (the factor printed above), but the mean TV falls only by about a tenth. Most of
# the single defender's recovered steps, and a large share of the dual's, sit above TV 0.99 (the
# shares printed above; they move by a few points from one CPU to another), against few of the
# modern defenders'.
#
# **Interpretation.** With $\sigma = 0.1$ the TV is saturated from about half an action unit on
# (section 2 of notebook 05): an action well over one unit away and one about half as far are both
# "completely different distributions", so most of the dual model's improvement happens where the
# TV cannot see it. The
# return does see it (notebook 05, section 3). For reporting a defence, the action distance (or the return itself) is the more informative
# number; the TV is only meaningful for small deviations, and its value depends on a $\sigma$ that
# the deterministic policy does not have.

# %% tags=["check", "remove-cell"] jupyter={"source_hidden": true}
assert dist["paper single"].mean() > 1 and dist["paper dual"].mean() > 0.5   # live: tolerance (1.34 and 0.73 on one CPU, 1.4 and 0.7 on another)
assert all(0.3 < tv[f"modern {o}"].mean() < 0.5 for o in ("single", "dual"))  # live: tolerance (0.36-0.40 in 2 runs on one CPU; answer 4: "near 0.4")

# %% [markdown]
# ## Check your understanding: answers
#
# 1. **Why the action distribution.** The value of a policy depends on the observation only through
#    the action it causes: two observations that give the same action distribution give the same
#    future. The TV distance between the two action distributions bounds how differently the two can
#    behave. For a deterministic DDPG policy we must *assume* a distribution: here the Gaussian of
#    its exploration noise, $\mathcal N(\pi(s), \sigma^2 I)$, and the numbers depend on that $\sigma$.
# 2. **Why one state decides it.** The bound is proved for the worst state, because an attacker (or
#    an unlucky trajectory) can steer the agent there; the right-hand side is $\alpha$ times the
#    *maximum* TV, so one badly recovered state sets it, however good the others are.
# 3. **What it still tells a designer.** Protect the *action*, not the state: a recovery is judged by
#    $\pi(x_t)$ against $\pi(s_t)$ (the dual objective's term). Every recovered step counts, the worst
#    one most (the second step of a burst). And at long horizons ($\gamma$ near 1) per-step errors
#    are amplified, so guarantees need near-exact recoveries (Exercise 1).
# 4. **Mean TV and return.** The TV is an average over one step in 20, capped at 1; the return also
#    depends on whether the policy recovers on the clean steps that follow, and on compounding when
#    errors repeat. The modern defenders keep the whole return at a mean TV near 0.4; an undefended
#    agent can lose much or little at a TV near 1, depending on when the trigger catches it.
