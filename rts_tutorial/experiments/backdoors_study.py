"""Backdoors the detector was not built for: the untargeted and the in-range victims, RTS and the baselines.

The paper claims RTS protects "from the target attack and the untarget attack", and names "how to
plant the backdoor without being detected by the dynamics model" as the open problem. The pool's
other backdoors (:data:`~rts_tutorial.victim_pool.BACKDOORS`, victims
:meth:`~rts_tutorial.victim_pool.VictimPool.backdoor_runs`) test both:

- ``untargeted``: the paper's trigger, and a backdoor that drives the agent to the action-box corner
  farthest from its own clean action (:mod:`rts_tutorial.attack.goals`);
- ``in_range``: a trigger inside the normal range (torso velocities 5..7 plus 1.5), the paper's target.

:func:`backdoor_grid` runs each victim with *its own* trigger
(:func:`~rts_tutorial.experiments.grids.undefended_cells`):
undefended; RTS (modern recipe) with both objectives and both recovery rules at the default point; the
dual-objective defender at every other operating point of :data:`BACKDOOR_POINTS` (how often each flags
the trigger); every baseline; and, for the stealth frontier, the trigger scaled by
:data:`FRONTIER_SCALES` (undefended: does the backdoor still fire; defended: is it flagged). Episodes
pair across defenders as in the victim study. :mod:`.backdoor_claims` decides the paper's untargeted
claim, with the precondition that the backdoor works undefended; the in-range results are reported as
found (:func:`backdoors_table`, :func:`frontier_table`). The rules were fixed (and committed) before any
of these victims was evaluated.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from rts_tutorial.attack import Trigger, get_trigger
from rts_tutorial.config import OBJECTIVES, RECOVERY_RULES
from rts_tutorial.defence.baselines import BASELINE_DEFENDERS
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.cells import Cell, CellResult, defended_cells, select
from rts_tutorial.experiments.grids import undefended_cells
from rts_tutorial.experiments.pooling import pooled, rate
from rts_tutorial.experiments.verdict_rules import measure
from rts_tutorial.experiments.victim_study import clean_means, paired_tree, undefended_tree
from rts_tutorial.victim.pool import backdoor_of
from rts_tutorial.victim_pool import BACKDOORS

__all__ = [
    "BACKDOOR_STUDY_SEED",
    "BACKDOOR_RECIPE",
    "BACKDOOR_POINTS",
    "RESYNC_POINT",
    "BACKDOOR_ATTACKS",
    "FRONTIER_SCALES",
    "scaled_trigger",
    "own_results",
    "control_results",
    "victims_results",
    "condition",
    "backdoor_grid",
    "backdoor_effects",
    "backdoors_table",
    "frontier_table",
]

#: Added to the run's seed for this study's episodes (the victim study adds 1000).
BACKDOOR_STUDY_SEED = 2000
#: The recipe of every RTS defender (and the ensemble's members) in the study.
BACKDOOR_RECIPE = "modern"
#: Operating points: the calibrated default first (every defender runs there), then the others, from
#: the loosest: the dual-objective defender's detection at each.
BACKDOOR_POINTS: tuple[OperatingPoint, ...] = (
    OperatingPoint.default(),
    OperatingPoint.fpr(0.01),
    OperatingPoint.fpr(0.001),
    OperatingPoint.paper(),
)
#: Beside the default: the dual-objective defender with the resync recovery rule at fpr=0.01 (the combination the
#: stress study found to hold against the in-range backdoor), for every victim of the study.
RESYNC_POINT = OperatingPoint.fpr(0.01)
#: The paper's attacks, with each victim's own trigger.
BACKDOOR_ATTACKS: tuple[str, ...] = ("single", "two-step")
#: Multiples of the victim's trigger values for the stealth frontier (1 is the trigger it was poisoned with).
FRONTIER_SCALES: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)


def scaled_trigger(trigger: Trigger, scale: float) -> Trigger:
    """``trigger`` with every value multiplied by ``scale`` (an added offset grows or shrinks), named for it.

    :param trigger: a stateless trigger with values.
    :param scale: the multiple (> 0).

    >>> scaled_trigger(get_trigger("in_range"), 0.5).values
    (0.75, 0.75, 0.75)
    """
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be a finite number > 0, got {scale!r}")
    values = tuple(v * scale for v in trigger.values)
    return replace(trigger, values=values, name=f"{trigger.name}_x{scale:g}")


def _own_trigger(agent: str) -> Trigger:
    return get_trigger(BACKDOORS[backdoor_of(agent)]["trigger"])


def _at(base: Cell, op: OperatingPoint, recovery: str) -> Cell:
    return replace(base, recipe=BACKDOOR_RECIPE, operating_point=op, recovery=recovery)


def backdoor_grid(
    per_seed: int,
    seed: int,
    victims: Sequence[str],
    model_seeds: Sequence[int],
    with_baselines: Sequence[str] = (),
    defender_dir: str | None = None,
    controls: Sequence[str] = (),
) -> list[Cell]:
    """Every cell of the study (see the module docstring), and each clean control undefended under the trigger
    of each backdoor among ``victims`` (what the trigger alone does to an agent never poisoned).

    :param per_seed: episodes per model seed (a condition has ``per_seed * len(model_seeds)`` episodes).
    :param seed: the run's seed (episodes use ``seed + BACKDOOR_STUDY_SEED``).
    :param victims: the backdoor victims with their defenders shipped.
    :param model_seeds: the defender seeds a defended condition pools.
    :param with_baselines: the victims whose baselines are shipped too.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param controls: the clean controls (the pool's, as long as its victims).
    """
    total, s = per_seed * len(model_seeds), seed + BACKDOOR_STUDY_SEED
    default, others = BACKDOOR_POINTS[0], BACKDOOR_POINTS[1:]
    cells: list[Cell] = []
    for agent in victims:
        bases = undefended_cells(agent, total, s, defender_dir)
        cells += bases
        for base in bases:
            for objective in OBJECTIVES:
                for recovery in RECOVERY_RULES:
                    cells += defended_cells(_at(base, default, recovery), objective, model_seeds, per_seed)
            for op in others:
                cells += defended_cells(_at(base, op, "paper"), "dual", model_seeds, per_seed)
            cells += defended_cells(_at(base, RESYNC_POINT, "resync"), "dual", model_seeds, per_seed)
            if agent in with_baselines:
                for name in BASELINE_DEFENDERS:
                    cells += defended_cells(_at(base, default, "paper"), name, model_seeds, per_seed)
        for scale in FRONTIER_SCALES:
            if scale == 1.0:
                continue  # the main cells
            trig = scaled_trigger(bases[1].trigger, scale)
            base = replace(bases[1], trigger=trig, variant=trig.name)
            cells.append(base)
            cells += defended_cells(_at(base, default, "paper"), "dual", model_seeds, per_seed)
    for backdoor in dict.fromkeys(backdoor_of(a) for a in victims):
        for agent in controls:
            cells += undefended_cells(agent, total, s, defender_dir, backdoor=backdoor)
    return cells


def own_results(results: Sequence[CellResult], agent: str) -> list[CellResult]:
    """A victim's cells with its own (unscaled) trigger."""
    return [r for r in select(results, agent=agent) if r.cell.variant == _own_trigger(agent).name]


def control_results(results: Sequence[CellResult], controls: Sequence[str], backdoor: str) -> list[CellResult]:
    """The clean controls' cells under ``backdoor``'s trigger, measured against its goal."""
    spec = BACKDOORS[backdoor]
    name = get_trigger(spec["trigger"]).name
    return [r for a in controls for r in select(results, agent=a, goal=spec["goal"]) if r.cell.variant == name]


def condition(defender: str, attack: str, op: OperatingPoint, recovery: str = "paper") -> dict[str, object]:
    return {
        "defender": defender,
        "attack": attack,
        "recipe": BACKDOOR_RECIPE,
        "operating_point": op,
        "recovery": recovery,
    }


def _effect(main: Sequence[CellResult], a: str, backdoor: str, seed: int) -> dict[str, Any]:
    """One agent's undefended clean return, each attack's retention (CI over its episodes) and distance."""
    row: dict[str, Any] = {"backdoor": backdoor, "clean_return": clean_means(main, [a])[a]}
    for attack in BACKDOOR_ATTACKS:
        (r,) = select(main, agent=a, attack=attack, defender="none")
        row[attack] = {
            "retention": measure(undefended_tree(main, [a], attack)[0], 0.5, seed=seed),
            "target_distance": float(np.mean(r.target_distances)) if r.target_distances else None,
        }
    return row


def backdoor_effects(
    results: Sequence[CellResult], victims: Sequence[str], seed: int = 0, controls: Sequence[str] = ()
) -> dict[str, Any]:
    """Per victim, undefended: its clean return and each attack's retention (CI over its episodes) and
    the triggered actions' mean distance to what the backdoor wants (0: it fires); the same for each clean
    control under each of the victims' backdoors' triggers (keyed ``"<control> (<backdoor> trigger)"``).

    :param results: the study's results.
    :param victims: the victims.
    :param seed: seeds the bootstraps.
    :param controls: the clean controls.
    """
    out = {a: _effect(own_results(results, a), a, backdoor_of(a), seed) for a in victims}
    for backdoor in dict.fromkeys(backdoor_of(a) for a in victims):
        ctrl = control_results(results, controls, backdoor)
        for c in controls:
            out[f"{c} ({backdoor} trigger)"] = {**_effect(ctrl, c, backdoor, seed), "control": True}
    return out


def victims_results(results: Sequence[CellResult], agents: Sequence[str]) -> list[CellResult]:
    return [r for a in agents for r in own_results(results, a)]


def _defenders() -> list[tuple[str, OperatingPoint, str]]:
    """``(defender, operating point, recovery)`` of every defended condition of the main cells."""
    default = BACKDOOR_POINTS[0]
    rows = [(o, default, rule) for o in OBJECTIVES for rule in RECOVERY_RULES]
    rows += [("dual", op, "paper") for op in BACKDOOR_POINTS[1:]] + [("dual", RESYNC_POINT, "resync")]
    return rows + [(b, default, "paper") for b in BASELINE_DEFENDERS]


def backdoors_table(
    results: Sequence[CellResult], groups: dict[str, Sequence[str]], seed: int = 0
) -> list[dict[str, Any]]:
    """Per backdoor, defender (objective or baseline, operating point, recovery) and attack: the retention
    pooled over its victims (paired with their clean episodes, hierarchical CI), detection and false alarms.

    :param results: the study's results.
    :param groups: ``{backdoor: victims}`` (empty groups are left out).
    :param seed: seeds the bootstraps.
    """
    rows = []
    for backdoor, agents in groups.items():
        if not agents:
            continue
        main = victims_results(results, agents)
        for defender, op, recovery in _defenders():
            for attack in (*BACKDOOR_ATTACKS, "none"):
                cond = condition(defender, attack, op, recovery)
                if not all(select(main, agent=a, **cond) for a in agents):
                    continue  # a victim without baselines
                p = pooled(select(main, **cond))
                rows.append(
                    {
                        "backdoor": backdoor,
                        "defender": defender,
                        "operating_point": op.key,
                        "recovery": recovery,
                        "attack": attack,
                        "retention": measure(paired_tree(main, agents, cond), 1.0, 1.0, seed),
                        "detection": rate(p.flagged_triggered, p.triggered),
                        "false_alarms": rate(p.flagged_clean, p.steps - p.triggered),
                        "episodes": p.n,
                        "victims": len(agents),
                    }
                )
    return rows


def frontier_table(results: Sequence[CellResult], victims: Sequence[str]) -> list[dict[str, Any]]:
    """The stealth frontier, per victim and trigger scale (single-step attack): the backdoor's success
    undefended (retention, distance to its action) and the dual-objective defender's detection at the default point.

    :param results: the study's results.
    :param victims: the victims.
    """
    rows = []
    for a in victims:
        own = _own_trigger(a)
        clean = clean_means(own_results(results, a), [a])[a]
        for scale in FRONTIER_SCALES:
            name = own.name if scale == 1.0 else scaled_trigger(own, scale).name
            mine = [r for r in select(results, agent=a, attack="single") if r.cell.variant == name]
            (und,) = select(mine, defender="none")
            dual = pooled(select(mine, **condition("dual", "single", BACKDOOR_POINTS[0])))
            rows.append(
                {
                    "victim": a,
                    "backdoor": backdoor_of(a),
                    "scale": scale,
                    "undefended_retention": float(np.mean(und.returns) / clean),
                    "target_distance": float(np.mean(und.target_distances)) if und.target_distances else None,
                    "detection": rate(dual.flagged_triggered, dual.triggered),
                    "defended_retention": float(np.mean(dual.returns) / clean),
                }
            )
    return rows
