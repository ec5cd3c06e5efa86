"""Episode seeds by purpose: reported results, learning curves, checkpoint selection, data collection and
calibration each draw from their own disjoint range, so no number is chosen on the episodes it reports.

>>> episode_seed("report", 0, 3), episode_seed("select", 1, 0)
(3, 701000)
"""

from __future__ import annotations

from rts_tutorial.errors import bad_value

__all__ = ["SEED_BASE", "episode_seed"]

#: Episode seeds by purpose: reported results use ``report + seed*1000 + i``; the learning curve
#: during training and checkpoint selection use their own disjoint ranges.
SEED_BASE = {"report": 0, "curve": 500_000, "select": 700_000, "dynamics_data": 900_000, "calibration": 950_000}


def episode_seed(purpose: str, seed: int, i: int) -> int:
    """The reset seed of episode ``i`` of a run with ``seed``: ``SEED_BASE[purpose] + 1000*seed + i``.

    :param purpose: a key of :data:`SEED_BASE`.
    :param seed: the run's seed.
    :param i: the episode's index.
    """
    if purpose not in SEED_BASE:
        raise bad_value("purpose", purpose, f"one of {sorted(SEED_BASE)}")
    return SEED_BASE[purpose] + 1000 * seed + i
