"""Recipes, threshold rules, paired statistics and the claims table (issue "What makes RTS work")."""

import copy
from dataclasses import fields

import numpy as np
import pytest

from rts_tutorial.config import RECIPES, DefenderConfig, DynamicsConfig, dynamics_recipe, rate_rule
from rts_tutorial.defence.store import calibrate_rules
from rts_tutorial.experiments.claims import verdict_attack, verdict_errors, verdict_rescue, verdict_retention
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


def test_verdicts_follow_their_rules():
    assert verdict_retention(0.97, 0.92) == "reproduces" and verdict_retention(0.9, 0.8) == "partly"
    assert verdict_retention(0.5, 0.4) == "does not"
    assert verdict_rescue(0.2, 0.9, 0.3) == "reproduces" and verdict_rescue(0.05, 0.9, 0.8) == "partly"
    assert verdict_rescue(-0.01, 0.9, 0.3) == "does not"
    assert verdict_errors([1, 1, 1, 1, 1], [2, 2, 2, 2, 2], [2, 2, 2, 2, 2], [1, 1, 1, 1, 1]) == "reproduces"
    assert verdict_errors([1, 1, 1, 1, 1], [2, 2, 2, 2, 2], [1, 1, 1, 1, 1], [2, 2, 2, 2, 2]) == "partly"
    assert verdict_attack(0.02, 0.05) == "reproduces" and verdict_attack(0.6, 0.7) == "does not"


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
