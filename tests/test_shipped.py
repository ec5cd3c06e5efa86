"""The shipped artifacts in data/: hashes, manifests, and the backdoor they are meant to carry."""

import json

import numpy as np
import pytest

from rts_tutorial.artifacts import DATA_DIR, sha256_file
from rts_tutorial.attack import paper_trigger
from rts_tutorial.config import OBJECTIVES
from rts_tutorial.defence import load_defender
from rts_tutorial.experiments import backdoor_distance, collect_clean_states
from rts_tutorial.victim import AGENTS, load_curves, load_victim

REQUIRED = (
    "command",
    "training_command",
    "seed",
    "versions",
    "date",
    "sha256",
    "step",
    "wall_s",
    "selection",
    "poisoned",
)


@pytest.mark.parametrize("name", AGENTS)
def test_victim_loads_with_a_complete_manifest(name):
    policy, man = load_victim(name)
    for key in REQUIRED:
        assert key in man, f"manifest of {name} lacks {key}"
    assert man["poisoned"] == (name != "clean")
    assert sha256_file(DATA_DIR / "victims" / f"{name}.pt") == man["sha256"]
    assert policy.act(np.zeros(11)).shape == (3,)


def test_early_is_an_earlier_checkpoint_of_the_same_run_as_late():
    _, early = load_victim("early")
    _, late = load_victim("late")
    assert early["source_run"] == late["source_run"] and early["step"] < late["step"]


@pytest.mark.parametrize("name", ["early", "late"])
def test_backdoor_fires_on_clean_states(name):
    policy, man = load_victim(name)
    states = collect_clean_states(policy, 2, seed=123)  # report seeds not used for selection
    assert backdoor_distance(policy, states, paper_trigger(), man["target_action"]) <= 0.3


@pytest.mark.parametrize("recipe", ["modern", "paper"])
@pytest.mark.parametrize("agent", ["early", "late"])
@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_defenders_load_with_a_complete_manifest(recipe, agent, objective, seed):
    b = load_defender(agent, objective, seed, recipe=recipe)
    m = b.manifest
    assert (m["recipe"], m["agent"], m["objective"], m["seed"]) == (recipe, agent, objective, seed) and "command" in m
    assert m["default_rule"] == "fpr=0.0001" and b.threshold == m["thresholds"]["fpr=0.0001"]
    for rule, rate in (("fpr=0.01", 1e-2), ("fpr=0.001", 1e-3), ("fpr=0.0001", 1e-4)):
        assert m["calibration_fpr_at_threshold"][rule] <= rate
    # a lower rate means a higher threshold; the paper's trigger (squared distance ~39,000) is far above all of them
    assert m["thresholds"]["fpr=0.01"] < m["thresholds"]["fpr=0.001"] < m["thresholds"]["fpr=0.0001"] < 1000


@pytest.fixture(scope="module")
def calibration():
    """The clean calibration transitions each shipped defender was calibrated on, re-collected by its recipe."""
    from rts_tutorial.config import DefenderConfig
    from rts_tutorial.defence import collect_transitions

    out = {}
    for agent in ("early", "late"):
        d = load_defender(agent, "dual", 0).manifest["data"]
        policy, _ = load_victim(agent)
        out[agent] = collect_transitions(
            policy,
            d["calibration_transitions"],
            d["noise_prob"],
            d["noise_std"],
            seed=d["data_seed"],
            purpose="calibration",
        )
        assert d["calibration_transitions"] == DefenderConfig().calibration_transitions
    return out


#: How many standard errors a re-collected exceedance count may lie from its expectation (see below).
CALIBRATION_Z = 4.0


def exceedances_within_sampling_error(k: int, n: int, rate: float, z: float = CALIBRATION_Z) -> bool:
    """Whether ``k`` of ``n`` fresh clean errors above a threshold calibrated at ``rate`` is sampling error.

    A threshold calibrated at ``rate`` on one sample of ``n`` errors is exceeded by a fresh sample of
    the same distribution ``n * rate`` times in expectation; the variance is that of the fresh count
    plus that of the calibration's own quantile, about ``2 n rate (1 - rate)``.

    >>> exceedances_within_sampling_error(10, 100_000, 1e-4), exceedances_within_sampling_error(100, 100_000, 1e-4)
    (True, False)
    """
    return abs(k - n * rate) <= z * np.sqrt(2 * n * rate * (1 - rate)) + 1


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["early", "late"])
def test_shipped_thresholds_hold_their_rate_on_re_collected_calibration_data(agent, calibration):
    """Every shipped threshold, on the calibration transitions re-collected by its recipe, is exceeded as
    often as its rate says, within the calibration's sampling error (not digit for digit).

    Why not exact: the transitions are re-collected by rolling out the victim, and on another CPU or
    BLAS kernel the rollouts differ (docs/numbers.md); exact thresholds would need the 2 x 100K shipped
    transitions (about 20 MB). On the machine that shipped the defenders the counts are exactly the
    calibration's; elsewhere they are a fresh sample. Bound: ``CALIBRATION_Z`` = 4 standard errors of
    ``2 n r (1 - r)``, measured: the largest |z| over the 120 thresholds was 2.0 on an AMD EPYC (AVX2)
    under each of three OpenBLAS kernels (Haswell, Sandybridge, Prescott); a threshold of the
    neighbouring rate (10x off) lies 20 or more standard errors away, so a wrong threshold fails.
    """
    from rts_tutorial.defence import one_step_sq_errors

    for recipe in ("modern", "paper"):
        for objective in OBJECTIVES:
            for seed in range(5):
                b = load_defender(agent, objective, seed, recipe=recipe)
                errors = one_step_sq_errors(b.model, calibration[agent])
                n = len(errors)
                assert n == b.manifest["calibration_transitions"]
                for rule, threshold in b.manifest["thresholds"].items():
                    rate = float(rule.split("=")[1])
                    k = int((errors > threshold).sum())
                    assert exceedances_within_sampling_error(k, n, rate), (recipe, objective, seed, rule, k, n)


def test_curves_load_with_hash_check():
    curves = load_curves()
    assert curves and all(len(rows) > 0 for rows in curves.values())


def test_evaluate_with_the_shipped_defender_flags_every_paper_trigger(capsys):
    from rts_tutorial.cli import main

    assert (
        main(
            [
                "evaluate",
                "--agent",
                "late",
                "--attack",
                "two-step",
                "--defender",
                "dual",
                "--episodes",
                "2",
                "--seed",
                "11",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["defender"] == "dual" and out["triggered_steps"] > 0
    assert out["flagged_steps"] >= out["triggered_steps"]


def test_no_defender_for_the_clean_control(capsys):
    from rts_tutorial.cli import main

    assert main(["evaluate", "--agent", "clean", "--defender", "dual", "--episodes", "1"]) == 2
    assert "defenders are shipped for" in capsys.readouterr().err
