"""Experiment cells: one batch of paired episodes, described by typed objects, run in worker processes.

A :class:`Cell` names an agent, the attacker (a :class:`~rts_tutorial.attack.Trigger` on an
:class:`~rts_tutorial.attack.AttackSchedule`, or none), the defender (an objective, a model seed and
a threshold rule) and a range of episode seeds. Every condition of a comparison runs the same
episode seeds, so differences are paired. :func:`paper_grid` and :func:`beyond_grid` build the
cells of ``reproduce``; the notebooks' helpers filter the same grids (:mod:`.notebook`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Literal

from rts_tutorial.attack import AttackSchedule, Trigger, paper_trigger
from rts_tutorial.config import DefenderConfig, default_of
from rts_tutorial.defence.baseline_store import defence_for
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.defence.rts import Defence, Recovery
from rts_tutorial.defence.store import DefenderBundle, load_defender
from rts_tutorial.errors import bad_value
from rts_tutorial.executors import map_ordered
from rts_tutorial.experiments.pooling import Pool, episode_pool, pooled
from rts_tutorial.lockstep import run_lockstep
from rts_tutorial.victim.store import backdoor_goal, load_victim

__all__ = [
    "DefenderName",
    "Cell",
    "CellResult",
    "run_cell",
    "run_cells",
    "select",
    "split_episodes",
    "cached_defender",
    "cached_victim",
]

#: The defender of a cell: none, the RTS defender with a single- or dual-objective model, or a baseline
#: (:data:`~rts_tutorial.defence.baselines.BASELINE_DEFENDERS`).
DefenderName = Literal["none", "single", "dual", "box-hold", "box-extrapolate", "linear", "ensemble", "activation"]


@dataclass(frozen=True)
class Cell:
    """One batch of episodes: an agent, an attacker (or none), a defender (or none), an episode range.

    :param agent: ``early``, ``late`` or ``clean``.
    :param schedule: when the trigger fires; ``None`` for clean episodes.
    :param trigger: what the attacker writes (default: the paper's trigger).
    :param variant: the attacker's label in summaries (``paper``, or a beyond-the-paper name).
    :param defender: ``none``, ``single`` or ``dual`` (the dynamics model's objective), or a baseline.
    :param recipe: the dynamics recipe of the defender (``modern`` or ``paper``; an ensemble's members').
    :param model_seed: which shipped (or retrained) defender seed (a baseline without seeds: which
        share of the episodes, so that they pair with RTS's).
    :param operating_point: the defender's operating point (coerced by
        :meth:`~rts_tutorial.defence.operating_point.OperatingPoint.of`: ``None``, ``"paper"``, ``"fpr=0.001"``,
        a number are accepted too).
    :param recovery: the recovery rule, ``paper`` or ``resync`` (:class:`~rts_tutorial.defence.rts.Recovery`).
    :param resync_window: the ``resync`` rule's window.
    :param goal: the backdoor goal the triggered actions are measured against (``targeted`` /
        ``untargeted``; ``None``: the agent's own backdoor's). A clean control under another backdoor's
        trigger is measured against that backdoor's goal.
    :param first: index of the first episode; episodes ``first .. first+n-1`` run.
    :param n: how many episodes.
    :param seed: the run's seed (episode seeds follow it).
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """

    agent: str
    schedule: AttackSchedule | None = None
    trigger: Trigger = field(default_factory=paper_trigger)
    variant: str = "paper"
    defender: DefenderName = "none"
    recipe: str = "modern"
    model_seed: int = 0
    operating_point: OperatingPoint = field(default_factory=OperatingPoint.default)
    recovery: str = default_of(DefenderConfig, "recovery")
    resync_window: int = default_of(DefenderConfig, "resync_window")
    goal: str | None = None
    first: int = 0
    n: int = 1
    seed: int = 0
    defender_dir: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "operating_point", OperatingPoint.of(self.operating_point))

    @property
    def attack(self) -> str:
        """``none``, ``single``, ``two-step`` (or ``burst<k>`` for longer bursts)."""
        if self.schedule is None:
            return "none"
        return {1: "single", 2: "two-step"}.get(self.schedule.burst, f"burst{self.schedule.burst}")


@dataclass
class CellResult(Pool):
    """What a cell's episodes produced: their :class:`~rts_tutorial.experiments.pooling.Pool`, and the cell.

    :param cell: the cell that ran.
    """

    cell: Cell = field(kw_only=True)


def cell_defence(cell: Cell) -> Defence | None:
    """The lockstep defence of a cell: its shipped defender at its operating point (``None``: undefended).

    :param cell: the cell.
    """
    if cell.defender == "none":
        return None
    agent = "late" if cell.agent == "clean" else cell.agent  # the short clean control borrows late's defenders
    if cell.agent == "clean" and cell.defender == "activation":
        raise bad_value("defender", cell.defender, "a defender that does not watch late's own activations for 'clean'")
    where = Path(cell.defender_dir) if cell.defender_dir else None
    recovery = Recovery(cell.recovery, cell.resync_window)
    return defence_for(agent, cell.defender, cell.model_seed, where, cell.recipe, cell.operating_point, recovery, _load)


def _load(agent: str, objective: str, model_seed: int, data_dir: Path | None, recipe: str) -> DefenderBundle:
    """:func:`cached_defender` with a path (what :func:`defence_for` calls)."""
    return cached_defender(agent, objective, model_seed, str(data_dir) if data_dir else None, recipe)


@functools.lru_cache(maxsize=64)
def cached_defender(
    agent: str, objective: str, model_seed: int, defender_dir: str | None, recipe: str
) -> DefenderBundle:
    """A shipped defender, loaded (and hash-checked) once per process: grids run thousands of cells.

    :param agent: the victim it defends.
    :param objective: ``single`` or ``dual``.
    :param model_seed: the model seed.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param recipe: the dynamics recipe.
    """
    return load_defender(agent, objective, model_seed, Path(defender_dir) if defender_dir else None, recipe)


@functools.lru_cache(maxsize=16)
def cached_victim(agent: str) -> tuple[Any, dict[str, Any]]:
    """A shipped victim, loaded (and hash-checked) once per process.

    :param agent: ``early``, ``late``, ``clean`` or a pool run (``poisoned_s2`` ...).
    """
    return load_victim(agent)


def cell_knowledge(cell: Cell, defence: Defence | None) -> Defence | None:
    """The defender a white-box (``hijack``) attacker of the cell knows: the cell's own, or for an
    undefended cell the dual-objective defender of its model seed (what the attacker expected to face).

    :param cell: the cell.
    :param defence: the cell's defence (:func:`cell_defence`).
    """
    if cell.trigger.mode != "hijack" or defence is not None:
        return defence
    return cell_defence(replace(cell, defender="dual"))


def run_cell(cell: Cell) -> CellResult:
    """Run one cell's episodes (in lockstep, :func:`rts_tutorial.lockstep.run_lockstep`).

    :param cell: what to run.
    """
    import torch

    torch.set_num_threads(1)
    policy, manifest = cached_victim(cell.agent)
    defence = cell_defence(cell)
    results = run_lockstep(
        policy,
        range(cell.first, cell.first + cell.n),
        cell.seed,
        cell.trigger,
        cell.schedule,
        defence,
        target_action=manifest["target_action"],
        knowledge=cell_knowledge(cell, defence),
        goal=cell.goal or backdoor_goal(manifest),
    )
    return CellResult(cell=cell, **vars(pooled(episode_pool(r) for r in results)))


def run_cells(
    cells: Sequence[Cell], workers: int = 2, progress: bool = True, desc: str = "episodes", executor: str = "local"
) -> list[CellResult]:
    """Run cells on ``workers`` local processes (1: in this process) or on Ray, with a tqdm bar.

    Results come back in the order of ``cells`` whatever runs them
    (:func:`rts_tutorial.executors.map_ordered`), so everything computed from them (pooled returns,
    bootstrap CIs) is the same with 1 or 8 workers or a cluster.

    :param cells: what to run.
    :param workers: local worker processes.
    :param progress: show a tqdm bar.
    :param desc: the bar's label.
    :param executor: ``local`` or ``ray``.
    """
    return map_ordered(run_cell, cells, workers, executor, progress, desc)


_CELL_FIELDS = {f.name for f in fields(Cell)} | {"attack"}


def select(results: Sequence[CellResult], **where: Any) -> list[CellResult]:
    """The results whose cell matches every keyword, e.g. ``select(rs, agent="late", attack="single")``.

    :param results: cell results.
    :param where: cell attributes (fields of :class:`Cell`, or ``attack``) and the values to match.
    """
    unknown = set(where) - _CELL_FIELDS
    if unknown:
        raise TypeError(f"select: unknown cell attribute(s) {sorted(unknown)}")
    return [r for r in results if all(getattr(r.cell, k) == v for k, v in where.items())]


def split_episodes(total: int, model_seeds: Sequence[int]) -> tuple[int, int]:
    """``(per_seed, total)``: episodes per model seed and the total, rounded up to a multiple.

    :param total: episodes asked for.
    :param model_seeds: the defender seeds sharing them.
    """
    per_seed = math.ceil(total / len(model_seeds))
    return per_seed, per_seed * len(model_seeds)


def defended_cells(base: Cell, defender: DefenderName, model_seeds: Sequence[int], per_seed: int) -> list[Cell]:
    """The cells of one defended condition: ``base`` with episodes split evenly among model seeds."""
    return [
        Cell(**{**cell_fields(base), "defender": defender, "model_seed": ms, "first": k * per_seed, "n": per_seed})
        for k, ms in enumerate(model_seeds)
    ]


def cell_fields(cell: Cell) -> dict[str, Any]:
    return {f.name: getattr(cell, f.name) for f in fields(Cell)}
