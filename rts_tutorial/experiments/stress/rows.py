"""The stress grid's cells, and its results as rows: one per point and condition, pooled over model seeds."""

from __future__ import annotations

from typing import Any

import numpy as np

from rts_tutorial.attack import Trigger
from rts_tutorial.config import OBJECTIVES
from rts_tutorial.experiments.cells import Cell, cached_defender, split_episodes
from rts_tutorial.experiments.pooling import Pool
from rts_tutorial.experiments.stress.grid import RECIPE, Point, condition_name
from rts_tutorial.stats import summarize_returns

__all__ = ["point_cells", "row", "row_of", "rows_of"]


def _trigger(point: Point, objective: str, model_seed: int) -> Trigger:
    """The trigger of ``point`` against the defender of ``objective`` and ``model_seed``.

    An attacker who knows the defender knows the one it expects: the cell's own RTS defender, or for
    an undefended or baseline cell the dual-objective defender of that model seed.
    """
    if point.attack.aware is None:
        return point.attack.against(0.0, None)
    known = cached_defender(point.agent, objective if objective in OBJECTIVES else "dual", model_seed, None, RECIPE)
    return point.attack.against(known.threshold_at(point.operating_point), known.box)


def point_cells(point: Point, seed: int) -> list[list[Cell]]:
    """The cells of every condition of ``point``: its episodes split evenly among its model seeds.

    :param point: the point.
    :param seed: the run's seed.
    """
    per_seed, _ = split_episodes(point.n, point.model_seeds)
    return [
        [
            Cell(
                agent=point.agent,
                schedule=point.attack.schedule,
                trigger=_trigger(point, objective, ms),
                variant=f"{point.section}:{point.label}",
                defender=objective,
                recipe=RECIPE,
                recovery=recovery,
                resync_window=point.window,
                operating_point=point.operating_point,
                model_seed=ms,
                first=k * per_seed,
                n=per_seed,
                seed=seed,
            )
            for k, ms in enumerate(point.model_seeds)
        ]
        for objective, recovery in point.conditions
    ]


def row(point: Point, condition: tuple[str, str], pool: Pool, clean: list[float], seed: int) -> dict[str, Any]:
    """The JSON row of one point under one condition (retention against the paired clean episodes).

    :param point: the point.
    :param condition: (objective, recovery).
    :param pool: its episodes, pooled over model seeds.
    :param clean: the clean undefended headline returns (the same episode seeds, first).
    :param seed: seeds the bootstrap.
    """
    rets = pool.returns
    clean_mean = float(np.mean(clean[: len(rets)]))
    s = summarize_returns(rets, clean_mean=clean_mean, seed=seed)
    trig = pool.triggered
    defended = condition[0] != "none"
    return {
        "section": point.section,
        "label": point.label,
        "x": point.x,
        "condition": condition_name(*condition),
        "objective": condition[0],
        "recovery": condition[1] if defended else None,
        "window": point.window if condition[1] == "resync" and defended else None,
        "threshold_rule": point.operating_point.rule,
        "n": len(rets),
        "mean": s["mean"],
        "ci95": s["ci95"],
        "retention": s["mean"] / clean_mean,
        "retention_ci95": [v / clean_mean for v in s["ci95"]],
        "fell": float(np.mean([length < 1000 for length in pool.lengths])),
        "attacked_steps": trig,
        "flagged_attacked": pool.flagged_triggered / trig if trig else None,
        "flagged_share": pool.flagged / pool.steps,
        "flagged_clean_steps": pool.flagged_clean,
        "resynced_steps": pool.resynced,
    }


def row_of(rows: list[dict], section: str, label: str, condition: str, rule: str | None = None) -> dict:
    """The row of one attack under one condition (and operating point).

    :param rows: ``result["rows"]``.
    :param section: the sweep, e.g. ``one_shot``.
    :param label: the attack's label, e.g. ``+0.5``.
    :param condition: e.g. ``dual/paper``.
    :param rule: the operating point, e.g. ``fpr=0.01`` (``None``: the first row that matches).
    """
    return next(
        r
        for r in rows
        if (r["section"], r["label"], r["condition"]) == (section, label, condition)
        and (rule is None or r["threshold_rule"] == rule)
    )


def rows_of(result: dict[str, Any], section: str, condition: str | None = None) -> list[dict[str, Any]]:
    """The rows of one section (optionally one condition), in grid order.

    :param result: :func:`~rts_tutorial.experiments.stress.stress`'s result (or ``load_stress``'s).
    :param section: e.g. ``one_shot``.
    :param condition: e.g. ``dual/resync``.
    """
    return [r for r in result["rows"] if r["section"] == section and (condition is None or r["condition"] == condition)]
