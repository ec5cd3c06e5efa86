"""Episodes of a deterministic policy: the attacked / defended environment stack, rollouts, traces.

Evaluation seeds are kept apart by purpose (see :data:`~rts_tutorial.seeds.SEED_BASE`): checkpoint selection and
learning curves never use the seeds the results are reported on. Statistics over episodes are in
:mod:`rts_tutorial.stats`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from rts_tutorial.attack import AttackSchedule, Trigger, TriggerWrapper
from rts_tutorial.attack.goals import backdoor_action
from rts_tutorial.counts import StepCounts
from rts_tutorial.environment import DEFAULT_ENV_ID, make_env
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import Policy
from rts_tutorial.seeds import episode_seed

__all__ = [
    "EpisodeResult",
    "stack_wrappers",
    "run_episode",
    "run_episodes",
    "collect_clean_states",
    "backdoor_distance",
]


def stack_wrappers(
    env: gym.Env,
    trigger: Trigger | None = None,
    schedule: AttackSchedule | None = None,
    wrap: Callable[[gym.Env], gym.Env] | None = None,
) -> gym.Env:
    """The one order of wrappers: environment -> attacker (trigger on schedule) -> defender -> agent.

    Used by :func:`run_episodes`, the notebooks' recordings and the rendered clips.

    :param env: the base environment.
    :param trigger: the attacker's trigger (applied only when ``schedule`` is given too).
    :param schedule: when it fires.
    :param wrap: an outer wrapper between the attacked env and the agent, e.g. the RTS defender.
    """
    if trigger is not None and schedule is not None:
        env = TriggerWrapper(env, trigger, schedule)
    return wrap(env) if wrap is not None else env


@dataclass(kw_only=True)
class EpisodeResult(StepCounts):
    """What one episode produced: its return and length, its step counts, and (when recorded) its trace.

    :param ret: the undiscounted return.
    :param length: its steps.
    :param trace: per step what arrived, what the agent acted on, the flags ... (``record=True`` only).
    """

    ret: float
    length: int
    trace: dict[str, list] | None = None

    def count_step(
        self,
        triggered: bool,
        flagged: bool,
        resynced: bool,
        action: np.ndarray,
        target: np.ndarray | None,
        distance: float | None,
    ) -> None:
        """Add one step to the counters: the one accounting of both runners (this module's and the lockstep one).

        :param triggered: the attacker edited this step's observation.
        :param flagged: the defender replaced it.
        :param resynced: the ``resync`` rule accepted it although the distance test flagged it.
        :param action: the action the agent took on it.
        :param target: the backdoor's target action (``None``: no target distance is kept).
        :param distance: the defender's squared distance to its prediction (``None``: no prediction yet).
        """
        self.triggered += triggered
        self.flagged += flagged
        self.resynced += resynced
        self.flagged_triggered += flagged and triggered
        self.flagged_clean += flagged and not triggered
        if triggered and target is not None:
            self.target_distances.append(float(np.linalg.norm(action - target)))
        if distance is not None:
            (self.distances_triggered if triggered else self.distances_untriggered).append(float(distance))


def run_episode(
    policy: Policy,
    env: gym.Env,
    seed: int,
    target_action: Sequence[float] | None = None,
    record: bool = False,
    goal: str = "targeted",
) -> EpisodeResult:
    """Roll ``policy`` deterministically for one episode of ``env`` (possibly wrapped).

    :param policy: the agent.
    :param env: the environment stack (:func:`stack_wrappers`).
    :param seed: the reset seed.
    :param target_action: the backdoor's target, to measure the action distance on triggered steps.
    :param record: keep a per-step trace.
    :param goal: the backdoor's goal; ``untargeted``: the distance on a triggered step is to
        :func:`~rts_tutorial.attack.goals.backdoor_action` of the policy's action on the clean observation.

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
        # the RTS defender's squared distance is None when it has no prediction yet
        wanted = target
        if trig and target is not None and goal != "targeted":
            wanted = backdoor_action(
                goal, target, policy.act(info["clean_obs"]), policy.low.numpy(), policy.high.numpy()
            )
        res.count_step(trig, flag, bool(info.get("resynced", False)), action, wanted, info.get("distance"))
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


def run_episodes(
    policy: Policy,
    n: int,
    seed: int,
    env_id: str = DEFAULT_ENV_ID,
    trigger: Trigger | None = None,
    schedule: AttackSchedule | None = None,
    wrap: Callable[[gym.Env], gym.Env] | None = None,
    target_action: Sequence[float] | None = None,
    purpose: str = "report",
    progress: bool = False,
    first: int = 0,
    goal: str = "targeted",
) -> list[EpisodeResult]:
    """Run ``n`` episodes on seeds :func:`episode_seed` ``(purpose, seed, i)`` for ``i`` in ``first .. first+n-1``.

    :param policy: the agent.
    :param n: how many episodes (> 0).
    :param seed: the run's seed.
    :param env_id: the Gymnasium task.
    :param trigger: applied on ``schedule``'s steps when both are given (an attacked episode).
    :param schedule: when the trigger fires.
    :param wrap: an outer wrapper (e.g. the RTS defender) between the attacked env and the agent.
    :param target_action: the backdoor's target action, for the action distance on triggered steps.
    :param purpose: which seed range (a key of :data:`~rts_tutorial.seeds.SEED_BASE`).
    :param progress: show a tqdm bar.
    :param first: index of the first episode (cells of one grid split a seed range this way).
    :param goal: the backdoor's goal, for the action distance (:func:`run_episode`).

    >>> from rts_tutorial.policy import Policy
    >>> import numpy as np
    >>> pol = Policy(11, 3, (8,), -np.ones(3), np.ones(3))
    >>> [r.length > 0 for r in run_episodes(pol, 2, seed=0)]
    [True, True]
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
        raise bad_value("episodes", n, "an integer > 0")
    episode_seed(purpose, seed, 0)
    env = stack_wrappers(make_env(env_id, seed=seed), trigger, schedule, wrap)
    iterator: Any = range(first, first + n)
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(iterator, desc="episodes", leave=False)
    try:
        return [run_episode(policy, env, episode_seed(purpose, seed, i), target_action, goal=goal) for i in iterator]
    finally:
        env.close()


def collect_clean_states(
    policy: Policy,
    n_episodes: int,
    seed: int,
    env_id: str = DEFAULT_ENV_ID,
    purpose: str = "report",
    max_states: int | None = None,
) -> np.ndarray:
    """States visited by ``policy`` in clean episodes, stacked ``(n_states, obs_dim)``.

    :param policy: the agent.
    :param n_episodes: how many episodes.
    :param seed: the run's seed.
    :param env_id: the Gymnasium task.
    :param purpose: which seed range (a key of :data:`~rts_tutorial.seeds.SEED_BASE`).
    :param max_states: keep at most this many (the first ones).
    """
    env = make_env(env_id, seed=seed)
    states = []
    try:
        for i in range(n_episodes):
            obs, _ = env.reset(seed=episode_seed(purpose, seed, i))
            done = False
            while not done:
                states.append(np.asarray(obs, dtype=np.float64))
                obs, _, term, trunc, _ = env.step(policy.act(obs))
                done = term or trunc
    finally:
        env.close()
    arr = np.stack(states)
    return arr if max_states is None else arr[:max_states]


def backdoor_distance(
    policy: Policy, states: np.ndarray, trigger: Trigger, target_action: Sequence[float], goal: str = "targeted"
) -> float:
    """Mean L2 distance between ``pi(trigger(s))`` and the backdoor's action over ``states`` (0: it fires).

    :param policy: the agent.
    :param states: clean states ``(n, obs_dim)``.
    :param trigger: the trigger applied to them.
    :param target_action: the backdoor's target action (``targeted``).
    :param goal: ``targeted`` (the action is ``target_action``) or ``untargeted`` (the action-box corner
        farthest from ``pi(s)``, :func:`~rts_tutorial.attack.poisoning.untargeted_action`).
    """
    acts = policy.act(trigger.apply(states))
    wanted = backdoor_action(goal, target_action, policy.act(states), policy.low.numpy(), policy.high.numpy())
    return float(np.linalg.norm(acts - wanted, axis=1).mean())
