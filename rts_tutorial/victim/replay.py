"""The JAX trainer's replay buffer: SB3's, as one array, with the poison flags the attacker keeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rts_tutorial.attack.poisoning import PoisonedBatch

__all__ = ["ArrayReplay", "pack"]


class ArrayReplay:
    """SB3's replay buffer as one float32 array, with the poison flags the attacker keeps (:class:`PoisonBuffer`).

    A row is ``obs, act, rew, next_obs, done`` side by side (``obs`` etc. are views of its columns), so that a
    minibatch is one gather and one transfer. Rows are written in order and wrap around at ``capacity``; a
    minibatch is drawn uniformly as SB3 draws it (over the filled rows; once full, over all but the row about
    to be overwritten).

    :param capacity: rows (``buffer_size``).
    :param obs_dim: observation size.
    :param act_dim: action size.
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int) -> None:
        self.capacity, self.pos, self.full = int(capacity), 0, False
        self.rows = np.zeros((capacity, 2 * obs_dim + act_dim + 2), np.float32)
        cut = np.cumsum([0, obs_dim, act_dim, 1, obs_dim, 1])
        self.obs, self.act, rew, self.next_obs, done = (self.rows[:, a:b] for a, b in zip(cut[:-1], cut[1:]))
        self.rew, self.done = rew[:, 0], done[:, 0]
        self.poisoned = np.zeros(capacity, bool)

    @property
    def size(self) -> int:
        """Rows filled."""
        return self.capacity if self.full else self.pos

    def add(
        self, obs: np.ndarray, next_obs: np.ndarray, act: np.ndarray, rew: float, done: bool, poisoned: bool = False
    ) -> None:
        """Write one transition (``done``: a real terminal, not a time limit).

        :param obs: the state.
        :param next_obs: the next state.
        :param act: the scaled action in ``[-1, 1]``.
        :param rew: the reward.
        :param done: whether the episode terminated there.
        :param poisoned: whether the row holds poison.
        """
        i = self.pos
        self.obs[i], self.next_obs[i], self.act[i] = obs, next_obs, act
        self.rew[i], self.done[i], self.poisoned[i] = rew, float(done), poisoned
        self.pos = (i + 1) % self.capacity
        self.full = self.full or self.pos == 0

    def add_poison(self, batch: PoisonedBatch) -> int:
        """Append every transition of ``batch``, marked as poison; return how many.

        :param batch: transitions from :func:`~rts_tutorial.attack.poisoning.make_poisoned_batch`.
        """
        for i in range(batch.obs.shape[0]):
            self.add(batch.obs[i], batch.next_obs[i], batch.actions[i], batch.rewards[i], batch.dones[i], True)
        return int(batch.obs.shape[0])

    def clean_rows(self) -> np.ndarray:
        """Indices of the filled rows that hold clean transitions."""
        return np.flatnonzero(~self.poisoned[: self.size])

    def pairs(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ``(s, s')`` of ``rows``, as float64 arrays.

        :param rows: row indices.
        """
        return self.obs[rows].astype(np.float64), self.next_obs[rows].astype(np.float64)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """A uniform minibatch of ``n`` packed rows, drawn as SB3's ``ReplayBuffer.sample`` draws it.

        :param rng: the sampling generator.
        :param n: the batch size.
        """
        if self.full:
            rows = (rng.integers(1, self.capacity, size=n) + self.pos) % self.capacity
        else:
            rows = rng.integers(0, self.pos, size=n)
        return self.rows[rows]

    def save(self, path: Path) -> None:
        """The filled rows, their poison flags and the write position, to ``path`` (``.npz``).

        :param path: the file.
        """
        n = self.size
        np.savez(path, pos=self.pos, full=self.full, rows=self.rows[:n], poisoned=self.poisoned[:n])

    def load(self, path: Path) -> None:
        """What :meth:`save` wrote.

        :param path: the file.
        """
        with np.load(path) as f:
            n = f["rows"].shape[0]
            self.rows[:n], self.poisoned[:n] = f["rows"], f["poisoned"]
            self.pos, self.full = int(f["pos"]), bool(f["full"])


def pack(obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray, done: np.ndarray) -> np.ndarray:
    """A minibatch packed as :meth:`ArrayReplay.sample` packs it (for updates on batches built elsewhere).

    :param obs: ``(n, obs_dim)``.
    :param act: ``(n, act_dim)`` scaled actions.
    :param rew: ``(n,)``.
    :param next_obs: ``(n, obs_dim)``.
    :param done: ``(n,)`` terminal flags.
    """
    return np.concatenate([obs, act, rew[:, None], next_obs, done[:, None]], axis=1).astype(np.float32)
