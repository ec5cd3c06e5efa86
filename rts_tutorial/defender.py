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

from rts_tutorial.dynamics import DynamicsModel, Transitions
from rts_tutorial.errors import bad_value

__all__ = ["PAPER_THRESHOLD", "calibrate_threshold", "one_step_sq_errors", "ObservationBox", "RTSDefender"]

#: The paper's code: ``MSELoss(pred, obs) > 10`` over 11 dims, i.e. squared L2 > 110.
PAPER_THRESHOLD = 110.0


def one_step_sq_errors(model: DynamicsModel, data: Transitions) -> np.ndarray:
    """Squared L2 one-step prediction errors ``||T(s,a) - s'||^2`` on clean ``data``."""
    return ((model.predict(data.s, data.a) - data.s2) ** 2).sum(axis=1)


def calibrate_threshold(clean_errors: np.ndarray, fpr: float = 0.01) -> float:
    """The threshold whose false-positive rate on ``clean_errors`` is at most ``fpr``.

    It is the smallest observed error ``e`` with ``mean(clean_errors > e) <= fpr`` (an order
    statistic, so the empirical rate never exceeds the target). Use *held-out* clean errors.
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
    """Per-dimension plausible range: clean ``[min, max]`` widened by ``margin`` times the span."""

    low: np.ndarray
    high: np.ndarray

    @classmethod
    def from_data(cls, data: Transitions, margin: float = 0.5) -> "ObservationBox":
        both = np.concatenate([data.s, data.s2])
        lo, hi = both.min(0), both.max(0)
        span = np.maximum(hi - lo, 1e-3)
        return cls(lo - margin * span, hi + margin * span)

    def contains(self, obs: np.ndarray) -> bool:
        return bool(np.all(obs >= self.low) and np.all(obs <= self.high))


class RTSDefender(gym.Wrapper):
    """Recover Triggered States around an (attacked) environment.

    :param env: the environment whose observations may be attacked.
    :param model: the dynamics model ``T``.
    :param threshold: squared-L2 threshold on ``||o_t - T(x_{t-1}, a_{t-1})||^2``.
    :param box: plausible observation range (``None`` disables the range check).
    :param initial_state: substitute for a flagged first observation.

    ``info`` gains ``flagged`` (bool), ``distance`` (squared L2, ``inf`` for a non-finite or
    misshapen observation) and ``prediction``; counters ``n_steps`` and ``n_flagged`` add up over
    the wrapper's lifetime.
    """

    def __init__(self, env: gym.Env, model: DynamicsModel, threshold: float, box: ObservationBox | None = None,
                 initial_state: np.ndarray | None = None) -> None:
        super().__init__(env)
        if not np.isfinite(threshold) or threshold <= 0:
            raise bad_value("threshold", threshold, "a finite squared-L2 distance > 0")
        self.model, self.threshold, self.box = model, float(threshold), box
        self.obs_dim = int(model.obs_dim)
        self.initial_state = (np.zeros(self.obs_dim) if initial_state is None
                              else np.asarray(initial_state, dtype=np.float64))
        self.state: np.ndarray | None = None
        self.n_steps = 0
        self.n_flagged = 0

    def _valid(self, obs: Any) -> np.ndarray | None:
        """The observation as a float vector if it is finite and of the right shape, else ``None``."""
        try:
            arr = np.asarray(obs, dtype=np.float64)
        except (TypeError, ValueError):
            return None
        if arr.shape != (self.obs_dim,) or not np.all(np.isfinite(arr)):
            return None
        return arr

    def _screen(self, obs: Any, prediction: np.ndarray | None, info: dict[str, Any]) -> np.ndarray:
        arr = self._valid(obs)
        if arr is None:
            flagged, dist = True, float("inf")
        else:
            dist = float(((arr - prediction) ** 2).sum()) if prediction is not None else 0.0
            flagged = dist > self.threshold or (self.box is not None and not self.box.contains(arr))
        fallback = prediction if prediction is not None else self.initial_state
        out = fallback.copy() if flagged else arr
        self.n_steps += 1
        self.n_flagged += int(flagged)
        info["flagged"] = bool(flagged)
        info["distance"] = dist
        info["prediction"] = None if prediction is None else prediction.copy()
        self.state = out
        return out

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        info = dict(info)
        return self._screen(obs, None, info), info

    def step(self, action: Any):
        if self.state is None:
            raise RuntimeError("RTSDefender.step called before reset")
        prediction = self.model.predict(self.state, np.asarray(action, dtype=np.float64))
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        return self._screen(obs, prediction, info), reward, terminated, truncated, info
