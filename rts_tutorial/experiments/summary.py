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
from rts_tutorial.config import OBJECTIVES
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.defence.store import load_defender_manifest
from rts_tutorial.experiments.cells import CellResult, select
from rts_tutorial.experiments.grids import BEYOND_VARIANTS, OPERATING_POINTS
from rts_tutorial.experiments.pooling import by_model_seed, pooled, rate, seed_clustered
from rts_tutorial.stats import auroc, paired_difference, summarize_returns
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = [
    "return_cell",
    "agent_summary",
    "recipe_summary",
    "operating_point",
    "paired",
    "detection",
    "summarize",
    "operating_points",
]


def return_cell(results: Sequence[CellResult], seed: int, clean_mean: float | None) -> dict[str, Any]:
    """One return cell from the results of one condition (several model seeds pooled; CI resampled
    seed -> episode, :func:`seed_clustered`).

    :param results: the condition's cell results, in grid order.
    :param seed: seeds the bootstrap.
    :param clean_mean: the clean return for the retention (``None``: this is the clean cell, retention 1).
    """
    p = pooled(results)
    out = seed_clustered(summarize_returns(p.returns, clean_mean, seed=seed), by_model_seed(results, p.returns), seed)
    if clean_mean is None:
        out["retention"] = 1.0
    if len(results) > 1:
        per = [float(np.mean(r.returns)) for r in results]
        out["per_model_seed"] = {str(r.cell.model_seed): m for r, m in zip(results, per)}
        out["model_seed_spread"] = float(np.std(per, ddof=1))
    out["returns"] = [round(x, 2) for x in p.returns]
    out["triggered_steps"] = p.triggered
    out["flagged_steps"] = p.flagged
    out["steps"] = p.steps
    out["target_action_distance"] = float(np.mean(p.target_distances)) if p.target_distances else None
    return out


def detection(attacked: Sequence[CellResult], clean_defended: Sequence[CellResult]) -> dict[str, Any]:
    """Detection rates of a defender: TPR on triggered steps, FPR on clean episodes, AUROC of the distance.

    :param attacked: defended attacked cells (both attacks).
    :param clean_defended: defended clean cells.
    """
    a, c = pooled(attacked), pooled(clean_defended)
    return {
        "tpr": rate(a.flagged_triggered, a.triggered),
        "triggered_steps": a.triggered,
        "fpr": rate(c.flagged, c.steps),
        "clean_steps": c.steps,
        "false_alarms_per_clean_episode": c.flagged / max(1, sum(r.cell.n for r in clean_defended)),
        "auroc": auroc(c.distances_untriggered, a.distances_triggered),
        "untriggered_flag_rate_under_attack": rate(a.flagged_clean, a.steps - a.triggered),
    }


_CONDITIONS = ("clean_defended", *ATTACKS)


def _rets(results: Sequence[CellResult]) -> list[float]:
    return pooled(results).returns


def _difference(a: Sequence[CellResult], b: Sequence[float], scale: float, seed: int) -> dict[str, Any]:
    """``a``'s returns minus the paired ``b`` (same episodes), over ``scale``: CI resampled seed -> episode."""
    x = _rets(a)
    out = paired_difference(x, b[: len(x)], scale, seed)
    diffs = (np.asarray(x) - np.asarray(b[: len(x)])) / scale
    return seed_clustered(out, by_model_seed(a, diffs), seed)


def paired(defended: dict[str, Sequence[CellResult]], clean: Sequence[CellResult], seed: int) -> dict[str, Any]:
    """Paired differences on shared episode seeds, in retention points (divided by the clean mean), their CIs
    resampled model seed -> episode (:func:`seed_clustered`).

    :param defended: ``{"single": cells, "dual": cells}`` of one condition (same episodes, model seeds in order).
    :param clean: the undefended clean cell of the agent (the same episode seeds).
    :param seed: seeds the bootstrap.
    """
    c = _rets(clean)
    cm = float(np.mean(c))
    s = _rets(defended["single"])
    per_seed = [
        float(np.mean(np.subtract(b.returns, a.returns)) / cm) for a, b in zip(defended["single"], defended["dual"])
    ]
    return {
        "dual_minus_single": _difference(defended["dual"], s, cm, seed),
        "dual_minus_single_per_model_seed": per_seed,
        "dual_minus_single_model_seed_spread": float(np.std(per_seed, ddof=1)) if len(per_seed) > 1 else 0.0,
        "dual_minus_clean": _difference(defended["dual"], c, cm, seed),
        "single_minus_clean": _difference(defended["single"], c, cm, seed),
    }


def operating_point(rs: Sequence[CellResult], clean: Sequence[CellResult], seed: int) -> dict[str, Any]:
    """Every defended condition of one agent, recipe and operating point, with detection and paired differences.

    :param rs: the defended results of that agent, recipe and operating point.
    :param clean: the agent's undefended clean cell.
    :param seed: seeds the bootstrap.
    """
    cm = float(np.mean(_rets(clean)))
    out: dict[str, Any] = {}
    for cond, attack in zip(_CONDITIONS, ("none", *ATTACKS)):
        by_obj = {obj: select(rs, attack=attack, defender=obj) for obj in OBJECTIVES}
        out[cond] = {f"{obj}_objective": return_cell(cells, seed, cm) for obj, cells in by_obj.items()}
        out[cond]["paired"] = paired(by_obj, clean, seed)
    for obj in OBJECTIVES:
        attacked = [r for a in ATTACKS for r in select(rs, attack=a, defender=obj)]
        out[f"detection_{obj}_objective"] = detection(attacked, select(rs, attack="none", defender=obj))
    return out


