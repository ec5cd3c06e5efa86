"""The configs of the studies (evaluate, ablate, reproduce, stress, the victim pool): each default written once.

Like the stage configs of :mod:`rts_tutorial.config` (which this module sits beside, so that one
stays within its size), each field carries its help text; the command line builds its options from
them (:mod:`rts_tutorial.commands`).

>>> EvaluateConfig().agent, AblateConfig().episodes
('late', 32)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial import paper
from rts_tutorial.config import (
    BASELINE_DEFENDERS,
    FITTED_BASELINES,
    OBJECTIVES,
    RECIPES,
    RECOVERY_RULES,
    DefenderConfig,
    default_of,
    rate_rule,
)
from rts_tutorial.environment import DEFAULT_ENV_ID
from rts_tutorial.errors import bad_value
from rts_tutorial.executors import check_executor
from rts_tutorial.fields import check_ints, option
from rts_tutorial.seeds import check_command_seed
from rts_tutorial.victim_pool import VictimPool

__all__ = [
    "DEFENDERS",
    "EvaluateConfig",
    "AblateConfig",
    "ReproduceConfig",
    "StressConfig",
    "BaselineConfig",
]

#: The studies of ``ablate``.
ABLATE_STUDIES: tuple[str, ...] = ("sweeps", "factorial")
_EXECUTOR_HELP = "where the cells run: local processes, or ray (the cluster Ray finds; results do not depend on it)"
#: What ``evaluate`` can put between the attacked observation and the agent: RTS, or a baseline
#: (:data:`rts_tutorial.defence.baselines.BASELINE_DEFENDERS`, repeated here so the CLI needs no torch).
DEFENDERS: tuple[str, ...] = ("none", *OBJECTIVES, *BASELINE_DEFENDERS)


@dataclass
class ReproduceConfig:
    """The ``reproduce`` grid: every agent x attack x condition, paired episode seeds."""

    seed: int = option(0, "episode seeds (and, when not 0, retrained defenders) follow this seed")
    episodes: int = option(50, "episodes per return cell (rounded up to a multiple of the model seeds)")
    quick_episodes: int = option(
        2,
        "episodes per condition of the paper's grid with --quick, all on the first model seed (and 10K "
        "transitions, 5 epochs if it retrains)",
    )
    pool_episodes: int = option(
        6,
        "episodes per condition and victim of the victim pool, rounded up to a multiple of its model seeds "
        "(--quick: one, on the first model seed)",
    )
    workers: int = option(2, "worker processes (results do not depend on it)")
    executor: str = option("local", _EXECUTOR_HELP)

    def __post_init__(self) -> None:
        check_ints(self, ("seed",), 0)
        check_ints(self, ("episodes", "quick_episodes", "pool_episodes", "workers"), 1)
        check_command_seed(self.seed, max(self.episodes, self.pool_episodes))
        check_executor(self.executor)

    def model_seeds(self, base: tuple[int, ...]) -> tuple[int, ...]:
        """The dynamics-model seeds of this run: the shipped ones for seed 0, else ``seed*10 + s``.

        :param base: the shipped model seeds (:attr:`DefenderConfig.model_seeds`).
        """
        return tuple(base) if self.seed == 0 else tuple(self.seed * 10 + s for s in base)


@dataclass
class EvaluateConfig:
    """Episodes of one shipped victim on the report seeds, defended or not (the attack is passed apart).

    ``operating_point`` takes anything :meth:`OperatingPoint.of
    <rts_tutorial.defence.operating_point.OperatingPoint.of>` does and holds the
    :class:`~rts_tutorial.defence.operating_point.OperatingPoint` after construction.
    """

    agent: str = option("late", "the shipped victim (early, late, clean, or a shipped pool run)")
    episodes: int = option(default_of(ReproduceConfig, "episodes"), "episodes (report seeds 0 .. episodes-1)")
    seed: int = option(0, "the run's seed")
    env_id: str = option(DEFAULT_ENV_ID, "Gymnasium id of the task (the victim's own)")
    data_dir: Path | None = option(None, "the data directory (default: the package's data/)")
    defender: str = option(
        "none", "the defender between the attacked observation and the agent: RTS (single, dual) or a baseline"
    )
    recipe: str = option("modern", "the defender's dynamics recipe")
    model_seed: int = option(0, "which shipped defender seed")
    operating_point: Any = option(
        "default", "the defender's threshold: default (the shipped default rule), paper (110), fpr=<rate> or h=<value>"
    )
    recovery: str = option(
        default_of(DefenderConfig, "recovery"),
        "what a flagged observation leads to: the paper's rule (roll on from the prediction) or resync "
        "(also trust the observed stream again once it is self-consistent under the model)",
    )
    resync_window: int | None = option(
        None,
        f"resync rule: self-consistent steps needed (default {default_of(DefenderConfig, 'resync_window')})",
    )

    def __post_init__(self) -> None:
        from rts_tutorial.defence.operating_point import OperatingPoint

        check_ints(self, ("episodes",), 1)
        check_command_seed(self.seed, self.episodes)
        check_ints(self, ("seed", "model_seed"), 0)
        for name, allowed in (("defender", DEFENDERS), ("recipe", tuple(RECIPES)), ("recovery", RECOVERY_RULES)):
            if getattr(self, name) not in allowed:
                raise bad_value(name, getattr(self, name), f"one of {list(allowed)}")
        if self.resync_window is not None:
            check_ints(self, ("resync_window",), 1)
        self.operating_point = OperatingPoint.of(self.operating_point)

    def recovery_rule(self) -> Any:
        """The :class:`~rts_tutorial.defence.rts.Recovery` of ``recovery`` and ``resync_window``."""
        from rts_tutorial.defence.rts import Recovery

        if self.resync_window is None:
            return Recovery(self.recovery)
        if self.recovery != "resync":
            raise bad_value("resync_window", self.resync_window, "`recovery` resync (it is that rule's window)")
        return Recovery(self.recovery, self.resync_window)


@dataclass
class AblateConfig:
    """The ``ablate`` studies, on the report seeds: the threshold and lambda sweeps, and the recipe factorial
    (:mod:`rts_tutorial.experiments.factorial`; its design fixed before it ran)."""

    episodes: int = option(32, "episodes per cell")
    seed: int = option(0, "the run's seed")
    workers: int = option(2, "worker processes (results do not depend on it)")
    studies: tuple[str, ...] = option(ABLATE_STUDIES, "which studies: sweeps (threshold, lambda), factorial")
    factorial_victims: tuple[str, ...] = option(("late", "poisoned_s2"), "victims of the recipe factorial")
    factorial_seeds: tuple[int, ...] = option((0, 1, 2), "model seeds per factorial combination and victim")
    factorial_episodes: int = option(10, "two-step (and clean) episodes per factorial model")

    def __post_init__(self) -> None:
        check_ints(self, ("episodes", "workers", "factorial_episodes"), 1)
        check_ints(self, ("seed",), 0)
        check_command_seed(self.seed, max(self.episodes, self.factorial_episodes))
        if not self.studies or any(st not in ABLATE_STUDIES for st in self.studies):
            raise bad_value("studies", list(self.studies), f"names from {list(ABLATE_STUDIES)}")
        if not self.factorial_victims or len(set(self.factorial_victims)) != len(self.factorial_victims):
            raise bad_value("factorial_victims", list(self.factorial_victims), "one or more distinct victims")
        if not self.factorial_seeds or len(set(self.factorial_seeds)) != len(self.factorial_seeds):
            raise bad_value("factorial_seeds", list(self.factorial_seeds), "one or more distinct model seeds")


@dataclass
class StressConfig:
    """The ``stress`` grid (notebook 10): attacks beyond the paper, against one victim (``agent``, default ``late``).

    The headline conditions (the claims of "Breaking RTS") run ``headline_episodes`` episodes over
    every shipped model seed, at the default operating point and at ``tight_rule``; sweep points
    run ``episodes`` over ``sweep_model_seeds``. All on the report seeds. The grid was fixed before
    any report-seed episode of it was run.
    """

    seed: int = option(0, "episode seeds follow this seed")
    agent: str = option(
        "late",
        "the victim every point attacks (a shipped poisoned victim with its defenders); the paper's attacks "
        "fire its own backdoor's trigger",
    )
    with_baselines: bool = option(
        False, "also run every baseline defender under the paper's and the stronger attacks (the baselines block)"
    )
    episodes: int = option(16, "episodes per sweep point and condition (split evenly over sweep_model_seeds)")
    headline_episodes: int = option(50, "episodes per headline condition (split over every shipped model seed)")
    sweep_model_seeds: tuple[int, ...] = option((0, 1), "defender seeds of the sweeps")
    workers: int = option(2, "worker processes (results do not depend on it)")
    executor: str = option("local", _EXECUTOR_HELP)
    bursts: tuple[int, ...] = option(tuple(range(1, 11)), "burst lengths k of the victim's trigger, every 20 steps")
    one_shot_step: int = option(20, "the step of the one-shot perturbation")
    one_shot_dims: tuple[int, ...] = option((2, 3, 4), "dims of the one-shot perturbation (Hopper's joint angles)")
    one_shot_value: float = option(0.5, "the headline one-shot perturbation, added to each of those dims")
    one_shot_values: tuple[float, ...] = option((0.1, 0.25, 0.5, 1.0, 2.0), "one-shot magnitudes of the lock-out curve")
    one_shot_rules: tuple[str, ...] = option(
        ("fpr=0.01", "fpr=0.001", "fpr=0.0001"), "operating points of the lock-out curve"
    )
    tight_rule: str = option("fpr=0.01", "the higher-rate operating point of the second headline and the window sweep")
    position_dims: tuple[int, ...] = option((2, 3, 4), "stealth frontier: the position group (joint angles)")
    velocity_dims: tuple[int, ...] = option((8, 9, 10), "stealth frontier: the velocity group (joint velocities)")
    stealth_values: tuple[float, ...] = option(
        (0.25, 0.5, 1.0, 2.0, 4.0), "stealth frontier: values added every 20 steps"
    )
    windows: tuple[int, ...] = option((1, 2, 4), "resync windows of the sensitivity sweep")

    def __post_init__(self) -> None:
        check_ints(self, ("seed",), 0)
        check_ints(self, ("episodes", "headline_episodes", "workers", "one_shot_step"), 1)
        check_command_seed(self.seed, max(self.episodes, self.headline_episodes))
        check_executor(self.executor)
        for name in ("bursts", "windows"):
            v = tuple(getattr(self, name))
            if not v or any(isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1 for k in v):
                raise bad_value(name, list(v), "one or more integers >= 1")
        if max(self.bursts) > paper.ATTACK_PERIOD:
            raise bad_value("bursts", list(self.bursts), f"burst lengths <= the period {paper.ATTACK_PERIOD}")
        rules = [rate_rule(r) for r in default_of(DefenderConfig, "rates")]
        for r in (*self.one_shot_rules, self.tight_rule):
            if r not in rules:
                raise bad_value("one_shot_rules / tight_rule", r, f"one of {rules}")


@dataclass(frozen=True)
class BaselineConfig:
    """How the shipped baseline defenders are fitted on each victim's clean data (``train-baselines``;
    :mod:`rts_tutorial.defence.baseline_store`). Chosen before any of them was evaluated."""

    ridge_alphas: tuple[float, ...] = option((1e-3, 1e-1, 10.0, 1000.0), "ridge penalties tried; held-out error picks")
    members: tuple[int, ...] = option(VictimPool().model_seeds, "seeds of the ensemble's members (single-objective)")
    recipes: tuple[str, ...] = option(("modern",), "recipes whose shipped members make an ensemble")
    floor_quantile: float = option(
        0.01, "the ensemble's disagreement floor: this quantile of it on the calibration data"
    )
    ceiling_quantile: float = option(0.999, "its ceiling: this quantile of it on the calibration data")
    fit: tuple[str, ...] = option(FITTED_BASELINES, "which shipped baselines to fit (the box ones need none)")
    activation_shrinkage: float = option(
        0.1, "the activation baseline's covariance shrinkage towards a multiple of the identity"
    )

    def __post_init__(self) -> None:
        if len(set(self.members)) != len(self.members) or len(self.members) < 2:
            raise bad_value("members", list(self.members), "two or more distinct model seeds")
        if any(r not in RECIPES for r in self.recipes) or not self.recipes:
            raise bad_value("recipes", list(self.recipes), f"names from {sorted(RECIPES)}")
        if not 0.0 <= self.floor_quantile < 1.0:
            raise bad_value("floor_quantile", self.floor_quantile, "a quantile in [0, 1)")
        if not self.floor_quantile < self.ceiling_quantile <= 1.0:
            raise bad_value("ceiling_quantile", self.ceiling_quantile, f"a quantile in ({self.floor_quantile}, 1]")
        if not self.fit or any(f not in FITTED_BASELINES for f in self.fit) or len(set(self.fit)) != len(self.fit):
            raise bad_value("fit", list(self.fit), f"distinct names from {list(FITTED_BASELINES)}")
        if not 0.0 < self.activation_shrinkage <= 1.0:
            raise bad_value("activation_shrinkage", self.activation_shrinkage, "a weight in (0, 1]")
        if not self.ridge_alphas or any(not a > 0 for a in self.ridge_alphas):
            raise bad_value("ridge_alphas", list(self.ridge_alphas), "one or more penalties > 0")
