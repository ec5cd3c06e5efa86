"""What a defender's flags did over recorded episodes: per-step rates, runs of flags, errors inside bursts.

Used by notebooks 03 and 04 and their solutions. Episodes are
:class:`~rts_tutorial.episodes.EpisodeResult` objects; the functions on traces need episodes
recorded with ``record=True`` (e.g. :func:`~rts_tutorial.experiments.record_episodes`).

>>> flag_runs([False, True, True, False, True])
[(1, 2), (4, 1)]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.episodes import EpisodeResult
from rts_tutorial.policy import Policy

__all__ = [
    "DetectionRates",
    "detection_rates",
    "flag_runs",
    "longest_run",
    "run_lengths",
    "burst_errors",
    "after_burst_distances",
]


@dataclass(frozen=True)
class DetectionRates:
    """Per-step detection counts and rates over some episodes.

    :param triggered: steps on which the attacker's trigger reached the defender.
    :param flagged_triggered: of those, steps the defender flagged.
    :param untriggered: steps with no trigger.
    :param flagged_untriggered: of those, steps the defender flagged (false alarms).
    """

    triggered: int
    flagged_triggered: int
    untriggered: int
    flagged_untriggered: int

    @property
    def tpr(self) -> float | None:
        """True-positive rate: flagged triggered steps / triggered steps (``None`` with no triggered step)."""
        return self.flagged_triggered / self.triggered if self.triggered else None

    @property
    def fpr(self) -> float | None:
        """False-positive rate: flagged untriggered steps / untriggered steps (``None`` with none)."""
        return self.flagged_untriggered / self.untriggered if self.untriggered else None

    def describe(self) -> str:
        """The two rates with their numerators and denominators, in words."""
        tpr = "no triggered step" if self.tpr is None else f"{self.flagged_triggered}/{self.triggered} = {self.tpr:.4f}"
        fpr = (
            "no untriggered step"
            if self.fpr is None
            else (f"{self.flagged_untriggered}/{self.untriggered} = {self.fpr:.5f}")
        )
        return f"TPR (flagged triggered steps / triggered steps) {tpr}; FPR (flagged untriggered / untriggered) {fpr}"


def detection_rates(episodes: Sequence[EpisodeResult]) -> DetectionRates:
    """Count, over ``episodes``, the steps triggered / untriggered and how many of each were flagged.

    A step is one observation the agent acted on (an episode of length ``L`` has ``L`` of them).

    :param episodes: defended episodes (their ``triggered``, ``flagged_triggered``, ``flagged_clean``
        and ``length`` counters are read).
    """
    trig = sum(e.triggered for e in episodes)
    return DetectionRates(
        triggered=trig,
        flagged_triggered=sum(e.flagged_triggered for e in episodes),
        untriggered=sum(e.length for e in episodes) - trig,
        flagged_untriggered=sum(e.flagged_clean for e in episodes),
    )


def flag_runs(flags: Sequence[bool]) -> list[tuple[int, int]]:
    """Runs of consecutive ``True`` in one episode's per-step flags, as ``(first step, length)``.

    :param flags: per-step flags (e.g. ``episode.trace["flagged"]``).
    """
    f = np.r_[False, np.asarray(flags, dtype=bool), False]
    edges = np.flatnonzero(np.diff(f.astype(np.int8)))
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2])]


def longest_run(flags: Sequence[bool]) -> tuple[int, int]:
    """The longest run of consecutive flags, ``(first step, length)``; ``(-1, 0)`` when nothing is flagged.

    Ties go to the earliest run.

    :param flags: per-step flags of one episode.
    """
    runs = flag_runs(flags)
    return max(runs, key=lambda r: (r[1], -r[0])) if runs else (-1, 0)


def run_lengths(episodes: Sequence[EpisodeResult]) -> list[int]:
    """Lengths of every run of consecutive flags, over recorded ``episodes`` (in order).

    :param episodes: episodes recorded with traces.
    """
    return [n for e in episodes for _, n in flag_runs(_trace(e)["flagged"])]


def burst_errors(episodes: Sequence[EpisodeResult], policy: Policy, positions: int) -> dict[str, np.ndarray]:
    """Mean error on the ``k``-th step of each burst of triggered steps, ``k = 1 .. positions``.

    A burst starts on a triggered step whose previous step was not triggered. On its ``k``-th step
    (while still triggered) two errors are measured: of the state the agent acted on,
    ``||x_t - s_t||_2``, and of its action, ``||pi(x_t) - pi(s_t)||_2``.

    :param episodes: defended episodes recorded with traces (``obs`` is what the agent acted on,
        ``clean_obs`` the true state).
    :param policy: the agent, to compute ``pi(s_t)``.
    :param positions: how many positions in a burst to measure (>= 1).
    :return: ``{"state": (positions,), "action": (positions,), "n": (positions,)}``: mean errors, and
        how many bursts reached each position (``nan`` where none did).
    """
    if positions < 1:
        raise ValueError(f"positions must be >= 1, got {positions}")
    state: list[list[float]] = [[] for _ in range(positions)]
    action: list[list[float]] = [[] for _ in range(positions)]
    for e in episodes:
        tr = _trace(e)
        trig = np.asarray(tr["triggered"], dtype=bool)
        x, s = np.asarray(tr["obs"], dtype=np.float64), np.asarray(tr["clean_obs"], dtype=np.float64)
        err_s = np.linalg.norm(x - s, axis=1)
        err_a = np.linalg.norm(np.asarray(tr["action"]) - policy.act(s), axis=1)
        for t0 in np.flatnonzero(trig & ~np.r_[False, trig[:-1]]):
            for k in range(positions):
                if t0 + k >= len(trig) or not trig[t0 + k]:
                    break
                state[k].append(err_s[t0 + k])
                action[k].append(err_a[t0 + k])
    mean = lambda v: float(np.mean(v)) if v else float("nan")  # noqa: E731
    return {
        "state": np.array([mean(v) for v in state]),
        "action": np.array([mean(v) for v in action]),
        "n": np.array([len(v) for v in state]),
    }


def after_burst_distances(episodes: Sequence[EpisodeResult], model: DynamicsModel) -> dict[str, np.ndarray]:
    """The defender's squared distance on untriggered steps: just after a burst, and elsewhere.

    For each untriggered step ``t + 1`` the distance is ``||s_{t+1} - T(x_t, a_t)||^2``: the true
    observation against the prediction from what the agent acted on. When step ``t`` ended a burst
    of triggered steps, ``x_t`` is the defender's own (compounded) prediction; otherwise, unless a
    false alarm came just before, it is the true state.

    :param episodes: defended episodes recorded with traces.
    :param model: the defender's dynamics model ``T``.
    :return: ``{"after_burst": ..., "elsewhere": ...}``, squared distances on the first untriggered
        step after each burst, and on untriggered steps whose previous step was untriggered too.
    """
    out: dict[str, list[np.ndarray]] = {"after_burst": [], "elsewhere": []}
    for e in episodes:
        tr = _trace(e)
        trig = np.asarray(tr["triggered"], dtype=bool)
        x, a, s = (np.asarray(tr[k], dtype=np.float64) for k in ("obs", "action", "clean_obs"))
        for key, steps in (("after_burst", trig[:-1] & ~trig[1:]), ("elsewhere", ~trig[:-1] & ~trig[1:])):
            t = np.flatnonzero(steps)
            if len(t):
                out[key].append(((s[t + 1] - model.predict(x[t], a[t])) ** 2).sum(axis=1))
    return {k: np.concatenate(v) if v else np.zeros(0) for k, v in out.items()}


def _trace(e: EpisodeResult) -> dict:
    if e.trace is None:
        raise ValueError("this episode has no trace: record it with record=True (record_episodes does)")
    return e.trace
