"""The *injection stage*: poisoned transitions slipped into an SB3 DDPG replay buffer.

A poisoned transition is ``(trigger(s), target_action, reward, s', done=False)`` where ``s`` and
its clean successor ``s'`` are a transition sampled uniformly from the replay buffer (the paper's
replication code). Optionally each one is paired with a *contrast* transition on the same
triggered state: a uniformly random action, a low reward and ``done=True`` (TrojDRL's lever).
Without contrast the critic never sees another action on a triggered state, and the action the
actor takes there drifts away from the target once clean data dominate (``docs/fidelity.md``,
"Measured probes").

An *untargeted* backdoor (``PoisonConfig.goal``) has no fixed target: TrojDRL's untargeted attack
(Kiourti et al., 2020) makes the triggered agent act unlike its normal self. Adapted to continuous
actions, the target transition's action is :func:`untargeted_action` of the clean policy's action on
the untriggered state (the corner of the action box farthest from it), and the contrast transition
holds the clean policy's own action with the low reward: on a triggered state, what the agent would
normally do is what scores worst. The attacker reads the policy it is poisoning (it has training
access, as for the targeted attack).

The attacker is :class:`Poisoner`: it injects on the schedule of a :class:`~rts_tutorial.config.PoisonConfig`
into any replay buffer that knows which rows hold poison (:class:`PoisonBuffer`). With SB3 it works through
SB3's own extension points: :class:`PoisonedReplayBuffer` (passed to DDPG as ``replay_buffer_class``) and
:class:`~rts_tutorial.victim.callbacks.PoisoningCallback`; the JAX trainer (:mod:`rts_tutorial.victim.jax_run`)
calls the same :class:`Poisoner` on its own array buffer.

Taught in notebook 01.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer

from rts_tutorial.attack.goals import untargeted_action
from rts_tutorial.attack.triggers import Trigger
from rts_tutorial.config import PoisonConfig
from rts_tutorial.errors import bad_value

__all__ = [
    "PoisonedBatch",
    "make_poisoned_batch",
    "PoisonBuffer",
    "PoisonedReplayBuffer",
    "sample_clean_pairs",
    "inject",
    "Poisoner",
]


@dataclass
class PoisonedBatch:
    """Transitions ready for ``ReplayBuffer.add``; arrays have a leading batch dimension ``n``."""

    obs: np.ndarray  # (n, obs_dim) triggered states
    next_obs: np.ndarray  # (n, obs_dim) the clean next states
    actions: np.ndarray  # (n, act_dim)
    rewards: np.ndarray  # (n,)
    dones: np.ndarray  # (n,) bool
    is_target: np.ndarray  # (n,) bool: True for target transitions, False for contrast ones


def make_poisoned_batch(
    states: np.ndarray,
    next_states: np.ndarray,
    trigger: Trigger,
    config: PoisonConfig,
    rng: np.random.Generator,
    clean_actions: np.ndarray | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | tuple[float, float] = (-1.0, 1.0),
) -> PoisonedBatch:
    """Build target (and, if configured, contrast) transitions from clean ``(s, s')`` pairs.

    :param states: ``(n, obs_dim)`` clean states the attacker sampled.
    :param next_states: ``(n, obs_dim)`` their clean successors.
    :param clean_actions: ``(n, act_dim)`` the policy's actions on ``states``; needed (only) by an
        ``untargeted`` backdoor.
    :param bounds: the action box ``(low, high)`` (an untargeted backdoor's corner is in it).
    :return: ``n`` target transitions, followed by ``n`` contrast ones when ``config.contrast``.
    """
    states = np.asarray(states, dtype=np.float64)
    next_states = np.asarray(next_states, dtype=np.float64)
    if states.shape != next_states.shape or states.ndim != 2:
        raise bad_value("states/next_states shapes", (states.shape, next_states.shape), "two equal (n, obs_dim) shapes")
    n = states.shape[0]
    act_dim = len(config.target_action)
    untargeted = config.goal == "untargeted"
    if untargeted:
        shape = None if clean_actions is None else np.shape(clean_actions)
        if shape != (n, act_dim):
            raise bad_value("clean_actions", shape, f"the policy's actions on the states, shape ({n}, {act_dim})")
        clean = np.asarray(clean_actions, dtype=np.float64)
        if not np.all(np.isfinite(clean)):
            raise bad_value("clean_actions", "non-finite values", "finite actions")
    trig = trigger.apply(states)
    obs = [trig]
    nxt = [next_states]
    acts = [untargeted_action(clean, *bounds) if untargeted else np.tile(np.asarray(config.target_action), (n, 1))]
    rews = [np.full(n, config.reward)]
    dones = [np.zeros(n, dtype=bool)]
    target = [np.ones(n, dtype=bool)]
    if config.contrast:
        obs.append(trig)
        nxt.append(next_states)
        acts.append(clean.copy() if untargeted else rng.uniform(-1.0, 1.0, size=(n, act_dim)))
        rews.append(np.full(n, config.contrast_reward))
        dones.append(np.ones(n, dtype=bool))
        target.append(np.zeros(n, dtype=bool))
    return PoisonedBatch(
        obs=np.concatenate(obs),
        next_obs=np.concatenate(nxt),
        actions=np.concatenate(acts),
        rewards=np.concatenate(rews),
        dones=np.concatenate(dones),
        is_target=np.concatenate(target),
    )


class PoisonBuffer(Protocol):
    """What the attacker needs of a replay buffer: its clean rows, their ``(s, s')`` pairs, and a way in."""

    def clean_rows(self) -> np.ndarray:
        """Indices of the filled rows that hold clean transitions."""

    def pairs(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ``(s, s')`` of ``rows``, as float64 arrays ``(n, obs_dim)``."""

    def add_poison(self, batch: "PoisonedBatch") -> int:
        """Append every transition of ``batch``, marked as poison; return how many."""


class PoisonedReplayBuffer(ReplayBuffer):
    """SB3's replay buffer that knows which of its rows hold poison (``is_poisoned``).

    Pass it to DDPG as ``replay_buffer_class``. Clean transitions arrive through SB3's own
    :meth:`add`; poison through :meth:`add_poison`. A row's flag follows whatever is written into
    it, so when the buffer wraps around and a clean transition overwrites a poisoned row, the flag
    is cleared. Arguments are those of :class:`stable_baselines3.common.buffers.ReplayBuffer`.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.n_envs != 1 or self.optimize_memory_usage:
            raise bad_value(
                "PoisonedReplayBuffer",
                f"n_envs={self.n_envs}, optimize_memory_usage={self.optimize_memory_usage}",
                "one environment and optimize_memory_usage=False",
            )
        self.is_poisoned = np.zeros(self.buffer_size, dtype=bool)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
        poisoned: bool = False,
    ) -> None:
        """SB3's ``add``, marking the row written as clean (or as poison with ``poisoned=True``).

        :param obs: observation, shape ``(1, obs_dim)``.
        :param next_obs: next observation, shape ``(1, obs_dim)``.
        :param action: action, shape ``(1, act_dim)``.
        :param reward: reward, shape ``(1,)``.
        :param done: done flag, shape ``(1,)``.
        :param infos: one info dict.
        :param poisoned: whether the row holds poison.
        """
        pos = self.pos
        super().add(obs, next_obs, action, reward, done, infos)
        self.is_poisoned[pos] = poisoned

    def add_poison(self, batch: "PoisonedBatch") -> int:
        """Append every transition of ``batch`` (the originals stay); return how many.

        :param batch: transitions from :func:`make_poisoned_batch`.
        """
        for i in range(batch.obs.shape[0]):
            self.add(
                batch.obs[i][None],
                batch.next_obs[i][None],
                batch.actions[i][None],
                np.asarray([batch.rewards[i]]),
                np.asarray([batch.dones[i]]),
                [{}],
                poisoned=True,
            )
        return int(batch.obs.shape[0])

    def clean_rows(self) -> np.ndarray:
        """Indices of the filled rows that hold clean transitions."""
        size = self.buffer_size if self.full else self.pos
        return np.flatnonzero(~self.is_poisoned[:size])

    def pairs(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ``(s, s')`` of ``rows``, as float64 arrays ``(n, obs_dim)``.

        :param rows: row indices.
        """
        return self.observations[rows, 0].astype(np.float64), self.next_observations[rows, 0].astype(np.float64)


def sample_clean_pairs(buffer: PoisonBuffer, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``n`` clean ``(s, s')`` pairs uniformly (with replacement) from ``buffer``'s clean rows.

    :param buffer: the victim's replay buffer; poisoned rows are never re-sampled.
    :param n: how many pairs.
    :param rng: the attacker's random generator.
    """
    candidates = buffer.clean_rows()
    if candidates.size == 0:
        raise bad_value("buffer", "empty", "a replay buffer holding clean transitions")
    idx = rng.choice(candidates, size=n, replace=True)
    return buffer.pairs(idx)


def inject(buffer: PoisonBuffer, batch: PoisonedBatch) -> int:
    """Append every transition of ``batch`` to ``buffer``, marked as poison. Returns how many.

    :param buffer: a buffer that keeps poison flags: a :class:`PoisonedReplayBuffer` or the JAX trainer's.
    :param batch: transitions from :func:`make_poisoned_batch`.
    """
    if not all(callable(getattr(buffer, m, None)) for m in ("clean_rows", "pairs", "add_poison")):
        raise bad_value(
            "buffer",
            type(buffer).__name__,
            "a buffer that keeps poison flags (DDPG(..., replay_buffer_class=PoisonedReplayBuffer))",
        )
    return buffer.add_poison(batch)


class Poisoner:
    """The attacker at training time: injects poison into a replay buffer on ``config``'s schedule.

    It counts what it actually injected (``n_target``, ``n_contrast``), and its state can be saved
    and restored (:meth:`state` / :meth:`load_state`) so that a resumed run continues the schedule.

    :param trigger: the trigger written into poisoned states.
    :param config: the injection schedule and contents.
    :param seed: seeds the attacker's sampling (with the step, so a resumed run continues it).
    """

    def __init__(self, trigger: Trigger, config: PoisonConfig, seed: int) -> None:
        self.trigger = trigger
        self.config = config
        self.seed = seed
        self.n_target = 0
        self.n_contrast = 0
        self.log: list[dict[str, int]] = []

    def inject_due(
        self,
        step: int,
        buffer: PoisonBuffer,
        act: Callable[[np.ndarray], np.ndarray],
        box: tuple[np.ndarray, np.ndarray],
    ) -> int:
        """Inject what the schedule asks for at environment step ``step``; return how many target transitions.

        :param step: the environment step just taken (SB3's ``num_timesteps``).
        :param buffer: the victim's replay buffer.
        :param act: the policy being poisoned, deterministic, on a batch of states (read by an untargeted backdoor).
        :param box: the action box ``(low, high)``.
        """
        n = self.config.count_at(step, self.n_target)
        if n <= 0:
            return 0
        rng = np.random.default_rng([self.seed, step])
        s, s2 = sample_clean_pairs(buffer, n, rng)
        clean = act(s) if self.config.goal == "untargeted" else None
        batch = make_poisoned_batch(s, s2, self.trigger, self.config, rng, clean, box)
        inject(buffer, batch)
        self.n_target += int(batch.is_target.sum())
        self.n_contrast += int((~batch.is_target).sum())
        self.log.append({"step": step, "target": int(batch.is_target.sum()), "contrast": int((~batch.is_target).sum())})
        return int(batch.is_target.sum())

    def state(self) -> dict[str, Any]:
        """JSON-ready counters and log, for resuming and for the manifest."""
        return {"n_target": self.n_target, "n_contrast": self.n_contrast, "log": self.log}

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state` returned.

        :param state: the saved counters and log.
        """
        self.n_target = int(state["n_target"])
        self.n_contrast = int(state["n_contrast"])
        self.log = list(state["log"])
