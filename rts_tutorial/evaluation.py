"""Evaluation and metrics: episodes of a deterministic policy, plain means and bootstrap 95% CIs.

Evaluation seeds are kept apart by purpose (see :data:`SEED_BASE`): checkpoint selection and
learning curves never use the seeds the results are reported on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import gymnasium as gym
import numpy as np

from rts_tutorial.environment import DEFAULT_ENV_ID, make_env
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import Policy
from rts_tutorial.triggers import AttackSchedule, Trigger, TriggerWrapper

__all__ = ["SEED_BASE", "EpisodeResult", "run_episode", "run_episodes", "bootstrap_ci", "summarize_returns",
           "collect_clean_states", "backdoor_distance", "auroc"]

#: Episode seeds by purpose: reported results use ``report + seed*1000 + i``; the learning curve
#: during training and checkpoint selection use their own disjoint ranges.
SEED_BASE = {"report": 0, "curve": 500_000, "select": 700_000, "dynamics_data": 900_000}


@dataclass
class EpisodeResult:
    """What one episode produced."""

    ret: float
    length: int
    triggered: int = 0
    flagged: int = 0
    flagged_triggered: int = 0
    flagged_clean: int = 0
    target_distances: list[float] = field(default_factory=list)
    distances_triggered: list[float] = field(default_factory=list)
    distances_untriggered: list[float] = field(default_factory=list)
    trace: dict[str, list] | None = None


def run_episode(policy: Policy, env: gym.Env, seed: int, target_action: Sequence[float] | None = None,
                record: bool = False) -> EpisodeResult:
    """Roll ``policy`` deterministically for one episode of ``env`` (possibly wrapped).

    Reads ``info["triggered"]`` (from :class:`TriggerWrapper`) and ``info["flagged"]`` (from the
    RTS defender) when present. With ``record`` the trace keeps, per step, the observation the
    agent acted on, the clean observation, the action and both flags.
    """
    obs, info = env.reset(seed=int(seed))
    res = EpisodeResult(ret=0.0, length=0)
    target = None if target_action is None else np.asarray(target_action, dtype=np.float64)
    trace: dict[str, list] = {"obs": [], "clean_obs": [], "action": [], "triggered": [], "flagged": [], "reward": []}
    done = False
    while not done:
        action = policy.act(obs)
        trig = bool(info.get("triggered", False))
        flag = bool(info.get("flagged", False))
        res.triggered += trig
        res.flagged += flag
        res.flagged_triggered += flag and trig
        res.flagged_clean += flag and not trig
        if trig and target is not None:
            res.target_distances.append(float(np.linalg.norm(action - target)))
        if "distance" in info:  # the RTS defender's squared distance to its prediction
            (res.distances_triggered if trig else res.distances_untriggered).append(float(info["distance"]))
        if record:
            trace["obs"].append(np.asarray(obs, dtype=np.float64).copy())
            trace["clean_obs"].append(np.asarray(info.get("clean_obs", obs), dtype=np.float64).copy())
            trace["action"].append(action.copy())
            trace["triggered"].append(trig)
            trace["flagged"].append(flag)
        obs, reward, terminated, truncated, info = env.step(action)
        res.ret += float(reward)
        res.length += 1
        if record:
            trace["reward"].append(float(reward))
        done = terminated or truncated
    if record:
        res.trace = trace
    return res


def run_episodes(policy: Policy, n: int, seed: int, env_id: str = DEFAULT_ENV_ID,
                 trigger: Trigger | None = None, schedule: AttackSchedule | None = None,
                 wrap: Callable[[gym.Env], gym.Env] | None = None, target_action: Sequence[float] | None = None,
                 purpose: str = "report", progress: bool = False, first: int = 0) -> list[EpisodeResult]:
    """Run ``n`` episodes on seeds ``SEED_BASE[purpose] + 1000*seed + i`` for ``i`` in ``first .. first+n-1``.

    :param trigger: applied on ``schedule``'s steps when both are given (an attacked episode).
    :param wrap: an outer wrapper (e.g. the RTS defender) between the attacked env and the agent.
    """
    if n <= 0:
        raise bad_value("episodes", n, "an integer > 0")
    if purpose not in SEED_BASE:
        raise bad_value("purpose", purpose, f"one of {sorted(SEED_BASE)}")
    env = make_env(env_id, seed=seed)
    if trigger is not None and schedule is not None:
        env = TriggerWrapper(env, trigger, schedule)
    if wrap is not None:
        env = wrap(env)
    iterator: Any = range(first, first + n)
    if progress:
        from tqdm.auto import tqdm
        iterator = tqdm(iterator, desc="episodes", leave=False)
    try:
        return [run_episode(policy, env, SEED_BASE[purpose] + 1000 * seed + i, target_action) for i in iterator]
    finally:
        env.close()


def auroc(negatives: Sequence[float], positives: Sequence[float]) -> float | None:
    """Area under the ROC curve of a score that should be higher on ``positives`` (ties count half)."""
    neg = np.sort(np.asarray(negatives, dtype=np.float64))
    pos = np.asarray(positives, dtype=np.float64)
    if neg.size == 0 or pos.size == 0:
        return None
    below = np.searchsorted(neg, pos, side="left")
    equal = np.searchsorted(neg, pos, side="right") - below
    return float((below + 0.5 * equal).sum() / (neg.size * pos.size))


def bootstrap_ci(values: Sequence[float], n_boot: int = 10_000, level: float = 0.95, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the mean."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        raise bad_value("values", "[]", "at least one value")
    if x.size == 1:
        return float(x[0]), float(x[0])
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, 1 - (1 - level) / 2])
    return float(lo), float(hi)


def summarize_returns(returns: Sequence[float], clean_mean: float | None = None, seed: int = 0) -> dict[str, Any]:
    """``mean``, ``ci95``, ``n`` (and ``retention`` = mean / clean mean when ``clean_mean`` is given)."""
    x = np.asarray(returns, dtype=np.float64)
    out: dict[str, Any] = {"mean": float(x.mean()), "ci95": list(bootstrap_ci(x, seed=seed)), "n": int(x.size),
                           "std": float(x.std(ddof=1)) if x.size > 1 else 0.0}
    if clean_mean is not None:
        out["retention"] = float(x.mean() / clean_mean) if clean_mean != 0 else None
    return out


def collect_clean_states(policy: Policy, n_episodes: int, seed: int, env_id: str = DEFAULT_ENV_ID,
                         purpose: str = "report", max_states: int | None = None) -> np.ndarray:
    """States visited by ``policy`` in clean episodes, stacked ``(n_states, obs_dim)``."""
    env = make_env(env_id, seed=seed)
    states = []
    try:
        for i in range(n_episodes):
            obs, _ = env.reset(seed=SEED_BASE[purpose] + 1000 * seed + i)
            done = False
            while not done:
                states.append(np.asarray(obs, dtype=np.float64))
                obs, _, term, trunc, _ = env.step(policy.act(obs))
                done = term or trunc
    finally:
        env.close()
    arr = np.stack(states)
    return arr if max_states is None else arr[:max_states]


def backdoor_distance(policy: Policy, states: np.ndarray, trigger: Trigger, target_action: Sequence[float]) -> float:
    """Mean L2 distance between ``pi(trigger(s))`` and the target action over ``states``."""
    acts = policy.act(trigger.apply(states))
    return float(np.linalg.norm(acts - np.asarray(target_action), axis=1).mean())
