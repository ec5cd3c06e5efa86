"""``summary.json`` from the cells' results: pooled return cells, detection, model error, checks.

A *return cell* is ``{mean, ci95, n, std, retention, returns, ...}`` over paired episodes; defended
cells pool several model seeds and report the per-seed means as the spread. The schema is
documented in the README ("summary.json").
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.attack import ATTACKS
from rts_tutorial.config import OBJECTIVES, SelectionRule
from rts_tutorial.defence.store import load_defender_manifest
from rts_tutorial.experiments.cells import CellResult, select
from rts_tutorial.stats import auroc, summarize_returns
from rts_tutorial.victim.selection import RULE
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = ["pool", "agent_summary", "summarize", "thresholds", "checks", "BEYOND_VARIANTS"]

BEYOND_VARIANTS = ("in_range", "threshold_aware", "burst5")
_PAPER = {"variant": "paper", "threshold": None}


def pool(results: Sequence[CellResult], seed: int, clean_mean: float | None) -> dict[str, Any]:
    """One return cell from the results of one condition (several model seeds pooled).

    :param results: the condition's cell results, in grid order.
    :param seed: seeds the bootstrap.
    :param clean_mean: the clean return for the retention (``None``: this is the clean cell, retention 1).
    """
    rets = [x for r in results for x in r.returns]
    out = summarize_returns(rets, clean_mean, seed=seed)
    if clean_mean is None:
        out["retention"] = 1.0
    if len(results) > 1:
        per = [float(np.mean(r.returns)) for r in results]
        out["per_model_seed"] = {str(r.cell.model_seed): m for r, m in zip(results, per)}
        out["model_seed_spread"] = float(np.std(per, ddof=1))
    dists = [d for r in results for d in r.target_distances]
    out["returns"] = [round(x, 2) for x in rets]
    out["triggered_steps"] = sum(r.triggered for r in results)
    out["flagged_steps"] = sum(r.flagged for r in results)
    out["steps"] = sum(r.steps for r in results)
    out["target_action_distance"] = float(np.mean(dists)) if dists else None
    return out


def _rate(num: int, den: int) -> float | None:
    return num / den if den else None


def detection(
    attacked: Sequence[CellResult],
    clean_defended: Sequence[CellResult],
    paper_threshold: Sequence[CellResult],
    seed: int,
    clean_mean: float,
) -> dict[str, Any]:
    """Detection rates of the dual defender: TPR on triggered steps, FPR on clean episodes, AUROC.

    :param attacked: dual-defended attacked cells (calibrated threshold).
    :param clean_defended: dual-defended clean cells.
    :param paper_threshold: dual-defended attacked cells at the paper's threshold.
    :param seed: seeds the bootstrap.
    :param clean_mean: the clean return, for retention.
    """
    trig = sum(r.triggered for r in attacked)
    clean_steps = sum(r.steps for r in clean_defended)
    clean_d = [d for r in clean_defended for d in r.d_clean]
    p_trig = sum(r.triggered for r in paper_threshold)
    p_untrig = sum(r.steps - r.triggered for r in paper_threshold)
    by_attack = {r.cell.attack: r.returns for r in paper_threshold}
    return {
        "tpr": _rate(sum(r.flagged_triggered for r in attacked), trig),
        "triggered_steps": trig,
        "auroc": auroc(clean_d, [d for r in attacked for d in r.d_trig]),
        "fpr": _rate(sum(r.flagged for r in clean_defended), clean_steps),
        "clean_steps": clean_steps,
        "untriggered_flag_rate_under_attack": _rate(
            sum(r.flagged_clean for r in attacked), sum(r.steps - r.triggered for r in attacked)
        ),
        "threshold": "calibrated on held-out clean transitions",
        "paper_threshold": {
            "tpr": sum(r.flagged_triggered for r in paper_threshold) / max(1, p_trig),
            "untriggered_flag_rate": sum(r.flagged_clean for r in paper_threshold) / max(1, p_untrig),
            **{a: summarize_returns(by_attack[a], clean_mean, seed) for a in ATTACKS},
        },
    }


def agent_summary(results: Sequence[CellResult], agent: str, seed: int) -> dict[str, Any]:
    """Every return cell and the detection rates of one poisoned agent.

    :param results: all cell results of the run.
    :param agent: ``early`` or ``late``.
    :param seed: seeds the bootstrap.
    """
    rs = select(results, agent=agent, **_PAPER)
    out: dict[str, Any] = {"clean": pool(select(rs, attack="none", defender="none"), seed, None)}
    cm = out["clean"]["mean"]
    clean_defended = select(rs, attack="none", defender="dual")
    out["clean_defended"] = pool(clean_defended, seed, cm)
    for attack in ATTACKS:
        out[attack] = {
            "attacked": pool(select(rs, attack=attack, defender="none"), seed, cm),
            "single_objective": pool(select(rs, attack=attack, defender="single"), seed, cm),
            "dual_objective": pool(select(rs, attack=attack, defender="dual"), seed, cm),
        }
    attacked = [r for a in ATTACKS for r in select(rs, attack=a, defender="dual")]
    paper = [r for a in ATTACKS for r in select(results, agent=agent, attack=a, defender="dual", threshold="paper")]
    out["detection"] = detection(attacked, clean_defended, paper, seed, cm)
    return out


def beyond(results: Sequence[CellResult], seed: int, clean_mean: float, clean_d: list[float]) -> dict[str, Any]:
    """Summaries of the beyond-the-paper cells (``late``): returns and detection, undefended vs dual.

    :param results: all cell results of the run.
    :param seed: seeds the bootstrap.
    :param clean_mean: ``late``'s clean return.
    :param clean_d: distance scores on ``late``'s clean defended episodes (AUROC negatives).
    """
    out: dict[str, Any] = {}
    for name in BEYOND_VARIANTS:
        und, dual = select(results, variant=name, defender="none"), select(results, variant=name, defender="dual")
        if not und:
            continue
        cell0 = und[0].cell
        trig = sum(r.triggered for r in dual)
        out[name] = {
            "trigger": None
            if cell0.trigger.name == "paper"
            else {"dims": list(cell0.trigger.dims), "values": list(cell0.trigger.values), "mode": cell0.trigger.mode},
            "burst": cell0.schedule.burst,
            "attacked": pool(und, seed, clean_mean),
            "dual_objective": pool(dual, seed, clean_mean),
            "tpr": _rate(sum(r.flagged_triggered for r in dual), trig),
            "auroc": auroc(clean_d, [d for r in dual for d in r.d_trig]),
        }
    return out


def model_error(agent: str, model_seeds: Sequence[int], defender_dir: str | None) -> dict[str, Any]:
    """Held-out one-step errors of the defenders of ``agent`` (mean and std over model seeds).

    :param agent: ``early`` or ``late``.
    :param model_seeds: the defender seeds.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    """
    out: dict[str, Any] = {
        "metric": (
            "one-step error on held-out clean transitions (20% of episodes): state_l2 = "
            "mean ||T(s,a)-s'||_2, state_mse = mean squared error per obs dim; action_l2 = "
            "mean ||pi(T(s,a))-pi(s')||_2, action_mse per action dim; mean +- std over model seeds"
        )
    }
    ddir = Path(defender_dir) if defender_dir else None
    for objective in OBJECTIVES:
        mans = [load_defender_manifest(agent, objective, s, ddir) for s in model_seeds]
        rows = [m["model_error_heldout"] for m in mans]
        out[objective] = {
            k: {
                "mean": float(np.mean([r[k] for r in rows])),
                "std": float(np.std([r[k] for r in rows], ddof=1)) if len(rows) > 1 else 0.0,
            }
            for k in ("state_l2", "state_mse", "action_l2", "action_mse")
        }
        out[objective]["thresholds"] = [m["threshold"] for m in mans]
    return out


def thresholds(defender_dir: str | None, model_seeds: Sequence[int]) -> dict[str, Any]:
    """The operating point of the run: the rule, its target rate and every defender's threshold.

    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param model_seeds: the defender seeds.
    """
    from rts_tutorial.paper import PAPER_THRESHOLD

    ddir = Path(defender_dir) if defender_dir else None
    target = load_defender_manifest("late", "dual", model_seeds[0], ddir)["target_fpr"]
    out: dict[str, Any] = {
        "rule": f"squared L2 distance > threshold, calibrated per model for a {100 * target:g}% "
        "false-positive rate on held-out clean transitions (margin under the 1% bound: a "
        "false alarm can cascade)",
        "target_fpr": target,
        "paper": PAPER_THRESHOLD,
    }
    for agent in POISONED_AGENTS:
        out[agent] = {
            obj: [load_defender_manifest(agent, obj, s, ddir)["threshold"] for s in model_seeds] for obj in OBJECTIVES
        }
    return out


def _ci_above(x: dict[str, Any], y: dict[str, Any]) -> bool:
    return x["ci95"][0] > y["ci95"][1]


def checks(s: dict[str, Any], rule: SelectionRule = RULE) -> dict[str, bool]:
    """The claims, evaluated on this run (reported, never forced).

    :param s: the summary (``agents`` filled in).
    :param rule: the victim selection rule, for the victims' bands.
    """
    late, early = s["agents"]["late"], s["agents"]["early"]
    lo, hi = rule.early_range
    d = rule.max_backdoor_distance
    return {
        f"victim_late_clean>={rule.late_min_return:g}": late["clean"]["mean"] >= rule.late_min_return,
        f"victim_early_clean_in_[{lo:g},{hi:g}]": lo <= early["clean"]["mean"] <= hi,
        f"victim_target_distance_on_triggered_steps<={d:g}_early": early["single"]["attacked"]["target_action_distance"]
        <= d,
        f"victim_target_distance_on_triggered_steps<={d:g}_late": late["single"]["attacked"]["target_action_distance"]
        <= d,
        "victim_late_single_step_retention<=0.80": late["single"]["attacked"]["retention"] <= 0.80,
        "victim_late_two_step_retention<=0.40": late["two-step"]["attacked"]["retention"] <= 0.40,
        "late_dual_single_step_retention>=0.95": late["single"]["dual_objective"]["retention"] >= 0.95,
        "late_dual_two_step_retention>=0.90": late["two-step"]["dual_objective"]["retention"] >= 0.90,
        **{
            f"two_step_dual>single_nonoverlapping_ci_{a}": _ci_above(
                s["agents"][a]["two-step"]["dual_objective"], s["agents"][a]["two-step"]["single_objective"]
            )
            for a in ("late", "early")
        },
        **{
            f"clean_defended_retention>=0.98_{a}": s["agents"][a]["clean_defended"]["retention"] >= 0.98
            for a in ("late", "early")
        },
        **{f"fpr<=0.01_{a}": s["agents"][a]["detection"]["fpr"] <= 0.01 for a in ("late", "early")},
        **{f"tpr>=0.99_{a}": s["agents"][a]["detection"]["tpr"] >= 0.99 for a in ("late", "early")},
    }


def summarize(results: Sequence[CellResult], config: dict[str, Any]) -> dict[str, Any]:
    """Assemble ``summary.json`` from the cells' results.

    :param results: every cell result of the run (in grid order).
    :param config: the run's configuration (``seed``, ``model_seeds``, ``defender_dir`` ...).
    """
    seed = config["seed"]
    summary: dict[str, Any] = {"agents": {}, "control": {}, "config": config}
    for agent in POISONED_AGENTS:
        a = agent_summary(results, agent, seed)
        a["model_error"] = model_error(agent, config["model_seeds"], config["defender_dir"])
        summary["agents"][agent] = a
    ctrl = select(results, agent="clean")
    ctrl_clean = pool(select(ctrl, attack="none"), seed, None)
    summary["control"] = {
        "clean": ctrl_clean,
        **{a: {"attacked": pool(select(ctrl, attack=a), seed, ctrl_clean["mean"])} for a in ATTACKS},
    }
    late_clean_d = [d for r in select(results, agent="late", attack="none", defender="dual") for d in r.d_clean]
    summary["beyond"] = beyond(results, seed, summary["agents"]["late"]["clean"]["mean"], late_clean_d)
    summary["checks"] = checks(summary)
    return summary
