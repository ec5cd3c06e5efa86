"""The RTS defender: predict, compare, recover. A Gymnasium wrapper between observation and agent.

At every step the defender predicts the arriving observation from the last state the agent acted
on and the action it took, ``p = T(x_{t-1}, a_{t-1})``. The observation ``o_t`` is *flagged* when

- it is not a finite vector of the right shape (NaN, inf, wrong shape: always an attack), or
- it lies outside the clean data's range by more than a margin, or
- ``||o_t - p||_2^2 > threshold``.

A flagged observation never reaches the agent: it gets ``p`` instead, and ``p`` becomes
``x_t``, the seed of the next prediction, so consecutive recoveries compound (as in the paper).
At ``reset`` there is no prediction yet; a flagged first observation is replaced by the mean
initial state of the clean data.

Taught in notebooks 04 and 05.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import RecordConstructorArgs

from rts_tutorial.config import DefenderConfig, default_of
from rts_tutorial.defence.data import Transitions
from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.errors import bad_value

__all__ = ["calibrate_threshold", "one_step_sq_errors", "ObservationBox", "RTSDefender"]


def one_step_sq_errors(model: DynamicsModel, data: Transitions) -> np.ndarray:
    """Squared L2 one-step prediction errors ``||T(s,a) - s'||^2`` on clean ``data``.

    :param model: the dynamics model.
    :param data: clean transitions (held out from training, for calibration).
    """
    return ((model.predict(data.s, data.a) - data.s2) ** 2).sum(axis=1)


def calibrate_threshold(clean_errors: np.ndarray, fpr: float = default_of(DefenderConfig, "target_fpr")) -> float:
    """The threshold whose false-positive rate on ``clean_errors`` is at most ``fpr``.

    It is the smallest observed error ``e`` with ``mean(clean_errors > e) <= fpr`` (an order
    statistic, so the empirical rate never exceeds the target). Use *held-out* clean errors.

    :param clean_errors: squared one-step errors on held-out clean transitions.
    :param fpr: the target false-positive rate, in (0, 1).

    >>> calibrate_threshold(np.arange(1000.0), fpr=0.01)
    989.0
    """
    e = np.sort(np.asarray(clean_errors, dtype=np.float64))
    if e.size == 0 or not np.all(np.isfinite(e)):
        raise bad_value("clean_errors", f"array of size {e.size}", "a non-empty array of finite errors")
    if not 0.0 < fpr < 1.0:
        raise bad_value("fpr", fpr, "a rate in (0, 1)")
    k = int(np.ceil((1.0 - fpr) * e.size)) - 1  # at most floor(fpr*n) errors lie above e[k]
    return float(e[min(max(k, 0), e.size - 1)])


@dataclass(frozen=True)
class ObservationBox:
    """Per-dimension plausible range: clean ``[min, max]`` widened by ``margin`` times the span.

    :param low: lower bounds, shape ``(obs_dim,)``.
    :param high: upper bounds, shape ``(obs_dim,)``.
    """

    low: np.ndarray
    high: np.ndarray

    @classmethod
    def from_data(cls, data: Transitions, margin: float = default_of(DefenderConfig, "box_margin")) -> "ObservationBox":
        """The box of the states in ``data``, widened by ``margin`` times each dimension's span.

        :param data: clean (training) transitions.
        :param margin: widening, as a share of the span.
        """
        both = np.concatenate([data.s, data.s2])
        lo, hi = both.min(0), both.max(0)
        span = np.maximum(hi - lo, 1e-3)
        return cls(lo - margin * span, hi + margin * span)

    def contains(self, obs: np.ndarray) -> bool:
        """Whether every dimension of ``obs`` lies inside the box.

        :param obs: an observation ``(obs_dim,)``.
        """
        return bool(np.all(obs >= self.low) and np.all(obs <= self.high))


class RTSDefender(gym.Wrapper, RecordConstructorArgs):
    """Recover Triggered States around an (attacked) environment.

    :param env: the environment whose observations may be attacked.
    :param model: the dynamics model ``T``.
    :param threshold: squared-L2 threshold on ``||o_t - T(x_{t-1}, a_{t-1})||^2``.
    :param box: plausible observation range (``None`` disables the range check).
    :param initial_state: substitute for a flagged first observation.

    ``info`` gains ``flagged`` (bool), ``distance`` (squared L2 to the prediction; ``inf`` for an
    observation that is not a finite real vector of the right shape; ``None`` on the first step of
    an episode, which has no prediction) and ``prediction``; counters ``n_steps`` and ``n_flagged``
    add up over the wrapper's lifetime. The agent always receives a fresh copy of a finite float64
    vector: editing it in place cannot corrupt the defender's next prediction.

    >>> import torch
    >>> from rts_tutorial.environment import make_env
    >>> model = DynamicsModel(11, 3)
    >>> env = RTSDefender(make_env(), model, threshold=1e9)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["flagged"]
    ((11,), False)
    >>> env.close()
    """

    def __init__(
        self,
        env: gym.Env,
        model: DynamicsModel,
        threshold: float,
        box: ObservationBox | None = None,
        initial_state: np.ndarray | None = None,
    ) -> None:
        RecordConstructorArgs.__init__(self, model=model, threshold=threshold, box=box, initial_state=initial_state)
        gym.Wrapper.__init__(self, env)
        if (
            not isinstance(threshold, (int, float, np.integer, np.floating))
            or not np.isfinite(threshold)
            or threshold <= 0
        ):
            raise bad_value("threshold", threshold, "a finite squared-L2 distance > 0")
        self.model, self.threshold, self.box = model, float(threshold), box
        self.obs_dim = int(model.obs_dim)
        self.initial_state = (
            np.zeros(self.obs_dim) if initial_state is None else np.asarray(initial_state, dtype=np.float64)
        )
        self.state: np.ndarray | None = None
        self.n_steps = 0
        self.n_flagged = 0

    def _valid(self, obs: Any) -> np.ndarray | None:
        """The observation as a fresh float64 vector if it is acceptable, else ``None``.

        Acceptable: a real-valued numeric array (NumPy floating or integer dtype, or a list / tuple of
        Python ``int`` / ``float``) of shape ``(obs_dim,)`` with only finite values. Everything else
        (strings, numeric strings, objects, complex numbers, booleans, other shapes) is an attack or a
        broken sensor and is flagged; nothing is converted silently.
        """
        if isinstance(obs, (list, tuple)):
            if not all(
                isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))
                for v in obs
            ):
                return None
            obs = np.array(obs, dtype=np.float64)
        if not isinstance(obs, np.ndarray) or obs.dtype.kind not in "fiu" or obs.shape != (self.obs_dim,):
            return None
        arr = obs.astype(np.float64, copy=True)
        return arr if np.all(np.isfinite(arr)) else None

    def _screen(self, obs: Any, prediction: np.ndarray | None, info: dict[str, Any]) -> np.ndarray:
        """Flag or pass ``obs``; return what the agent acts on (always a finite float vector, a copy)."""
        arr = self._valid(obs)
        dist: float | None = None
        if arr is None:
            flagged, dist = True, float("inf")
        else:
            if prediction is not None:
                with np.errstate(over="ignore", invalid="ignore"):
                    dist = float(np.sum((arr - prediction) ** 2))
                dist = dist if np.isfinite(dist) else float("inf")
            flagged = (dist is not None and dist > self.threshold) or (
                self.box is not None and not self.box.contains(arr)
            )
        fallback = prediction if prediction is not None else self.initial_state
        self.state = fallback.copy() if flagged else arr
        self.n_steps += 1
        self.n_flagged += int(flagged)
        info["flagged"] = bool(flagged)
        info["distance"] = dist  # None on the first step: there is no prediction to compare with
        info["prediction"] = None if prediction is None else prediction.copy()
        return self.state.copy()

    def _predict(self, action: Any) -> np.ndarray:
        """``T(x_{t-1}, a_{t-1})``; if the model returns a non-finite value, the last state stands in."""
        prediction = self.model.predict(self.state, np.asarray(action, dtype=np.float64))
        return prediction if np.all(np.isfinite(prediction)) else self.state.copy()

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        info = dict(info)
        return self._screen(obs, None, info), info

    def step(self, action: Any):
        if self.state is None:
            raise RuntimeError("RTSDefender.step called before reset")
        prediction = self._predict(action)
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        return self._screen(obs, prediction, info), reward, terminated, truncated, info
