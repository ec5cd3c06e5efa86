"""Baseline defenders: what RTS is measured against. Each is a :class:`~rts_tutorial.defence.rts.Defence`.

Every baseline runs through the same wrapper, lockstep runner, cells, ``evaluate`` and studies as
RTS, because it *is* a :class:`Defence` (a predictor, a threshold, the range box, the reset
stand-in, a recovery rule and its :class:`Screen`). The range box and the reset stand-in are the
victim's RTS ones (fitted on the same clean training transitions); a threshold, where there is one,
is calibrated by the same rule on the same clean calibration transitions
(:mod:`rts_tutorial.defence.baseline_store`).

- ``box-hold`` (:func:`box_hold`): flag by the range box and the finiteness check only; the agent acts
  on the last accepted observation (zero-order hold). Assumes a trigger leaves the box; an attacker
  who knows it stays inside the box and is never flagged.
- ``box-extrapolate`` (:func:`box_extrapolate`): the same flags; the agent acts on a constant-velocity
  extrapolation of the last two observations it acted on (:class:`ExtrapolationScreen`). Assumes
  the state moves smoothly over a few steps; the same in-box attacker defeats it.
- ``linear``: RTS's detection and recovery with a ridge-regression dynamics model in place of the MLP.
  Assumes the dynamics are nearly linear one step ahead; an attacker who knows the model can move
  along the directions it predicts badly, where its calibrated threshold is wide.
- ``ensemble`` (:class:`EnsembleModel`, :class:`EnsembleScreen`): the mean prediction of several
  dynamics models; the threshold scales with their disagreement, as model-based RL's ensembles use
  it for uncertainty, clipped to the clean data's range of disagreement. Assumes the members disagree
  where the model is unsure; an attacker who knows the members perturbs where they agree wrongly, or
  drives the state where they disagree (a threshold up to the ceiling's).
- ``activation`` (:mod:`rts_tutorial.defence.activation`): a published defence of another
  family, after Vyas, Hicks & Mavroudis, "Mitigating Deep Reinforcement Learning Backdoors in the Neural
  Activation Space" (2024, arXiv:2407.15168): a detector trained on clean samples only, watching the
  policy network's own activations, which differ when a trigger is present however well the trigger
  blends into the observations. Here: a Gaussian fitted to the victim's last-hidden-layer activations
  on clean training states (covariance shrunk towards a multiple of the identity); the score is the
  squared Mahalanobis distance, its threshold calibrated at the same rates; a flagged observation is
  replaced by the last accepted one (as box + hold), so what it adds over box + hold is its detection.
  It needs no dynamics model and does not look at time at all. Assumes a trigger moves the activations
  off the clean manifold; an attacker who knows the detector picks a trigger (or a backdoor) whose
  activations stay typical, e.g. by poisoning with an activation-matching penalty, and a frozen or
  replayed sensor, whose observations are all clean-looking, passes it by construction.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rts_tutorial.config import BASELINE_DEFENDERS
from rts_tutorial.defence.rts import Decision, Defence, ObservationBox, Recovery, Screen
from rts_tutorial.errors import bad_value

__all__ = [
    "BASELINE_DEFENDERS",
    "BASELINE_OPTIONS",
    "HoldModel",
    "ExtrapolationScreen",
    "EnsembleModel",
    "EnsembleScreen",
    "box_hold",
    "box_extrapolate",
    "ensemble_scores",
]

#: The defender options each baseline uses (``evaluate`` refuses the others: they would do nothing). The box
#: baselines have no threshold and accept every plausible observation (so no recovery rule changes them);
#: the ridge model has no seeds; the ensemble uses all its members and the paper's recovery rule only.
BASELINE_OPTIONS: dict[str, tuple[str, ...]] = {
    "box-hold": (),
    "box-extrapolate": (),
    "linear": ("operating_point", "recovery", "resync_window"),
    "ensemble": ("recipe", "operating_point"),
    "activation": ("operating_point",),
}


class HoldModel:
    """The prediction of the box-only baselines: ``T(x, a) = x`` (nothing changes).

    :param obs_dim: observation size.
    :param act_dim: action size.
    """

    def __init__(self, obs_dim: int, act_dim: int) -> None:
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)

    def predict(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``s`` as float64 (a copy), for one state or a batch.

        :param s: a state ``(obs_dim,)`` or states ``(n, obs_dim)``.
        :param a: the matching action(s) (unused).
        """
        return np.array(s, dtype=np.float64)


