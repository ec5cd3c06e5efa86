"""Many episodes stepped in lockstep: one batched actor call and one batched dynamics-model call per
step for all of them, the MuJoCo simulations stepped one by one (:mod:`rts_tutorial.simulation`).

This is how ``reproduce``, ``evaluate``, ``ablate`` and the notebooks' tables run their episodes: the
per-step cost of the actor and of the RTS defender is shared by ``WIDTH`` episodes, so a defended
step costs barely more than an undefended one. The decision per step is the same function the
Gymnasium wrapper uses (:func:`rts_tutorial.defence.rts.rts_step`), and the attacker is the same
:class:`~rts_tutorial.attack.Trigger` on the same :class:`~rts_tutorial.attack.AttackSchedule`.

Reproducibility: episode ``i`` always runs in slot ``i % WIDTH`` of a batch of exactly ``WIDTH``
rows (unused rows are padding). A float32 matrix product's row depends on that row, its slot and the
batch height (measured with numpy's OpenBLAS: the same row gives other last bits in slot 6 than in
slot 0), and all three are fixed, so an episode's result depends on its seed and index only, never on
how many episodes were asked for or how they were split among workers (nor on which other episodes
share its batch). (A one-row call takes another BLAS
path and can differ in the last bit, so the one-episode-at-a-time wrapper path is not bit-identical
to this one; tests check that the two agree exactly where the arithmetic is exact.)

>>> import numpy as np
>>> from rts_tutorial.policy import Policy
>>> pol = Policy(11, 3, (8,), -np.ones(3), np.ones(3))
>>> [r.length > 0 for r in run_lockstep(pol, range(3), seed=0)]
[True, True, True]
"""

from __future__ import annotations

import atexit
from collections.abc import Callable, Sequence

import numpy as np

from rts_tutorial.attack import AttackSchedule, Trigger, make_attack
from rts_tutorial.attack.goals import untargeted_action
from rts_tutorial.config import BACKDOOR_GOALS
from rts_tutorial.defence.rts import Decision, Defence, Screen
from rts_tutorial.environment import DEFAULT_ENV_ID, make_env
from rts_tutorial.episodes import EpisodeResult
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import Policy
from rts_tutorial.seeds import episode_seed
from rts_tutorial.simulation import stepper

__all__ = ["WIDTH", "Defence", "run_lockstep"]

#: Rows of every batched call (episodes per batch; fewer are padded).
WIDTH = 16


class _Batch:
    """The state of one batch of ``WIDTH`` lockstep episodes."""

    def __init__(self, envs: list, indices: list[int], seed: int, purpose: str, record: bool) -> None:
        self.envs, self.slots = envs, [i % WIDTH for i in indices]
        self.steps = [stepper(env) for env in envs]
        self.max_steps = envs[0].spec.max_episode_steps
        obs_dim = envs[0].observation_space.shape[0]
        self.true_obs = np.zeros((WIDTH, obs_dim))
        self.alive = np.zeros(WIDTH, dtype=bool)
        self.results = {slot: EpisodeResult(ret=0.0, length=0) for slot in self.slots}
        self.traces = {slot: _empty_trace() for slot in self.slots} if record else None
        for i, slot in zip(indices, self.slots):
            obs, _ = envs[slot].reset(seed=episode_seed(purpose, seed, i))
            self.true_obs[slot], self.alive[slot] = obs, True

    def step(self, actions: np.ndarray) -> None:
        for slot in np.flatnonzero(self.alive):
            # the bare MuJoCo env: Gymnasium's wrappers only check order and count steps, done here
            obs, reward, terminated = self.steps[slot](actions[slot])
            res = self.results[slot]
            res.ret += reward
            res.length += 1
            truncated = res.length >= self.max_steps
            if self.traces is not None:
                self.traces[slot]["reward"].append(float(reward))
            self.true_obs[slot] = obs
            self.alive[slot] = not (terminated or truncated)


def _empty_trace() -> dict[str, list]:
    keys = ("obs", "seen", "clean_obs", "action", "triggered", "flagged", "resynced", "distance", "reward")
    return {k: [] for k in keys}


def _account(
    batch: _Batch,
    t_triggered: bool,
    seen: np.ndarray,
    decision: Decision,
    actions: np.ndarray,
    target: np.ndarray | None,
) -> None:
    """Add this step's counters (and trace rows) to every live episode of the batch."""
    distance = decision.distance
    for slot in np.flatnonzero(batch.alive):
        res, flag = batch.results[slot], bool(decision.flagged[slot])
        d = None if distance is None else distance[slot]
        row_target = target[slot] if target is not None and target.ndim == 2 else target
        res.count_step(t_triggered, flag, bool(decision.resynced[slot]), actions[slot], row_target, d)
        if batch.traces is not None:
            tr = batch.traces[slot]
            tr["obs"].append(decision.acted[slot].copy())
            tr["seen"].append(seen[slot].copy())
            tr["clean_obs"].append(batch.true_obs[slot].copy())
            tr["action"].append(actions[slot].copy())
            tr["triggered"].append(t_triggered)
            tr["flagged"].append(flag)
            tr["resynced"].append(bool(decision.resynced[slot]))
            tr["distance"].append(None if distance is None else float(distance[slot]))


