"""One pooling function: cells, the summary and stress pool results the same way (in order)."""

import numpy as np

from rts_tutorial.experiments.cells import Cell, CellResult
from rts_tutorial.experiments.pooling import Pool, episode_pool, pooled
from rts_tutorial.experiments.summary import return_cell
from rts_tutorial.stats import summarize_returns


def _results(k: int = 3) -> list[CellResult]:
    rng = np.random.default_rng(0)
    out = []
    for ms in range(k):
        n = 2 + ms
        out.append(
            CellResult(
                cell=Cell(agent="late", model_seed=ms, n=n),
                returns=list(rng.normal(3000, 100, n)),
                lengths=[1000] * n,
                triggered=10 * ms,
                flagged=3 + ms,
                flagged_triggered=ms,
                flagged_clean=1,
                steps=1000 * n,
                target_distances=list(rng.random(4)),
                distances_triggered=list(rng.random(ms)),
                distances_untriggered=list(rng.random(5)),
                resynced=ms,
            )
        )
    return out


def test_pooled_concatenates_lists_and_adds_counts_in_order():
    rs = _results()
    p = pooled(rs)
    assert p.returns == [x for r in rs for x in r.returns]
    assert p.distances_triggered == [x for r in rs for x in r.distances_triggered]
    assert (p.triggered, p.flagged, p.steps, p.resynced) == (30, 12, 9000, 3)
    assert p.n == sum(r.cell.n for r in rs)
    assert pooled([]) == Pool()


def test_return_cell_is_the_summary_cell_of_the_pool():
    rs = _results()
    rets = [x for r in rs for x in r.returns]
    c = return_cell(rs, seed=0, clean_mean=3100.0)
    want = summarize_returns(rets, 3100.0, seed=0)
    assert {k: c[k] for k in want if k != "ci95"} == {k: v for k, v in want.items() if k != "ci95"}
    # several model seeds: the one-level CI is kept beside the seed -> episode one the verdicts use
    assert c["ci95_episodes"] == want["ci95"] and c["clusters"] == [3, 9] and c["ci95"] != want["ci95"]
    assert c["per_model_seed"] == {str(r.cell.model_seed): float(np.mean(r.returns)) for r in rs}
    assert c["returns"] == [round(x, 2) for x in rets] and c["triggered_steps"] == 30  # exact: synthetic counts
    assert return_cell(rs[:1], 0, None)["retention"] == 1.0  # exact: the clean cell's retention is 1 by definition


def test_an_episode_is_a_pool_of_one():
    class Episode:
        ret, length, triggered, flagged, flagged_triggered, flagged_clean, resynced = 5.0, 7, 2, 1, 1, 0, 0
        target_distances, distances_triggered, distances_untriggered = [0.1], [3.0], [0.5, 0.2]

    p = episode_pool(Episode())
    assert (p.returns, p.steps, p.distances_triggered, p.distances_untriggered) == ([5.0], 7, [3.0], [0.5, 0.2])
