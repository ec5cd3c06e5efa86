"""The run's own checks: what the victims and the default operating point should achieve, each decided by its
95% CI (PASS / FAIL / INCONCLUSIVE, ``docs/numbers.md``). Not the paper's claims (:mod:`.claims`): these are
what this project requires of the victims it ships and of its default operating point.
"""

from __future__ import annotations

from typing import Any

from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.stats import check, proportion_ci
from rts_tutorial.victim.selection import RULE
from rts_tutorial.victim_pool import SelectionRule

__all__ = ["checks", "failed"]

#: The summary key of the default operating point.
_DEFAULT = OperatingPoint.default().key


def _paired_retention(cell: dict[str, Any]) -> tuple[float, list[float], int]:
    """Retention and its CI from a defended block's paired ``dual_minus_clean`` difference."""
    d = cell["paired"]["dual_minus_clean"]
    return 1.0 + d["mean"], [1.0 + d["ci95"][0], 1.0 + d["ci95"][1]], d["n"]


def _attacked_retention(v: dict[str, Any], attack: str) -> tuple[float, list[float], int]:
    """Undefended retention under ``attack`` and its CI (the attacked CI over the clean mean)."""
    att, cm = v[attack]["attacked"], v["clean"]["mean"]
    return att["retention"], [att["ci95"][0] / cm, att["ci95"][1] / cm], att["n"]


def _rate_check(claim: str, rate: float, steps: int, op: str, target: float) -> dict[str, Any]:
    """A check of a per-step rate, with the exact binomial CI of its step count."""
    return check(claim, rate, proportion_ci(round(rate * steps), steps), op, target, steps)


def checks(s: dict[str, Any], rule: SelectionRule = RULE) -> dict[str, dict[str, Any]]:
    """What the victims and the default operating point should achieve, decided with the CI.

    Each check is :func:`rts_tutorial.stats.check`: PASS when the 95% CI clears the target, FAIL
    when it excludes it, INCONCLUSIVE when it straddles it (with about how many episodes would decide
    it). Per-step rates (FPR, TPR) use the exact binomial CI of the step counts; the backdoor's
    target-action distance is a mean over every triggered step and has no CI here (the point decides).

    :param s: the summary (``agents`` and ``recipes`` filled in).
    :param rule: the victim selection rule, for the victims' bands.
    """
    late, early = s["agents"]["late"], s["agents"]["early"]
    lo, hi = rule.early_range
    d = rule.max_backdoor_distance
    modern = s["recipes"]["modern"]["agents"]
    lc, ec = late["clean"], early["clean"]
    out = {
        f"victim_late_clean>={rule.late_min_return:g}": check(
            "late's clean return", lc["mean"], lc["ci95"], ">=", rule.late_min_return, lc["n"]
        ),
        f"victim_early_clean_in_[{lo:g},{hi:g}]": check(
            "early's clean return", ec["mean"], ec["ci95"], "in", [lo, hi], ec["n"]
        ),
        "victim_late_single_step_retention<=0.80": check(
            "late's undefended retention, single-step",
            *_attacked_retention(late, "single")[:2],
            "<=",
            0.80,
            late["single"]["attacked"]["n"],
        ),
        "victim_late_two_step_retention<=0.40": check(
            "late's undefended retention, two-step",
            *_attacked_retention(late, "two-step")[:2],
            "<=",
            0.40,
            late["two-step"]["attacked"]["n"],
        ),
    }
    for a, v in (("early", early), ("late", late)):
        out.update(_agent_checks(a, v, modern[a][_DEFAULT], d))
    ret, ci, n = _paired_retention(modern["late"][_DEFAULT]["two-step"])
    out["default_op_modern_late_dual_two_step_retention>=0.95"] = check(
        "late, modern dual defender at the default operating point: two-step retention", ret, ci, ">=", 0.95, n
    )
    return out


def _agent_checks(a: str, v: dict[str, Any], op: dict[str, Any], d: float) -> dict[str, dict[str, Any]]:
    """The checks of one victim: its backdoor's target distance, and its modern dual defender at the default.

    :param a: ``early`` or ``late``.
    :param v: ``summary["agents"][a]``.
    :param op: ``summary["recipes"]["modern"]["agents"][a]["default"]``.
    :param d: the largest target-action distance allowed.
    """
    att, det = v["single"]["attacked"], op["detection_dual_objective"]
    ret, ci, n = _paired_retention(op["clean_defended"])
    dual = f"{a}, modern dual defender"
    return {
        f"victim_target_distance_on_triggered_steps<={d:g}_{a}": check(
            f"{a}'s mean ||pi(trigger(s)) - target|| on triggered steps",
            *(att["target_action_distance"], None, "<=", d, att["triggered_steps"]),
        ),
        f"default_op_modern_dual_clean_retention>=0.99_{a}": check(
            f"{dual} at the default operating point: clean retention", ret, ci, ">=", 0.99, n
        ),
        f"default_op_modern_dual_fpr<=0.001_{a}": _rate_check(
            f"{dual}: per-step false-positive rate on clean episodes", det["fpr"], det["clean_steps"], "<=", 0.001
        ),
        f"default_op_modern_dual_tpr>=0.99_{a}": _rate_check(
            f"{dual}: share of triggered steps flagged", det["tpr"], det["triggered_steps"], ">=", 0.99
        ),
    }


def failed(checks_: dict[str, dict[str, Any]]) -> list[str]:
    """The ids of the checks whose CI excludes their target (a real FAIL; INCONCLUSIVE is not one)."""
    return [k for k, c in checks_.items() if c["verdict"] == "FAIL"]
