"""The sweeps' tables: the threshold sweep's cells and the lambda sweep's points (data; :mod:`.sweeps` runs them)."""

from __future__ import annotations

from dataclasses import replace

from rts_tutorial.attack import registry
from rts_tutorial.config import OBJECTIVES, RECIPES
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.cells import Cell
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = ["THRESHOLDS", "LAMBDAS", "LAMBDA_SEEDS", "ATTACKERS", "threshold_cells", "lambda_points"]

#: Squared-L2 thresholds of the sweep (log-spaced; 110 is the paper's).
THRESHOLDS: tuple[float, ...] = (1.0, 3.0, 10.0, 30.0, 110.0, 300.0, 1000.0, 3000.0, 10000.0)
#: The dual objective's weights of the lambda sweep (0: the single objective).
LAMBDAS: tuple[float, ...] = (0.0, 0.1, 1.0, 10.0, 100.0)
#: The model seeds of each lambda point.
LAMBDA_SEEDS: tuple[int, ...] = (0, 1)
#: name -> (trigger, schedule) of the sweep's conditions (``clean``: no attack)
_NAMED = (registry.clean(), registry.paper_attack("single"), registry.paper_attack("two-step"), registry.in_range())
ATTACKERS = {a.name: (a.trigger, a.schedule) for a in (*_NAMED, registry.burst(5))}  # defined once, in the registry


def threshold_cells(episodes: int, seed: int) -> list[Cell]:
    """The threshold sweep's cells: per victim and attacker, the undefended cell, then every recipe x objective
    x threshold (the rows keep this order).

    :param episodes: episodes per cell (report seeds).
    :param seed: the run's seed.
    """
    cells = []
    for agent in POISONED_AGENTS:
        for name, (trigger, schedule) in ATTACKERS.items():
            base = Cell(agent=agent, schedule=schedule, trigger=trigger, variant=name, n=episodes, seed=seed)
            cells.append(base)
            for recipe in RECIPES:
                for obj in OBJECTIVES:
                    for h in THRESHOLDS:
                        cells.append(
                            replace(base, defender=obj, recipe=recipe, operating_point=OperatingPoint.value(h))
                        )
    return cells


def lambda_points(model_seeds: tuple[int, ...] = LAMBDA_SEEDS) -> list[tuple[str, float, int]]:
    """The lambda sweep's points ``(recipe, lambda, model seed)``, in the order its rows keep.

    :param model_seeds: model seeds per point.
    """
    return [(r, lam, s) for r in RECIPES for lam in LAMBDAS for s in model_seeds]
