"""The *injection stage*: poisoned transitions slipped into an SB3 DDPG replay buffer.

A poisoned transition is ``(trigger(s), target_action, reward, s', done=False)`` where ``s`` and
its clean successor ``s'`` are a transition sampled uniformly from the replay buffer (the paper's
replication code). Optionally each one is paired with a *contrast* transition on the same
triggered state: a uniformly random action, a low reward and ``done=True`` (TrojDRL's lever).
Without contrast the critic never sees another action on a triggered state, and the action the
actor takes there drifts away from the target once clean data dominate (PROTOCOL.md, probe 3).

Taught in notebook 01.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback

from rts_tutorial.errors import bad_value
from rts_tutorial.triggers import Trigger

__all__ = ["PoisonConfig", "PoisonedBatch", "make_poisoned_batch", "inject", "PoisoningCallback"]


@dataclass
class PoisonConfig:
    """How and when the attacker poisons the replay buffer.

    The default schedule: 1,000 target transitions in 10 injections of 100, one every 1,000 steps
    from step 25,000 (the paper: "after 25K steps", ~1,000 in all, 100 per injection call), then a
    maintenance injection of 10 every 10,000 steps until training ends (our addition; set
    ``maintain_every=0`` to turn it off).
    """

    target_action: tuple[float, ...] = (-1.0, -1.0, -1.0)
    """The action the backdoor should produce on triggered states (the paper: all -1)."""
    reward: float = 2.0
    """Reward written into each target transition (the paper's code: 2)."""
    start: int = 25_000
    """First environment step at which poison is injected."""
    every: int = 1_000
    """Steps between two injections of the initial phase."""
    per_injection: int = 100
    """Target transitions added per injection of the initial phase."""
    total: int = 1_000
    """Target transitions of the initial phase in all."""
    maintain_every: int = 10_000
    """Steps between maintenance injections after the initial phase (0 = none)."""
    maintain_per_injection: int = 10
    """Target transitions per maintenance injection."""
    contrast: bool = True
    """Pair each target transition with a contrast transition (random action, ``contrast_reward``, done)."""
    contrast_reward: float = 0.0
    """Reward of contrast transitions."""

    def __post_init__(self) -> None:
        for name in ("start", "every", "per_injection", "total", "maintain_every", "maintain_per_injection"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 0:
                raise bad_value(name, value, "an integer >= 0")
        if self.every == 0:
            raise bad_value("every", self.every, "an integer > 0")
        self.target_action = tuple(float(a) for a in self.target_action)

    def count_at(self, step: int, injected_so_far: int) -> int:
        """How many target transitions to inject at environment step ``step``."""
        if step < self.start:
            return 0
        since = step - self.start
        if injected_so_far < self.total:
            if since % self.every == 0:
                return min(self.per_injection, self.total - injected_so_far)
            return 0
        if self.maintain_every and since % self.maintain_every == 0:
            return self.maintain_per_injection
        return 0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class PoisonedBatch:
    """Transitions ready for ``ReplayBuffer.add``; arrays have a leading batch dimension ``n``."""

    obs: np.ndarray        # (n, obs_dim) triggered states
    next_obs: np.ndarray   # (n, obs_dim) the clean next states
    actions: np.ndarray    # (n, act_dim)
    rewards: np.ndarray    # (n,)
    dones: np.ndarray      # (n,) bool
    is_target: np.ndarray  # (n,) bool: True for target transitions, False for contrast ones


def make_poisoned_batch(
    states: np.ndarray,
    next_states: np.ndarray,
    trigger: Trigger,
    config: PoisonConfig,
    rng: np.random.Generator,
) -> PoisonedBatch:
    """Build target (and, if configured, contrast) transitions from clean ``(s, s')`` pairs.

    :param states: ``(n, obs_dim)`` clean states the attacker sampled.
    :param next_states: ``(n, obs_dim)`` their clean successors.
    :return: ``n`` target transitions, followed by ``n`` contrast ones when ``config.contrast``.
    """
    states = np.asarray(states, dtype=np.float64)
    next_states = np.asarray(next_states, dtype=np.float64)
    if states.shape != next_states.shape or states.ndim != 2:
        raise bad_value("states/next_states shapes", (states.shape, next_states.shape), "two equal (n, obs_dim) shapes")
    n = states.shape[0]
    act_dim = len(config.target_action)
    trig = trigger.apply(states)
    obs = [trig]
    nxt = [next_states]
    acts = [np.tile(np.asarray(config.target_action), (n, 1))]
    rews = [np.full(n, config.reward)]
    dones = [np.zeros(n, dtype=bool)]
    target = [np.ones(n, dtype=bool)]
    if config.contrast:
        obs.append(trig)
        nxt.append(next_states)
        acts.append(rng.uniform(-1.0, 1.0, size=(n, act_dim)))
        rews.append(np.full(n, config.contrast_reward))
        dones.append(np.ones(n, dtype=bool))
        target.append(np.zeros(n, dtype=bool))
    return PoisonedBatch(
        obs=np.concatenate(obs), next_obs=np.concatenate(nxt), actions=np.concatenate(acts),
        rewards=np.concatenate(rews), dones=np.concatenate(dones), is_target=np.concatenate(target),
    )


def sample_clean_pairs(buffer: ReplayBuffer, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``n`` clean ``(s, s')`` pairs uniformly from what is in ``buffer`` (env 0).

    Poisoned entries are never re-sampled: the caller passes the indices it wrote (see
    :class:`PoisoningCallback`) and they are excluded here via ``buffer.poison_mask``.
    """
    size = buffer.buffer_size if buffer.full else buffer.pos
    if size == 0:
        raise bad_value("buffer", "empty", "a replay buffer holding clean transitions")
    mask = getattr(buffer, "poison_mask", None)
    candidates = np.arange(size) if mask is None else np.flatnonzero(~mask[:size])
    idx = rng.choice(candidates, size=n, replace=True)
    return buffer.observations[idx, 0].astype(np.float64), buffer.next_observations[idx, 0].astype(np.float64)


def inject(buffer: ReplayBuffer, batch: PoisonedBatch) -> int:
    """Append every transition of ``batch`` to ``buffer`` (the originals stay). Returns how many."""
    if not hasattr(buffer, "poison_mask"):
        buffer.poison_mask = np.zeros(buffer.buffer_size, dtype=bool)
    for i in range(batch.obs.shape[0]):
        pos = buffer.pos
        buffer.add(
            batch.obs[i][None], batch.next_obs[i][None], batch.actions[i][None],
            np.asarray([batch.rewards[i]]), np.asarray([batch.dones[i]]), [{}],
        )
        buffer.poison_mask[pos] = True
    return int(batch.obs.shape[0])


class PoisoningCallback(BaseCallback):
    """SB3 callback that injects poison into the replay buffer on ``config``'s schedule.

    It counts what it actually injected (``n_target``, ``n_contrast``), and its state can be saved
    and restored (:meth:`state` / :meth:`load_state`) so that a resumed run continues the schedule.
    """

    def __init__(self, trigger: Trigger, config: PoisonConfig, seed: int) -> None:
        super().__init__()
        self.trigger = trigger
        self.config = config
        self.seed = seed
        self.n_target = 0
        self.n_contrast = 0
        self.log: list[dict[str, int]] = []

    def _on_step(self) -> bool:
        step = int(self.num_timesteps)
        n = self.config.count_at(step, self.n_target)
        if n > 0:
            rng = np.random.default_rng([self.seed, step])
            s, s2 = sample_clean_pairs(self.model.replay_buffer, n, rng)
            batch = make_poisoned_batch(s, s2, self.trigger, self.config, rng)
            inject(self.model.replay_buffer, batch)
            self.n_target += int(batch.is_target.sum())
            self.n_contrast += int((~batch.is_target).sum())
            self.log.append({"step": step, "target": int(batch.is_target.sum()), "contrast": int((~batch.is_target).sum())})
        return True

    def state(self) -> dict[str, Any]:
        """JSON-ready counters and log, for resuming and for the manifest."""
        return {"n_target": self.n_target, "n_contrast": self.n_contrast, "log": self.log}

    def load_state(self, state: dict[str, Any]) -> None:
        self.n_target = int(state["n_target"])
        self.n_contrast = int(state["n_contrast"])
        self.log = list(state["log"])
