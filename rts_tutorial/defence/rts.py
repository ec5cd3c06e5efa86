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

What happens after a flag is the *recovery rule* (:class:`Recovery`): ``paper`` (the paper's
Algorithm 1, the default) keeps rolling the model from its own predictions until an observation
matches one again, which may be never (the *lock-out*: one accepted sub-threshold perturbation
puts ``x`` off the true state, every true observation after it is then flagged, and the agent
acts open loop on predictions until it falls); ``resync`` also trusts the observed stream again
once it has been self-consistent under ``T`` for a few steps. :class:`Screen` is the defender's
per-episode state for a batch of rows, used by :class:`RTSDefender` (one row), the lockstep
runner (many) and the white-box attacker who simulates the defender.

Taught in notebooks 03, 04 and 10.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from rts_tutorial.config import RECOVERY_RULES, DefenderConfig, default_of
from rts_tutorial.errors import bad_value

if TYPE_CHECKING:  # types only: the decision needs no training code and no data collection
    from rts_tutorial.defence.data import Transitions
    from rts_tutorial.defence.dynamics import DynamicsModel

__all__ = ["ObservationBox", "rts_step", "predict_next", "Recovery", "Defence", "Decision", "Screen"]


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

    def contains(self, obs: np.ndarray) -> bool | np.ndarray:
        """Whether every dimension of ``obs`` lies inside the box (per row for a batch).

        :param obs: an observation ``(obs_dim,)`` or a batch ``(n, obs_dim)``.
        """
        inside = ((obs >= self.low) & (obs <= self.high)).all(axis=-1)
        return bool(inside) if np.ndim(inside) == 0 else inside


