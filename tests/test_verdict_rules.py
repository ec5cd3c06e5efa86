"""The verdict machinery's corrections (issue 33): each test fails on the code before them."""

from __future__ import annotations

import numpy as np
import pytest

from rts_tutorial.experiments.verdict_rules import (
    backdoor_verdict,
    decide_at_holm,
    measure,
    rescue_verdict,
    to_decide,
)
from rts_tutorial.stats import decide, samples_to_decide, t_interval


def _tree(values: list[float], clusters: int = 5, per: int = 10, seed: int = 0) -> list:
    """``clusters`` victims, each one seed of ``per`` episodes around its value."""
    rng = np.random.default_rng(seed)
    return [[list(v + 0.01 * rng.standard_normal(per))] for v in values[:clusters]]


def test_p_value_is_against_the_nearest_boundary_of_a_band() -> None:
    """A mean just above a band's upper edge is tested against that edge, not the far lower one (the old code
    tested against ``paper - 0.15`` whatever the side, and printed p = 0.014 beside a CI that barely clears)."""
    tree = _tree([0.88, 0.90, 0.91, 0.89, 0.87])
    band = [0.589, 0.889]
    far = measure(tree, band[0])  # the old call
    near = measure(tree, band)
    assert near["p_against"] == pytest.approx(0.889)  # exact: the band's edge given above, chosen, not computed
    assert far["p"] < 0.01 and near["p"] > far["p"]


def test_strict_inequalities_as_the_rules_state_them() -> None:
    """A gap of exactly 0 does not pass "> 0" (the old code used ">=")."""
    assert decide([0.0, 0.3], ">", 0.0) == "INCONCLUSIVE"
    assert decide([-0.3, 0.0], ">", 0.0) == "FAIL"
    assert rescue_verdict([0.0, 0.3], [0.9, 1.0], [0.1, 0.2]) == "inconclusive"
    assert backdoor_verdict([0.0, 1.0], [-0.5, -0.1]) == "inconclusive"


def test_samples_to_decide_is_one_sided_at_80_percent_power_and_never_below_n() -> None:
    # asymmetric CI: the side towards the boundary counts (the old code took the symmetric half-width)
    wide_low, wide_high = samples_to_decide(1.0, [0.9, 1.01], 5, 0.95), samples_to_decide(1.0, [0.99, 1.1], 5, 0.95)
    assert wide_low > wide_high
    # 80% power needs about (2.80 / 1.96)^2 = 2.04 times the old 50%-power answer
    old = 5 * (0.05 / 0.04) ** 2
    assert samples_to_decide(1.0, [0.95, 1.05], 5, 0.96) == pytest.approx(old * 2.04, rel=0.05)  # exact: no sampling
    # never at or below what is in already, even where the CI clears the boundary
    assert samples_to_decide(1.0, [0.999, 1.001], 6, 0.9) == 7


def test_to_decide_names_the_binding_condition_not_the_decided_one() -> None:
    """The rescue claim decided on dual - single but open on single's retention: "to decide" is on single's
    (the old code computed it on dual - single, the measure already decided, and said "about 1 victims")."""
    row = {
        "verdict": "inconclusive",
        "measures": {
            "dual_minus_single": {"mean": 0.4, "ci95": [0.3, 0.5]},
            "dual": {"mean": 0.95, "ci95": [0.9, 1.0]},
            "single": {"mean": 0.55, "ci95": [0.4, 0.7]},
        },
    }
    conds = [("dual_minus_single", ">", 0.0), ("dual", ">=", 0.85), ("single", "<=", 0.50)]
    to_decide(row, conds, 5, "victims")
    assert row["binding"] == "single <= 0.5"
    assert row["decided_on"] == ["dual_minus_single > 0: holds", "dual >= 0.85: holds"]
    assert row["victims_to_decide"] > 5


def test_verdicts_are_decided_at_holms_level() -> None:
    """A verdict whose CI decides it but whose Holm-adjusted p is above 0.05 is inconclusive (the old code
    printed "reproduces" beside Holm p = 0.34)."""
    rows = [
        {"id": "a", "verdict": "reproduces", "measures": {"m": {"p": 0.001, "mean": 1, "ci95": [0.95, 1.05]}}},
        {"id": "b", "verdict": "reproduces", "measures": {"m": {"p": 0.04, "mean": 1, "ci95": [0.91, 1.05]}}},
        {"id": "c", "verdict": "reproduces", "measures": {"m": {"p": 0.03, "mean": 1, "ci95": [0.92, 1.05]}}},
    ]
    for r in rows:
        r.update(conditions=[["m", ">=", 0.9]], n=5)
    decide_at_holm(rows, {"a": "m", "b": "m", "c": "m"})
    assert [r["verdict"] for r in rows] == ["reproduces", "inconclusive", "inconclusive"]
    assert rows[1]["verdict_ci"] == "reproduces" and rows[1]["victims_to_decide"] > 5


def test_pooled_measure_is_as_conservative_as_the_victim_level_t_interval() -> None:
    """With five victims, the pooled CI is the hull of the bootstrap's and the t interval (the old one was the
    bootstrap's alone, narrower than t by about a third at five clusters)."""
    tree = _tree([0.80, 0.95, 1.00, 0.88, 1.02])
    m = measure(tree, 0.9, clusters_t=True)
    means = [0.80, 0.95, 1.00, 0.88, 1.02]
    t_ci = t_interval(means)
    assert m["ci95"][0] <= min(m["ci95_bootstrap"][0], t_ci[0] + 0.01)
    assert m["ci95"][1] - m["ci95"][0] >= m["ci95_bootstrap"][1] - m["ci95_bootstrap"][0]
