"""The recipe factorial's design (:data:`FACTORS`, :func:`combinations`) and what its points say.

The points are :func:`rts_tutorial.experiments.factorial.factorial_point` rows, one per (factor
combination, model seed, victim). :func:`factor_effects` estimates each factor's main effect on the
dual - single two-step retention difference (mean at the modern level - mean at the paper level, a
balanced contrast over the other three factors); :func:`error_trend` fits the line of that
difference against the single model's held-out error, with a pointwise 95% band; :func:`error_effects` says
how much each factor changes the single model's held-out errors (a ratio, modern level / paper
level). The bootstrap resamples model seeds within each victim x combination, and the episodes (one
draw per victim, shared by its points: every point of a victim runs the same episodes); the victims
and combinations are the design, not a sample. A factor "explains" the difference when its effect's
CI excludes 0 (four unadjusted 95% CIs: with no factor mattering, one of them excludes 0 by chance
about one time in five).

>>> sorted(FACTORS), len(combinations())
(['lr', 'normalize', 'predict_delta', 'weight_decay'], 16)
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from rts_tutorial.config import RECIPES
from rts_tutorial.errors import bad_value

__all__ = ["FACTORS", "combinations", "factorial_jobs", "factor_effects", "effects_by_victim", "error_trend"]
__all__ += ["error_effects", "within_levels", "one_at_a_time", "effect_verdict", "check_points", "N_BOOT"]

#: bootstrap replicates of every CI here (one source for the default).
N_BOOT = 2000

#: factor -> (the paper recipe's level, the modern recipe's level), read from the recipes themselves.
FACTORS: dict[str, tuple[Any, Any]] = {k: (RECIPES["paper"][k], RECIPES["modern"][k]) for k in RECIPES["modern"]}


def combinations() -> list[dict[str, Any]]:
    """The 16 combinations of :data:`FACTORS`' levels, the paper recipe first and the modern one last."""
    return [dict(zip(FACTORS, levels)) for levels in itertools.product(*FACTORS.values())]


def factorial_jobs(victims: Sequence[str], seeds: Sequence[int]) -> list[tuple[str, dict[str, Any], int]]:
    """``(victim, combination, model seed)`` of every point, victim-major.

    :param victims: the victims.
    :param seeds: the model seeds.
    """
    return [(v, combo, s) for v in victims for combo in combinations() for s in seeds]


def effect_verdict(ci95: Sequence[float]) -> str:
    """``lowers it`` / ``raises it`` when the effect's 95% CI lies wholly below / above 0, else ``no effect shown``.

    :param ci95: ``[low, high]`` of the effect (finite, low <= high).

    >>> effect_verdict([-0.3, -0.1]), effect_verdict([0.0, 0.0]), effect_verdict([-0.1, 0.2])
    ('lowers it', 'no effect shown', 'no effect shown')
    """
    lo, hi = float(ci95[0]), float(ci95[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise bad_value("ci95", list(ci95), "[low, high], finite, with low <= high")
    return "lowers it" if hi < 0.0 else "raises it" if lo > 0.0 else "no effect shown"


def check_points(rows: Sequence[dict[str, Any]], n_boot: int = N_BOOT) -> None:
    """Refuse points the analysis would read wrongly: the design incomplete or unbalanced (every victim x
    combination needs the same number of model seeds, at least one), unequal episode counts within a victim
    (its points share one episode draw), non-finite returns or errors, or fewer than 1 bootstrap replicate.

    :param rows: :func:`~rts_tutorial.experiments.factorial.factorial_point` rows.
    :param n_boot: the bootstrap replicates asked for.
    :raises ValueError: naming ``rows`` or ``n_boot`` (via :func:`~rts_tutorial.errors.bad_value`).
    """
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 1:
        raise bad_value("n_boot", n_boot, "an integer >= 1")
    if not rows:
        raise bad_value("rows", "no points", "at least one victim's complete design")
    seeds: dict[tuple, int] = {}
    for r in rows:
        key = (r["victim"], *(r[k] for k in FACTORS))
        seeds[key] = seeds.get(key, 0) + 1
    for victim in {r["victim"] for r in rows}:
        counts = {seeds.get((victim, *c.values()), 0) for c in combinations()}
        if len(counts) != 1 or 0 in counts:
            raise bad_value(
                "rows", f"{victim}: model seeds per combination {sorted(counts)}", "a complete, balanced design"
            )
        lengths = {len(r["dual"]["returns"]) for r in rows if r["victim"] == victim}
        lengths |= {len(r["single"]["returns"]) for r in rows if r["victim"] == victim}
        if len(lengths) != 1:
            raise bad_value("rows", f"{victim}: episode counts {sorted(lengths)}", "the same episodes for every point")
    values = [v for r in rows for o in ("single", "dual") for v in r[o]["returns"]]
    values += [r["clean_mean"] for r in rows] + [r["single"][e] for r in rows for e in ("state_l2", "action_l2")]
    if not np.all(np.isfinite(values)):
        raise bad_value("rows", "a non-finite return, clean mean or error", "finite numbers")


def _resampled(rows: Sequence[dict[str, Any]], n_boot: int, seed: int) -> list[list[dict[str, Any]]]:
    """Bootstrap replicates of ``rows``: within each victim x combination the model seeds are resampled;
    the episodes are resampled once per victim and replicate (every point of a victim runs the same
    episodes, so one draw serves them all); a replicate point's ``dual_minus_single`` is the mean of its
    paired episode differences over the drawn episodes."""
    rng = np.random.default_rng(seed)
    cells: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["victim"], *(r[k] for k in FACTORS)), []).append(r)
    groups = list(cells.values())
    diffs = {id(r): np.subtract(r["dual"]["returns"], r["single"]["returns"]) / r["clean_mean"] for r in rows}
    lengths = {r["victim"]: len(diffs[id(r)]) for r in rows}
    reps = []
    for _ in range(n_boot):
        episodes = {v: rng.integers(0, n, n) for v, n in lengths.items()}
        picked = [g[i] for g in groups for i in rng.integers(0, len(g), len(g))]
        reps.append([{**r, "dual_minus_single": float(diffs[id(r)][episodes[r["victim"]]].mean())} for r in picked])
    return reps


