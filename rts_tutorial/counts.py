"""What every defended episode counts: :class:`StepCounts`, the counters an episode and a pool share.

An episode's result (:class:`~rts_tutorial.episodes.EpisodeResult`, whose ``count_step`` is the one place a
step is counted, by both runners) and a pool of episodes (:class:`~rts_tutorial.experiments.pooling.Pool`,
their sums) hold the same counters under the same names.

>>> StepCounts(triggered=2, flagged_triggered=1).flagged_triggered
1
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["StepCounts"]


@dataclass
class StepCounts:
    """Step counters and the scores they come with.

    :param triggered: attacked steps (the attacker edited the observation).
    :param flagged: steps the distance test flagged.
    :param resynced: steps the ``resync`` rule accepted although flagged.
    :param flagged_triggered: attacked steps flagged.
    :param flagged_clean: steps flagged that were not attacked.
    :param target_distances: per attacked step, the action's distance to the backdoor's target action.
    :param distances_triggered: the defender's distance scores on attacked steps.
    :param distances_untriggered: its scores on the other steps.
    """

    triggered: int = 0
    flagged: int = 0
    resynced: int = 0
    flagged_triggered: int = 0
    flagged_clean: int = 0
    target_distances: list[float] = field(default_factory=list)
    distances_triggered: list[float] = field(default_factory=list)
    distances_untriggered: list[float] = field(default_factory=list)
