"""Calibrating the defender's threshold on clean data: one-step errors, and the threshold of a false-positive rate.

Use *held-out* clean transitions (never trained on, never evaluated on): the threshold is the
operating point every later number depends on.
"""

from __future__ import annotations

import numpy as np

from rts_tutorial.config import DefenderConfig
from rts_tutorial.defence.data import Transitions
from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.errors import bad_value

__all__ = ["one_step_sq_errors", "calibrate_threshold"]


def one_step_sq_errors(model: DynamicsModel, data: Transitions) -> np.ndarray:
    """Squared L2 one-step prediction errors ``||T(s,a) - s'||^2`` on clean ``data``.

    :param model: the dynamics model.
    :param data: clean transitions (held out from training, for calibration).
    """
    return ((model.predict(data.s, data.a) - data.s2) ** 2).sum(axis=1)


def calibrate_threshold(clean_errors: np.ndarray, fpr: float = DefenderConfig().default_rate) -> float:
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
    above = e.size - np.searchsorted(e, e, side="right")  # errors strictly above each candidate
    return float(e[np.argmax(above / e.size <= fpr)])  # the largest error always qualifies (0 above it)
