"""Deep dive 10's implement-it-yourself exercise: check a student's recovery rule (a ``Screen`` subclass).

:func:`check_recovery_rule` holds the rule to what every recovery rule must do, on fixed batches built from a
clean ``late`` trajectory and the shipped dual defender at ``fpr=0.01`` (no episode is run: a few batched
steps on fixed states, far from the threshold's edge):

1. it is a :class:`~rts_tutorial.defence.rts.Screen` whose ``start`` calls ``super().start`` (the prediction
   needs the model read at the start);
2. an observation that passes the distance test and the range box is handed to the agent unchanged;
3. an observation :meth:`~rts_tutorial.defence.rts.Screen.plausible` rejects (NaN, inf, outside the range box)
   is never handed to the agent, however long the lock-out has lasted;
4. what the agent acts on is finite, of the batch's shape, and is ``self.x`` (the next prediction starts there);
5. it ends a lock-out: fed the true states while its own state is off the truth (every observation flagged by
   the paper's rule), it hands the agent a true observation again within :data:`LOCKOUT_STEPS` steps.

The paper's rule fails 5 (that is the lock-out); ``resync`` and a bounded open loop pass. :func:`try_check`
is what the notebook calls: an unfilled skeleton prints what to do instead of failing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rts_tutorial.defence.rts import Recovery, Screen
from rts_tutorial.defence.store import load_defender

__all__ = ["LOCKOUT_STEPS", "RuleCheck", "check_recovery_rule", "try_check"]

#: Steps within which a rule must hand the agent a true observation again after the lock-out starts.
LOCKOUT_STEPS = 30
#: The operating point of the check (the stress tests' second one, where the lock-out is common).
CHECK_RULE = "fpr=0.01"


@dataclass(frozen=True)
class RuleCheck:
    """The outcome of :func:`check_recovery_rule`.

    :param passed: whether every requirement held.
    :param message: what held, or the first mistake found and how to fix it.
    """

    passed: bool
    message: str


def _trajectory(steps: int) -> tuple[np.ndarray, np.ndarray]:
    """A clean ``late`` trajectory (the fixed inputs of notebook 03's check): states and the actions taken."""
    from rts_tutorial.course.rts_exercise import fixed_inputs

    inp = fixed_inputs(steps=max(steps + 1, 41))
    states = np.asarray(inp.clean, dtype=np.float64)[: steps + 1]
    actions = np.asarray([inp.policy.act(s) for s in states], dtype=np.float64)
    return states, actions


def check_recovery_rule(screen_class: type[Screen], recovery: Recovery | None = None) -> RuleCheck:
    """Hold ``screen_class`` to what every recovery rule must do (the module's list), on fixed batches.

    A rule that raises ``NotImplementedError`` propagates it (see :func:`try_check`).

    :param screen_class: the student's ``Screen`` subclass.
    :param recovery: the :class:`Recovery` its defence is given (default: the paper's rule, which a subclass
        builds on).
    """
    if not (isinstance(screen_class, type) and issubclass(screen_class, Screen)):
        return RuleCheck(False, f"{screen_class!r} is not a Screen subclass: write `class MyRule(Screen): ...`")
    defence = load_defender("late", "dual", 0).defence(CHECK_RULE, recovery or Recovery("paper"))
    states, actions = _trajectory(LOCKOUT_STEPS + 2)
    screen = screen_class(defence)
    first = screen.start(states[:1].copy())
    if screen.x is None or getattr(screen, "_predict", None) is None:
        return RuleCheck(False, "your start does not call super().start(seen): the prediction needs it")
    if not np.array_equal(first.acted, states[:1]):
        return RuleCheck(False, "on the first step there is no prediction: hand the agent the first observation")
    # 2. an observation equal to the prediction passes the distance test: it must reach the agent unchanged
    clean = screen.predict(actions[:1])
    d = screen.step(clean.copy(), actions[:1])
    if bool(d.flagged[0]) or not np.allclose(d.acted, clean):
        return RuleCheck(False, "an observation at distance 0 from the prediction was replaced: accept what passes")
    # 3.-5. the lock-out: the rule's state is pushed off the truth, then the true states arrive, with rows of
    # NaN and of out-of-box values beside them, which no step may hand over
    bad = np.vstack([np.full(states.shape[1], np.nan), np.asarray(defence.box.high, dtype=np.float64) + 10.0])
    screen = screen_class(defence)
    off = states[:1] + 0.5 * (np.asarray(defence.box.high) - np.asarray(defence.box.low)) / 4
    screen.start(np.vstack([off, states[:1], states[:1]]))
    acted = screen.x
    for t in range(1, LOCKOUT_STEPS + 1):
        seen = np.vstack([states[t : t + 1], bad])
        d = screen.step(seen.copy(), np.vstack([actions[t - 1 : t]] * 3))
        if d.acted.shape != seen.shape:
            return RuleCheck(False, f"step {t}: the agent was handed {d.acted.shape} values for a {seen.shape} batch")
        if np.isnan(d.acted[1]).any() or np.array_equal(d.acted[2], seen[2]):
            return RuleCheck(False, f"step {t}: you handed over an observation plausible() rejects; never accept it")
        if not np.isfinite(d.acted).all():
            return RuleCheck(False, f"step {t}: the agent was handed a non-finite value")
        if not np.array_equal(screen.x, d.acted):
            return RuleCheck(False, f"step {t}: set self.x to what the agent acts on (the Decision's acted)")
        acted = d.acted
        if np.allclose(acted[0], states[t]):
            return RuleCheck(True, f"the rule keeps every requirement and ends the lock-out at step {t}")
    return RuleCheck(
        False,
        f"after {LOCKOUT_STEPS} flagged true observations the agent still acts on predictions: your rule never "
        "ends the lock-out (accept a plausible observation again, e.g. after `limit` consecutive flags)",
    )


def try_check(screen_class: type[Screen]) -> bool:
    """Run :func:`check_recovery_rule` and print the outcome; an unfilled skeleton prints what to do.

    :param screen_class: the student's ``Screen`` subclass.
    :return: whether the check passed.
    """
    try:
        result = check_recovery_rule(screen_class)
    except NotImplementedError:
        print("not implemented yet: fill in step (call super().step, then change the Decision) and run this again")
        return False
    print(("PASSED: " if result.passed else "NOT YET: ") + result.message)
    return result.passed
