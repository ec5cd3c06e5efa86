"""The RTS defender as a Gymnasium wrapper between the (attacked) observation and the agent.

One row of :class:`~rts_tutorial.defence.rts.Screen` per step: the same decision the lockstep
runner makes for many episodes at once (:mod:`rts_tutorial.defence.rts` explains it).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import RecordConstructorArgs

from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.defence.rts import Defence, ObservationBox, Recovery, Screen
from rts_tutorial.errors import bad_value

__all__ = ["RTSDefender"]


class RTSDefender(gym.Wrapper, RecordConstructorArgs):
    """Recover Triggered States around an (attacked) environment.

    :param env: the environment whose observations may be attacked.
    :param model: the dynamics model ``T``.
    :param threshold: squared-L2 threshold on ``||o_t - T(x_{t-1}, a_{t-1})||^2``.
    :param box: plausible observation range (``None`` disables the range check).
    :param initial_state: substitute for a flagged first observation.
    :param recovery: what a flag leads to (:class:`Recovery`; default: the paper's rule).
    :param screen_class: the defender's state machine (``None``: :class:`Screen`; a baseline's, see
        :mod:`rts_tutorial.defence.baselines`).

    ``info`` gains ``flagged`` (bool), ``resynced`` (bool: flagged by the distance test but accepted
    by the ``resync`` rule), ``distance`` (squared L2 to the prediction; ``inf`` for an observation
    that is not a finite real vector of the right shape; ``None`` on the first step of an episode,
    which has no prediction) and ``prediction``; counters ``n_steps``, ``n_flagged`` and
    ``n_resynced`` add up over the wrapper's lifetime. The agent always receives a fresh copy of a
    finite float64 vector: editing it in place cannot corrupt the defender's next prediction.

    >>> import torch
    >>> from rts_tutorial.environment import make_env
    >>> model = DynamicsModel(11, 3)
    >>> env = RTSDefender(make_env(), model, threshold=1e9)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["flagged"]
    ((11,), False)
    >>> env.close()
    """

    @classmethod
    def around(cls, env: gym.Env, defence: Defence) -> "RTSDefender":
        """``env`` behind ``defence`` (RTS or a baseline: :class:`Defence` holds everything it is).

        :param env: the (attacked) environment.
        :param defence: the defender.
        """
        d = defence
        return cls(env, d.model, d.threshold, d.box, d.initial_state, d.recovery, d.screen_class)

    def __init__(
        self,
        env: gym.Env,
        model: DynamicsModel,
        threshold: float,
        box: ObservationBox | None = None,
        initial_state: np.ndarray | None = None,
        recovery: Recovery | None = None,
        screen_class: type[Screen] | None = None,
    ) -> None:
        gym.Wrapper.__init__(self, env)
        if not isinstance(threshold, (int, float, np.integer, np.floating)) or not threshold > 0:
            raise bad_value("threshold", threshold, "a squared-L2 distance > 0 (inf: no distance test)")
        if recovery is not None and not isinstance(recovery, Recovery):
            raise bad_value("recovery", recovery, "a Recovery (rule 'paper' or 'resync')")
        self.obs_dim = int(model.obs_dim)
        start = np.zeros(self.obs_dim) if initial_state is None else np.asarray(initial_state, dtype=np.float64)
        self.defence = Defence(model, float(threshold), box, start, recovery or Recovery(), screen_class)
        # what rebuilds this wrapper from the env's spec: the defender, with its defaults filled in
        RecordConstructorArgs.__init__(self, **{f.name: getattr(self.defence, f.name) for f in fields(Defence)})
        self.screen = self.defence.screen()
        self.n_steps = 0
        self.n_flagged = 0
        self.n_resynced = 0

    # The defender's parts, read from its one Defence (read-only: a changed threshold would not reach the screen).
    @property
    def model(self) -> DynamicsModel:
        """The dynamics model ``T``."""
        return self.defence.model

    @property
    def threshold(self) -> float:
        """The squared-L2 threshold."""
        return self.defence.threshold

    @property
    def box(self) -> ObservationBox | None:
        """The plausible observation range (``None``: no range check)."""
        return self.defence.box

    @property
    def initial_state(self) -> np.ndarray:
        """The stand-in for a flagged first observation."""
        return self.defence.initial_state

    @property
    def recovery(self) -> Recovery:
        """What a flag leads to."""
        return self.defence.recovery

    @property
    def state(self) -> np.ndarray | None:
        """What the agent acted on last (``x_{t-1}``), or ``None`` before the first ``reset``."""
        return None if self.screen.x is None else self.screen.x[0]

    def _valid(self, obs: Any) -> np.ndarray | None:
        """The observation as a fresh float64 vector if it is acceptable, else ``None``.

        Acceptable: a real-valued numeric array (NumPy integer dtype or floating up to float64, or a list /
        tuple of Python ``int`` / ``float``) of shape ``(obs_dim,)`` whose values are finite as float64. Everything else
        (strings, numeric strings, objects, complex numbers, booleans, other shapes) is an attack or a
        broken sensor and is flagged; nothing is converted silently.
        """
        if isinstance(obs, (list, tuple)):
            if not all(
                isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))
                for v in obs
            ):
                return None
            try:
                with np.errstate(over="ignore", invalid="ignore"):
                    obs = np.array(obs, dtype=np.float64)
            except (OverflowError, ValueError):
                return None
        if not isinstance(obs, np.ndarray) or obs.shape != (self.obs_dim,):
            return None
        if not (obs.dtype.kind in "iu" or (obs.dtype.kind == "f" and obs.dtype.itemsize <= 8)):
            return None  # strings, objects, complex, bool, extended precision
        with np.errstate(over="ignore", invalid="ignore"):
            arr = obs.astype(np.float64, copy=True)
        return arr if np.all(np.isfinite(arr)) else None

    def _screen(self, obs: Any, action: Any | None, info: dict[str, Any]) -> np.ndarray:
        """Flag or pass ``obs`` (:class:`Screen`); return what the agent acts on (a finite float vector, a copy)."""
        arr = self._valid(obs)
        seen = np.full((1, self.obs_dim), np.nan) if arr is None else arr[None]
        if action is None:
            prediction, decision = None, self.screen.start(seen)
        else:
            actions = np.asarray(action, dtype=np.float64).reshape(1, -1)
            prediction = self.screen.predict(actions)
            decision = self.screen.step(seen, actions, prediction)
        self.n_steps += 1
        self.n_flagged += int(decision.flagged[0])
        self.n_resynced += int(decision.resynced[0])
        info["flagged"] = bool(decision.flagged[0])
        info["resynced"] = bool(decision.resynced[0])
        distance = decision.distance
        # None on the first step (no prediction to compare with); inf for an unacceptable observation
        info["distance"] = float("inf") if arr is None else (None if distance is None else float(distance[0]))
        info["prediction"] = None if prediction is None else prediction[0].copy()
        return decision.acted[0].copy()

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        info = dict(info)
        return self._screen(obs, None, info), info

    def step(self, action: Any):
        if self.screen.x is None:
            raise RuntimeError("RTSDefender.step called before reset")
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        return self._screen(obs, action, info), reward, terminated, truncated, info
