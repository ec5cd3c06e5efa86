"""The recipe factorial's tables, as the course and the report print them (markdown).

>>> FACTOR_LABELS["weight_decay"]
'weight decay'
"""

from __future__ import annotations

from typing import Any

from rts_tutorial.experiments.factorial_design import FACTORS

__all__ = ["FACTOR_LABELS", "effects_table", "error_effects_table"]


#: how the course names each factor (the recipes' keys are :data:`FACTORS`').
FACTOR_LABELS = {
    "normalize": "standardised inputs",
    "predict_delta": "predicts the state change",
    "lr": "learning rate",
    "weight_decay": "weight decay",
}


def _levels(factor: str) -> str:
    """``paper level -> modern level`` of a factor, as the table prints it."""
    word = {True: "yes", False: "no"}
    return " -> ".join(word[v] if isinstance(v, bool) else f"{v:g}" for v in FACTORS[factor])


def effects_table(result: dict[str, Any]) -> str:
    """Markdown: each factor's main effect on dual - single two-step retention, pooled and per victim.

    :param result: the factorial (:func:`~rts_tutorial.experiments.factorial.load_factorial`).

    >>> ci = {"mean": -0.4, "ci95": [-0.5, -0.3], "verdict": "lowers it"}
    >>> r = {"victims": ["v"], "effects": {"effects": {f: ci for f in FACTORS}}}
    >>> r["effects_by_victim"] = {"v": r["effects"]}
    >>> effects_table(r).splitlines()[-1]
    '| weight decay | 0.01 -> 0 | -0.40 [-0.50, -0.30] lowers it | -0.40 [-0.50, -0.30] lowers it |'
    """
    fmt = lambda e: f"{e['mean']:+.2f} [{e['ci95'][0]:+.2f}, {e['ci95'][1]:+.2f}] {e['verdict']}"  # noqa: E731
    head = ["factor", "paper -> modern", "effect on dual - single, pooled", *result["victims"]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for f in FACTORS:
        cells = [fmt(result["effects"]["effects"][f])]
        cells += [fmt(result["effects_by_victim"][v]["effects"][f]) for v in result["victims"]]
        lines.append("| " + " | ".join([FACTOR_LABELS[f], _levels(f), *cells]) + " |")
    return "\n".join(lines)


def error_effects_table(result: dict[str, Any]) -> str:
    """Markdown: how much each factor's modern level changes the single model's held-out errors (ratio [CI]).

    :param result: the factorial (:func:`~rts_tutorial.experiments.factorial.load_factorial`).
    """
    fmt = lambda e: f"x{e['ratio']:.2f} [{e['ci95'][0]:.2f}, {e['ci95'][1]:.2f}]"  # noqa: E731
    lines = ["| factor | paper -> modern | state L2 | action L2 |", "|---|---|---|---|"]
    for f in FACTORS:
        ee = result["error_effects"]
        lines.append(f"| {FACTOR_LABELS[f]} | {_levels(f)} | {fmt(ee['state_l2'][f])} | {fmt(ee['action_l2'][f])} |")
    return "\n".join(lines)
