"""Clean-rollout data for the dynamics model: transitions with correct episode boundaries.

:func:`collect_transitions` rolls the (possibly poisoned) victim in a clean environment, with
Gaussian action noise on a stated share of steps, and keeps episode boundaries right: the last
transition of an episode ends in its terminal observation, and the state after ``reset`` starts
the next one (the paper's code overwrote it, giving one wrong transition per episode).
Taught in notebook 02.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rts_tutorial.config import DefenderConfig, default_of
from rts_tutorial.environment import DEFAULT_ENV_ID, make_env
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import Policy
from rts_tutorial.seeds import SEED_BASE, episode_seed

__all__ = ["Transitions", "collect_transitions"]


@dataclass
class Transitions:
    """Clean transitions, row ``i`` is ``(s[i], a[i]) -> s2[i]`` in episode ``episode[i]``."""

    s: np.ndarray  # (n, obs_dim)
    a: np.ndarray  # (n, act_dim)
    s2: np.ndarray  # (n, obs_dim)
    episode: np.ndarray  # (n,) int
    initial_states: np.ndarray  # (n_episodes, obs_dim): what reset returned

    def __len__(self) -> int:
        return int(self.s.shape[0])

    def select(self, mask: np.ndarray) -> "Transitions":
        """The rows where ``mask`` is True, with the initial states of the episodes they belong to.

        :param mask: a boolean array of length ``len(self)``.
        """
        keep_eps = np.unique(self.episode[mask])
        return Transitions(
            self.s[mask],
            self.a[mask],
            self.s2[mask],
            self.episode[mask],
            self.initial_states[np.isin(np.arange(len(self.initial_states)), keep_eps)],
        )

    def split_by_episode(
        self, held_out: float = default_of(DefenderConfig, "held_out"), seed: int = 0
    ) -> tuple["Transitions", "Transitions"]:
        """Split into (training, held-out) so that no episode is in both.

        :param held_out: share of episodes held out.
        :param seed: seeds which episodes are held out.
        """
        if not 0.0 < held_out < 1.0:
            raise bad_value("held_out", held_out, "a fraction in (0, 1)")
        eps = np.unique(self.episode)
        if eps.size < 2:
            raise bad_value("episodes", int(eps.size), "at least 2 episodes to split by episode")
        rng = np.random.default_rng(seed)
        n_hold = max(1, int(round(held_out * eps.size)))
        hold = rng.choice(eps, size=n_hold, replace=False)
        m = np.isin(self.episode, hold)
        return self.select(~m), self.select(m)


def collect_transitions(
    policy: Policy,
    n_transitions: int = default_of(DefenderConfig, "n_transitions"),
    noise_prob: float = default_of(DefenderConfig, "noise_prob"),
    noise_std: float = default_of(DefenderConfig, "noise_std"),
    seed: int = 0,
    env_id: str = DEFAULT_ENV_ID,
    progress: bool = False,
    purpose: str = "dynamics_data",
) -> Transitions:
    """Roll ``policy`` in a clean env until ``n_transitions`` transitions are collected.

    :param policy: the victim (deterministic; its actions are what the defender will see).
    :param n_transitions: how many transitions.
    :param noise_prob: probability, per step, of adding Gaussian noise to the action (paper: 0.01).
    :param noise_std: std of that noise; the action is clipped to the action box.
    :param seed: seeds the noise and the episodes (``SEED_BASE["dynamics_data"] + 1000*seed + i``).
    :param env_id: the Gymnasium task.
    :param progress: show a tqdm bar.
    :param purpose: the episode seed range (``dynamics_data``; ``calibration`` for the calibration set).
    """
    if n_transitions <= 0:
        raise bad_value("n_transitions", n_transitions, "an integer > 0")
    if not 0.0 <= noise_prob <= 1.0:
        raise bad_value("noise_prob", noise_prob, "a probability in [0, 1]")
    rng = np.random.default_rng([seed, 17] if purpose == "dynamics_data" else [seed, 17, SEED_BASE[purpose]])
    env = make_env(env_id, seed=seed)
    low, high = env.action_space.low, env.action_space.high
    S, A, S2, E, init = [], [], [], [], []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_transitions, desc="collecting", leave=False)
    ep = 0
    try:
        while len(S) < n_transitions:
            obs, _ = env.reset(seed=episode_seed(purpose, seed, ep))
            init.append(np.asarray(obs, dtype=np.float64))
            done = False
            while not done and len(S) < n_transitions:
                a = policy.act(obs)
                if rng.random() < noise_prob:
                    a = np.clip(a + rng.normal(0.0, noise_std, size=a.shape), low, high)
                nxt, _, term, trunc, _ = env.step(a)
                S.append(np.asarray(obs, dtype=np.float64))
                A.append(a)
                S2.append(np.asarray(nxt, dtype=np.float64))
                E.append(ep)
                obs = nxt
                done = term or trunc
                if bar is not None:
                    bar.update(1)
            ep += 1
    finally:
        env.close()
        if bar is not None:
            bar.close()
    return Transitions(np.stack(S), np.stack(A), np.stack(S2), np.asarray(E), np.stack(init))
