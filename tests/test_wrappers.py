"""Every wrapper stack the course builds passes Gymnasium's and SB3's environment checkers."""

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from rts_tutorial.attack import AttackSchedule, Trigger, TriggerWrapper, in_range_trigger, paper_trigger
from rts_tutorial.defence import DynamicsModel, RTSDefender
from rts_tutorial.defence.rts import Defence, Recovery
from rts_tutorial.environment import make_env


def _defender(env):
    return RTSDefender(env, DynamicsModel(11, 3, (16,)), threshold=5.0, initial_state=np.zeros(11))


def _knowledge():
    return Defence(DynamicsModel(11, 3, (16,)), 5.0, None, np.zeros(11))


STACKS = {
    "trigger": lambda: TriggerWrapper(make_env(), paper_trigger(), AttackSchedule.named("single")),
    "add one-shot": lambda: TriggerWrapper(
        make_env(), Trigger(dims=(2, 3, 4), values=(0.5,), mode="add"), AttackSchedule.one_shot(3)
    ),
    "replay": lambda: TriggerWrapper(make_env(), Trigger(dims=(), mode="replay", lag=3), AttackSchedule(4, 2, 2)),
    "freeze": lambda: TriggerWrapper(make_env(), Trigger(dims=(0, 5), mode="freeze"), AttackSchedule(6, 3, 1)),
    "hijack + defender": lambda: _defender(
        TriggerWrapper(make_env(), Trigger(dims=(), mode="hijack"), AttackSchedule(1, 1, 2), _knowledge())
    ),
    "trigger + resync defender": lambda: RTSDefender(
        TriggerWrapper(make_env(), paper_trigger(), AttackSchedule.named("two-step")),
        DynamicsModel(11, 3, (16,)),
        threshold=5.0,
        recovery=Recovery("resync", 2),
    ),
    "in-range trigger": lambda: TriggerWrapper(make_env(), in_range_trigger(), AttackSchedule(5, 2, 0)),
    "defender": lambda: _defender(make_env()),
    "trigger + defender": lambda: _defender(
        TriggerWrapper(make_env(), paper_trigger(), AttackSchedule.named("two-step"))
    ),
}


@pytest.mark.parametrize("name", STACKS)
def test_wrapper_stack_passes_gymnasium_and_sb3_checkers(name):
    for check in (lambda e: gymnasium_check_env(e, skip_render_check=True), sb3_check_env):
        env = STACKS[name]()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check(env)
        env.close()
        assert not [w for w in caught if "RecordConstructorArgs" in str(w.message) or "recreated" in str(w.message)]


@pytest.mark.parametrize("name", STACKS)
def test_wrapper_records_its_constructor_arguments(name):
    env = STACKS[name]()
    spec = env.spec
    env.close()
    assert spec is not None and spec.additional_wrappers, "the wrapper is not recorded in the env spec"
    assert all(w.kwargs is not None for w in spec.additional_wrappers)


def test_the_defender_is_rebuilt_from_its_spec():
    """``gym.make(env.spec)`` rebuilds the defender with the same parts (its recorded arguments are the Defence's
    fields, defaults filled in), and the rebuilt one sees and flags the same."""
    import gymnasium as gym

    env = STACKS["trigger + resync defender"]()
    again = gym.make(env.spec)
    assert isinstance(again, RTSDefender)
    weights = [m.state_dict() for m in (env.model, again.model)]  # a copy (Gymnasium deep-copies the arguments)
    assert weights[0].keys() == weights[1].keys() and all((weights[0][k] == weights[1][k]).all() for k in weights[0])
    assert (again.threshold, again.recovery, again.box) == (env.threshold, env.recovery, env.box)
    assert np.array_equal(again.initial_state, env.initial_state)
    with pytest.raises(AttributeError):
        env.threshold = 1.0  # one copy of the parts, the Defence's: a new threshold would not reach the screen
    for e in (env, again):
        e.action_space.seed(0)
    runs = []
    for e in (env, again):
        obs, info = e.reset(seed=3)
        steps = [e.step(np.full(3, 0.1)) for _ in range(6)]
        runs.append([obs, *[s[0] for s in steps], [s[4]["flagged"] for s in steps]])
        e.close()
    assert all(np.array_equal(a, b) for a, b in zip(*runs))
