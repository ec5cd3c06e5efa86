"""The lockstep runner's simulator step (:mod:`rts_tutorial.simulation`) is Gymnasium's, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rts_tutorial.simulation import HopperStep, stepper


def _compare(kwargs: dict, actions: np.ndarray, seed: int) -> int:
    """Step two copies of Hopper, one through Gymnasium's ``step`` and one through :func:`stepper`, with
    the same actions; assert every observation, reward and termination is identical; return how many
    episodes ended."""
    ref, lean = gym.make("Hopper-v5", **kwargs).unwrapped, gym.make("Hopper-v5", **kwargs).unwrapped
    step = stepper(lean)
    ended, episode = 0, 0
    ref.reset(seed=seed)
    lean.reset(seed=seed)
    for action in actions:
        obs, reward, terminated, _, _ = ref.step(action)
        obs2, reward2, terminated2 = step(action)
        assert obs.tobytes() == obs2.tobytes()
        assert float(reward) == reward2 and np.float64(reward).tobytes() == np.float64(reward2).tobytes()
        assert bool(terminated) == bool(terminated2)
        assert ref.data.qpos.tobytes() == lean.data.qpos.tobytes()
        if terminated:
            ended, episode = ended + 1, episode + 1
            ref.reset(seed=seed + episode)
            lean.reset(seed=seed + episode)
    return ended


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"exclude_current_positions_from_observation": False}, {"healthy_state_range": (-1.0, 1.0)}],
    ids=["default", "with-x", "narrow-state-range"],
)
def test_hopper_step_is_gymnasiums(kwargs: dict) -> None:
    rng = np.random.default_rng(0)
    actions = np.concatenate([rng.uniform(-1, 1, (1500, 3)), 0.2 * rng.standard_normal((1500, 3))])
    assert _compare(kwargs, actions, seed=3) >= 5  # falls, terminations and resets are covered


def test_hopper_step_healthy_ranges_as_arrays() -> None:
    """Ranges given as arrays take numpy's comparisons, with the same answers."""
    rng = np.random.default_rng(1)
    kwargs = {"healthy_state_range": np.array([-2.0, 2.0])}
    assert _compare(kwargs, rng.uniform(-1, 1, (800, 3)), seed=5) >= 1


def test_stepper_falls_back_to_the_environments_own_step() -> None:
    """Another task steps through its own ``step`` (no lean path for it)."""
    env = gym.make("Walker2d-v5")
    env.reset(seed=0)
    obs, reward, terminated = stepper(env)(np.zeros(6))
    assert obs.shape == (17,) and isinstance(reward, float) and terminated in (True, False)
    assert isinstance(stepper(gym.make("Hopper-v5")), HopperStep)
    assert not isinstance(stepper(gym.make("Hopper-v5", render_mode="rgb_array")), HopperStep)


def test_hopper_step_refuses_a_wrong_action_shape() -> None:
    env = gym.make("Hopper-v5").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        HopperStep(env)(np.zeros(4))


def test_hopper_step_follows_a_rebuilt_simulation() -> None:
    """A new ``MjData`` (the environment rebuilt its simulation) is read, not the old one's views."""
    import mujoco

    env = gym.make("Hopper-v5").unwrapped
    step = HopperStep(env)
    env.data = mujoco.MjData(env.model)
    env.reset(seed=0)
    obs, _, _ = step(np.zeros(3))
    assert step.data is env.data and obs.tobytes() == env._get_obs().tobytes()
