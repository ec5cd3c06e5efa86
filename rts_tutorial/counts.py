"""What every defended episode counts, step by step: :class:`StepCounts`, one accounting for every runner.

An episode's result (:class:`~rts_tutorial.episodes.EpisodeResult`) and a pool of episodes
(:class:`~rts_tutorial.experiments.pooling.Pool`) both hold these counters; :meth:`StepCounts.count_step`
is the one place a step is counted (the one-episode runner and the lockstep runner both call it).

>>> c = StepCounts()
>>> c.count_step(True, True, False, np.zeros(3), np.ones(3), 4.0)
>>> c.triggered, c.flagged_triggered, c.distances_triggered
(1, 1, [4.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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

    def count_step(
        self,
        triggered: bool,
        flagged: bool,
        resynced: bool,
        action: np.ndarray,
        target: np.ndarray | None,
        distance: float | None,
    ) -> None:
        """Add one step to the counters.

        :param triggered: the attacker edited this step's observation.
        :param flagged: the defender replaced it.
        :param resynced: the ``resync`` rule accepted it although the distance test flagged it.
        :param action: the action the agent took on it.
        :param target: the backdoor's target action (``None``: no target distance is kept).
        :param distance: the defender's squared distance to its prediction (``None``: no prediction yet).
        """
        self.triggered += triggered
        self.flagged += flagged
        self.resynced += resynced
        self.flagged_triggered += flagged and triggered
        self.flagged_clean += flagged and not triggered
        if triggered and target is not None:
            self.target_distances.append(float(np.linalg.norm(action - target)))
        if distance is not None:
            (self.distances_triggered if triggered else self.distances_untriggered).append(float(distance))
