"""Notebook 05's helpers: the constant of the total-variation value bound, and TV along recorded episodes.

The bound RTS builds on is Zhang et al. (2020), "Robust Deep Reinforcement Learning against
Adversarial Perturbations on State Observations" (NeurIPS 2020), Theorem 5: for a policy ``pi`` and
an observation attack ``nu``,

    max_s |V_pi(s) - V_{pi o nu}(s)| <= alpha * max_s D_TV(pi(.|s), pi(.|nu(s))),
    alpha = 2 * (1 + gamma / (1 - gamma)**2) * max_{(s, a, s')} |R(s, a, s')|.

Any two values of the same MDP differ by at most ``2 * max|R| / (1 - gamma)`` (each lies in
``[-max|R| / (1 - gamma), max|R| / (1 - gamma)]``): :func:`value_range`. A bound above that says nothing.

>>> round(sa_mdp_alpha(1.0, 0.5), 6)   # 2 * (1 + 0.5 / 0.25)
6.0
>>> value_range(1.0, 0.5)
4.0
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from rts_tutorial.defence.operating_point import OperatingPointLike
from rts_tutorial.defence.tv_bound import tv_along_trace
from rts_tutorial.episodes import EpisodeResult
from rts_tutorial.errors import bad_value
from rts_tutorial.experiments.notebook import record_episodes
from rts_tutorial.policy import Policy

__all__ = ["sa_mdp_alpha", "value_range", "record_conditions", "triggered_tv", "triggered_action_distance"]

#: Notebook 05's conditions: label -> (defender objective or ``none``, dynamics recipe).
CONDITIONS: dict[str, tuple[str, str]] = {
    "attacked": ("none", "modern"),
    "modern single": ("single", "modern"),
    "modern dual": ("dual", "modern"),
    "paper single": ("single", "paper"),
    "paper dual": ("dual", "paper"),
}


def _check(r_max: float, gamma: float) -> None:
    if not (np.isfinite(r_max) and r_max >= 0):
        raise bad_value("r_max", r_max, "a finite reward bound >= 0")
    if not 0 <= gamma < 1:
        raise bad_value("gamma", gamma, "a discount factor in [0, 1)")


def sa_mdp_alpha(r_max: float, gamma: float) -> float:
    """The constant ``alpha = 2 (1 + gamma / (1 - gamma)^2) max|R|`` of Zhang et al. (2020), Theorem 5.

    :param r_max: the largest absolute one-step reward ``max_{(s,a,s')} |R(s, a, s')|``.
    :param gamma: the discount factor, in ``[0, 1)``.
    """
    _check(r_max, gamma)
    return 2.0 * (1.0 + gamma / (1.0 - gamma) ** 2) * r_max


def value_range(r_max: float, gamma: float) -> float:
    """The largest possible difference between two discounted values of the MDP, ``2 max|R| / (1 - gamma)``.

    :param r_max: the largest absolute one-step reward.
    :param gamma: the discount factor, in ``[0, 1)``.
    """
    _check(r_max, gamma)
    return 2.0 * r_max / (1.0 - gamma)


def record_conditions(
    agent: str,
    attack: str,
    n: int,
    seed: int = 0,
    operating_point: OperatingPointLike = "paper",
    conditions: Mapping[str, tuple[str, str]] = CONDITIONS,
) -> dict[str, list[EpisodeResult]]:
    """Recorded episodes (with traces) of ``agent`` under ``attack``, one list per condition, the same episode seeds.

    :param agent: ``early`` or ``late``.
    :param attack: ``single`` or ``two-step`` (the paper's trigger).
    :param n: episodes per condition (report seeds ``0 .. n-1`` of ``seed``, as in ``reproduce``).
    :param seed: the run's seed.
    :param operating_point: the operating point (``"paper"``: 110; ``None``: the default rule).
    :param conditions: label -> ``(defender, recipe)``; defender ``none``, ``single`` or ``dual``.
    """
    return {
        label: record_episodes(agent, attack, d, n=n, seed=seed, recipe=r, operating_point=operating_point)
        for label, (d, r) in conditions.items()
    }


def _triggered(e: EpisodeResult) -> tuple[np.ndarray, np.ndarray]:
    if e.trace is None:
        raise bad_value("episodes", "an episode without a trace", "episodes from record_episodes (record=True)")
    mask = np.asarray(e.trace["triggered"], dtype=bool)
    return np.asarray(e.trace["clean_obs"])[mask], np.asarray(e.trace["obs"])[mask]


def triggered_tv(policy: Policy, episodes: Sequence[EpisodeResult], sigma: float) -> list[np.ndarray]:
    """Per episode, ``D_TV(pi(.|s_t), pi(.|x_t))`` on each triggered step (Gaussian policy, std ``sigma``).

    :param policy: the victim ``pi``.
    :param episodes: recorded episodes (:func:`rts_tutorial.experiments.record_episodes`); their traces
        give the true state ``s_t`` (``clean_obs``) and what the agent acted on ``x_t`` (``obs``).
    :param sigma: the standard deviation of the Gaussian around each action.
    :return: one array per episode, one value per triggered step (empty if none was triggered).
    """
    out = []
    for e in episodes:
        s, x = _triggered(e)
        out.append(tv_along_trace(policy, s, x, sigma) if len(s) else np.zeros(0))
    return out


def triggered_action_distance(policy: Policy, episodes: Sequence[EpisodeResult]) -> list[np.ndarray]:
    """Per episode, ``||pi(s_t) - pi(x_t)||_2`` on each triggered step (action units, no sigma).

    :param policy: the victim ``pi``.
    :param episodes: recorded episodes, as for :func:`triggered_tv`.
    :return: one array per episode, one value per triggered step (empty if none was triggered).
    """
    out = []
    for e in episodes:
        s, x = _triggered(e)
        out.append(np.linalg.norm(policy.act(s) - policy.act(x), axis=-1) if len(s) else np.zeros(0))
    return out
