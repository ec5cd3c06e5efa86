"""ROC curves and AUROC of the distance score per attack of the stress grid (dual defender, paper rule)."""

from __future__ import annotations

from typing import Any

from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.pooling import Pool
from rts_tutorial.experiments.stress.grid import Point
from rts_tutorial.stats import auroc, roc_curve

__all__ = ["point_key", "stress_roc"]


def point_key(section: str, label: str, rule: str) -> str:
    """The key of an attack point in ``result["roc"]``: ``section:label``, plus ``@rule`` off the default rule.

    :param section: the sweep.
    :param label: the attack's label.
    :param rule: its operating point's rule (:attr:`OperatingPoint.rule`, e.g. ``fpr=0.01``).
    """
    base = f"{section}:{label}"
    return base if rule == OperatingPoint.default().rule else f"{base}@{rule}"


def stress_roc(points: list[Point], pools: dict[tuple[int, str], Pool], clean_key: tuple[int, str]) -> dict[str, Any]:
    """ROC curve and AUROC of the distance score per attack (dual, paper rule); negatives: clean steps.

    :param points: the grid's points.
    :param pools: ``(point index, condition name) -> pool``.
    :param clean_key: the key of the clean headline point's ``dual/paper`` pool (the negatives).
    """
    negatives = pools[clean_key].distances_untriggered
    out = {}
    for i, p in enumerate(points):
        key = (i, "dual/paper")
        if p.attack.schedule is None or key not in pools or not pools[key].distances_triggered:
            continue
        pos = pools[key].distances_triggered
        curve = roc_curve(negatives, pos)
        name = point_key(p.section, p.label, p.operating_point.rule)
        out[name] = {"auroc": auroc(negatives, pos), "fpr": curve["fpr"], "tpr": curve["tpr"]}
    return out
