"""Attackers at test time: the edits a :class:`~rts_tutorial.attack.Trigger` describes, run through an episode.

An :class:`Attack` sits between the sensor and the defender. It sees the true observation ``s_t``
and the action the agent took last, and on its schedule's steps returns an edited observation
``o_t``; on the other steps ``o_t = s_t``. It works on a batch of rows (one per episode, all at the
same step), so the same object serves the Gymnasium wrapper (one row) and the lockstep runner.
What each attacker must know:

==========  =====================================================================================
overwrite   nothing about the agent or the defender: writes fixed values (the paper's trigger).
add         the observation layout; to stay under the threshold, its value ``h`` (threshold-aware).
replay      nothing: shows the true observation from ``lag`` steps earlier (a recorded stream).
freeze      nothing: the sensor sticks at its last value before the burst.
hijack      everything (white box): the defender's model ``T``, threshold, range box and recovery
            rule, and the agent's actions. It runs its own copy of the defender on what it
            delivers and writes that copy's prediction ``p_t`` (plus an optional nudge under the
            threshold), so its observations are never flagged, under any recovery rule.
==========  =====================================================================================

>>> import numpy as np
>>> from rts_tutorial.attack import AttackSchedule, Trigger
>>> atk = make_attack(Trigger(dims=(0,), mode="replay", lag=2), AttackSchedule.one_shot(3))
>>> [float(atk.observe(t, np.array([[float(t)]]), None)[0][0, 0]) for t in range(5)]
[0.0, 1.0, 2.0, 1.0, 4.0]
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from rts_tutorial.attack.schedule import AttackSchedule
from rts_tutorial.attack.triggers import Trigger
from rts_tutorial.errors import bad_value

if TYPE_CHECKING:  # the defence imports the attack side; the attacker's knowledge is a Defence
    from rts_tutorial.defence.rts import Defence

__all__ = ["Attack", "TriggerAttack", "ReplayAttack", "FreezeAttack", "HijackAttack", "make_attack"]


class Attack:
    """An attacker on the observation channel, for ``n`` rows stepped together.

    Call :meth:`observe` once per step, ``t = 0, 1, 2, ...``; ``t = 0`` starts a new episode.

    :param trigger: what it writes.
    :param schedule: on which steps.
    """

    def __init__(self, trigger: Trigger, schedule: AttackSchedule) -> None:
        self.trigger, self.schedule = trigger, schedule

    def observe(
        self, t: int, obs: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None = None
    ) -> tuple[np.ndarray, bool]:
        """What arrives at the defender at step ``t``, and whether it is an attacked step.

        :param t: the step (0: the observation ``reset`` returned; starts a new episode).
        :param obs: the true observations ``(n, obs_dim)``.
        :param actions: the actions taken on step ``t - 1`` ``(n, act_dim)`` (``None`` at ``t = 0``).
        :param alive: rows whose episode is still running (``None``: all); others may be left as they are.
        """
        obs = np.asarray(obs, dtype=np.float64)
        self.trigger.check_obs_dim(obs.shape[-1])
        if t == 0:
            self._start(obs)
        triggered = self.schedule.is_triggered(t)
        seen = self._edit(t, obs, actions, alive) if triggered else obs.copy()
        self._remember(t, obs, seen, actions, alive)
        return seen, triggered

    def _start(self, obs: np.ndarray) -> None:
        """Forget the previous episode (subclasses with state)."""

    def _edit(self, t: int, obs: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None) -> np.ndarray:
        raise NotImplementedError

    def _remember(
        self, t: int, obs: np.ndarray, seen: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None
    ) -> None:
        """Keep what later steps need (subclasses with state)."""


class TriggerAttack(Attack):
    """``overwrite`` / ``add``: the trigger applied to the current observation (needs no history)."""

    def _edit(self, t: int, obs: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None) -> np.ndarray:
        return self.trigger.apply(obs)


def _dims(trigger: Trigger, obs_dim: int) -> list[int]:
    """The trigger's dimensions, or every dimension when it names none."""
    return list(trigger.dims) if trigger.dims else list(range(obs_dim))