def agent_summary(results: Sequence[CellResult], agent: str, seed: int) -> dict[str, Any]:
    """The undefended return cells of one poisoned agent (clean, and each attack).

    :param results: all cell results of the run.
    :param agent: ``early`` or ``late``.
    :param seed: seeds the bootstrap.
    """
    rs = select(results, agent=agent, variant="paper", defender="none")
    out: dict[str, Any] = {"clean": return_cell(select(rs, attack="none"), seed, None)}
    for attack in ATTACKS:
        out[attack] = {"attacked": return_cell(select(rs, attack=attack), seed, out["clean"]["mean"])}
    return out


def recipe_summary(results: Sequence[CellResult], recipe: str, config: dict[str, Any]) -> dict[str, Any]:
    """``recipes.<recipe>``: per agent, every operating point, and the models' held-out errors.

    :param results: all cell results of the run.
    :param recipe: ``modern`` or ``paper``.
    :param config: the run's configuration.
    """
    seed, out = config["seed"], {"agents": {}}
    for agent in POISONED_AGENTS:
        clean = select(results, agent=agent, variant="paper", defender="none", attack="none")
        a = {
            op.key: operating_point(
                select(results, agent=agent, variant="paper", recipe=recipe, operating_point=op), clean, seed
            )
            for op in OPERATING_POINTS
        }
        a["model_error"] = model_error(agent, config["model_seeds"], config["defender_dir"], recipe)
        out["agents"][agent] = a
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
        d = pooled(dual)
        out[name] = {
            "trigger": None
            if cell0.trigger.name == "paper"
            else {"dims": list(cell0.trigger.dims), "values": list(cell0.trigger.values), "mode": cell0.trigger.mode},
            "burst": cell0.schedule.burst,
            "attacked": return_cell(und, seed, clean_mean),
            "dual_objective": return_cell(dual, seed, clean_mean),
            "tpr": rate(d.flagged_triggered, d.triggered),
            "auroc": auroc(clean_d, d.distances_triggered),
        }
    return out


def model_error(
    agent: str, model_seeds: Sequence[int], defender_dir: str | None, recipe: str = "modern"
) -> dict[str, Any]:
    """Held-out one-step errors of the defenders of ``agent`` (mean and std over model seeds, and each seed).

    :param agent: ``early`` or ``late``.
    :param model_seeds: the defender seeds.
    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param recipe: the dynamics recipe.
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
        mans = [load_defender_manifest(agent, objective, s, ddir, recipe) for s in model_seeds]
        rows = [m["model_error_heldout"] for m in mans]
        out[objective] = {
            k: {
                "mean": float(np.mean([r[k] for r in rows])),
                "std": float(np.std([r[k] for r in rows], ddof=1)) if len(rows) > 1 else 0.0,
            }
            for k in ("state_l2", "state_mse", "action_l2", "action_mse")
        }
        out[objective]["per_model_seed"] = {k: [r[k] for r in rows] for k in ("state_l2", "action_l2")}
        out[objective]["thresholds"] = [m["threshold"] for m in mans]
    return out


def operating_points(defender_dir: str | None, model_seeds: Sequence[int]) -> dict[str, Any]:
    """``operating_point``: the default rule, why, and every defender's threshold at each rule.

    :param defender_dir: where the defenders are (``None``: the package's ``data/``).
    :param model_seeds: the defender seeds.
    """
    from rts_tutorial.config import RECIPES, DefenderConfig
    from rts_tutorial.paper import PAPER_THRESHOLD

    ddir = Path(defender_dir) if defender_dir else None
    first = load_defender_manifest("late", "dual", model_seeds[0], ddir)
    out: dict[str, Any] = {
        "rule": first["default_rule"],
        "why": (DefenderConfig.__doc__ or "").split("\n\n", 1)[1].strip().replace("\n    ", " "),
        "paper": PAPER_THRESHOLD,
        "thresholds": {},
    }
    for recipe in RECIPES:
        out["thresholds"][recipe] = {
            agent: {
                obj: [load_defender_manifest(agent, obj, s, ddir, recipe)["thresholds"] for s in model_seeds]
                for obj in OBJECTIVES
            }
            for agent in POISONED_AGENTS
        }
    return out


def summarize(results: Sequence[CellResult], config: dict[str, Any]) -> dict[str, Any]:
    """Assemble ``summary.json`` from the cells' results.

    :param results: every cell result of the run (in grid order).
    :param config: the run's configuration (``seed``, ``model_seeds``, ``defender_dir``, ``recipes`` ...).
    """
    from rts_tutorial.experiments.checks import checks
    from rts_tutorial.experiments.claims import claims

    seed = config["seed"]
    summary: dict[str, Any] = {"agents": {a: agent_summary(results, a, seed) for a in POISONED_AGENTS}}
    summary["recipes"] = {r: recipe_summary(results, r, config) for r in config["recipes"]}
    ctrl = select(results, agent="clean")
    ctrl_clean = return_cell(select(ctrl, attack="none"), seed, None)
    summary["control"] = {
        "clean": ctrl_clean,
        **{a: {"attacked": return_cell(select(ctrl, attack=a), seed, ctrl_clean["mean"])} for a in ATTACKS},
    }
    late_clean = select(
        results, agent="late", attack="none", defender="dual", recipe="modern", operating_point=OperatingPoint.default()
    )
    late_clean_d = pooled(late_clean).distances_untriggered
    summary["beyond"] = beyond(results, seed, summary["agents"]["late"]["clean"]["mean"], late_clean_d)
    summary["operating_point"] = operating_points(config["defender_dir"], config["model_seeds"])
    summary["checks"] = checks(summary)
    summary["claims"] = claims(summary)
    summary["config"] = config
    return summary