def rts_step(
    seen: np.ndarray,
    prediction: np.ndarray | None,
    threshold: float | np.ndarray,
    box: ObservationBox | None,
    initial_state: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The RTS decision (the paper's Algorithm 1, plus range and finiteness checks) for a batch of rows.

    A row is *flagged* when it is not finite, when it lies outside ``box``, or when its squared L2
    distance to ``prediction`` exceeds ``threshold``; a flagged row is replaced by its prediction
    (by ``initial_state`` on the first step, which has no prediction). What comes back is what the
    agent acts on, and it seeds the next prediction. :class:`RTSDefender` calls this with one row;
    :mod:`rts_tutorial.lockstep` with many.

    :param seen: arriving observations ``(n, obs_dim)``, float64.
    :param prediction: ``T(x_{t-1}, a_{t-1})`` per row ``(n, obs_dim)``, or ``None`` on the first step.
    :param threshold: squared-L2 threshold (a scalar, or one per row ``(n,)``).
    :param box: plausible observation range (``None``: no range check).
    :param initial_state: stand-in for a flagged first observation ``(obs_dim,)``.
    :return: ``(acted, flagged, distance)``: ``(n, obs_dim)``, ``(n,)`` bool, and ``(n,)`` squared
        distances (``inf`` for a non-finite row), or ``None`` on the first step.
    """
    finite = np.isfinite(seen).all(axis=1)
    flagged = ~finite
    distance = None
    if prediction is not None:
        with np.errstate(over="ignore", invalid="ignore"):
            distance = np.sum((seen - prediction) ** 2, axis=1)
        distance = np.where(np.isfinite(distance), distance, np.inf)
        flagged = flagged | (distance > threshold)
    if box is not None:
        with np.errstate(invalid="ignore"):
            flagged = flagged | ~box.contains(np.where(finite[:, None], seen, 0.0))
    fallback = prediction if prediction is not None else np.broadcast_to(initial_state, seen.shape)
    return np.where(flagged[:, None], fallback, seen), flagged, distance


def predict_next(predict: Callable, state: np.ndarray, action: np.ndarray) -> np.ndarray:
    """``T(x_{t-1}, a_{t-1})`` per row; a row the model maps to a non-finite value keeps its last state.

    :param predict: the dynamics model's ``predict(states, actions)`` (or its ``frozen_predict()``).
    :param state: what the agent acted on last ``(n, obs_dim)``.
    :param action: the action it took ``(n, act_dim)``.
    """
    prediction = predict(state, action)
    return np.where(np.isfinite(prediction).all(axis=-1, keepdims=True), prediction, state)


@dataclass(frozen=True)
class Recovery:
    """What the defender does after it flags an observation.

    - ``"paper"`` (the paper's Algorithm 1): the agent gets the prediction ``p_t``, which becomes
      ``x_t``; the next observation is compared with ``T(x_t, a_t)``. Once ``x`` is off the true
      state, by an accepted perturbation or an inaccurate model, every later true observation may
      be flagged and the defender never comes back (the lock-out).
    - ``"resync"``: besides the check against the prediction, the defender checks the *observed*
      stream against itself: the observed transition ``o_{t-1} -> o_t`` is *self-consistent* when
      both observations are finite and inside the range box and ``||o_t - T(o_{t-1}, a_{t-1})||^2
      <= threshold`` (the same threshold: on clean data it is the same one-step error, so a clean
      stream is self-consistent at the calibrated rate). A flagged observation that ends ``window``
      consecutive self-consistent transitions is accepted: the defender resynchronises on it. After
      a one-step perturbation the true stream is self-consistent again from the second clean step,
      so the defender runs open loop for about ``window`` steps instead of until the agent falls.

    What an attacker who knows ``resync`` can do: anything self-consistent under ``T`` is trusted
    after ``window`` steps, so (1) a *persistent* edit that ``T`` carries along (e.g. a constant
    offset on a slowly varying dimension) is accepted as if undefended, where the paper's rule
    would run open loop; (2) re-perturbing every ``window + 2`` steps re-locks the defender each time
    it resynchronises; (3) an attacker who knows ``T`` can write ``T``'s own predictions (plus a
    nudge under the threshold) and is never flagged under either rule: no rule built on ``T`` can
    tell a stream faked with ``T`` from a real one (:class:`~rts_tutorial.attack.HijackAttack`).
    A persistent out-of-range trigger (the paper's) is never accepted: the box check is not relaxed.

    :param rule: ``"paper"`` or ``"resync"`` (:data:`rts_tutorial.config.RECOVERY_RULES`).
    :param window: ``resync`` only: consecutive self-consistent observed transitions needed (>= 1).
    """

    rule: str = default_of(DefenderConfig, "recovery")
    window: int = default_of(DefenderConfig, "resync_window")

    def __post_init__(self) -> None:
        if self.rule not in RECOVERY_RULES:
            raise bad_value("recovery", self.rule, f"one of {list(RECOVERY_RULES)}")
        if isinstance(self.window, bool) or not isinstance(self.window, (int, np.integer)) or self.window < 1:
            raise bad_value("resync_window", self.window, "an integer >= 1")

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description."""
        return {"rule": self.rule, "window": int(self.window) if self.rule == "resync" else None}


@dataclass(frozen=True)
class Defence:
    """Everything the RTS defender is: its model, operating point, range box, reset stand-in and recovery rule.

    :param model: the dynamics model ``T``.
    :param threshold: squared-L2 threshold (``inf``: no distance test, as in the box-only baselines).
    :param box: plausible observation range (``None``: no range check).
    :param initial_state: stand-in for a flagged first observation.
    :param recovery: what a flag leads to (:class:`Recovery`).
    :param screen_class: its per-episode state machine (``None``: :class:`Screen`; a baseline's subclass,
        :mod:`rts_tutorial.defence.baselines`).
    """

    model: DynamicsModel
    threshold: float
    box: ObservationBox | None
    initial_state: np.ndarray
    recovery: Recovery = Recovery()
    screen_class: type[Screen] | None = None

    def screen(self) -> Screen:
        """A fresh :class:`Screen` of this defender (what a white-box attacker simulates, too)."""
        return (self.screen_class or Screen)(self)


@dataclass
class Decision:
    """The defender's verdict on one step, per row.

    :param acted: what the agent acts on ``(n, obs_dim)``.
    :param flagged: rows whose observation was replaced ``(n,)``.
    :param distance: squared distance to the prediction ``(n,)`` (``inf``: not finite), ``None`` on the first step.
    :param resynced: rows flagged by the distance test but accepted by the ``resync`` rule ``(n,)``.
    """

    acted: np.ndarray
    flagged: np.ndarray
    distance: np.ndarray | None
    resynced: np.ndarray


class Screen:
    """The defender's state through an episode, for ``n`` rows at once (one row per episode).

    ``start`` takes the first observations, ``step`` each later one with the actions just taken;
    both return a :class:`Decision` (arrays with one row per episode). The state is ``x`` (what
    each row acted on last) and, for ``resync``, the last observation and the length of the current
    run of self-consistent observed transitions; ``start`` also reads the model's weights for the episode.
    To try another recovery rule, subclass it: override ``start`` to call ``super().start`` and reset your
    own per-row state, and ``step`` to call ``super().step`` and then change
    ``Decision.acted`` / ``flagged`` / ``resynced`` and ``self.x`` (what the next prediction starts
    from); accept only rows :meth:`plausible` allows. ``run_lockstep(..., screen_class=YourScreen)``
    runs it.

    :param defence: the defender.
    """

    def __init__(self, defence: Defence) -> None:
        self.defence = defence
        self.x: np.ndarray | None = None
        self._last_seen: np.ndarray | None = None
        self._last_plausible: np.ndarray | None = None
        self._run: np.ndarray | None = None
        self._predict: Callable | None = None  # the model's prediction, set at each episode's start

    def plausible(self, seen: np.ndarray) -> np.ndarray:
        """Rows that are finite and inside the range box (what a recovery rule may ever accept).

        :param seen: observations ``(n, obs_dim)``, float64.
        """
        finite = np.isfinite(seen).all(axis=1)
        if self.defence.box is None:
            return finite
        with np.errstate(invalid="ignore"):
            return finite & self.defence.box.contains(np.where(finite[:, None], seen, 0.0))

    def start(self, seen: np.ndarray) -> Decision:
        """The first step of an episode: no prediction yet.

        :param seen: the first observations ``(n, obs_dim)``, float64.
        """
        d = self.defence
        acted, flagged, _ = rts_step(seen, None, d.threshold, d.box, d.initial_state)
        self.x = acted
        self._last_seen, self._last_plausible = seen.copy(), self.plausible(seen)
        self._run = np.zeros(len(seen), dtype=np.int64)
        model = d.model  # its weights read once per episode (DynamicsModel.frozen_predict); another model as it is
        self._predict = model.frozen_predict() if hasattr(model, "frozen_predict") else getattr(model, "predict", None)
        return Decision(acted, flagged, None, np.zeros(len(seen), dtype=bool))

    def predict(self, actions: np.ndarray) -> np.ndarray:
        """The prediction ``T(x_{t-1}, a_{t-1})`` of every row's next observation.

        :param actions: the actions just taken ``(n, act_dim)``.
        """
        if self.x is None or self._predict is None:
            raise RuntimeError("Screen.predict called before start (a subclass's start must call super().start)")
        return predict_next(self._predict, self.x, actions)

    def row_threshold(self) -> float | np.ndarray:
        """The distance test's threshold for the step being screened: the defender's, or one per row (a subclass)."""
        return self.defence.threshold

    def step(self, seen: np.ndarray, actions: np.ndarray, prediction: np.ndarray | None = None) -> Decision:
        """Screen the observations that follow ``actions``.

        :param seen: arriving observations ``(n, obs_dim)``, float64.
        :param actions: the actions taken on the previous step ``(n, act_dim)``.
        :param prediction: :meth:`predict` ``(actions)``, if already computed.
        """
        d = self.defence
        if prediction is None:
            prediction = self.predict(actions)
        acted, flagged, distance = rts_step(seen, prediction, self.row_threshold(), d.box, d.initial_state)
        resynced = np.zeros(len(seen), dtype=bool)
        if d.recovery.rule == "resync":
            plausible = self.plausible(seen)
            own = predict_next(self._predict, np.where(self._last_plausible[:, None], self._last_seen, 0.0), actions)
            with np.errstate(over="ignore", invalid="ignore"):
                gap = np.sum((seen - own) ** 2, axis=1)
            consistent = plausible & self._last_plausible & (gap <= d.threshold)
            self._run = np.where(consistent, self._run + 1, 0)
            resynced = flagged & plausible & (self._run >= d.recovery.window)
            acted = np.where(resynced[:, None], seen, acted)
            flagged = flagged & ~resynced
            self._last_seen, self._last_plausible = seen.copy(), plausible
        self.x = acted
        return Decision(acted, flagged, distance, resynced)
