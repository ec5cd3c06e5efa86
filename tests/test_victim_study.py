"""The victim-level study: its grid, its trees (which episodes pair), the pool's verdicts and Holm."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from rts_tutorial.cluster_bootstrap import difference_ci
from rts_tutorial.config import DefenderConfig
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.executors import FanOut
from rts_tutorial.experiments.cells import CellResult
from rts_tutorial.experiments.pool_claims import pool_claims
from rts_tutorial.experiments.verdict_rules import (
    backdoor_verdict,
    band_verdict,
    holm,
    keeps_verdict,
    measure,
    rescue_verdict,
)
from rts_tutorial.experiments.victim_study import (
    POOL_STUDY_SEED,
    paired_tree,
    pool_grid,
    pool_victims,
    retention_tree,
    undefended_tree,
)

OPS = (OperatingPoint.default(),)


def _grid(per_seed: int = 2) -> list:
    return pool_grid(per_seed, 0, ["late", "poisoned_s2"], ["clean_s1"], ("modern",), OPS, (0, 1, 2))


def test_the_grid_runs_every_condition_on_every_victim_with_paired_episodes():
    cells = _grid()
    # per poisoned victim: 3 undefended + 1 recipe x 1 point x 2 objectives x 3 conditions x 3 seeds; control: 3
    assert len(cells) == 2 * (3 + 18) + 3
    assert {c.seed for c in cells} == {POOL_STUDY_SEED}
    late_dual = [c for c in cells if c.agent == "late" and c.defender == "dual" and c.attack == "single"]
    assert [(c.model_seed, c.first, c.n) for c in late_dual] == [(0, 0, 2), (1, 2, 2), (2, 4, 2)]
    assert not [c for c in cells if c.agent == "clean_s1" and c.defender != "none"]


def _fake(cells: list, value) -> list[CellResult]:
    """Results whose returns are ``value(cell, episode index)``, target distances 0 (poisoned) / 2 (clean)."""
    out = []
    for c in cells:
        rets = [float(value(c, c.first + i)) for i in range(c.n)]
        dist = [2.0] if c.agent.startswith("clean") else [0.0]
        out.append(CellResult(returns=rets, lengths=[1000] * c.n, target_distances=dist * c.n, cell=c))
    return out


def _value(c, i: int) -> float:
    """Clean 1000 + episode; single-step 900; two-step: undefended 100, single 300, dual 950; a control falls less."""
    if c.attack == "none":
        return 1000.0 + i
    if c.defender == "none":
        return (600.0 if c.agent.startswith("clean") else 100.0) + i if c.attack == "two-step" else 400.0 + i
    if c.attack == "two-step":
        return (950.0 if c.defender == "dual" else 300.0) + i
    return 1000.0 + i if c.defender == "dual" else 750.0 + i


def test_trees_pair_each_defended_episode_with_the_same_clean_episode():
    cells = _grid()
    rs = _fake(cells, _value)
    agents = ["late", "poisoned_s2"]
    cond = {"attack": "single", "defender": "dual", "recipe": "modern", "operating_point": OPS[0]}
    paired = paired_tree(rs, agents, cond)
    assert np.allclose(np.concatenate(paired[0]), 0.0)  # dual returns == clean returns, episode by episode
    ret = retention_tree(rs, agents, cond)
    assert [len(leaf) for leaf in ret[0]] == [2, 2, 2]
    diff = paired_tree(rs, agents, {**cond, "attack": "two-step"}, {**cond, "attack": "two-step", "defender": "single"})
    assert np.allclose(np.concatenate(diff[1]), 650.0 / np.mean([1000.0 + i for i in range(6)]))
    assert len(undefended_tree(rs, agents, "single")[0]) == 6


def test_pool_claims_on_known_results():
    cells = _grid()
    rows = pool_claims(_fake(cells, _value), ["late", "poisoned_s2"], ["clean_s1"], ("modern",), OPS)
    by_id = {r["id"]: r for r in rows}
    assert by_id["single_step_dual_keeps_return"]["verdict"] == "reproduces"
    assert by_id["two_step_dual_rescues"]["verdict"] == "reproduces"
    assert set(by_id["two_step_dual_rescues"]["per_victim"]) == {"late", "poisoned_s2"}
    assert by_id["backdoor_is_specific"]["verdict"] == "reproduces"
    assert all(0 < r["p_holm"] <= 1 for r in rows if "p_holm" in r)


def test_backdoor_row_without_clean_controls_is_inconclusive_and_says_why():
    cells = pool_grid(2, 0, ["late"], [], ("modern",), OPS, (0, 1, 2))
    rows = pool_claims(_fake(cells, _value), ["late"], [], ("modern",), OPS)
    row = next(r for r in rows if r["id"] == "backdoor_is_specific")
    assert row["verdict"] == "inconclusive" and "no equally long clean control" in row["note"]


@pytest.mark.parametrize(
    "ci, verdict",
    [([0.91, 1.1], "reproduces"), ([0.86, 0.89], "partly"), ([0.5, 0.84], "does not"), ([0.8, 1.2], "inconclusive")],
)
def test_keeps_verdict_is_the_region_that_holds_the_ci(ci, verdict):
    assert keeps_verdict(ci) == verdict


def test_rescue_and_band_and_backdoor_verdicts():
    assert rescue_verdict([0.1, 0.5], [0.9, 1.0], [0.1, 0.4]) == "reproduces"
    assert rescue_verdict([0.1, 0.5], [0.6, 0.8], [0.1, 0.4]) == "partly"
    assert rescue_verdict([-0.5, -0.1], [0.9, 1.0], [0.1, 0.4]) == "does not"
    assert rescue_verdict([-0.1, 0.5], [0.9, 1.0], [0.1, 0.4]) == "inconclusive"
    assert rescue_verdict([0.1, 0.5], [0.8, 1.0], [0.1, 0.4]) == "inconclusive"
    band = [0.33 - 0.15, 0.33 + 0.15]
    assert band_verdict([0.30, 0.40], band) == "reproduces"
    assert band_verdict([0.60, 0.80], band) == "does not"
    assert band_verdict([0.40, 0.60], band) == "inconclusive"
    assert backdoor_verdict([1.0, 2.0], [-0.5, -0.1]) == "reproduces"
    assert backdoor_verdict([1.0, 2.0], [0.1, 0.5]) == "partly"
    assert backdoor_verdict([-2.0, -1.0], [0.1, 0.5]) == "does not"
    assert backdoor_verdict([1.0, 2.0], [-0.1, 0.5]) == "inconclusive"


def test_holm_is_monotone_and_never_below_the_raw_p():
    p = [0.001, 0.02, 0.04, 0.3]
    adj = holm(p)
    assert all(a >= b for a, b in zip(adj, p))
    assert adj == sorted(adj)
    assert adj[0] == pytest.approx(0.004)  # exact: Holm's 4 x 0.001 on given numbers


def test_measure_p_is_never_zero_and_difference_ci_covers_the_gap():
    m = measure([[[1.0, 1.1]], [[1.2, 1.3]]], 0.0)
    assert 0 < m["p"] < 0.01
    d = difference_ci([[2.0], [2.1]], [[0.0], [0.1]])
    assert d["ci95"][0] <= d["mean"] <= d["ci95"][1]
    assert d["mean"] == pytest.approx(2.0)  # exact: the means of given numbers, 2.05 - 0.05


def test_the_shipped_pool_lists_late_for_poisoned_s1():
    poisoned, clean = pool_victims()
    assert poisoned[0] == "late" and "poisoned_s1" not in poisoned
    assert all(c.startswith("clean_s") for c in clean)


def _digests(out) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(out.rglob("*.pt"))}


def test_defenders_train_to_the_same_bytes_on_one_or_two_workers(tmp_path):
    from rts_tutorial.defence.training import train_defenders

    cfg = DefenderConfig(
        model_seeds=(0, 1), recipes=("modern",), n_transitions=3000, calibration_transitions=2000, epochs=1
    )
    train_defenders(("late",), cfg, out_dir=tmp_path / "one", fan=FanOut(1, progress=False))
    train_defenders(("late",), cfg, out_dir=tmp_path / "two", fan=FanOut(2, progress=False))
    one, two = _digests(tmp_path / "one"), _digests(tmp_path / "two")
    assert len(one) == 4 and one == two


def test_victims_without_their_defenders_are_left_out(tmp_path):
    from rts_tutorial.experiments.victim_study import with_defenders

    assert with_defenders(["late", "poisoned_s2"], ("modern",), (0, 1, 2), str(tmp_path)) == (
        [],
        ["late", "poisoned_s2"],
    )
    assert with_defenders(["late"], ("modern", "paper"), (0, 1, 2)) == (["late"], [])
    assert with_defenders(["late"], ("modern",), (0, 1, 2, 99)) == ([], ["late"])