def _backdoor_action(
    policy: Policy,
    act: Callable[[np.ndarray], np.ndarray],
    batch: _Batch,
    triggered: bool,
    target: np.ndarray | None,
    goal: str,
) -> np.ndarray | None:
    """What the backdoor wants on this step: the target action, or per row (``untargeted``) the
    action-box corner farthest from the policy's action on the true observation; ``None`` when none is kept."""
    if target is None or not triggered or goal == "targeted":
        return target
    return untargeted_action(act(batch.true_obs), policy.low.numpy(), policy.high.numpy())


def _run_batch(
    policy: Policy,
    batch: _Batch,
    trigger: Trigger | None,
    schedule: AttackSchedule | None,
    defence: Defence | None,
    target: np.ndarray | None,
    knowledge: Defence | None,
    screen_class: type[Screen] | None,
    goal: str = "targeted",
) -> None:
    """Step one batch until every episode in it has ended."""
    attack = make_attack(trigger, schedule, knowledge) if trigger is not None and schedule is not None else None
    screen = None if defence is None else screen_class(defence) if screen_class else defence.screen()
    actions = None
    t = 0
    none = np.zeros(WIDTH, dtype=bool)
    act = policy.frozen_act()  # the weights do not change during the batch
    while batch.alive.any():
        if attack is not None:
            seen, triggered = attack.observe(t, batch.true_obs, actions, batch.alive)
        else:
            seen, triggered = batch.true_obs.copy(), False
        if screen is None:
            decision = Decision(seen, none, None, none)
        else:
            decision = screen.start(seen) if actions is None else screen.step(seen, actions)
            # rows whose episode has ended (or never started) hold their last true observation, so the
            # model is never rolled open loop on them; rows are independent, live ones are untouched
            decision.acted = np.where(batch.alive[:, None], decision.acted, batch.true_obs)
            screen.x = decision.acted
        actions = act(decision.acted)
        _account(
            batch, triggered, seen, decision, actions, _backdoor_action(policy, act, batch, triggered, target, goal)
        )
        batch.step(actions)
        t += 1


def run_lockstep(
    policy: Policy,
    indices: Sequence[int],
    seed: int,
    trigger: Trigger | None = None,
    schedule: AttackSchedule | None = None,
    defence: Defence | None = None,
    target_action: Sequence[float] | None = None,
    purpose: str = "report",
    env_id: str = DEFAULT_ENV_ID,
    record: bool = False,
    knowledge: Defence | None = None,
    screen_class: type[Screen] | None = None,
    goal: str = "targeted",
) -> list[EpisodeResult]:
    """Run the episodes ``indices`` (reset seeds :func:`~rts_tutorial.seeds.episode_seed`) in lockstep.

    :param policy: the agent.
    :param indices: episode indices; episode ``i`` resets with ``episode_seed(purpose, seed, i)``.
    :param seed: the run's seed.
    :param trigger: the attacker's trigger (applied on ``schedule``'s steps when both are given).
    :param schedule: when it fires.
    :param defence: the RTS defender (``None``: undefended).
    :param target_action: the backdoor's target action, for the action distance on triggered steps.
    :param purpose: which seed range (a key of :data:`~rts_tutorial.seeds.SEED_BASE`).
    :param env_id: the Gymnasium task.
    :param record: keep a per-step trace in each result (``EpisodeResult.trace``): per step what
        arrived (``seen``), what the agent acted on (``obs``), the true observation, the action, the
        attack / flag / resync marks, the distance to the prediction and the reward.
    :param knowledge: the defender a white-box (``hijack``) attacker knows (default: ``defence``).
    :param screen_class: the defender's state machine (``None``: the defence's own,
        :meth:`~rts_tutorial.defence.rts.Defence.screen`), or a subclass of
        :class:`~rts_tutorial.defence.rts.Screen` that tries another recovery rule (notebook 10's exercise).
    :param goal: the backdoor's goal (:data:`~rts_tutorial.config.BACKDOOR_GOALS`): for ``untargeted`` the
        action distance on triggered steps is to the corner farthest from the policy's action on the true
        observation (``target_action`` only switches the measurement on).
    :return: one :class:`~rts_tutorial.episodes.EpisodeResult` per index, in the order given.
    """
    indices = [int(i) for i in indices]
    if len(set(indices)) != len(indices) or any(i < 0 for i in indices):
        raise ValueError(f"indices must be distinct and >= 0, got {indices}")
    if goal not in BACKDOOR_GOALS:
        raise bad_value("goal", goal, f"one of {list(BACKDOOR_GOALS)}")
    target = None if target_action is None else np.asarray(target_action, dtype=np.float64)
    envs = _envs(env_id)
    out: dict[int, EpisodeResult] = {}
    for block in sorted({i // WIDTH for i in indices}):
        members = [i for i in indices if i // WIDTH == block]
        batch = _Batch(envs, members, seed, purpose, record)
        _run_batch(policy, batch, trigger, schedule, defence, target, knowledge or defence, screen_class, goal)
        for i in members:
            res = batch.results[i % WIDTH]
            if batch.traces is not None:
                res.trace = batch.traces[i % WIDTH]
            out[i] = res
    return [out[i] for i in indices]


_ENVS: dict[str, list] = {}


def _envs(env_id: str) -> list:
    """``WIDTH`` environments of ``env_id``, made once per process and reused (building one takes ~10 ms).

    Reuse changes nothing: every episode starts with ``reset(seed=...)``, which re-seeds the
    environment and resets the simulator, exactly as a fresh environment would be.
    """
    if env_id not in _ENVS:
        _ENVS[env_id] = [make_env(env_id) for _ in range(WIDTH)]
        atexit.register(lambda envs=_ENVS[env_id]: [e.close() for e in envs])
    return _ENVS[env_id]
