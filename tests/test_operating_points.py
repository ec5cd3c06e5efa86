"""Recipes, threshold rules, paired statistics and the claims table (issue "What makes RTS work")."""

import copy
from dataclasses import fields

import numpy as np
import pytest

from rts_tutorial.config import RECIPES, DefenderConfig, DynamicsConfig, dynamics_recipe, rate_rule
from rts_tutorial.defence.store import calibrate_rules
from rts_tutorial.experiments.verdict_rules import attack_verdict, errors_verdict, keeps_verdict, rescue_verdict
from rts_tutorial.stats import paired_difference


def test_the_recipes_differ_only_in_their_defining_fields():
    paper, modern = dynamics_recipe("paper"), dynamics_recipe("modern")
    differ = {f.name for f in fields(DynamicsConfig) if getattr(paper, f.name) != getattr(modern, f.name)}
    assert differ == set(RECIPES["paper"]) == set(RECIPES["modern"])
    assert (paper.normalize, paper.predict_delta, paper.lr, paper.weight_decay) == (False, False, 2e-4, 0.01)
    assert dynamics_recipe("paper", objective="single", seed=3).seed == 3


@pytest.mark.parametrize("rate", [1e-2, 1e-3, 1e-4])
def test_each_rule_hits_its_rate_on_synthetic_errors(rate):
    rng = np.random.default_rng(0)
    calibration, fresh = rng.chisquare(11, 200_000), rng.chisquare(11, 400_000)
    h = calibrate_rules(calibration, (rate,))[rate_rule(rate)]
    assert np.mean(calibration > h) <= rate
    # on new errors of the same distribution the rate holds up to sampling error
    assert abs(np.mean(fresh > h) - rate) < 4 * np.sqrt(rate / 200_000) + rate * 0.25


def test_the_default_rule_is_one_of_the_calibrated_rules():
    cfg = DefenderConfig()
    assert cfg.default_rule in {rate_rule(r) for r in cfg.rates} and cfg.default_rate == 1e-4


def test_the_paired_ci_covers_a_known_difference():
    rng = np.random.default_rng(1)
    covered = 0
    for trial in range(40):
        base = rng.normal(1000, 300, 50)  # episode difficulty, shared by both conditions (paired)
        a, b = base + 50 + rng.normal(0, 40, 50), base + rng.normal(0, 40, 50)
        d = paired_difference(a, b, seed=trial)
        covered += d["ci95"][0] <= 50 <= d["ci95"][1]
    assert covered >= 34  # ~95% of 40; pairing removes the shared variance, so the CI is narrow
    assert d["ci95"][1] - d["ci95"][0] < 60


def test_main_table_verdicts_follow_their_rules_and_leave_straddling_cis_open():
    assert keeps_verdict([0.92, 0.99]) == "reproduces" and keeps_verdict([0.86, 0.89]) == "partly"
    assert keeps_verdict([0.4, 0.6]) == "does not"
    # the old point rules called these "partly" / "does not"; their CIs straddle a boundary
    assert keeps_verdict([0.80, 0.95]) == "inconclusive" and keeps_verdict([0.70, 0.86]) == "inconclusive"
    assert rescue_verdict([0.1, 0.3], [0.9, 0.95], [0.2, 0.4]) == "reproduces"
    assert rescue_verdict([0.01, 0.1], [0.9, 0.95], [0.7, 0.9]) == "partly"
    assert rescue_verdict([-0.2, -0.01], [0.9, 0.95], [0.2, 0.4]) == "does not"
    assert rescue_verdict([-0.01, 0.2], [0.9, 0.95], [0.2, 0.4]) == "inconclusive"  # old: "does not"
    assert rescue_verdict([0.0, 0.2], [0.9, 0.95], [0.2, 0.4]) == "inconclusive"  # > 0 is strict
    assert errors_verdict([0.1, 0.3], [0.1, 0.2]) == "reproduces" and errors_verdict([0.1, 0.3], [-2, -1]) == "partly"
    assert (
        errors_verdict([-0.3, -0.1], [-2, -1]) == "does not"
        and errors_verdict([-0.1, 0.3], [0.1, 0.2]) == "inconclusive"
    )
    assert attack_verdict([0.02, 0.05]) == "reproduces" and attack_verdict([0.6, 0.7]) == "does not"
    assert attack_verdict([0.2, 0.4]) == "partly" and attack_verdict([0.1, 0.3]) == "inconclusive"


def test_defended_cis_resample_model_seeds_then_episodes():
    """Two defender seeds that differ widely: the pooled-episode CI is too narrow, the seed -> episode one is not."""
    from rts_tutorial.experiments.cells import Cell, CellResult
    from rts_tutorial.experiments.summary import paired, return_cell

    rng = np.random.default_rng(0)

    def cells(means):
        return [
            CellResult(
                cell=Cell(agent="late", model_seed=k, first=10 * k, n=10), returns=list(m + rng.normal(0, 5, 10))
            )
            for k, m in enumerate(means)
        ]

    dual, single = cells([900, 1100, 950, 1050, 1000]), cells([500] * 5)
    clean = [CellResult(cell=Cell(agent="late", n=50), returns=list(1000 + rng.normal(0, 5, 50)))]
    d = paired({"dual": dual, "single": single}, clean, seed=0)["dual_minus_clean"]
    width = d["ci95"][1] - d["ci95"][0]
    assert d["clusters"] == [5, 50] and width > 2 * (d["ci95_episodes"][1] - d["ci95_episodes"][0])
    cell = return_cell(dual, 0, 1000.0)
    assert (
        cell["clusters"] == [5, 50]
        and cell["ci95"][1] - cell["ci95"][0] > cell["ci95_episodes"][1] - cell["ci95_episodes"][0]
    )
    assert "clusters" not in return_cell(clean, 0, None)  # one cell: nothing to cluster


@pytest.fixture(scope="module")
def shipped_summary():
    from rts_tutorial.experiments.results import load_results

    return load_results()["summary"]


def test_the_claims_table_is_computed_from_the_summary(shipped_summary):
    from rts_tutorial.experiments.claims import claims

    assert claims(shipped_summary) == shipped_summary["claims"]
    s = copy.deepcopy(shipped_summary)
    two = s["recipes"]["paper"]["agents"]["late"]["paper_threshold"]["two-step"]
    two["paired"]["dual_minus_single"]["ci95"] = [-0.5, -0.1]
    row = next(
        c
        for c in claims(s)
        if c["id"] == "two_step_dual_rescues" and c["agent"] == "late" and c["operating_point"] == "paper_threshold"
    )
    assert row["ours"]["paper"]["verdict"] == "does not"
