"""Statistics over episodes: plain means, bootstrap 95% CIs, retention, AUROC of a detection score.

>>> summarize_returns([1.0, 2.0, 3.0])["mean"]
2.0
>>> auroc([0.0, 1.0], [2.0, 3.0])
1.0
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rts_tutorial.errors import bad_value

__all__ = ["bootstrap_ci", "summarize_returns", "auroc", "roc_curve", "paired_difference"]
__all__ += ["VERDICTS", "decide", "samples_to_decide", "t_interval", "POWER", "proportion_ci", "check"]


def auroc(negatives: Sequence[float], positives: Sequence[float]) -> float | None:
    """Area under the ROC curve of a score that should be higher on ``positives`` (ties count half).

    :param negatives: scores of negatives (clean steps); ``None`` is returned if empty.
    :param positives: scores of positives (triggered steps); ``None`` is returned if empty.
    """
    neg = np.sort(np.asarray(negatives, dtype=np.float64))
    pos = np.asarray(positives, dtype=np.float64)
    if neg.size == 0 or pos.size == 0:
        return None
    below = np.searchsorted(neg, pos, side="left")
    equal = np.searchsorted(neg, pos, side="right") - below
    return float((below + 0.5 * equal).sum() / (neg.size * pos.size))


def roc_curve(negatives: Sequence[float], positives: Sequence[float], points: int = 41) -> dict[str, list[float]]:
    """The ROC curve of a score (higher = more suspicious), at ``points`` thresholds spread over the scores' quantiles.

    Flagging means ``score > threshold`` (as the RTS defender does); the thresholds run from below
    every score (everything flagged: ``(1, 1)``) to the largest score (nothing flagged: ``(0, 0)``).

    :param negatives: scores of negatives (clean steps).
    :param positives: scores of positives (attacked steps).
    :param points: how many thresholds (>= 2).
    :return: ``{"threshold": [...], "fpr": [...], "tpr": [...]}``, thresholds increasing.

    >>> r = roc_curve([0.0, 1.0], [2.0, 3.0], points=3)
    >>> r["fpr"][0], r["tpr"][0], r["fpr"][-1], r["tpr"][-1]
    (1.0, 1.0, 0.0, 0.0)
    """
    neg, pos = np.sort(np.asarray(negatives, dtype=np.float64)), np.sort(np.asarray(positives, dtype=np.float64))
    if neg.size == 0 or pos.size == 0:
        raise bad_value("negatives, positives", f"sizes {neg.size}, {pos.size}", "two non-empty samples")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise bad_value("points", points, "an integer >= 2")
    both = np.concatenate([neg, pos])
    finite = both[np.isfinite(both)]
    qs = np.quantile(finite, np.linspace(0.0, 1.0, points - 1)) if finite.size else np.zeros(points - 1)
    thresholds = np.concatenate([[np.nextafter(both.min(), -np.inf)], qs[1:], [both.max()]])
    thresholds = np.maximum.accumulate(thresholds)

    def share_above(x: np.ndarray) -> list[float]:
        return [float((x.size - np.searchsorted(x, t, side="right")) / x.size) for t in thresholds]

    return {"threshold": [float(t) for t in thresholds], "fpr": share_above(neg), "tpr": share_above(pos)}


def bootstrap_ci(
    values: Sequence[float], n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the mean.

    :param values: the sample (e.g. episode returns).
    :param n_boot: bootstrap resamples.
    :param level: confidence level.
    :param seed: seeds the resampling.
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        raise bad_value("values", "[]", "at least one value")
    if x.size == 1:
        return float(x[0]), float(x[0])
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, 1 - (1 - level) / 2])
    return float(lo), float(hi)


def summarize_returns(returns: Sequence[float], clean_mean: float | None = None, seed: int = 0) -> dict[str, Any]:
    """``mean``, ``ci95``, ``n``, ``std`` (and ``retention`` = mean / clean mean when ``clean_mean`` is given).

    :param returns: episode returns.
    :param clean_mean: the clean return the retention is relative to.
    :param seed: seeds the bootstrap.
    """
    x = np.asarray(returns, dtype=np.float64)
    out: dict[str, Any] = {
        "mean": float(x.mean()),
        "ci95": list(bootstrap_ci(x, seed=seed)),
        "n": int(x.size),
        "std": float(x.std(ddof=1)) if x.size > 1 else 0.0,
    }
    if clean_mean is not None:
        out["retention"] = float(x.mean() / clean_mean) if clean_mean != 0 else None
    return out


def paired_difference(a: Sequence[float], b: Sequence[float], scale: float = 1.0, seed: int = 0) -> dict[str, Any]:
    """The paired difference ``a - b`` (same episode seeds, row by row), with bootstrap 95% CIs.

    Uses :func:`scipy.stats.bootstrap` (percentile method, 10,000 resamples of the episodes) for the
    mean difference and for the probability of improvement ``P(a_i > b_i)`` (ties count half).

    :param a: per-episode values of one condition.
    :param b: per-episode values of the other, same episodes in the same order.
    :param scale: divide the difference by this (e.g. the clean mean, for retention points).
    :param seed: seeds the bootstrap.
    :return: ``{mean, ci95, p_improvement, p_improvement_ci95, n}``.

    >>> r = paired_difference([2.0, 3.0, 4.0, 5.0], [1.0, 1.0, 1.0, 1.0])
    >>> r["mean"], r["p_improvement"]
    (2.5, 1.0)
    """
    from scipy.stats import bootstrap

    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.shape != y.shape or x.ndim != 1 or x.size < 2:
        raise bad_value("a, b", f"shapes {x.shape}, {y.shape}", "two equal-length 1-D samples of at least 2 episodes")
    d = (x - y) / scale
    wins = (d > 0) + 0.5 * (d == 0)
    out: dict[str, Any] = {"mean": float(d.mean()), "p_improvement": float(wins.mean()), "n": int(d.size)}
    for key, sample in (("ci95", d), ("p_improvement_ci95", wins)):
        if np.ptp(sample) == 0:
            out[key] = [float(sample[0]), float(sample[0])]
            continue
        res = bootstrap((sample,), np.mean, n_resamples=10_000, method="percentile", random_state=seed)
        out[key] = [float(res.confidence_interval.low), float(res.confidence_interval.high)]
    return out


#: The three verdicts of a check on a sample (``docs/numbers.md``, rule 4).
VERDICTS = ("PASS", "FAIL", "INCONCLUSIVE")


def decide(ci95: Sequence[float], op: str, target: float | Sequence[float]) -> str:
    """PASS when the whole 95% CI satisfies the rule, FAIL when none of it does, else INCONCLUSIVE.

    The operator is the rule's own: ``">"`` and ``"<"`` are strict (a CI that touches the boundary does not
    pass ``> 0``), ``">="`` and ``"<="`` are not.

    :param ci95: ``[low, high]`` of the estimate (``[x, x]`` for a number with no sampling error).
    :param op: ``">"``, ``">="``, ``"<"``, ``"<="`` or ``"in"`` (``target`` is then ``[low, high]`` of a band).
    :param target: the rule's boundary (or band).

    >>> decide([0.97, 1.01], ">=", 0.99), decide([0.995, 1.01], ">=", 0.99), decide([0.9, 0.98], ">=", 0.99)
    ('INCONCLUSIVE', 'PASS', 'FAIL')
    >>> decide([0.0, 0.2], ">=", 0.0), decide([0.0, 0.2], ">", 0.0), decide([-0.2, 0.0], ">", 0.0)
    ('PASS', 'INCONCLUSIVE', 'FAIL')
    >>> decide([1100, 1500], "in", [1000, 1800]), decide([900, 1500], "in", [1000, 1800])
    ('PASS', 'INCONCLUSIVE')
    """
    lo, hi = float(ci95[0]), float(ci95[1])
    if not lo <= hi:
        raise bad_value("ci95", list(ci95), "[low, high] with low <= high")
    if op in (">=", ">", "<=", "<"):
        t = float(target)  # type: ignore[arg-type]
        passes = {">=": lo >= t, ">": lo > t, "<=": hi <= t, "<": hi < t}[op]
        fails = {">=": hi < t, ">": hi <= t, "<=": lo > t, "<": lo >= t}[op]
        return "PASS" if passes else "FAIL" if fails else "INCONCLUSIVE"
    if op == "in":
        a, b = (float(v) for v in target)  # type: ignore[union-attr]
        return "PASS" if a <= lo and hi <= b else "FAIL" if hi < a or lo > b else "INCONCLUSIVE"
    raise bad_value("op", op, "one of '>', '>=', '<', '<=', 'in'")


#: The power at which :func:`samples_to_decide` sizes a sample (80%, the usual design power).
POWER = 0.8


def samples_to_decide(
    estimate: float, ci95: Sequence[float], n: int, target: float | Sequence[float], alpha: float = 0.05
) -> int | None:
    """About how many samples would decide the rule at 80% power, if the effect is what is estimated now.

    From the CI's one-sided half towards the nearest boundary (a CI may be asymmetric), the standard error now
    is ``half / z(1 - 0.05/2)``; it shrinks as ``1/sqrt(n)``, and a test at level ``alpha`` decides with power
    ``POWER`` once ``gap >= (z(1 - alpha/2) + z(POWER)) * se``. The answer is never at or below ``n`` (what is
    in already did not decide it). ``None`` when the estimate sits on the boundary (no sample size decides it).

    :param estimate: the point estimate.
    :param ci95: its 95% CI.
    :param n: the samples behind it (victims, episodes).
    :param target: the boundary, or a band ``[low, high]``.
    :param alpha: the level the decision is made at (smaller after a multiple-testing adjustment).

    >>> samples_to_decide(1.0, [0.97, 1.03], 50, 0.99)  # 50 * ((1.96 + 0.84) * (0.03 / 1.96) / 0.01) ** 2
    920
    >>> samples_to_decide(1.0, [0.995, 1.03], 50, 0.99)  # asymmetric: the side towards the boundary counts
    51
    """
    from scipy.stats import norm

    bounds = [float(target)] if np.isscalar(target) else [float(v) for v in target]  # type: ignore[union-attr]
    b = min(bounds, key=lambda v: abs(float(estimate) - v))
    gap = abs(float(estimate) - b)
    if gap == 0:
        return None
    half = float(estimate) - float(ci95[0]) if b < estimate else float(ci95[1]) - float(estimate)
    se = max(half, 0.0) / norm.ppf(0.975)
    need = n * ((norm.ppf(1 - alpha / 2) + norm.ppf(POWER)) * se / gap) ** 2
    return max(int(n) + 1, int(np.ceil(need)))


def t_interval(values: Sequence[float], against: Sequence[float] | None = None) -> list[float] | None:
    """The 95% Student-t interval of a mean over a few clusters (or Welch's, of the difference of two groups).

    With five victims a percentile bootstrap over them has few distinct resamples and no small-sample
    correction; the t interval has. Used beside the bootstrap, the more conservative deciding.

    :param values: one number per cluster (e.g. each victim's mean).
    :param against: a second, independent group: the interval is of ``mean(values) - mean(against)``.
    :return: ``[low, high]``, or ``None`` when a group has fewer than 2 clusters (no spread to scale by).

    >>> [round(v, 3) for v in t_interval([1.0, 2.0, 3.0])]
    [-0.484, 4.484]
    """
    from scipy import stats as st

    x = np.asarray(values, dtype=np.float64)
    y = None if against is None else np.asarray(against, dtype=np.float64)
    if x.size < 2 or (y is not None and y.size < 2):
        return None
    if np.ptp(x) == 0 and (y is None or np.ptp(y) == 0):  # no spread at all: the interval is the point
        d = float(x.mean() - (0.0 if y is None else y.mean()))
        return [d, d]
    res = st.ttest_1samp(x, 0.0) if y is None else st.ttest_ind(x, y, equal_var=False)
    ci = res.confidence_interval(0.95)
    return [float(ci.low), float(ci.high)]


def proportion_ci(k: int, n: int) -> list[float]:
    """Clopper-Pearson (exact) 95% CI of a proportion ``k / n`` (:func:`scipy.stats.binomtest`).

    Steps within an episode are not independent, so for per-step rates this is a lower bound on
    the true uncertainty; the checks that use it say so.

    >>> [round(v, 4) for v in proportion_ci(0, 1000)]
    [0.0, 0.0037]
    """
    from scipy.stats import binomtest

    if n <= 0 or not 0 <= k <= n:
        raise bad_value("k, n", f"{k}, {n}", "0 <= k <= n and n > 0")
    ci = binomtest(int(k), int(n)).proportion_ci(0.95, method="exact")
    return [float(ci.low), float(ci.high)]


def check(
    claim: str, estimate: float, ci95: Sequence[float] | None, op: str, target: float | Sequence[float], n: int
) -> dict[str, Any]:
    """One check of a run: what was measured, its CI, the rule, and the three-valued verdict.

    :param claim: what the check states, in words.
    :param estimate: the point estimate.
    :param ci95: its 95% CI (``None``: no sampling error is known; the point decides).
    :param op: ``">"``, ``">="``, ``"<"``, ``"<="`` or ``"in"``.
    :param target: the boundary (or band).
    :param n: the samples behind the estimate.

    >>> check("x", 1.0, [0.97, 1.03], ">=", 0.99, 50)["verdict"]
    'INCONCLUSIVE'
    """
    ci = [float(estimate), float(estimate)] if ci95 is None else [float(ci95[0]), float(ci95[1])]
    verdict = decide(ci, op, target)
    tgt = float(target) if np.isscalar(target) else [float(v) for v in target]  # type: ignore[union-attr]
    return {
        "claim": claim,
        "estimate": float(estimate),
        "ci95": None if ci95 is None else ci,
        "op": op,
        "target": tgt,
        "n": int(n),
        "verdict": verdict,
        "n_to_decide": samples_to_decide(estimate, ci, n, target) if verdict == "INCONCLUSIVE" else None,
    }
