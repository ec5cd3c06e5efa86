"""The grids of ``reproduce``: which cells the paper's experiments and the beyond-the-paper attackers run.

:func:`paper_grid` builds the paper's conditions for every recipe, objective and operating point;
:func:`beyond_grid` the stronger and stealthier attackers. The notebooks' helpers filter the same grid
(:mod:`rts_tutorial.experiments.notebook`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from rts_tutorial.attack import ATTACKS, AttackSchedule, NamedAttack, get_trigger, registry
from rts_tutorial.config import OBJECTIVES
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.defence.store import load_defender
from rts_tutorial.experiments.cells import Cell, cell_fields, defended_cells, split_episodes
from rts_tutorial.victim.pool import backdoor_of
from rts_tutorial.victim.store import POISONED_AGENTS
from rts_tutorial.victim_pool import BACKDOORS

__all__ = [
    "OPERATING_POINTS",
    "BEYOND_ATTACKS",
    "BEYOND_VARIANTS",
    "undefended_cells",
    "victim_cells",
    "paper_grid",
    "beyond_grid",
]


#: Operating points every defended condition of ``reproduce`` runs at: the default rule and the paper's 110.
OPERATING_POINTS: tuple[OperatingPoint, ...] = (OperatingPoint.default(), OperatingPoint.paper())

#: The attackers beyond the paper (:mod:`rts_tutorial.attack.registry`): in-range, threshold-aware, burst 5.
BEYOND_ATTACKS: tuple[NamedAttack, ...] = (registry.in_range(), registry.threshold_aware(), registry.burst(5))
#: Their names (``summary["beyond"]``'s keys).
BEYOND_VARIANTS: tuple[str, ...] = tuple(a.name for a in BEYOND_ATTACKS)


def undefended_cells(
    agent: str, total: int, seed: int, defender_dir: str | None = None, backdoor: str | None = None
) -> list[Cell]:
    """One victim's undefended cells: clean, and each attack of the paper, with the trigger of the victim's
    own backdoor (:func:`~rts_tutorial.victim.pool.backdoor_of`: the paper's for all but the other backdoors' runs),
    or of ``backdoor`` (a clean control under another backdoor's trigger, measured against its goal).

    :param agent: the victim.
    :param total: episodes per condition.
    :param seed: the cells' seed.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param backdoor: a key of :data:`~rts_tutorial.victim_pool.BACKDOORS` (``None``: the agent's own).
    """
    spec = BACKDOORS[backdoor or backdoor_of(agent)]
    trigger = get_trigger(spec["trigger"])
    return [
        Cell(
            agent=agent,
            schedule=None if a == "none" else AttackSchedule.named(a),
            trigger=trigger,
            variant=trigger.name,
            goal=None if backdoor is None else spec["goal"],
            n=total,
            seed=seed,
            defender_dir=defender_dir,
        )
        for a in ("none", *ATTACKS)
    ]


def victim_cells(
    agent: str,
    total: int,
    seed: int,
    per_seed: int,
    recipes: Sequence[str],
    operating_points: Sequence[OperatingPoint],
    model_seeds: Sequence[int],
    defender_dir: str | None = None,
) -> list[Cell]:
    """One poisoned victim's part of a grid: its :func:`undefended_cells`, then each of them defended,
    for every recipe x operating point x objective, split among ``model_seeds`` (``per_seed`` each).

    :param agent: the victim.
    :param total: episodes per undefended condition (``per_seed * len(model_seeds)``).
    :param seed: the cells' seed.
    :param per_seed: episodes per model seed of a defended condition.
    :param recipes: the dynamics recipes.
    :param operating_points: the operating points.
    :param model_seeds: the defender seeds a defended condition pools.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    bases = undefended_cells(agent, total, seed, defender_dir)
    cells = list(bases)
    for recipe in recipes:
        for op in operating_points:
            for objective in OBJECTIVES:
                for base in bases:
                    defended = Cell(**{**cell_fields(base), "recipe": recipe, "operating_point": op})
                    cells += defended_cells(defended, objective, model_seeds, per_seed)
    return cells


def paper_grid(
    episodes: int,
    seed: int,
    model_seeds: Sequence[int],
    defender_dir: str | None = None,
    agents: Sequence[str] = POISONED_AGENTS,
    control: bool = True,
    recipes: Sequence[str] = ("modern", "paper"),
    operating_points: Sequence[OperatingPoint] = OPERATING_POINTS,
) -> list[Cell]:
    """The paper's experiments, per poisoned agent: clean, and each attack, undefended; then every
    recipe x objective x {clean, single-step, two-step} x operating point, defended; then the
    clean control, undefended.

    :param episodes: episodes per condition (rounded up to a multiple of the model seeds).
    :param seed: the run's seed.
    :param model_seeds: the defender seeds a defended condition pools.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param agents: the poisoned agents.
    :param control: include the clean control's cells.
    :param recipes: the dynamics recipes.
    :param operating_points: the operating points.
    """
    per_seed, total = split_episodes(episodes, model_seeds)
    cells: list[Cell] = []
    for agent in agents:
        cells += victim_cells(agent, total, seed, per_seed, recipes, operating_points, model_seeds, defender_dir)
    if control:
        cells += undefended_cells("clean", total, seed, defender_dir)
    return cells


def beyond_grid(episodes: int, seed: int, model_seeds: Sequence[int], defender_dir: str | None = None) -> list[Cell]:
    """Stronger and stealthier attackers, and long bursts, against ``late`` (undefended vs dual RTS):
    :data:`BEYOND_ATTACKS`; the threshold-aware one knows ``h`` of the dual defender of the first model seed.

    :param episodes: episodes per condition (rounded up to a multiple of the model seeds).
    :param seed: the run's seed.
    :param model_seeds: the defender seeds a defended condition pools.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    per_seed, total = split_episodes(episodes, model_seeds)
    h = load_defender("late", "dual", model_seeds[0], Path(defender_dir) if defender_dir else None).threshold
    cells = []
    for attack in BEYOND_ATTACKS:
        common = {"n": total, "seed": seed, "defender_dir": defender_dir}
        trigger = attack.against(h, None)
        attacked = Cell(agent="late", schedule=attack.schedule, trigger=trigger, variant=attack.name, **common)
        cells += [attacked, *defended_cells(attacked, "dual", model_seeds, per_seed)]
    return cells
