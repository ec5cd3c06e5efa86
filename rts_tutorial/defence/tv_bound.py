"""The paper's bound: value loss <= alpha * max_s TV(pi(.|s), pi(.|s*)), for a Gaussian policy.

A DDPG policy is deterministic; to speak of a total-variation distance we treat it, as its
exploration does, as the Gaussian ``N(pi(s), sigma^2 I)``. For two Gaussians with the same
isotropic covariance the TV distance has a closed form (Delta = ||mu1 - mu2|| / sigma)::

    TV = 2 * Phi(Delta / 2) - 1 = erf(Delta / (2 * sqrt(2)))

It is 0 for equal actions and tends to 1 as the actions separate by many sigmas. Taught in
notebook 05.

>>> round(tv_gaussian([0.0, 0.0], [0.0, 0.0], 0.1), 6)
0.0
>>> round(tv_gaussian([0.0], [0.2], 0.1), 4)   # two sigmas apart
0.6827
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rts_tutorial.errors import bad_value

__all__ = ["tv_gaussian", "tv_gaussian_batch", "tv_monte_carlo", "tv_along_trace"]


def tv_gaussian(mu1: Sequence[float], mu2: Sequence[float], sigma: float) -> float:
    """Closed-form TV distance between ``N(mu1, sigma^2 I)`` and ``N(mu2, sigma^2 I)``."""
    if not sigma > 0:
        raise bad_value("sigma", sigma, "a standard deviation > 0")
    d = float(np.linalg.norm(np.asarray(mu1, dtype=float) - np.asarray(mu2, dtype=float)))
    return math.erf(d / (2.0 * math.sqrt(2.0) * sigma))


def tv_gaussian_batch(mu1: np.ndarray, mu2: np.ndarray, sigma: float) -> np.ndarray:
    """Row-wise :func:`tv_gaussian` for arrays ``(n, act_dim)``."""
    if not sigma > 0:
        raise bad_value("sigma", sigma, "a standard deviation > 0")
    d = np.linalg.norm(np.asarray(mu1, dtype=float) - np.asarray(mu2, dtype=float), axis=-1)
    return np.vectorize(math.erf)(d / (2.0 * math.sqrt(2.0) * sigma))


def tv_monte_carlo(mu1: Sequence[float], mu2: Sequence[float], sigma: float, n: int = 200_000, seed: int = 0) -> float:
    """Monte-Carlo estimate of the same TV distance: ``E_p[max(0, 1 - q/p)]`` (a check of the formula)."""
    rng = np.random.default_rng(seed)
    m1, m2 = np.asarray(mu1, dtype=float), np.asarray(mu2, dtype=float)
    x = m1 + sigma * rng.normal(size=(n, m1.size))
    log_ratio = (((x - m1) ** 2).sum(1) - ((x - m2) ** 2).sum(1)) / (2 * sigma**2)  # log q/p
    return float(np.mean(np.maximum(0.0, 1.0 - np.exp(log_ratio))))


def tv_along_trace(policy, clean_obs: np.ndarray, acted_obs: np.ndarray, sigma: float) -> np.ndarray:
    """TV between the policy on the true state and on what the agent acted on, per step."""
    return tv_gaussian_batch(policy.act(np.asarray(clean_obs)), policy.act(np.asarray(acted_obs)), sigma)
