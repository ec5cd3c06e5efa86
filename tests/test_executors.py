"""The fan-out: local processes and a local Ray instance give the same results, in the order of the jobs."""

from __future__ import annotations

from dataclasses import asdict

import pytest

from rts_tutorial.attack import AttackSchedule
from rts_tutorial.errors import RTSInputError
from rts_tutorial.executors import map_ordered


def _square(x: int) -> int:
    return x * x


def test_unknown_executor_is_refused():
    with pytest.raises(RTSInputError, match="executor='dask'"):
        map_ordered(_square, [1, 2], executor="dask")


def test_local_results_keep_the_order_of_the_jobs():
    assert map_ordered(_square, list(range(7)), workers=2, progress=False) == [x * x for x in range(7)]
    assert map_ordered(_square, [3], workers=1, progress=False) == [9]


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    from rts_tutorial.executors import ray_runtime_env

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env=ray_runtime_env())
    yield ray
    ray.shutdown()


def test_ray_gives_the_local_results_for_a_small_grid(local_ray):
    """Four cells of a reproduce-like grid (clean and single-step, undefended and dual RTS), 2 episodes each."""
    from rts_tutorial.experiments.cells import Cell, run_cell

    cells = [
        Cell(agent="late", schedule=schedule, defender=defender, n=2, seed=0)
        for schedule in (None, AttackSchedule.named("single"))
        for defender in ("none", "dual")
    ]
    local = map_ordered(run_cell, cells, workers=2, progress=False)
    remote = map_ordered(run_cell, cells, executor="ray", progress=False)
    diffs = [(i, k) for i, (a, b) in enumerate(zip(local, remote)) for k, v in asdict(a).items() if asdict(b)[k] != v]
    assert diffs == []  # exact: same machine, same seeds, same bytes
    assert map_ordered(abs, [-1, 2, -3], executor="ray", progress=False) == [1, 2, 3]
