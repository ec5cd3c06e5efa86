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
CALIBRATION_Z = 3.5


def exceedance_z(exceeds: np.ndarray, episode: np.ndarray, rate: float) -> float:
    """How many standard errors the exceedance count of a threshold calibrated at ``rate`` lies from ``n * rate``.

    The count is a sum over episodes, and a hard episode (a fall) exceeds on several steps, so the
    variance is the episode-clustered one, ``E/(E-1) * sum_e (k_e - n_e p)^2`` (never below the
    binomial one); the calibration sample that set the threshold had the same design, so the
    difference of the two has about twice that variance.

    :param exceeds: per transition, whether its clean squared error is above the threshold.
    :param episode: per transition, its episode.
    :param rate: the rate the threshold was calibrated for.

    >>> ep = np.repeat(np.arange(100), 1000)
    >>> round(exceedance_z(np.arange(100_000) % 1000 == 0, ep, 1e-3), 2)  # exactly n * rate
    0.0
    >>> exceedance_z(np.arange(100_000) % 100 == 0, ep, 1e-3) > 10  # a threshold of 10x the rate
    True
    """
    n, k = len(exceeds), float(np.sum(exceeds))
    _, inv = np.unique(episode, return_inverse=True)
    k_e, n_e = np.bincount(inv, weights=exceeds.astype(float)), np.bincount(inv)
    p = max(k / n, rate)
    var = max(len(k_e) / (len(k_e) - 1) * float(np.sum((k_e - n_e * p) ** 2)), n * rate * (1 - rate))
    return float((k - n * rate) / np.sqrt(2 * var))


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["early", "late"])
def test_shipped_thresholds_hold_their_rate_on_re_collected_calibration_data(agent, calibration):
    """Every shipped threshold, on the calibration transitions re-collected by its recipe, is exceeded as
    often as its rate says, within the calibration's sampling error (not digit for digit).

    Why not exact: the transitions are re-collected by rolling out the victim, and on another CPU or
    BLAS kernel the rollouts differ (docs/numbers.md); exact thresholds would need the 2 x 100K shipped
    transitions (about 20 MB). So the test is statistical, with the episode-clustered standard error
    of :func:`exceedance_z`. Measured on an AMD EPYC (AVX2), over the 120 thresholds: largest |z| 1.63
    (OpenBLAS Haswell), 1.98 (Sandybridge), 1.57 (Prescott, torch default kernels); the bound is 3.5.
    Power: a threshold 10x off in rate lies 4-12 standard errors away at 1e-2 and 1e-3 on the first
    two kernels; at 1e-4, with about 100 episodes and 10 expected exceedances, it can be as close as
    0.9: the calibration cannot tell 1e-4 from 1e-3 on every sample, which is the uncertainty of the
    default operating point itself.
    """
    from rts_tutorial.defence import one_step_sq_errors

    for recipe in ("modern", "paper"):
        for objective in OBJECTIVES:
            for seed in range(5):
                b = load_defender(agent, objective, seed, recipe=recipe)
                errors = one_step_sq_errors(b.model, calibration[agent])
                assert len(errors) == b.manifest["calibration_transitions"]
                for rule, threshold in b.manifest["thresholds"].items():
                    z = exceedance_z(errors > threshold, calibration[agent].episode, float(rule.split("=")[1]))
                    assert abs(z) <= CALIBRATION_Z, (recipe, objective, seed, rule, z)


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
