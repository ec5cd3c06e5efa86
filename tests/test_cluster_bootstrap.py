"""The hierarchical bootstrap: its statistic, its errors, and that it covers where the flat one does not."""

from __future__ import annotations

import numpy as np
import pytest

from rts_tutorial.cluster_bootstrap import cluster_bootstrap, cluster_ci, tree_mean
from rts_tutorial.errors import RTSInputError
from rts_tutorial.stats import bootstrap_ci


def _tree(rng, victims=5, seeds=5, episodes=10, victim_sd=1.0, seed_sd=0.3, episode_sd=0.3, mean=0.0):
    """Values with a random effect per victim and per seed (what the project's episodes look like)."""
    out = []
    for v in rng.normal(mean, victim_sd, victims):
        out.append([list(rng.normal(v + s, episode_sd, episodes)) for s in rng.normal(0.0, seed_sd, seeds)])
    return out


def test_the_statistic_weighs_each_cluster_equally():
    assert tree_mean([[[1.0, 1.0, 1.0, 1.0]], [[3.0]]]) == 2.0  # exact: (1 + 3) / 2 in binary floating point
    assert tree_mean([1.0, 2.0, 6.0]) == 3.0  # exact: a leaf alone is a plain mean


def test_same_seed_same_replicates_and_identical_clusters_give_a_point():
    tree = [[[2.0, 2.0], [2.0]], [[2.0, 2.0, 2.0]]]
    assert cluster_ci(tree, 100, seed=3)["ci95"] == [2.0, 2.0]  # exact: every resample of constant data is 2
    rng = np.random.default_rng(0)
    t = _tree(rng)
    np.testing.assert_array_equal(cluster_bootstrap(t, 50, seed=1), cluster_bootstrap(t, 50, seed=1))


def test_the_ci_is_wider_than_the_flat_one_when_victims_differ():
    rng = np.random.default_rng(0)
    t = _tree(rng)
    flat = [x for v in t for s in v for x in s]
    lo, hi = cluster_ci(t, 1000, seed=0)["ci95"]
    flo, fhi = bootstrap_ci(flat)
    assert hi - lo > 3 * (fhi - flo)  # live: direction (victim sd 1.0 vs episode sd 0.3; measured ratio ~4)


def test_coverage_beats_the_flat_bootstrap():
    """Over 60 simulated studies with a true mean of 0, the cluster CI covers 0 far more often than the flat one."""
    rng = np.random.default_rng(7)
    covered = {"cluster": 0, "flat": 0}
    for k in range(60):
        t = _tree(rng, victims=6, seeds=3, episodes=6)
        lo, hi = cluster_ci(t, 300, seed=k)["ci95"]
        covered["cluster"] += lo <= 0.0 <= hi
        flo, fhi = bootstrap_ci([x for v in t for s in v for x in s], seed=k)
        covered["flat"] += flo <= 0.0 <= fhi
    # live: direction; a percentile cluster bootstrap with 6 clusters under-covers (about 80-90%), the flat one
    # ignores the victims' spread (about 20-35%); 60 studies give each rate a binomial SE of about 6 points
    assert covered["cluster"] >= 42 and covered["flat"] <= 30, covered


@pytest.mark.parametrize(
    "tree, match",
    [
        ([], "tree="),
        ([[1.0, 2.0], []], "tree="),
        ([[1.0, np.nan]], "finite"),
        ([[[1.0]], [2.0]], "same depth"),
        ("abc", "tree="),
    ],
)
def test_malformed_trees_are_refused(tree, match):
    with pytest.raises(RTSInputError, match=match):
        cluster_bootstrap(tree, 10)


def test_n_boot_is_checked():
    with pytest.raises(RTSInputError, match="n_boot="):
        cluster_bootstrap([1.0, 2.0], 1)


def test_the_variance_split_recovers_known_components():
    """Simulated victim / seed / episode effects of known size: each estimate near its truth, and the
    episode term's share of a CI's width falls as episodes grow."""
    from rts_tutorial.cluster_bootstrap import variance_split

    rng = np.random.default_rng(0)

    def draw(episodes: int) -> list:
        return [
            [list(v + s + rng.normal(0, 1.0, episodes)) for s in rng.normal(0, 0.5, 4)] for v in rng.normal(0, 2.0, 100)
        ]

    r = variance_split(draw(20))
    assert r["levels"] == ("victim", "model_seed", "episode") and r["clusters"] == [100, 400, 8000]
    comp = r["components"]
    assert abs(comp["episode"] - 1.0) < 0.1 and abs(comp["model_seed"] - 0.25) < 0.1 and abs(comp["victim"] - 4.0) < 1.5
    assert abs(sum(r["shares"].values()) - 1.0) < 1e-9
    few, many = variance_split(draw(2), ci_width=0.2), variance_split(draw(50), ci_width=0.2)
    assert many["episode_width_share"] < few["episode_width_share"]
    assert few["episodes_for_quarter"] > 2
    two_level = variance_split([[1.0, 2.0, 3.0], [5.0, 6.0, 7.0]])
    assert two_level["levels"] == ("victim", "episode")
    assert two_level["components"]["episode"] == 1.0  # exact: the variance of 1, 2, 3 (and of 5, 6, 7) is 1
    with pytest.raises(ValueError, match="depth"):
        variance_split([1.0, 2.0])
