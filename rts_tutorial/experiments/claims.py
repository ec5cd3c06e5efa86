"""The paper's claims, each beside our measurement per recipe, with a verdict computed from the summary.

Every verdict follows a rule stated in :data:`CLAIMS` ("reproduces" / "partly" / "does not", or
"inconclusive" where a CI straddles a boundary), evaluated on the numbers in ``summary.json``; nothing
is typed in by hand. The paper's figures come from :mod:`rts_tutorial.paper`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.verdict_rules import attack_verdict, errors_verdict, keeps_verdict, rescue_verdict
from rts_tutorial.paper import PAPER_MODEL_ERROR, PAPER_RETURNS
from rts_tutorial.stats import t_interval

__all__ = ["CLAIMS", "claims", "claims_table"]

#: id -> (statement, how the verdict is decided). Every rule is decided on a 95% CI (each row on its own,
#: no multiplicity adjustment: these rows describe the two paper victims; the pooled table, decided at
#: Holm's level, is :mod:`.pool_claims`); a CI that straddles a boundary is "inconclusive". The defended
#: CIs resample model seed -> episode (:func:`~.pooling.seed_clustered`).
CLAIMS: dict[str, tuple[str, str]] = {
    "single_step_dual_keeps_return": (
        "Under single-step attacks the dual-objective defender keeps ~100% of the clean return.",
        "retention (1 + paired dual - clean): reproduces if its CI is >= 0.90, partly if in [0.85, 0.90), does not "
        "if < 0.85; else inconclusive",
    ),
    "two_step_dual_rescues": (
        "Under two-step attacks the dual-objective defender keeps ~95% while the single-objective one collapses.",
        "reproduces: dual - single > 0, dual >= 0.85 and single <= 0.50, each CI wholly so; partly: dual - single > 0 "
        "and a CI excludes one of the others; does not: dual - single's CI <= 0; else inconclusive",
    ),
    "dual_trades_state_for_action_error": (
        "The dual-objective model has the larger held-out state error and the smaller action error.",
        "t-intervals over the seed-matched model pairs: reproduces if dual - single state error > 0 and single - dual "
        "action error > 0; does not if both < 0; partly if one holds and the other fails; else inconclusive",
    ),
    "attack_alone_costs_most": (
        "The two-step attack alone (no defence) costs most of the clean return.",
        "undefended retention: reproduces if its CI is <= 0.15, partly if in (0.15, 0.50], does not if > 0.50; "
        "else inconclusive",
    ),
}


def _retention_ci(pd: dict[str, Any]) -> list[float]:
    """A paired (defended - clean) difference in retention points, as a retention CI."""
    return [1.0 + pd["ci95"][0], 1.0 + pd["ci95"][1]]


def _seed_gap_ci(bigger: list[float], smaller: list[float]) -> list[float]:
    """The t-interval of ``bigger - smaller`` over seed-matched pairs (the point twice with one pair)."""
    gaps = np.subtract(bigger, smaller)
    ci = t_interval(gaps)
    return ci if ci is not None else [float(gaps.mean())] * 2


def _ours_defence(s: dict[str, Any], recipe: str, agent: str, op: str, claim: str) -> dict[str, Any]:
    block = s["recipes"][recipe]["agents"][agent][op]
    if claim == "single_step_dual_keeps_return":
        cell = block["single"]["dual_objective"]
        ci = _retention_ci(block["single"]["paired"]["dual_minus_clean"])
        return {"value": cell["retention"], "ci95": ci, "verdict": keeps_verdict(ci)}
    two = block["two-step"]
    diff = two["paired"]["dual_minus_single"]
    dual, single = two["dual_objective"]["retention"], two["single_objective"]["retention"]
    dual_ci, single_ci = (_retention_ci(two["paired"][f"{o}_minus_clean"]) for o in ("dual", "single"))
    return {
        "value": {"dual": dual, "single": single, "dual_minus_single": diff["mean"]},
        "ci95": diff["ci95"],
        "ci95_dual": dual_ci,
        "ci95_single": single_ci,
        "p_improvement": diff["p_improvement"],
        "verdict": rescue_verdict(diff["ci95"], dual_ci, single_ci),
    }


def _ours_errors(s: dict[str, Any], recipe: str, agent: str) -> dict[str, Any]:
    me = s["recipes"][recipe]["agents"][agent]["model_error"]
    ps = {obj: me[obj]["per_model_seed"] for obj in ("single", "dual")}
    value = {k: {obj: me[obj][k]["mean"] for obj in ("single", "dual")} for k in ("state_l2", "action_l2")}
    gaps = {
        "dual_minus_single_state_l2": _seed_gap_ci(ps["dual"]["state_l2"], ps["single"]["state_l2"]),
        "single_minus_dual_action_l2": _seed_gap_ci(ps["single"]["action_l2"], ps["dual"]["action_l2"]),
    }
    return {"value": value, "ci95": gaps, "verdict": errors_verdict(*gaps.values())}


def _defence_rows(s: dict[str, Any], agent: str) -> list[dict[str, Any]]:
    """The two defence claims of one agent, at both operating points."""
    p = PAPER_RETURNS[agent]
    paper = {
        "single_step_dual_keeps_return": p["single"]["dual_objective"] / p["clean"],
        "two_step_dual_rescues": {
            "dual": p["two-step"]["dual_objective"] / p["clean"],
            "single": p["two-step"]["single_objective"] / p["clean"],
        },
    }
    return [
        {
            "id": cid,
            "agent": agent,
            "operating_point": op,
            "statement": CLAIMS[cid][0],
            "rule": CLAIMS[cid][1],
            "paper": paper[cid],
            "ours": {r: _ours_defence(s, r, agent, op, cid) for r in s["recipes"]},
        }
        for op in (OperatingPoint.paper().key, OperatingPoint.default().key)
        for cid in paper
    ]


def _row(cid: str, agent: str, paper: Any, ours: dict[str, Any], op: str | None = None) -> dict[str, Any]:
    return {
        "id": cid,
        "agent": agent,
        "operating_point": op,
        "statement": CLAIMS[cid][0],
        "rule": CLAIMS[cid][1],
        "paper": paper,
        "ours": ours,
    }


def claims(s: dict[str, Any]) -> list[dict[str, Any]]:
    """The claims table: one row per claim x agent (x operating point for the defence claims).

    :param s: the summary, with ``agents`` and ``recipes`` filled in.
    """
    rows = []
    for agent in ("late", "early"):
        rows += _defence_rows(s, agent)
        pe, p = PAPER_MODEL_ERROR[agent], PAPER_RETURNS[agent]
        rows.append(
            _row(
                "dual_trades_state_for_action_error",
                agent,
                {"state": pe["state"], "action": pe["action"]},
                {r: _ours_errors(s, r, agent) for r in s["recipes"]},
            )
        )
        att, cm = s["agents"][agent]["two-step"]["attacked"], s["agents"][agent]["clean"]["mean"]
        ci = [att["ci95"][0] / cm, att["ci95"][1] / cm]
        ours = {"value": att["retention"], "ci95": ci, "verdict": attack_verdict(ci)}
        rows.append(
            _row(
                "attack_alone_costs_most",
                agent,
                p["two-step"]["attacked"] / p["clean"],
                dict.fromkeys(s["recipes"], ours),
            )
        )
    return rows


def _fmt_value(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt_value(x)}" for k, x in v.items())
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def _fmt_ci(ci: list[float] | dict[str, list[float]] | None) -> str:
    """A claim's CI, or its named CIs (the model-error claim's two gaps), for the table."""
    if ci is None:
        return ""
    if isinstance(ci, dict):
        return " (" + "; ".join(f"{k} [{v[0]:.3g}, {v[1]:.3g}]" for k, v in ci.items()) + ")"
    return f" [{ci[0]:.2f}, {ci[1]:.2f}]"


def claims_table(summary: dict[str, Any]) -> str:
    """Markdown: each of the paper's claims, the paper's figure, ours per recipe, and the verdict.

    :param summary: a ``reproduce`` summary.
    """
    recipes = list(summary["recipes"])
    lines = [
        "| claim | agent | where | paper | " + " | ".join(f"ours, {r} recipe" for r in recipes) + " |",
        "|---|---|---|---|" + "---|" * len(recipes),
    ]
    for c in summary["claims"]:
        op = c["operating_point"]
        where = "-" if op is None else OperatingPoint.from_key(op).label
        ours = []
        for r in recipes:
            o = c["ours"][r]
            ci = _fmt_ci(o["ci95"])
            ours.append(f"{_fmt_value(o['value'])}{ci}: **{o['verdict']}**")
        lines.append(
            f"| {c['statement']} | {c['agent']} | {where} | {_fmt_value(c['paper'])} | " + " | ".join(ours) + " |"
        )
    return "\n".join(lines)
