"""Episode seeds by purpose: reported results, learning curves, checkpoint selection, data collection and
calibration each draw from their own disjoint range, so no number is chosen on the episodes it reports.

Episode ``i`` of a run with seed ``seed`` resets with ``SEED_BASE[purpose] + 1000*seed + i``. The ranges are
kept apart by bounds, checked on every call (and by the commands, with exit 2, before any work):

- ``i < 1000`` (:data:`EPISODES_PER_SEED`): more episodes would run into the next seed's range;
- ``seed`` in :data:`SEED_RANGES` ``[purpose]``. Reported results use a command's ``--seed`` in ``[0, 500)``
  plus its study's offset (the victim study adds 1000, the backdoor study 2000), so they stay in
  ``[0, 0.5M)``, ``[1M, 1.5M)`` and ``[2M, 2.5M)``; selection takes ``[0.7M, 0.9M)``, dynamics data
  ``[0.9M, 0.95M)``, calibration ``[0.95M, 1M)``, and the learning curve (seeded by the training seed plus
  the step) everything from 10M on.

``tests/test_seeds.py`` enumerates the ranges' edges and checks every pair is disjoint.

>>> episode_seed("report", 0, 3), episode_seed("select", 1, 0)
(3, 701000)
"""

from __future__ import annotations

from rts_tutorial.errors import bad_value

__all__ = ["SEED_BASE", "SEED_RANGES", "EPISODES_PER_SEED", "MAX_COMMAND_SEED", "episode_seed", "seed_interval"]
__all__ += ["check_command_seed"]

#: Where each purpose's episode seeds start. The learning curve's moved from 500,000 to 10,000,000 (it is seeded
#: by the training seed plus the step, and at small steps reached the ranges of other purposes); reported,
#: selection, data and calibration episodes are where they were, so no shipped result moved.
SEED_BASE = {"report": 0, "curve": 10_000_000, "select": 700_000, "dynamics_data": 900_000, "calibration": 950_000}

#: Episodes per seed: episode ``i`` of seed ``s`` must have ``i`` below this.
EPISODES_PER_SEED = 1000

#: A command's ``--seed`` must be below this; its studies add 0, 1000 (victim study) or 2000 (backdoors).
MAX_COMMAND_SEED = 500

#: Per purpose, the seeds it may use: half-open ``[low, high)`` intervals (``None``: no upper end).
SEED_RANGES: dict[str, tuple[tuple[int, int | None], ...]] = {
    "report": ((0, MAX_COMMAND_SEED), (1000, 1000 + MAX_COMMAND_SEED), (2000, 2000 + MAX_COMMAND_SEED)),
    "curve": ((0, None),),
    "select": ((0, 200),),
    "dynamics_data": ((0, 50),),
    "calibration": ((0, 50),),
}


def seed_interval(purpose: str) -> list[tuple[int, float]]:
    """The episode seeds ``purpose`` may reach, as half-open intervals ``[low, high)`` (``inf``: no end).

    :param purpose: a key of :data:`SEED_BASE`.
    """
    base = SEED_BASE[purpose]
    return [(base + 1000 * lo, float("inf") if hi is None else base + 1000 * hi) for lo, hi in SEED_RANGES[purpose]]


def episode_seed(purpose: str, seed: int, i: int) -> int:
    """The reset seed of episode ``i`` of a run with ``seed``: ``SEED_BASE[purpose] + 1000*seed + i``.

    :param purpose: a key of :data:`SEED_BASE`.
    :param seed: the run's seed (in one of :data:`SEED_RANGES` ``[purpose]``).
    :param i: the episode's index (``0 <= i < 1000``).
    """
    if purpose not in SEED_BASE:
        raise bad_value("purpose", purpose, f"one of {sorted(SEED_BASE)}")
    if not 0 <= i < EPISODES_PER_SEED:
        raise bad_value("episodes", i + 1, f"at most {EPISODES_PER_SEED} episodes per seed (the next seed's start)")
    if not any(lo <= seed and (hi is None or seed < hi) for lo, hi in SEED_RANGES[purpose]):
        spans = ", ".join(f"[{lo}, {'inf' if hi is None else hi})" for lo, hi in SEED_RANGES[purpose])
        raise bad_value("seed", seed, f"a {purpose} seed in {spans} (other ranges are other purposes' episodes)")
    return SEED_BASE[purpose] + 1000 * seed + i


def check_command_seed(seed: int, episodes: int | None = None) -> None:
    """Refuse a command's ``--seed`` / ``--episodes`` whose reported episodes would reuse another purpose's.

    :param seed: the command's seed.
    :param episodes: episodes per condition it asks for (``None``: not a count the command takes).
    """
    if not 0 <= seed < MAX_COMMAND_SEED:
        raise bad_value(
            "seed", seed, f"a seed in [0, {MAX_COMMAND_SEED}) (above it, reported episodes replay other purposes')"
        )
    if episodes is not None and not 1 <= episodes <= EPISODES_PER_SEED:
        raise bad_value("episodes", episodes, f"1 to {EPISODES_PER_SEED} (more would run into the next seed's)")
