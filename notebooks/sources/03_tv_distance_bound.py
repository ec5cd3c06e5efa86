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
# # 03 · The total-variation bound: action deviation and lost value
#
# **Learning goals.** After this notebook you can
# 1. state the bound the paper builds on: $\max_s |V_\pi(s) - V_{\pi \circ \beta}(s)| \le \alpha \max_s D_{TV}(\pi(\cdot|s), \pi(\cdot|\beta(s)))$;
# 2. compute the TV distance between two Gaussian policies in closed form, and check it by Monte Carlo;
# 3. measure it on triggered, single-recovered and dual-recovered states, against the return lost;
# 4. say what the bound promises and what it does not.
#
# **Prerequisites.** Notebooks 00-02; probability distributions, the value function.
#
# **Expected run time:** about 1.5 minutes on a 2-core laptop.

# %%
from rts_tutorial.course import setup

SEED = setup(0)

import matplotlib.pyplot as plt
import numpy as np

# %% [markdown]
# ## 1. The bound
#
# The trigger stage is an observation attack: the attacker maps the true state $s$ to
# $\beta(s)$ and the agent acts with $\pi(\cdot|\beta(s))$. Zhang et al. (2020) bound the value
# lost by such an attack by the largest total-variation distance it causes between the action
# distributions, times a constant $\alpha$ that depends on the MDP (rewards, discount), not on $\pi$.
# RTS aims to make $\beta$ harmless: if the state the agent acts on makes the *action* nearly what
# it would be on the true state, the TV distance, hence the value bound, is small. This is the case
# for the dual objective: it trains $T$ so that $\pi(T(s, a)) \approx \pi(s')$.
#
# ## 2. A closed form for Gaussian policies
#
# DDPG's policy is deterministic; its exploration is Gaussian. Treat it as
# $\pi(\cdot|s) = \mathcal N(\mu(s), \sigma^2 I)$. For two Gaussians with the same isotropic
# covariance, with $\Delta = \lVert \mu_1 - \mu_2 \rVert / \sigma$,
#
# $$D_{TV} = 2\,\Phi(\Delta / 2) - 1 = \operatorname{erf}\!\big(\Delta / (2\sqrt 2)\big).$$
#
# (Only the direction $\mu_1 - \mu_2$ matters; along it the two densities cross half way.)
# %%
from rts_tutorial.defence.tv_bound import tv_gaussian, tv_monte_carlo

SIGMA = 0.1   # the exploration noise the victims were trained with
checks = [(np.zeros(3), np.array([0.1, 0.0, 0.0])), (np.zeros(3), np.array([0.1, -0.2, 0.1])), (np.zeros(3), -np.ones(3))]
for mu1, mu2 in checks:
    exact, mc = tv_gaussian(mu1, mu2, SIGMA), tv_monte_carlo(mu1, mu2, SIGMA, seed=SEED)
    print(f"||mu1-mu2|| = {np.linalg.norm(mu1 - mu2):.3f}: closed form {exact:.4f}, Monte Carlo {mc:.4f}")
    assert abs(exact - mc) < 0.01

# %%
d = np.linspace(0, 1, 200)
plt.figure(figsize=(5, 3))
plt.plot(d, [tv_gaussian([0.0], [x], SIGMA) for x in d])
plt.xlabel("||pi(s) - pi(s*)|| (action units)"); plt.ylabel("TV distance"); plt.title(f"sigma = {SIGMA}")
plt.show()

# %% [markdown]
# With $\sigma = 0.1$, an action moved by 0.5 (five sigmas) is already at TV 0.988: the TV distance
# saturates quickly, so it separates *small* deviations well and large ones not at all.

# %%
assert round(tv_gaussian([0.0], [0.5], SIGMA), 3) == 0.988

# %% [markdown]
# ## 3. TV on triggered and recovered states, against the return lost
#
# The `late` victim, single-step attack every 20 steps, 4 episodes per condition: undefended,
# single-objective RTS, dual-objective RTS. On each triggered step we compute
# $D_{TV}(\pi(\cdot|s), \pi(\cdot|x))$, where $s$ is the true state and $x$ what the agent acted on
# (the triggered observation, or the defender's recovery).

# %%
from rts_tutorial.defence.tv_bound import tv_along_trace
from rts_tutorial.experiments import record_episodes, run_episodes
from rts_tutorial.victim import load_victim

late, _ = load_victim("late")
clean_mean = np.mean([r.ret for r in run_episodes(late, 4, seed=SEED)])
tv, lost = {}, {}
for label, defender in (("attacked", "none"), ("single RTS", "single"), ("dual RTS", "dual")):
    eps = record_episodes("late", "single", defender, n=4, seed=SEED)
    tv[label] = [tv_along_trace(late, np.array(e.trace["clean_obs"])[np.array(e.trace["triggered"])],
                                np.array(e.trace["obs"])[np.array(e.trace["triggered"])], SIGMA) for e in eps]
    lost[label] = [clean_mean - e.ret for e in eps]
    print(f"{label:10s} mean TV on triggered steps {np.mean(np.concatenate(tv[label])):.3f}, "
          f"max TV {np.max(np.concatenate(tv[label])):.3f}, mean return lost {np.mean(lost[label]):.0f}")

# %%
plt.figure(figsize=(6, 3.5))
for label in tv:
    plt.scatter([t.mean() for t in tv[label]], lost[label], label=label, s=40)
plt.xlabel("mean TV distance on triggered steps (per episode)"); plt.ylabel("return lost vs clean mean")
plt.axhline(0, color="k", lw=0.5); plt.legend(); plt.show()

# %% [markdown]
# On triggered steps the undefended agent's action distribution is almost disjoint from the one it
# would have had (mean TV above 0.9); both defenders bring the mean TV far down.

# %%
mean_tv = {k: float(np.mean(np.concatenate(v))) for k, v in tv.items()}
assert mean_tv["attacked"] > 0.9
assert mean_tv["single RTS"] < mean_tv["attacked"] and mean_tv["dual RTS"] < mean_tv["attacked"]

# %% [markdown]
# ## 4. What the bound promises, and what it does not
#
# - It is a **worst-case** statement over states, with an unknown constant $\alpha$: it says a small
#   TV everywhere implies a small value loss; it does not predict the return lost in an episode.
# - It is about the **max** over states: one badly recovered state (e.g. the second of a two-step
#   burst, notebook 05) can dominate it.
# - It treats the attack as a fixed map $\beta$; a recovery that compounds over steps changes the
#   states visited, which the one-step TV above does not capture.
# - It is silent on **detection**: a trigger the defender does not flag reaches the agent unchanged.
#
# ## Summary
#
# - For Gaussian policies with equal covariance, $D_{TV} = \operatorname{erf}(\Delta / 2\sqrt 2)$.
# - The paper's trigger moves the action by many sigmas (TV near 1); RTS recoveries bring it down.
# - The bound motivates the dual objective; it is not a guarantee on returns.
#
# ## Exercises
#
# 1. **Sigma matters.** Recompute the mean TV of the three conditions with $\sigma = 0.05$ and
#    $\sigma = 0.3$. Does the ranking change?
# 2. **Anisotropic noise.** For $\mathcal N(\mu_1, \Sigma)$ vs $\mathcal N(\mu_2, \Sigma)$ the same formula holds
#    with the Mahalanobis distance. Check it by Monte Carlo for a diagonal $\Sigma$ of your choice.
#
# Solutions: `solutions/03_solutions.ipynb`.