class ExtrapolationScreen(Screen):
    """Predict by constant velocity: ``p_t = x_{t-1} + (x_{t-1} - x_{t-2})`` from what the agent acted on.

    After a flag the agent gets ``p_t``, which becomes ``x_t``, so the extrapolation continues in a
    straight line from the last two accepted observations until one is accepted again, clipped to the
    range box (a long burst never walks the stand-in out of it). On the first step after a reset there
    is one state only, and the prediction holds it.
    """

    def start(self, seen: np.ndarray) -> Decision:
        decision = super().start(seen)
        self._previous = self.x.copy()
        return decision

    def predict(self, actions: np.ndarray) -> np.ndarray:
        if self.x is None:
            raise RuntimeError("Screen.predict called before start")
        with np.errstate(over="ignore", invalid="ignore"):
            p = 2.0 * self.x - self._previous
        p = np.where(np.isfinite(p).all(axis=-1, keepdims=True), p, self.x)  # never a non-finite stand-in
        box = self.defence.box
        return p if box is None else np.clip(p, box.low, box.high)  # nor one outside the plausible range

    def step(self, seen: np.ndarray, actions: np.ndarray, prediction: np.ndarray | None = None) -> Decision:
        before = self.x.copy() if self.x is not None else None
        decision = super().step(seen, actions, prediction)
        self._previous = before
        return decision


def _no_distance_test(obs_dim: int, act_dim: int, box: ObservationBox, initial_state: np.ndarray) -> dict:
    return {
        "model": HoldModel(obs_dim, act_dim),
        "threshold": float("inf"),
        "box": box,
        "initial_state": np.asarray(initial_state, dtype=np.float64),
    }


def box_hold(box: ObservationBox, initial_state: np.ndarray, act_dim: int, recovery: Recovery | None = None) -> Defence:
    """The box + hold baseline: flag out-of-box or non-finite observations, act on the last accepted one.

    :param box: the victim's range box (the RTS defender's, from the same clean data).
    :param initial_state: the stand-in for a flagged first observation.
    :param act_dim: action size.
    :param recovery: the recovery rule (``resync`` changes nothing: a box-only defender accepts every plausible row).
    """
    return Defence(**_no_distance_test(len(box.low), act_dim, box, initial_state), recovery=recovery or Recovery())


def box_extrapolate(
    box: ObservationBox, initial_state: np.ndarray, act_dim: int, recovery: Recovery | None = None
) -> Defence:
    """The box + extrapolate baseline: the box + hold flags, recovered by constant-velocity extrapolation.

    Parameters as :func:`box_hold`.
    """
    fields = _no_distance_test(len(box.low), act_dim, box, initial_state)
    return Defence(**fields, recovery=recovery or Recovery(), screen_class=ExtrapolationScreen)


