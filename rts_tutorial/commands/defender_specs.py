"""What the defender commands take (``train-defenders``, ``train-baselines``): config dataclasses and specs.

As :mod:`rts_tutorial.commands.specs` (declarations only; their ``run`` functions are in
:mod:`rts_tutorial.commands.pipeline`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rts_tutorial.commands.arguments import Arg
from rts_tutorial.commands.generate import Group, Spec
from rts_tutorial.commands.options import int_at_least, int_list, number_in, subset_of
from rts_tutorial.config import FITTED_BASELINES, DefenderConfig
from rts_tutorial.experiment_config import BaselineConfig
from rts_tutorial.fields import option

__all__ = [
    "ShipOptions",
    "TrainDefendersCommand",
    "TrainBaselinesCommand",
    "TRAIN_DEFENDERS",
    "TRAIN_BASELINES",
    "SPECS",
]


@dataclass
class ShipOptions:
    """What both defender commands take besides their config: where they ship, and how their jobs fan out."""

    out: Path | None = option(None, "data directory (default: the package's data/)")
    overwrite: bool = option(False, "replace what this command shipped there before")
    workers: int = option(
        2,
        "local worker processes, one job each (a victim's data collection, a defender); the files do not depend on it",
    )
    executor: str = option("local", "local processes, or ray: one task per job on the cluster Ray finds")


@dataclass
class TrainDefendersCommand(ShipOptions):
    """``train-defenders``: collect clean data and train single/dual defenders."""

    agents: tuple[str, ...] | None = option(None, "the victims, comma-separated (default: every poisoned one)")
    defender: DefenderConfig = field(default_factory=DefenderConfig)


_DEFENDER_OPTIONS = Group(
    DefenderConfig,
    ("recipes", "model_seeds", "n_transitions", "calibration_transitions", "noise_prob", "data_seed", "epochs"),
    into="defender",
    args={
        "model_seeds": Arg(flag="--seeds", type=int_list(0, distinct=True)),
        "n_transitions": Arg(flag="--transitions", type=int_at_least(100)),
        "calibration_transitions": Arg(type=int_at_least(100)),
        "noise_prob": Arg(type=number_in(0, 1)),
        "epochs": Arg(type=int_at_least(1)),
    },
)
TRAIN_DEFENDERS = Spec.around(
    "train-defenders", TrainDefendersCommand, _DEFENDER_OPTIONS, run="pipeline.run_train_defenders", head=("agents",)
)


@dataclass
class TrainBaselinesCommand(ShipOptions):
    """``train-baselines``: fit the linear (ridge), ensemble and activation baseline defenders on each victim's
    clean data.

    The ensemble is calibrated, not fitted: its members are the victim's shipped defenders.
    """

    agents: tuple[str, ...] | None = option(None, "the victims, comma-separated (default: early and late)")
    baselines: BaselineConfig = field(default_factory=BaselineConfig)


_BASELINE_OPTIONS = Group(
    BaselineConfig,
    ("members", "recipes", "floor_quantile", "ceiling_quantile", "fit", "activation_shrinkage"),
    into="baselines",
    args={
        "fit": Arg(type=subset_of(FITTED_BASELINES)),
        "activation_shrinkage": Arg(type=number_in(0, 1, open_low=True)),
        "members": Arg(type=int_list(0, distinct=True)),
        "floor_quantile": Arg(type=number_in(0, 1, open_high=True)),
        "ceiling_quantile": Arg(type=number_in(0, 1, open_low=True)),
    },
)
TRAIN_BASELINES = Spec.around(
    "train-baselines", TrainBaselinesCommand, _BASELINE_OPTIONS, run="pipeline.run_train_baselines", head=("agents",)
)


#: The specs of the defender commands, by name.
SPECS = {s.name: s for s in (TRAIN_DEFENDERS, TRAIN_BASELINES)}