def _effect(rows: Sequence[dict[str, Any]], factor: str) -> float:
    modern = FACTORS[factor][1]
    hi = [r["dual_minus_single"] for r in rows if r[factor] == modern]
    lo = [r["dual_minus_single"] for r in rows if r[factor] != modern]
    return float(np.mean(hi) - np.mean(lo))


def factor_effects(rows: Sequence[dict[str, Any]], n_boot: int = N_BOOT, seed: int = 0) -> dict[str, Any]:
    """Each factor's main effect on dual - single (modern level - paper level), its CI, and which explain it.

    :param rows: :func:`~rts_tutorial.experiments.factorial.factorial_point` rows.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the bootstrap.
    :return: ``{"effects": {factor: {mean, ci95, verdict}}, "explaining": [...], "conclusion": str}``.
    """
    check_points(rows, n_boot)
    reps = _resampled(rows, n_boot, seed)
    effects = {}
    for factor in FACTORS:
        boot = [_effect(rep, factor) for rep in reps]
        ci = [float(x) for x in np.percentile(boot, [2.5, 97.5])]
        verdict = effect_verdict(ci)
        effects[factor] = {"mean": _effect(rows, factor), "ci95": ci, "verdict": verdict}
    explaining = [f for f, e in effects.items() if e["verdict"] != "no effect shown"]
    conclusion = (
        f"{', '.join(explaining)} explain{'s' if len(explaining) == 1 else ''} the difference"
        if explaining
        else "no factor alone explains the difference"
    )
    return {"effects": effects, "explaining": explaining, "conclusion": conclusion}


def _slope(rows: Sequence[dict[str, Any]], error: str) -> tuple[float, float]:
    x = np.array([r["single"][error] for r in rows])
    y = np.array([r["dual_minus_single"] for r in rows])
    b, a = np.polyfit(x, y, 1)
    return float(a), float(b)


def error_trend(
    rows: Sequence[dict[str, Any]], error: str = "state_l2", n_boot: int = N_BOOT, seed: int = 0, grid: int = 25
) -> dict[str, Any]:
    """The least-squares line of dual - single against the single model's held-out ``error``, with CIs.

    :param rows: :func:`~rts_tutorial.experiments.factorial.factorial_point` rows.
    :param error: ``state_l2`` or ``action_l2``.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the bootstrap.
    :param grid: how many errors the pointwise 95% band of the line is given at (evenly spaced over the points' range).
    :return: ``intercept``, ``slope``, ``slope_ci95``, ``points`` and ``band`` (``x``, ``low``, ``high``).
    """
    check_points(rows, n_boot)
    a, b = _slope(rows, error)
    lines = np.array([_slope(rep, error) for rep in _resampled(rows, n_boot, seed)])
    ci = [float(x) for x in np.percentile(lines[:, 1], [2.5, 97.5])]
    errors = [r["single"][error] for r in rows]
    x = np.linspace(min(errors), max(errors), grid)
    low, high = np.percentile(lines[:, :1] + lines[:, 1:] * x, [2.5, 97.5], axis=0)
    band = {"x": x.tolist(), "low": low.tolist(), "high": high.tolist()}
    return {"error": error, "intercept": a, "slope": b, "slope_ci95": ci, "points": len(rows), "band": band}


def effects_by_victim(rows: Sequence[dict[str, Any]], n_boot: int = N_BOOT, seed: int = 0) -> dict[str, Any]:
    """:func:`factor_effects` on each victim's points alone (does one victim carry the pooled effect?).

    :param rows: the points of one or more victims.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the bootstrap.
    """
    victims = sorted({r["victim"] for r in rows})
    return {v: factor_effects([r for r in rows if r["victim"] == v], n_boot, seed) for v in victims}


