"""Deep dive 10's checker (rts_tutorial.course.recovery_exercise) passes the rules that end the lock-out safely and
names the mistake of each wrong one."""

import numpy as np
import pytest

from rts_tutorial.course.recovery_exercise import check_recovery_rule, try_check
from rts_tutorial.defence.rts import Decision, Recovery, Screen


class Bounded(Screen):
    """The bounded open loop of the solutions: after 3 consecutive flags, accept the next plausible observation."""

    limit = 3

    def start(self, seen):
        self.flag_run = np.zeros(len(seen), dtype=np.int64)
        return super().start(seen)

    def step(self, seen, actions, prediction=None):
        d = super().step(seen, actions, prediction)
        accept = d.flagged & self.plausible(seen) & (self.flag_run >= self.limit)
        d.acted = np.where(accept[:, None], seen, d.acted)
        d.flagged, d.resynced = d.flagged & ~accept, d.resynced | accept
        self.flag_run = np.where(d.flagged, self.flag_run + 1, 0)
        self.x = d.acted
        return d


class AcceptsEverything(Bounded):
    def step(self, seen, actions, prediction=None):
        d = Screen.step(self, seen, actions, prediction)
        d.acted = seen.copy()
        self.x = d.acted
        return d


class NoSuperStart(Bounded):
    def start(self, seen):
        self.flag_run, self.x = np.zeros(len(seen), dtype=np.int64), seen.copy()
        return Decision(seen, np.zeros(len(seen), bool), None, np.zeros(len(seen), bool))


class ForgetsX(Bounded):
    def step(self, seen, actions, prediction=None):
        d = super().step(seen, actions, prediction)
        self.x = seen.copy()
        return d


class Unfilled(Screen):
    def step(self, seen, actions, prediction=None):
        raise NotImplementedError


@pytest.mark.parametrize("rule, recovery", [(Bounded, None), (Screen, Recovery("resync"))], ids=["bounded", "resync"])
def test_rules_that_end_the_lock_out_safely_pass(rule, recovery):
    result = check_recovery_rule(rule, recovery)
    assert result.passed, result.message


@pytest.mark.parametrize(
    "rule, says",
    [
        (Screen, "never ends the lock-out"),
        (AcceptsEverything, "plausible() rejects"),
        (NoSuperStart, "super().start"),
        (ForgetsX, "self.x"),
        (int, "not a Screen subclass"),
    ],
    ids=["paper-rule", "accepts-everything", "no-super-start", "forgets-x", "not-a-screen"],
)
def test_each_wrong_rule_is_told_its_mistake(rule, says):
    result = check_recovery_rule(rule)
    assert not result.passed and says in result.message, result.message


def test_an_unfilled_skeleton_prints_what_to_do(capsys):
    assert try_check(Unfilled) is False
    assert "not implemented yet" in capsys.readouterr().out