class ReplayAttack(Attack):
    """``replay``: the true values of ``trigger.lag`` steps earlier (the first observation before that)."""

    def _start(self, obs: np.ndarray) -> None:
        # the last `lag` true observations: history[0] is step max(0, t - lag) when step t is edited
        self._history: deque[np.ndarray] = deque(maxlen=self.trigger.lag)

    def _edit(self, t: int, obs: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None) -> np.ndarray:
        seen, idx = obs.copy(), _dims(self.trigger, obs.shape[-1])
        if self._history:  # at t = 0 there is nothing earlier: the observation is its own replay
            seen[..., idx] = self._history[0][..., idx]
        return seen

    def _remember(
        self, t: int, obs: np.ndarray, seen: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None
    ) -> None:
        self._history.append(obs.copy())


class FreezeAttack(Attack):
    """``freeze``: during a burst the sensor repeats its last true value from before the burst."""

    def _start(self, obs: np.ndarray) -> None:
        self._last: np.ndarray = obs.copy()
        self._held: np.ndarray | None = None

    def _edit(self, t: int, obs: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None) -> np.ndarray:
        if self._held is None:  # the burst starts: hold the step before it (at t = 0, the first observation)
            self._held = self._last.copy()
        seen, idx = obs.copy(), _dims(self.trigger, obs.shape[-1])
        seen[..., idx] = self._held[..., idx]
        return seen

    def _remember(
        self, t: int, obs: np.ndarray, seen: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None
    ) -> None:
        if not self.schedule.is_triggered(t):
            self._held = None
        self._last = obs.copy()


class HijackAttack(Attack):
    """``hijack``: on its steps, the defender's own prediction ``p_t`` (plus the trigger's nudge).

    White box: the attacker holds a copy of the defender (``knowledge``) and feeds it exactly what
    the real one receives, with the agent's actions, so it knows ``x_{t-1}`` and hence ``p_t``. A
    fake observation at distance ``||nudge||^2 < h`` from ``p_t`` is never flagged, so from the
    first hijacked step the agent acts on the model's open-loop rollout (nudged), not on the
    world, and no recovery rule that trusts ``T`` can notice.

    :param trigger: mode ``hijack``; its ``dims`` / ``values`` are the nudge (empty: none).
    :param schedule: on which steps.
    :param knowledge: the defender the attacker knows.
    """

    def __init__(self, trigger: Trigger, schedule: AttackSchedule, knowledge: "Defence") -> None:
        super().__init__(trigger, schedule)
        self.knowledge = knowledge

    def _start(self, obs: np.ndarray) -> None:
        self._screen = self.knowledge.screen()
        self._prediction: np.ndarray | None = None

    def _edit(self, t: int, obs: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None) -> np.ndarray:
        if actions is None:  # step 0: no prediction yet; the clean data's mean initial state passes as well
            return obs.copy()
        self._prediction = self._screen.predict(np.asarray(actions, dtype=np.float64))
        fake = self._prediction.copy()
        if self.trigger.values:
            fake[..., list(self.trigger.dims)] += np.asarray(self.trigger.values)
        keep = np.ones(len(obs), dtype=bool) if alive is None else np.asarray(alive, dtype=bool)
        return np.where(keep[:, None], fake, obs)

    def _remember(
        self, t: int, obs: np.ndarray, seen: np.ndarray, actions: np.ndarray | None, alive: np.ndarray | None
    ) -> None:
        if t == 0:
            self._screen.start(seen)
        else:
            prediction = self._prediction if self.schedule.is_triggered(t) else None
            self._screen.step(seen, np.asarray(actions, dtype=np.float64), prediction)
            if alive is not None:  # ended rows hold what they last saw, as in the real defender
                self._screen.x = np.where(np.asarray(alive, dtype=bool)[:, None], self._screen.x, obs)
        self._prediction = None


def make_attack(trigger: Trigger, schedule: AttackSchedule, knowledge: "Defence | None" = None) -> Attack:
    """The attacker a trigger describes, on a schedule.

    :param trigger: what it writes (its ``mode`` picks the attacker class).
    :param schedule: when it fires.
    :param knowledge: the defender a ``hijack`` attacker knows (required for that mode, unused otherwise).
    """
    if not isinstance(schedule, AttackSchedule):
        raise bad_value("schedule", schedule, "an AttackSchedule")
    if trigger.mode == "hijack":
        if knowledge is None:
            raise bad_value("knowledge", None, "the defender a hijack attacker simulates (it writes its predictions)")
        return HijackAttack(trigger, schedule, knowledge)
    return {"overwrite": TriggerAttack, "add": TriggerAttack, "replay": ReplayAttack, "freeze": FreezeAttack}[
        trigger.mode
    ](trigger, schedule)