def _error_ratio(rows: Sequence[dict[str, Any]], factor: str, error: str) -> float:
    """Geometric mean of the single model's ``error`` at the factor's modern level / at its paper level."""
    modern = FACTORS[factor][1]
    logs = {lvl: [np.log(r["single"][error]) for r in rows if (r[factor] == modern) == lvl] for lvl in (True, False)}
    return float(np.exp(np.mean(logs[True]) - np.mean(logs[False])))


def error_effects(rows: Sequence[dict[str, Any]], n_boot: int = N_BOOT, seed: int = 0) -> dict[str, Any]:
    """How much each factor changes the single model's held-out errors: modern level / paper level.

    A ratio below 1 means the factor's modern level makes the model more accurate (a geometric-mean
    contrast, balanced over the other three factors), with the same bootstrap as :func:`factor_effects`.

    :param rows: :func:`~rts_tutorial.experiments.factorial.factorial_point` rows.
    :param n_boot: bootstrap replicates.
    :param seed: seeds the bootstrap.
    :return: ``{error: {factor: {"ratio", "ci95"}}}`` for ``state_l2`` and ``action_l2``.
    """
    check_points(rows, n_boot)
    reps = _resampled(rows, n_boot, seed)
    out: dict[str, Any] = {}
    for error in ("state_l2", "action_l2"):
        out[error] = {}
        for factor in FACTORS:
            boot = [_error_ratio(rep, factor, error) for rep in reps]
            ci = [float(x) for x in np.percentile(boot, [2.5, 97.5])]
            out[error][factor] = {"ratio": _error_ratio(rows, factor, error), "ci95": ci}
    return out


def within_levels(rows: Sequence[dict[str, Any]], factor: str = "weight_decay", error: str = "state_l2") -> list[dict]:
    """Does dual - single follow the single model's ``error`` *within* each level of ``factor``, per victim?

    The pooled trend (:func:`error_trend`) mixes two things where a factor moves the error a lot: the
    factor's contrast and the error's own relation. Pearson's r inside each (victim, level) separates
    them; its 95% CI is scipy's (Fisher z), which treats the points as independent (they are 8
    combinations x the model seeds: read it as a rough guide).

    :param rows: :func:`~rts_tutorial.experiments.factorial.factorial_point` rows.
    :param factor: a key of :data:`FACTORS`.
    :param error: ``state_l2`` or ``action_l2``.
    :return: one ``{victim, level, points, r, r_ci95, error_range}`` per victim and level.
    """
    from scipy.stats import pearsonr

    check_points(rows)
    out = []
    for victim in sorted({r["victim"] for r in rows}):
        for level in FACTORS[factor]:
            mine = [r for r in rows if r["victim"] == victim and r[factor] == level]
            x, y = [r["single"][error] for r in mine], [r["dual_minus_single"] for r in mine]
            fit = pearsonr(x, y)
            ci = fit.confidence_interval()
            out.append(
                {
                    "victim": victim,
                    "level": level,
                    "points": len(mine),
                    "r": float(fit.statistic),
                    "r_ci95": [float(ci.low), float(ci.high)],
                    "error_range": [float(min(x)), float(max(x))],
                }
            )
    return out


def one_at_a_time(rows: Sequence[dict[str, Any]], base: dict[str, Any]) -> dict[str, dict[str, dict[str, float]]]:
    """The gain (dual - single) at the combination ``base`` and with exactly one factor switched, per victim.

    Main effects (:func:`factor_effects`) average over the other factors; this is the other view of the
    same points: what switching one factor does *at* a given recipe (mean over its model seeds).

    :param rows: :func:`~rts_tutorial.experiments.factorial.factorial_point` rows.
    :param base: a combination (e.g. ``RECIPES["paper"]``).
    :return: ``{victim: {"base" or factor: {"gain", "state_l2"}}}``.
    """
    check_points(rows)
    if set(base) != set(FACTORS) or any(base[f] not in FACTORS[f] for f in FACTORS):
        raise bad_value("base", base, f"one level of each factor: {FACTORS}")
    out: dict[str, dict[str, dict[str, float]]] = {}
    for victim in sorted({r["victim"] for r in rows}):
        out[victim] = {}
        for name in ("base", *FACTORS):
            combo = dict(base) if name == "base" else {**base, name: next(v for v in FACTORS[name] if v != base[name])}
            mine = [r for r in rows if r["victim"] == victim and all(r[k] == combo[k] for k in FACTORS)]
            out[victim][name] = {
                "gain": float(np.mean([r["dual_minus_single"] for r in mine])),
                "state_l2": float(np.mean([r["single"]["state_l2"] for r in mine])),
            }
    return out
