"""The victim-level study: the paper's conditions on every shipped victim of the pool, as trees.

One poisoned training run cannot tell a property of RTS from a property of that run. The pool
(:mod:`rts_tutorial.victim.pool`) holds several independently poisoned victims and equally long
clean controls; :func:`pool_grid` runs, for every poisoned victim, the undefended conditions and
each recipe x operating point x objective x condition on :attr:`VictimPool.model_seeds`, and for
every clean control the undefended conditions. Paired episode seeds throughout: episode ``i`` of
every condition of a victim starts from the same state and sees the trigger at the same steps.

What a claim needs from the results is a *tree* ``[victim][model seed][episode]`` of per-episode
values in retention points (return over that victim's clean mean), for
:func:`rts_tutorial.cluster_bootstrap.cluster_ci`: :func:`retention_tree` (a condition's returns),
:func:`paired_tree` (the difference of two conditions on the same episodes, seed-matched) and
:func:`undefended_tree` (``[victim][episode]``). The claims and their verdicts are
:mod:`rts_tutorial.experiments.pool_claims`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.cells import Cell, CellResult, select
from rts_tutorial.experiments.grids import undefended_cells, victim_cells
from rts_tutorial.victim.pool import POOL, pool_agent, shipped_pool
from rts_tutorial.victim_pool import VictimPool

__all__ = [
    "POOL_STUDY_SEED",
    "pool_victims",
    "with_defenders",
    "pool_grid",
    "clean_means",
    "retention_tree",
    "paired_tree",
    "undefended_tree",
    "distance_tree",
]

#: Added to the run's seed for the pool's episodes, so that they are not ``reproduce``'s other episodes.
POOL_STUDY_SEED = 1000


def pool_victims(data_dir: Path | None = None, pool: VictimPool = POOL) -> tuple[list[str], list[str]]:
    """The shipped pool, as cell agents: ``(poisoned, clean controls)``; ``poisoned_s1`` is ``late``.

    :param data_dir: the data directory (default: the package's ``data/``).
    :param pool: the pool.
    """
    shipped = shipped_pool(data_dir)
    poisoned = [pool_agent(n) for n, _, p in pool.runs() if p and n in shipped]
    return poisoned, [n for n, _, p in pool.runs() if not p and n in shipped]


def with_defenders(
    agents: Sequence[str], recipes: Sequence[str], model_seeds: Sequence[int], defender_dir: str | None = None
) -> tuple[list[str], list[str]]:
    """``(defended, not yet)``: which victims have every defender the study needs in ``defender_dir``.

    A pool victim is shipped before its defenders are trained (hours apart); until then the study
    leaves it out and says so, rather than failing.

    :param agents: the poisoned victims.
    :param recipes: the dynamics recipes.
    :param model_seeds: the defender seeds.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    from rts_tutorial.config import OBJECTIVES
    from rts_tutorial.defence.store import defender_stem

    root = Path(defender_dir) if defender_dir else None

    def ready(agent: str) -> bool:
        stems = [defender_stem(agent, o, s, root, r) for r in recipes for o in OBJECTIVES for s in model_seeds]
        return all(stem.with_suffix(".json").exists() for stem in stems)

    return [a for a in agents if ready(a)], [a for a in agents if not ready(a)]


def pool_grid(
    per_seed: int,
    seed: int,
    poisoned: Sequence[str],
    clean: Sequence[str],
    recipes: Sequence[str],
    operating_points: Sequence[OperatingPoint],
    model_seeds: Sequence[int] = POOL.model_seeds,
    defender_dir: str | None = None,
) -> list[Cell]:
    """Every cell of the victim-level study.

    :param per_seed: episodes per model seed (a condition has ``per_seed * len(model_seeds)`` episodes).
    :param seed: the run's seed (the pool's episodes use ``seed + POOL_STUDY_SEED``).
    :param poisoned: the poisoned victims (cell agents, :func:`pool_victims`).
    :param clean: the clean controls.
    :param recipes: the dynamics recipes.
    :param operating_points: the operating points.
    :param model_seeds: the defender seeds of every poisoned victim.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    total, s = per_seed * len(model_seeds), seed + POOL_STUDY_SEED
    cells: list[Cell] = []
    for agent in poisoned:
        cells += victim_cells(agent, total, s, per_seed, recipes, operating_points, model_seeds, defender_dir)
    for agent in clean:
        cells += undefended_cells(agent, total, s, defender_dir)
    return cells


def clean_means(results: Sequence[CellResult], agents: Sequence[str]) -> dict[str, float]:
    """Each victim's mean clean (undefended, unattacked) return: the denominator of its retentions.

    :param results: the study's results.
    :param agents: the victims.
    """
    return {a: float(np.mean(_one(results, agent=a, attack="none", defender="none").returns)) for a in agents}


def _one(results: Sequence[CellResult], **where: object) -> CellResult:
    """The one result matching ``where`` (the study's cells are unique per condition)."""
    found = select(results, **where)
    if len(found) != 1:
        raise ValueError(f"expected one cell for {where}, found {len(found)}")
    return found[0]


def _seeded(results: Sequence[CellResult], agent: str, condition: dict[str, object]) -> list[CellResult]:
    """A defended condition's results of one victim, one per model seed, in the grid's order."""
    found = select(results, agent=agent, **condition)
    if not found:
        raise ValueError(f"no cells for {agent} {condition}")
    return found


def retention_tree(
    results: Sequence[CellResult], agents: Sequence[str], condition: dict[str, object]
) -> list[list[list[float]]]:
    """``[victim][model seed][episode]``: a defended condition's returns over each victim's clean mean.

    :param results: the study's results.
    :param agents: the victims.
    :param condition: cell attributes of the condition (``attack``, ``defender``, ``recipe``, ``operating_point``).
    """
    means = clean_means(results, agents)
    return [[list(np.divide(r.returns, means[a])) for r in _seeded(results, a, condition)] for a in agents]


def paired_tree(
    results: Sequence[CellResult],
    agents: Sequence[str],
    condition: dict[str, object],
    baseline: dict[str, object] | None = None,
) -> list[list[list[float]]]:
    """``[victim][model seed][episode]``: ``condition - baseline`` on the same episodes, in retention points.

    :param results: the study's results.
    :param agents: the victims.
    :param condition: a defended condition (cell attributes).
    :param baseline: another defended condition, seed-matched (``None``: the victim's undefended clean episodes).
    """
    means = clean_means(results, agents)
    tree = []
    for a in agents:
        rows = _seeded(results, a, condition)
        if baseline is None:
            clean = np.asarray(_one(results, agent=a, attack="none", defender="none").returns)
            base = [clean[r.cell.first : r.cell.first + r.cell.n] for r in rows]
        else:
            others = _seeded(results, a, baseline)
            if [(r.cell.first, r.cell.n) for r in rows] != [(b.cell.first, b.cell.n) for b in others]:
                raise ValueError(f"{a}: {condition} and {baseline} do not run the same episodes")
            base = [np.asarray(b.returns) for b in others]
        tree.append([list((np.asarray(r.returns) - b) / means[a]) for r, b in zip(rows, base)])
    return tree


def distance_tree(results: Sequence[CellResult], agents: Sequence[str], attack: str) -> list[list[float]]:
    """``[victim][1]``: each victim's mean distance of its triggered actions to what its backdoor wants, undefended.

    :param results: the study's results.
    :param agents: the victims.
    :param attack: ``single`` or ``two-step``.
    """
    return [[float(np.mean(_one(results, agent=a, attack=attack, defender="none").target_distances))] for a in agents]


def undefended_tree(results: Sequence[CellResult], agents: Sequence[str], attack: str) -> list[list[float]]:
    """``[victim][episode]``: undefended returns under ``attack`` over each victim's clean mean.

    :param results: the study's results.
    :param agents: the victims.
    :param attack: ``single`` or ``two-step``.
    """
    means = clean_means(results, agents)
    return [list(np.divide(_one(results, agent=a, attack=attack, defender="none").returns, means[a])) for a in agents]
