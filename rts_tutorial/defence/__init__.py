"""The defence side: clean data -> dynamics model (single or dual objective) -> RTS defender.

- :mod:`~rts_tutorial.defence.data`      clean transitions from the victim
- :mod:`~rts_tutorial.defence.dynamics`  the model ``T(s, a) -> s'`` and its two objectives
- :mod:`~rts_tutorial.defence.calibration`     the threshold of a false-positive rate, on held-out clean data
- :mod:`~rts_tutorial.defence.operating_point` :class:`OperatingPoint`: which threshold the defender uses
- :mod:`~rts_tutorial.defence.rts`       the RTS decision (predict, compare, recover), the recovery rules, ``Screen``
- :mod:`~rts_tutorial.defence.wrapper`   :class:`RTSDefender`, the decision as a Gymnasium wrapper
- :mod:`~rts_tutorial.defence.store`     shipped defenders: build, save, hash-checked load
- :mod:`~rts_tutorial.defence.training`  ``train-defenders``: every recipe x objective x seed, from a victim
- :mod:`~rts_tutorial.defence.tv_bound`  the paper's total-variation bound
"""

from rts_tutorial.defence.calibration import calibrate_threshold, one_step_sq_errors
from rts_tutorial.defence.data import Transitions, collect_transitions
from rts_tutorial.defence.dynamics import DynamicsModel, dual_loss, model_errors, train_dynamics
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.defence.rts import Defence, ObservationBox, Recovery, Screen
from rts_tutorial.defence.store import (
    DefenderBundle,
    build_defender,
    defender_stem,
    defender_wrapper,
    load_defender,
    load_defender_manifest,
    save_defender,
)
from rts_tutorial.defence.training import train_defenders
from rts_tutorial.defence.wrapper import RTSDefender

__all__ = [
    "Transitions",
    "collect_transitions",
    "DynamicsModel",
    "dual_loss",
    "model_errors",
    "train_dynamics",
    "OperatingPoint",
    "Defence",
    "ObservationBox",
    "Recovery",
    "RTSDefender",
    "Screen",
    "calibrate_threshold",
    "one_step_sq_errors",
    "DefenderBundle",
    "build_defender",
    "defender_stem",
    "defender_wrapper",
    "load_defender",
    "load_defender_manifest",
    "save_defender",
    "train_defenders",
]
