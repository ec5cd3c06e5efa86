"""The paper's claims over the victim pool: per victim and pooled, with hierarchical CIs and four verdicts.

Every statistic is a tree mean (:mod:`rts_tutorial.cluster_bootstrap`: victim -> model seed ->
episode, each level resampled) of the trees of :mod:`rts_tutorial.experiments.victim_study`.
A verdict is decided by the CI against the rule's conditions (:mod:`rts_tutorial.experiments.verdict_rules`):
the rule's region that holds the whole CI, or **inconclusive** when the CI straddles a boundary,
with the condition that binds and about how many victims (pooled) or episodes (one victim) would
decide it at 80% power. The rules were written (and committed) before the pool's later victims
finished training.

A pooled CI is the hull of the victim -> seed -> episode bootstrap and the victim-level t interval (the
more conservative of the two); a per-victim CI is the seed -> episode bootstrap. The pooled rows are
several tests on the same data, so a pooled verdict stands only at the Holm-adjusted level
(:func:`~rts_tutorial.experiments.verdict_rules.decide_at_holm`: its deciding measure's p-value against
the rule's nearest boundary, adjusted over the table, at most 0.05); per-victim verdicts are descriptive.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rts_tutorial.cluster_bootstrap import Tree
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiments.cells import CellResult
from rts_tutorial.experiments.verdict_rules import (
    CONDITIONS,
    backdoor_verdict,
    band_verdict,
    decide_at_holm,
    keeps_verdict,
    measure,
    rescue_verdict,
    to_decide,
)
from rts_tutorial.experiments.victim_study import distance_tree, paired_tree, undefended_tree
from rts_tutorial.paper import PAPER_RETURNS
from rts_tutorial.victim.selection import RULE

__all__ = ["POOL_CLAIMS", "BAND", "pool_claims"]

#: How far from the paper's number a retention may sit and still "reproduce" it (retention points).
BAND = 0.15
_LATE = PAPER_RETURNS["late"]  # the pool's victims are trained as long as the paper's "late" victim
_SINGLE_OBJECTIVE = _LATE["single"]["single_objective"] / _LATE["clean"]
_UNDEFENDED = _LATE["single"]["attacked"] / _LATE["clean"]
_BANDS = {"single_step_single_objective_as_paper": _SINGLE_OBJECTIVE, "single_step_undefended_as_paper": _UNDEFENDED}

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
        "does not if the CI of dual - single is <= 0; if it is > 0: reproduces if dual's CI >= 0.85 and single's "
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


def _decided(row: dict[str, Any], cid: str, verdict: Callable[..., str], extra: Sequence = ()) -> None:
    """Fill ``row``'s verdict from its claim's conditions' CIs, and what would decide it if it is open."""
    keys = list(dict.fromkeys(c[0] for c in row["conditions"]))
    row["verdict"] = verdict(*(row["measures"][k]["ci95"] for k in keys), *extra)
    to_decide(row, row["conditions"], row["n"], row["unit"])


def _conditions(cid: str) -> list[list[Any]]:
    """The claim's conditions, its band filled in from the paper's number."""
    band = [_BANDS[cid] - BAND, _BANDS[cid] + BAND] if cid in _BANDS else None
    return [[k, op, band if b == "band" else b] for k, op, b in CONDITIONS[cid]]


def _defence_row(cid: str, trees: dict[str, Tree], n: int, unit: str, seed: int) -> dict[str, Any]:
    """One defence claim's measures and verdict on ``trees`` (pooled trees, or one victim's subtrees)."""
    row: dict[str, Any] = {"conditions": _conditions(cid), "n": n, "unit": unit}
    pooled = unit == "victims"
    bounds = {k: [c[2] for c in row["conditions"] if c[0] == k] for k, _, _ in row["conditions"]}
    flat = {k: [x for b in v for x in (b if isinstance(b, list) else [b])] for k, v in bounds.items()}
    if cid == "two_step_dual_rescues":
        row["measures"] = {
            "dual_minus_single": measure(trees["diff"], flat["dual_minus_single"], seed=seed, clusters_t=pooled),
            "dual": measure(trees["dual"], flat["dual"], 1.0, seed, clusters_t=pooled),
            "single": measure(trees["single"], flat["single"], 1.0, seed, clusters_t=pooled),
        }
        _decided(row, cid, rescue_verdict)
        return row
    tree = trees["dual"] if cid == "single_step_dual_keeps_return" else trees["single"]
    row["measures"] = {"retention": measure(tree, flat["retention"], 1.0, seed, clusters_t=pooled)}
    if cid == "single_step_dual_keeps_return":
        _decided(row, cid, keeps_verdict)
    else:
        _decided(row, cid, band_verdict, (row["conditions"][0][2],))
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

    def distances(agents: Sequence[str]) -> list[list[float]]:
        return distance_tree(results, agents, "single")

    per = {a: {"target_distance": d[0]} for a, d in zip((*poisoned, *clean), distances([*poisoned, *clean]))}
    row: dict[str, Any] = {"per_victim": per, "conditions": _conditions("backdoor_is_specific")}
    row.update(n=len(clean), unit="victims")
    if not clean:
        row.update(measures={}, verdict="inconclusive", note="no equally long clean control is shipped yet")
        return row
    two_p, two_c = undefended_tree(results, poisoned, "two-step"), undefended_tree(results, clean, "two-step")
    row["measures"] = {
        "distance_gap": measure(distances(clean), 0.0, seed=seed, against=distances(poisoned), clusters_t=True),
        "retention_gap": measure(two_p, 0.0, seed=seed, against=two_c, clusters_t=True),
        "poisoned_target_distance": {"mean": float(np.mean([per[a]["target_distance"] for a in poisoned]))},
        "max_backdoor_distance": RULE.max_backdoor_distance,
    }
    _decided(row, "backdoor_is_specific", backdoor_verdict)
    return row


def _undefended_row(results: Sequence[CellResult], poisoned: Sequence[str], seed: int) -> dict[str, Any]:
    """``single_step_undefended_as_paper``, pooled and per victim."""
    tree = undefended_tree(results, poisoned, "single")

    def one(t: Tree, n: int, unit: str) -> dict[str, Any]:
        row: dict[str, Any] = {"conditions": _conditions("single_step_undefended_as_paper"), "n": n, "unit": unit}
        band = row["conditions"][0][2]
        row["measures"] = {"retention": measure(t, band, seed=seed, clusters_t=unit == "victims")}
        _decided(row, "single_step_undefended_as_paper", band_verdict, (band,))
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
    :return: rows with ``measures`` (mean, 95% CI, p), ``verdict`` (at Holm's level), ``verdict_ci``, ``per_victim``,
        ``p_holm``, and for an open verdict ``binding``, ``decided_on`` and ``victims_to_decide``.
    """
    rows = []
    for recipe in recipes:
        for op in operating_points:
            trees = _defence_trees(results, poisoned, recipe, op)
            for cid in _DEFENCE_CLAIMS:
                rows.append({**_head(cid, recipe, op), **_with_victims(cid, trees[cid], poisoned, seed)})
    rows.append({**_head("single_step_undefended_as_paper"), **_undefended_row(results, poisoned, seed)})
    rows.append({**_head("backdoor_is_specific"), **_backdoor_row(results, poisoned, clean, seed)})
    decide_at_holm(rows, _DECIDING)
    return rows
