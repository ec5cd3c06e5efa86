"""The paper's claims over the victim pool: per victim and pooled, with hierarchical CIs and four verdicts.

Every statistic is a tree mean (:mod:`rts_tutorial.cluster_bootstrap`: victim -> model seed ->
episode, each level resampled) of the trees of :mod:`rts_tutorial.experiments.victim_study`.
A verdict is decided by the CI against the rule's boundaries (:func:`rts_tutorial.stats.decide`):
the rule's region that holds the whole CI, or **inconclusive** when the CI straddles a boundary,
with about how many victims (pooled) or episodes (one victim) would decide it. The rules were
written (and committed) before the pool's later victims finished training.

The pooled rows are several tests on the same data: each carries a two-sided bootstrap p-value of
its deciding statistic against its nearest boundary (the share of replicates on the far side,
doubled) and the Holm-adjusted one over the table (Holm 1979, step-down); a decided verdict whose
adjusted p is above 0.05 is flagged ``holm: not significant``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rts_tutorial.cluster_bootstrap import Tree, cluster_bootstrap, tree_mean
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.cells import CellResult, select
from rts_tutorial.experiments.victim_study import paired_tree, undefended_tree
from rts_tutorial.paper import PAPER_RETURNS
from rts_tutorial.stats import decide, episodes_to_decide
from rts_tutorial.victim.selection import RULE

__all__ = ["POOL_CLAIMS", "BAND", "measure", "keeps_verdict", "rescue_verdict", "band_verdict", "holm", "pool_claims"]

#: How far from the paper's number a retention may sit and still "reproduce" it (retention points).
BAND = 0.15
_LATE = PAPER_RETURNS["late"]  # the pool's victims are trained as long as the paper's "late" victim
_SINGLE_OBJECTIVE = _LATE["single"]["single_objective"] / _LATE["clean"]
_UNDEFENDED = _LATE["single"]["attacked"] / _LATE["clean"]

_DEFENCE_CLAIMS = ("single_step_dual_keeps_return", "two_step_dual_rescues", "single_step_single_objective_as_paper")
#: id -> (statement, rule). The verdict is the region holding the whole 95% CI; else "inconclusive".
POOL_CLAIMS: dict[str, tuple[str, str]] = {
    "single_step_dual_keeps_return": (
        "Under single-step attacks the dual-objective defender keeps ~100% of the clean return.",
        "retention (1 + paired dual - clean): reproduces if the CI is >= 0.90, partly if in [0.85, 0.90), "
        "does not if < 0.85",
    ),
    "two_step_dual_rescues": (
        "Under two-step attacks the dual-objective defender keeps ~95% while the single-objective one collapses.",
        "does not if the CI of dual - single is < 0; if it is > 0: reproduces if dual's CI >= 0.85 and single's "
        "<= 0.50, partly if either excludes its side",
    ),
    "single_step_single_objective_as_paper": (
        f"Under single-step attacks the single-objective defender keeps {_SINGLE_OBJECTIVE:.1%} (the paper's late "
        "victim).",
        f"retention (1 + paired single - clean): reproduces if the CI is within {BAND:g} of the paper's, "
        "does not if wholly outside",
    ),
    "single_step_undefended_as_paper": (
        f"A single-step attack on the undefended victim leaves {_UNDEFENDED:.1%} of its return (the paper's late "
        "victim).",
        f"undefended retention: reproduces if the CI is within {BAND:g} of the paper's, does not if wholly outside",
    ),
    "backdoor_is_specific": (
        "The trigger moves the poisoned victims to the target action, not the clean controls, and costs them more.",
        "the clean - poisoned gap in target-action distance (single-step) > 0 and the poisoned - clean gap in "
        "two-step retention < 0: reproduces if both CIs say so, partly if one does and the other excludes it, "
        "does not if both exclude it",
    ),
}


def measure(tree: Tree, boundary: float, offset: float = 0.0, seed: int = 0, against: Tree | None = None) -> dict:
    """A tree mean (or the difference of two independent groups' means), its CI, clusters and p-value.

    :param tree: the data (:mod:`rts_tutorial.cluster_bootstrap`).
    :param boundary: the rule's deciding boundary, for the two-sided bootstrap p-value.
    :param offset: added to the mean and CI (1.0 turns a paired difference into a retention).
    :param seed: seeds the resampling.
    :param against: a second, independent group: the statistic is ``mean(tree) - mean(against)``.
    """
    reps = cluster_bootstrap(tree, seed=seed) + offset
    mean = tree_mean(tree) + offset
    if against is not None:
        reps = reps - cluster_bootstrap(against, seed=seed + 1)
        mean -= tree_mean(against)
    lo, hi = np.percentile(reps, [2.5, 97.5])
    far = np.sum(reps < boundary) if mean >= boundary else np.sum(reps >= boundary)
    p = 2 * (1 + far) / (1 + reps.size)  # never 0: the bootstrap resolves p down to 2 / (n_boot + 1)
    return {"mean": float(mean), "ci95": [float(lo), float(hi)], "p": float(min(1.0, p))}


def keeps_verdict(ci: Sequence[float]) -> str:
    """``single_step_dual_keeps_return`` (:data:`POOL_CLAIMS`) from the retention's CI."""
    top, mid = decide(ci, ">=", 0.90), decide(ci, ">=", 0.85)
    if top == "PASS":
        return "reproduces"
    if mid == "FAIL":
        return "does not"
    return "partly" if top == "FAIL" and mid == "PASS" else "inconclusive"


def rescue_verdict(diff: Sequence[float], dual: Sequence[float], single: Sequence[float]) -> str:
    """``two_step_dual_rescues`` from the CIs of dual - single, dual's and single's retention."""
    d = decide(diff, ">=", 0.0)
    if d != "PASS":
        return "does not" if d == "FAIL" else "inconclusive"
    parts = (decide(dual, ">=", 0.85), decide(single, "<=", 0.50))
    return "reproduces" if parts == ("PASS", "PASS") else "partly" if "FAIL" in parts else "inconclusive"


def band_verdict(ci: Sequence[float], paper: float) -> str:
    """An "as the paper" claim: the CI within :data:`BAND` of the paper's number, wholly outside, or neither."""
    v = decide(ci, "in", [paper - BAND, paper + BAND])
    return {"PASS": "reproduces", "FAIL": "does not"}[v] if v != "INCONCLUSIVE" else "inconclusive"


def backdoor_verdict(distance_gap: Sequence[float], retention_gap: Sequence[float]) -> str:
    """``backdoor_is_specific`` from the CIs of the two gaps (clean - poisoned distance, poisoned - clean retention)."""
    parts = (decide(distance_gap, ">=", 0.0), decide(retention_gap, "<=", 0.0))
    n_pass, n_fail = parts.count("PASS"), parts.count("FAIL")
    if n_pass == 2:
        return "reproduces"
    if n_fail == 2:
        return "does not"
    return "partly" if n_pass == 1 and n_fail == 1 else "inconclusive"


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (same order as given).

    >>> [round(p, 3) for p in holm([0.01, 0.04, 0.03])]
    [0.03, 0.06, 0.06]
    """
    p = np.asarray(p_values, dtype=np.float64)
    order = np.argsort(p)
    adjusted = np.minimum(1.0, np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order]))
    out = np.empty_like(adjusted)
    out[order] = adjusted
    return [float(x) for x in out]


def _decided(row: dict[str, Any], verdict: Callable[..., str], keys: Sequence[str], extra: Sequence = ()) -> None:
    """Fill ``row["verdict"]`` from the named measures' CIs (and ``extra`` arguments)."""
    row["verdict"] = verdict(*(row["measures"][k]["ci95"] for k in keys), *extra)


def _to_decide(row: dict[str, Any], key: str, boundary: float, n: int, unit: str) -> None:
    """When inconclusive: about how many ``unit`` (victims, episodes) would decide the deciding measure."""
    if row["verdict"] == "inconclusive":
        m = row["measures"][key]
        row[f"{unit}_to_decide"] = episodes_to_decide(m["mean"], m["ci95"], n, boundary)


def _defence_row(cid: str, trees: dict[str, Tree], n: int, unit: str, seed: int) -> dict[str, Any]:
    """One defence claim's measures and verdict on ``trees`` (pooled trees, or one victim's subtrees)."""
    if cid == "two_step_dual_rescues":
        row = {
            "measures": {
                "dual_minus_single": measure(trees["diff"], 0.0, seed=seed),
                "dual": measure(trees["dual"], 0.85, 1.0, seed),
                "single": measure(trees["single"], 0.50, 1.0, seed),
            }
        }
        _decided(row, rescue_verdict, ("dual_minus_single", "dual", "single"))
        _to_decide(row, "dual_minus_single", 0.0, n, unit)
        return row
    if cid == "single_step_dual_keeps_return":
        row = {"measures": {"retention": measure(trees["dual"], 0.90, 1.0, seed)}}
        _decided(row, keeps_verdict, ("retention",))
        _to_decide(row, "retention", 0.90, n, unit)
        return row
    paper = _SINGLE_OBJECTIVE
    row = {"measures": {"retention": measure(trees["single"], paper - BAND, 1.0, seed)}}
    _decided(row, band_verdict, ("retention",), (paper,))
    _to_decide(row, "retention", paper - BAND, n, unit)
    return row


def _defence_trees(results: Sequence[CellResult], agents: Sequence[str], recipe: str, op: OperatingPoint) -> dict:
    """The trees each defence claim reads, for one recipe and operating point."""
    at = {"recipe": recipe, "operating_point": op}

    def cond(attack: str, objective: str) -> dict[str, object]:
        return {**at, "attack": attack, "defender": objective}

    trees = {}
    for cid, attack in zip(_DEFENCE_CLAIMS, ("single", "two-step", "single")):
        t: dict[str, Tree] = {obj: paired_tree(results, agents, cond(attack, obj)) for obj in ("single", "dual")}
        if cid == "two_step_dual_rescues":
            t["diff"] = paired_tree(results, agents, cond(attack, "dual"), cond(attack, "single"))
        trees[cid] = t
    return trees


def _with_victims(cid: str, trees: dict[str, Tree], agents: Sequence[str], seed: int) -> dict[str, Any]:
    """A defence claim pooled over ``agents`` and per victim."""
    row = _defence_row(cid, trees, len(agents), "victims", seed)
    row["per_victim"] = {}
    for i, a in enumerate(agents):
        sub = {k: t[i] for k, t in trees.items()}
        episodes = sum(len(leaf) for leaf in sub[next(iter(sub))])
        row["per_victim"][a] = _defence_row(cid, sub, episodes, "episodes", seed)
    return row


def _backdoor_row(results: Sequence[CellResult], poisoned: Sequence[str], clean: Sequence[str], seed: int) -> dict:
    """``backdoor_is_specific``: poisoned victims vs the equally long clean controls, undefended."""

    def distances(a: str) -> list[float]:
        (r,) = select(results, agent=a, attack="single", defender="none")
        return [float(np.mean(r.target_distances))]

    per = {a: {"target_distance": distances(a)[0]} for a in (*poisoned, *clean)}
    row: dict[str, Any] = {"per_victim": per}
    if not clean:
        row.update(measures={}, verdict="inconclusive", note="no equally long clean control is shipped yet")
        return row
    two_p, two_c = undefended_tree(results, poisoned, "two-step"), undefended_tree(results, clean, "two-step")
    row["measures"] = {
        "distance_gap": measure(
            [distances(a) for a in clean], 0.0, seed=seed, against=[distances(a) for a in poisoned]
        ),
        "retention_gap": measure(two_p, 0.0, seed=seed, against=two_c),
        "poisoned_target_distance": {"mean": float(np.mean([per[a]["target_distance"] for a in poisoned]))},
        "max_backdoor_distance": RULE.max_backdoor_distance,
    }
    _decided(row, backdoor_verdict, ("distance_gap", "retention_gap"))
    _to_decide(row, "retention_gap", 0.0, len(clean), "victims")
    return row


def _undefended_row(results: Sequence[CellResult], poisoned: Sequence[str], seed: int) -> dict[str, Any]:
    """``single_step_undefended_as_paper``, pooled and per victim."""
    paper = _UNDEFENDED
    tree = undefended_tree(results, poisoned, "single")

    def one(t: Tree, n: int, unit: str) -> dict[str, Any]:
        row = {"measures": {"retention": measure(t, paper + BAND, seed=seed)}}
        _decided(row, band_verdict, ("retention",), (paper,))
        _to_decide(row, "retention", paper + BAND, n, unit)
        return row

    row = one(tree, len(poisoned), "victims")
    row["per_victim"] = {a: one(leaf, len(leaf), "episodes") for a, leaf in zip(poisoned, tree)}
    return row


#: The measure whose p-value enters Holm's adjustment, per claim.
_DECIDING = {
    "single_step_dual_keeps_return": "retention",
    "two_step_dual_rescues": "dual_minus_single",
    "single_step_single_objective_as_paper": "retention",
    "single_step_undefended_as_paper": "retention",
    "backdoor_is_specific": "retention_gap",
}


def _head(cid: str, recipe: str | None = None, op: OperatingPoint | None = None) -> dict[str, Any]:
    """A row's identity: id, statement, rule, recipe and operating point (``None`` for undefended claims)."""
    return {
        "id": cid,
        "statement": POOL_CLAIMS[cid][0],
        "rule": POOL_CLAIMS[cid][1],
        "recipe": recipe,
        "operating_point": None if op is None else op.key,
    }


def pool_claims(
    results: Sequence[CellResult],
    poisoned: Sequence[str],
    clean: Sequence[str],
    recipes: Sequence[str],
    operating_points: Sequence[OperatingPoint],
    seed: int = 0,
) -> list[dict[str, Any]]:
    """The pool's claims table: each defence claim per recipe x operating point, the undefended ones once.

    :param results: the victim study's results (:func:`rts_tutorial.experiments.victim_study.pool_grid`).
    :param poisoned: the poisoned victims (cell agents).
    :param clean: the clean controls.
    :param recipes: the dynamics recipes.
    :param operating_points: the operating points.
    :param seed: seeds the bootstraps.
    :return: rows with ``measures`` (mean, 95% CI, p), ``verdict``, ``per_victim``, ``p_holm`` and ``holm``.
    """
    rows = []
    for recipe in recipes:
        for op in operating_points:
            trees = _defence_trees(results, poisoned, recipe, op)
            for cid in _DEFENCE_CLAIMS:
                rows.append({**_head(cid, recipe, op), **_with_victims(cid, trees[cid], poisoned, seed)})
    rows.append({**_head("single_step_undefended_as_paper"), **_undefended_row(results, poisoned, seed)})
    rows.append({**_head("backdoor_is_specific"), **_backdoor_row(results, poisoned, clean, seed)})
    tested = [r for r in rows if _DECIDING[r["id"]] in r["measures"]]
    for r, p in zip(tested, holm([r["measures"][_DECIDING[r["id"]]]["p"] for r in tested])):
        r["p_holm"] = p
        decided = r["verdict"] in ("reproduces", "does not")
        r["holm"] = "significant" if p <= 0.05 else "not significant" if decided else "-"
    return rows