class EnsembleModel:
    """Several dynamics models as one: the mean prediction, and the members' disagreement.

    :param members: models with ``predict(s, a)`` and ``obs_dim`` / ``act_dim`` (at least two).
    :param floor: the smallest disagreement the threshold scales with (so that members that agree
        exactly cannot shrink the threshold to nothing); calibrated on clean data.
    :param ceiling: the largest (so that an attacker who steers the state where the members disagree
        cannot widen the threshold without bound); calibrated on clean data.
    """

    def __init__(self, members: Sequence, floor: float, ceiling: float = np.inf) -> None:
        if len(members) < 2:
            raise bad_value("members", len(members), "at least two dynamics models")
        if not (np.isfinite(floor) and floor > 0):
            raise bad_value("floor", floor, "a finite disagreement > 0")
        if not ceiling >= floor:
            raise bad_value("ceiling", ceiling, f"a disagreement >= the floor {floor}")
        self.members, self.floor, self.ceiling = list(members), float(floor), float(ceiling)
        self.obs_dim, self.act_dim = int(members[0].obs_dim), int(members[0].act_dim)

    def spread(self, s: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(mean prediction, disagreement)``: the disagreement is the members' mean squared L2
        distance to their mean (non-finite where a member's prediction is).

        :param s: states ``(n, obs_dim)``.
        :param a: actions ``(n, act_dim)``.
        """
        with np.errstate(over="ignore", invalid="ignore"):
            p = np.stack([m.predict(s, a) for m in self.members])
            mean = p.mean(0)
            return mean, ((p - mean) ** 2).sum(-1).mean(0)

    def predict(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The members' mean prediction.

        :param s: states ``(n, obs_dim)``.
        :param a: actions ``(n, act_dim)``.
        """
        return self.spread(s, a)[0]

    def scale(self, disagreement: np.ndarray) -> np.ndarray:
        """The factor the threshold is multiplied by: the disagreement clipped to ``[floor, ceiling]``; the
        floor (the strictest threshold) where it is not finite, so that a broken prediction never loosens the test.

        :param disagreement: :meth:`spread`'s second value.
        """
        finite = np.isfinite(disagreement)
        return np.where(finite, np.clip(np.where(finite, disagreement, 0.0), self.floor, self.ceiling), self.floor)


def ensemble_scores(model: EnsembleModel, s: np.ndarray, a: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """The ensemble's detection score ``||s2 - mean||^2 / max(disagreement, floor)`` per transition.

    A threshold on this score is what the ensemble's operating points calibrate (on clean data).

    :param model: the ensemble.
    :param s: states ``(n, obs_dim)``.
    :param a: actions ``(n, act_dim)``.
    :param s2: the next observations ``(n, obs_dim)``.
    """
    mean, u = model.spread(s, a)
    with np.errstate(over="ignore", invalid="ignore"):
        return ((s2 - mean) ** 2).sum(1) / model.scale(u)


class EnsembleScreen(Screen):
    """RTS with an ensemble: the distance to the mean prediction against ``h * clip(disagreement, floor, ceiling)``.

    ``defence.threshold`` is ``h``, a threshold on :func:`ensemble_scores`; the threshold on the
    squared distance of each row is ``h`` times that row's disagreement, so the defender is strict
    where its members agree and lenient where they do not. The ``resync`` rule is not defined for it.
    """

    def __init__(self, defence: Defence) -> None:
        if defence.recovery.rule != "paper":
            raise bad_value("recovery", defence.recovery.rule, "'paper' for the ensemble baseline")
        super().__init__(defence)
        self._scale: np.ndarray | None = None

    def predict(self, actions: np.ndarray) -> np.ndarray:
        """The mean prediction (the last state where it is not finite); keeps the step's threshold scale.

        :param actions: the actions just taken ``(n, act_dim)``.
        """
        if self.x is None:
            raise RuntimeError("Screen.predict called before start")
        mean, u = self.defence.model.spread(self.x, actions)
        self._scale = self.defence.model.scale(u)
        return np.where(np.isfinite(mean).all(axis=-1, keepdims=True), mean, self.x)

    def row_threshold(self) -> np.ndarray:
        """``h * clip(disagreement, floor, ceiling)`` per row, for the prediction just made."""
        return self.defence.threshold * self._scale

    def step(self, seen: np.ndarray, actions: np.ndarray, prediction: np.ndarray | None = None) -> Decision:
        if prediction is None or self._scale is None or len(self._scale) != len(seen):
            prediction = self.predict(actions)  # the scale must be the same step's
        decision = super().step(seen, actions, prediction)
        self._scale = None
        return decision
