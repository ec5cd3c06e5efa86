"""Attack schedules: *when* the trigger fires within an episode.

>>> AttackSchedule(period=20, burst=2, offset=20).triggered_steps(45)
[20, 21, 40, 41]
>>> AttackSchedule.named("two-step").burst
2
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from rts_tutorial import paper
from rts_tutorial.errors import bad_value

__all__ = ["AttackName", "ATTACKS", "AttackSchedule"]

#: The paper's test-time attacks (``none``: a clean episode). Not to be confused with the
#: *single-objective* dynamics model (:data:`rts_tutorial.config.Objective`).
AttackName = Literal["none", "single", "two-step"]
ATTACKS: tuple[str, ...] = ("single", "two-step")
_BURST = {"single": 1, "two-step": 2}


@dataclass(frozen=True)
class AttackSchedule:
    """When the trigger fires within an episode.

    Step ``t`` (the index of the observation, ``t = 0`` is the one ``reset`` returns) is triggered
    when ``t >= offset``, ``(t - offset) % period < burst`` and, with ``repeats``, the burst's number
    ``(t - offset) // period`` is below ``repeats``.

    :param period: steps between the starts of two bursts (the paper: 20).
    :param burst: consecutive triggered steps per period (1 = single-step, 2 = two-step).
    :param offset: the first triggered step (default 20: the agent gets one clean period first,
        so the defender has a prediction to fall back on).
    :param repeats: how many bursts (``None``: until the episode ends; ``1``: a one-shot attack).
    """

    period: int = paper.ATTACK_PERIOD
    burst: int = 1
    offset: int = 20
    repeats: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.period, (int, np.integer)) or self.period <= 0:
            raise bad_value("period", self.period, "an integer > 0")
        if not isinstance(self.burst, (int, np.integer)) or self.burst < 1:
            raise bad_value("burst", self.burst, "an integer >= 1")
        if self.burst > self.period:
            raise bad_value("burst", self.burst, f"at most period={self.period}")
        if not isinstance(self.offset, (int, np.integer)) or self.offset < 0:
            raise bad_value("offset", self.offset, "an integer >= 0")
        if self.repeats is not None and (
            isinstance(self.repeats, bool) or not isinstance(self.repeats, (int, np.integer)) or self.repeats < 1
        ):
            raise bad_value("repeats", self.repeats, "an integer >= 1, or None (until the episode ends)")

    def check_fires_within(self, horizon: int) -> None:
        """Refuse a schedule whose first triggered step lies past an episode of ``horizon`` steps: it would report
        a clean run as an attacked one.

        :param horizon: the episode's length (its time limit).

        >>> AttackSchedule(offset=999).check_fires_within(1000)
        >>> AttackSchedule(offset=1000).check_fires_within(1000)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rts_tutorial.errors.RTSInputError: offset=1000 is invalid: expected a first triggered step below ...
        """
        if self.offset >= horizon:
            raise bad_value(
                "offset",
                self.offset,
                f"a first triggered step below the episode's length ({horizon} steps), or the attack never fires",
            )

    def is_triggered(self, t: int) -> bool:
        """Whether the observation at step ``t`` of the episode carries the trigger.

        :param t: the step index (0 = the observation ``reset`` returns).
        """
        if t < self.offset or (t - self.offset) % self.period >= self.burst:
            return False
        return self.repeats is None or (t - self.offset) // self.period < self.repeats

    @classmethod
    def one_shot(cls, step: int, burst: int = 1) -> "AttackSchedule":
        """A single burst of ``burst`` steps starting at ``step``.

        :param step: the first (and, with ``burst=1``, only) triggered step.
        :param burst: consecutive triggered steps.

        >>> AttackSchedule.one_shot(20).triggered_steps(100)
        [20]
        """
        return cls(period=max(burst, 1), burst=burst, offset=step, repeats=1)

    def triggered_steps(self, horizon: int) -> list[int]:
        """All triggered steps in ``[0, horizon)``.

        :param horizon: one past the last step considered.
        """
        return [t for t in range(horizon) if self.is_triggered(t)]

    @classmethod
    def named(cls, attack: str, burst: int | None = None, period: int = paper.ATTACK_PERIOD) -> "AttackSchedule | None":
        """The schedule of a named attack: ``none`` -> ``None``, ``single`` -> burst 1, ``two-step`` -> burst 2.

        :param attack: ``"none"``, ``"single"`` or ``"two-step"``.
        :param burst: overrides the attack's burst length.
        :param period: steps between the starts of two bursts.
        """
        if attack == "none":
            return None
        if attack not in _BURST:
            raise bad_value("attack", attack, "one of 'none', 'single', 'two-step'")
        return cls(period=period, burst=_BURST[attack] if burst is None else burst)
