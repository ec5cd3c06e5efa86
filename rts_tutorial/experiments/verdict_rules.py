"""How a claim's verdict is decided: its measures, its rule's conditions, the level it is decided at, and
how many more samples would decide it.

- :func:`measure`: a tree mean with its 95% CI and p-value. Over a few top-level clusters (five victims) a
  percentile bootstrap has few distinct resamples and no small-sample correction, so a pooled measure
  also carries the victim-level Student-t (or Welch) interval, and its ``ci95`` is the hull of the two:
  a verdict is decided only where both intervals decide it the same way (the more conservative). Its
  p-value is against the rule's **nearest** boundary, the larger of the bootstrap's and the t-test's.
- :data:`CONDITIONS`: each claim's rule as conditions ``(measure, op, boundary)``; the verdict
  functions read the same conditions' CIs, with the rule's own (strict or not) inequalities.
- :func:`decide_at_holm`: the verdicts of one table are several tests on the same data; a verdict stands
  only if its deciding measure's Holm-adjusted p is at most 0.05 (Holm 1979), else it is
  "inconclusive": one level decides everywhere.
- :func:`to_decide`: for an open verdict, the condition that binds (the undecided one needing the most
  samples at 80% power, :func:`rts_tutorial.stats.samples_to_decide`) and those already decided.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rts_tutorial.cluster_bootstrap import Tree, cluster_bootstrap, tree_mean, variance_split
from rts_tutorial.stats import decide, samples_to_decide, t_interval

__all__ = ["CONDITIONS", "ALPHA", "measure", "keeps_verdict", "rescue_verdict", "band_verdict", "backdoor_verdict"]
__all__ += ["attack_verdict", "errors_verdict"]
__all__ += ["holm", "to_decide", "decide_at_holm"]

#: The level every verdict is decided at (after Holm's adjustment over its table).
ALPHA = 0.05

Condition = tuple[str, str, Any]

#: Each pooled claim's rule, as the conditions its verdict reads: ``(measure, op, boundary or band)``.
#: The band claims' band is filled in from the paper's number (``"band"``).
CONDITIONS: dict[str, list[Condition]] = {
    "single_step_dual_keeps_return": [("retention", ">=", 0.90), ("retention", ">=", 0.85)],
    "two_step_dual_rescues": [("dual_minus_single", ">", 0.0), ("dual", ">=", 0.85), ("single", "<=", 0.50)],
    "single_step_single_objective_as_paper": [("retention", "in", "band")],
    "single_step_undefended_as_paper": [("retention", "in", "band")],
    "backdoor_is_specific": [("distance_gap", ">", 0.0), ("retention_gap", "<", 0.0)],
}


def _nearest(mean: float, boundaries: float | Sequence[float]) -> float:
    bounds = [float(boundaries)] if np.isscalar(boundaries) else [float(b) for b in boundaries]  # type: ignore
    return min(bounds, key=lambda b: abs(mean - b))


def _t_p(values: np.ndarray, boundary: float, against: np.ndarray | None) -> float:
    """Two-sided t-test p of ``mean(values) [- mean(against)] == boundary`` (1.0 when it cannot be computed)."""
    from scipy import stats as st

    if values.size < 2 or (against is not None and against.size < 2):
        return 1.0
    if against is None:
        p = st.ttest_1samp(values, boundary).pvalue
    else:
        p = st.ttest_ind(values - boundary, against, equal_var=False).pvalue
    return 1.0 if not np.isfinite(p) else float(p)


def measure(
    tree: Tree,
    boundaries: float | Sequence[float],
    offset: float = 0.0,
    seed: int = 0,
    against: Tree | None = None,
    clusters_t: bool = False,
) -> dict[str, Any]:
    """A tree mean (or the difference of two independent groups' means), its 95% CI and its p-value.

    :param tree: the data (:mod:`rts_tutorial.cluster_bootstrap`).
    :param boundaries: the rule's boundaries; the p-value is against the one nearest the mean.
    :param offset: added to the mean and CI (1.0 turns a paired difference into a retention).
    :param seed: seeds the resampling.
    :param against: a second, independent group: the statistic is ``mean(tree) - mean(against)``.
    :param clusters_t: also the Student-t (Welch) interval over the top-level clusters, and ``ci95`` the hull;
        for one group, its :func:`~rts_tutorial.cluster_bootstrap.variance_split` too.
    """
    reps = cluster_bootstrap(tree, seed=seed) + offset
    mean = tree_mean(tree) + offset
    if against is not None:
        reps = reps - cluster_bootstrap(against, seed=seed + 1)
        mean -= tree_mean(against)
    boundary = _nearest(mean, boundaries)
    lo, hi = np.percentile(reps, [2.5, 97.5])
    far = np.sum(reps < boundary) if mean >= boundary else np.sum(reps >= boundary)
    p = min(1.0, 2 * (1 + far) / (1 + reps.size))  # never 0: the bootstrap resolves p down to 2 / (n_boot + 1)
    out: dict[str, Any] = {"mean": float(mean), "ci95": [float(lo), float(hi)], "p": float(p)}
    out["p_against"] = boundary
    if clusters_t:
        x = np.asarray([tree_mean(c) for c in tree], dtype=np.float64) + offset
        y = None if against is None else np.asarray([tree_mean(c) for c in against], dtype=np.float64)
        t_ci = t_interval(x, y)  # None with fewer than 2 clusters in a group: the bootstrap alone then
        out["ci95_bootstrap"], out["ci95_t"] = out["ci95"], t_ci
        if t_ci is not None:
            out["ci95"] = [min(float(lo), t_ci[0]), max(float(hi), t_ci[1])]
            out["p"] = max(out["p"], _t_p(x, boundary, y))
        if against is None:
            out["variance_split"] = variance_split(tree, out["ci95"][1] - out["ci95"][0])
    return out


def _ladder(top: str, mid: str) -> str:
    """A verdict from a CI held against two boundaries: reproduces past the top one, does not short of the middle
    one, partly between them, else inconclusive (``top`` and ``mid`` are :func:`~rts_tutorial.stats.decide`'s)."""
    if top == "PASS":
        return "reproduces"
    if mid == "FAIL":
        return "does not"
    return "partly" if top == "FAIL" and mid == "PASS" else "inconclusive"


def _both(parts: Sequence[str]) -> str:
    """A verdict from two conditions' decisions: reproduces if both hold, does not if both fail, partly if one
    holds and the other fails, else inconclusive."""
    n_pass, n_fail = list(parts).count("PASS"), list(parts).count("FAIL")
    if n_pass == 2:
        return "reproduces"
    if n_fail == 2:
        return "does not"
    return "partly" if n_pass == 1 and n_fail == 1 else "inconclusive"


def keeps_verdict(ci: Sequence[float]) -> str:
    """``single_step_dual_keeps_return`` from the retention's CI: reproduces if >= 0.90, partly if in
    [0.85, 0.90), does not if < 0.85, else inconclusive."""
    return _ladder(decide(ci, ">=", 0.90), decide(ci, ">=", 0.85))


def rescue_verdict(diff: Sequence[float], dual: Sequence[float], single: Sequence[float]) -> str:
    """``two_step_dual_rescues`` from the CIs of dual - single (> 0, strictly), dual's and single's retention."""
    d = decide(diff, ">", 0.0)
    if d != "PASS":
        return "does not" if d == "FAIL" else "inconclusive"
    parts = (decide(dual, ">=", 0.85), decide(single, "<=", 0.50))
    return "reproduces" if parts == ("PASS", "PASS") else "partly" if "FAIL" in parts else "inconclusive"


def attack_verdict(ci: Sequence[float]) -> str:
    """``attack_alone_costs_most`` from the undefended retention's CI: reproduces if <= 0.15, partly if in
    (0.15, 0.50], does not if > 0.50, else inconclusive."""
    return _ladder(decide(ci, "<=", 0.15), decide(ci, "<=", 0.50))


def errors_verdict(state_gap: Sequence[float], action_gap: Sequence[float]) -> str:
    """``dual_trades_state_for_action_error`` from the t-intervals (over seed-matched model pairs) of dual - single
    state error (> 0: dual's is larger) and single - dual action error (> 0: dual's is smaller)."""
    return _both((decide(state_gap, ">", 0.0), decide(action_gap, ">", 0.0)))


def band_verdict(ci: Sequence[float], band: Sequence[float]) -> str:
    """An "as the paper" claim: the CI within ``band``, wholly outside it, or neither."""
    v = decide(ci, "in", band)
    return {"PASS": "reproduces", "FAIL": "does not"}[v] if v != "INCONCLUSIVE" else "inconclusive"


def backdoor_verdict(distance_gap: Sequence[float], retention_gap: Sequence[float]) -> str:
    """``backdoor_is_specific`` from the CIs of the two gaps: clean - poisoned distance > 0 and poisoned - clean
    retention < 0 (both strict, as the rule states them)."""
    return _both((decide(distance_gap, ">", 0.0), decide(retention_gap, "<", 0.0)))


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


def to_decide(
    row: dict[str, Any], conditions: Sequence[Condition], n: int, unit: str, alpha: float = ALPHA, holm: bool = False
) -> None:
    """For an inconclusive row: the binding condition and about how many ``unit`` would decide it.

    Sets ``binding`` (the undecided condition needing the most samples), ``decided_on`` (the conditions the CIs
    decide already, each with whether it holds or fails) and ``<unit>_to_decide`` (at 80% power and level
    ``alpha``; never at or below ``n``).

    :param row: a claim row with ``measures`` and ``verdict``.
    :param conditions: the claim's conditions (band filled in).
    :param n: the samples behind the measures.
    :param unit: ``victims`` or ``episodes``.
    :param alpha: the level the verdict is decided at.
    :param holm: the CI decides the conditions but the adjusted level does not: each counts as open.
    """
    if row["verdict"] != "inconclusive":
        return
    open_, done = [], []
    for key, op, boundary in conditions:
        m = row["measures"][key]
        label = f"{key} {op} " + (f"{boundary:.3g}" if np.isscalar(boundary) else "[{:.3g}, {:.3g}]".format(*boundary))
        outcome = decide(m["ci95"], op, boundary)
        if outcome == "INCONCLUSIVE" or holm:
            open_.append((samples_to_decide(m["mean"], m["ci95"], n, boundary, alpha), label))
        else:
            done.append(f"{label}: {'holds' if outcome == 'PASS' else 'fails'}")
    if not open_:  # every condition decided, yet the verdict is open: the deciding level is the reason
        return
    need = [k for k, _ in open_ if k is not None]
    row[f"{unit}_to_decide"] = max(need) if len(need) == len(open_) else None
    row["binding"] = max(open_, key=lambda x: float("inf") if x[0] is None else x[0])[1]
    row["decided_on"] = done


def decide_at_holm(rows: list[dict[str, Any]], deciding: dict[str, str], unit: str = "victims") -> None:
    """Adjust one table's p-values by Holm and decide each verdict at that level (in place).

    Each row keeps its CI verdict as ``verdict_ci``; ``verdict`` is it where the deciding measure's adjusted
    p (``p_holm``) is at most :data:`ALPHA`, else "inconclusive", with the samples that would decide it at
    the Bonferroni level ``alpha / m`` (which bounds Holm's: enough there is enough for Holm).

    :param rows: the table's rows (each with ``id``, ``measures``, ``verdict``, and ``conditions``).
    :param deciding: per claim id, the measure whose p-value enters the adjustment.
    :param unit: what the pooled rows' samples are.
    """
    tested = [r for r in rows if deciding[r["id"]] in r["measures"]]
    raw = [r["measures"][deciding[r["id"]]]["p"] for r in tested]
    for r, p in zip(tested, holm(raw)):
        r["p_holm"], r["verdict_ci"] = p, r["verdict"]
        if r["verdict"] != "inconclusive" and p > ALPHA:
            r["verdict"] = "inconclusive"
            cond = [c for c in r["conditions"] if c[0] == deciding[r["id"]]]
            to_decide(r, cond, r.get("n", 0), unit, alpha=ALPHA / len(tested), holm=True)
            r["holm_note"] = f"decided by its 95% CI ({r['verdict_ci']}), not at Holm's level (p_holm {p:.3f})"
