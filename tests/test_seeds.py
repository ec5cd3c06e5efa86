"""Seeds that cannot collide: every purpose's episode seeds in its own range, checked at the edges (issue 33)."""

from __future__ import annotations

import itertools
import subprocess
import sys

import pytest

from rts_tutorial.errors import RTSInputError
from rts_tutorial.seeds import EPISODES_PER_SEED, MAX_COMMAND_SEED, SEED_RANGES, episode_seed, seed_interval


def test_every_pair_of_purposes_is_disjoint() -> None:
    spans = {p: seed_interval(p) for p in SEED_RANGES}
    for (a, ia), (b, ib) in itertools.combinations(spans.items(), 2):
        for (lo1, hi1), (lo2, hi2) in itertools.product(ia, ib):
            assert hi1 <= lo2 or hi2 <= lo1, f"{a} [{lo1}, {hi1}) meets {b} [{lo2}, {hi2})"


@pytest.mark.parametrize("purpose", sorted(SEED_RANGES))
def test_the_edges_of_each_range(purpose: str) -> None:
    """The first and last seed of each interval, first and last episode, land inside it; one past is refused."""
    for (lo, hi), (slo, shi) in zip(SEED_RANGES[purpose], seed_interval(purpose)):
        assert episode_seed(purpose, lo, 0) == slo
        if hi is not None:
            assert episode_seed(purpose, hi - 1, EPISODES_PER_SEED - 1) == shi - 1
            with pytest.raises(RTSInputError, match="seed"):
                episode_seed(purpose, hi, 0)
    with pytest.raises(RTSInputError, match="episodes"):
        episode_seed(purpose, 0, EPISODES_PER_SEED)


def test_studies_stay_in_the_report_ranges() -> None:
    """The largest command seed plus each study's offset is still a report seed; its episodes never reach the
    learning curve's (the old layout: ``reproduce --seed 500`` replayed the curve's seeds)."""
    from rts_tutorial.experiments.backdoors_study import BACKDOOR_STUDY_SEED
    from rts_tutorial.experiments.victim_study import POOL_STUDY_SEED

    for offset in (0, POOL_STUDY_SEED, BACKDOOR_STUDY_SEED):
        episode_seed("report", MAX_COMMAND_SEED - 1 + offset, EPISODES_PER_SEED - 1)


@pytest.mark.parametrize(
    "args",
    [
        ["reproduce", "--seed", "500"],
        ["reproduce", "--episodes", "1001"],
        ["stress", "--seed", "700"],
        ["ablate", "--seed", "500"],
        ["evaluate", "--agent", "late", "--attack", "single", "--seed", "500"],
        ["evaluate", "--agent", "late", "--attack", "single", "--offset", "1000"],
    ],
)
def test_commands_refuse_colliding_seeds_and_attacks_that_never_fire(args: list[str]) -> None:
    """Exit 2 naming the flag, before any work."""
    out = subprocess.run([sys.executable, "-m", "rts_tutorial", *args], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    flag = next(a for a in args if a.startswith("--") and a not in ("--agent", "--attack"))
    assert flag in out.stderr and "Traceback" not in out.stderr
