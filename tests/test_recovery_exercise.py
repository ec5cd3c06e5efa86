"""Deep dive 10's checker (rts_tutorial.course.recovery_exercise) passes the rules that end the lock-out safely and
names the mistake of each wrong one."""

import sys
from pathlib import Path

import numpy as np
import pytest

from rts_tutorial.course.recovery_exercise import check_recovery_rule, try_check
from rts_tutorial.defence.rts import Decision, Recovery, Screen

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from build_assignments import SOLUTIONS, definition  # noqa: E402


def _solution() -> type[Screen]:
    """The bounded open loop of deep dive 10's solutions, read from the solutions notebook's source."""
    scope = {"np": np, "Screen": Screen}
    exec(definition(SOLUTIONS / "10_solutions.py", "BoundedOpenLoop"), scope)
    return scope["BoundedOpenLoop"]


Bounded = _solution()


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
