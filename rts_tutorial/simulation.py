"""One simulator step as the lockstep runner needs it: ``(observation, reward, terminated)``.

Gymnasium's ``HopperEnv.step`` spends about as long in Python (two health checks, an info dict, shape
checks) as MuJoCo spends simulating. For Gymnasium's own ``HopperEnv`` :func:`stepper` returns
:func:`hopper_step`: the same operations on the same numbers in the same order (so the same bits,
checked step by step against Gymnasium in ``tests/test_simulation.py``), without the info dict and with
the health check done once. Any other environment (another task, a subclass, a render mode) steps
through its own ``step``.

>>> from rts_tutorial.environment import make_env
>>> env = make_env("Hopper-v5")
>>> obs, _ = env.reset(seed=0)
>>> step = stepper(env)
>>> obs, reward, terminated = step([0.0, 0.0, 0.0])
>>> obs.shape, bool(terminated)
((11,), False)
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.envs.mujoco.hopper_v5 import HopperEnv

__all__ = ["Step", "stepper", "HopperStep"]

#: ``step(action) -> (observation, reward, terminated)`` of one environment.
Step = Callable[[np.ndarray], tuple[np.ndarray, float, bool]]


def stepper(env: gym.Env) -> Step:
    """The step function of ``env``'s bare simulation (no ``TimeLimit``: the caller counts steps).

    :param env: a Gymnasium environment.
    """
    bare = env.unwrapped
    if type(bare) is HopperEnv and bare.render_mode is None:
        return HopperStep(bare)

    def generic(action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        obs, reward, terminated, _, _ = bare.step(action)
        return obs, float(reward), bool(terminated)

    return generic


class HopperStep:
    """``HopperEnv.step`` (Gymnasium 1.x, Hopper-v5) without its info dict: the same arithmetic in the same
    order, with the environment's constants (frame skip, reward weights, healthy ranges) read when it is
    built: build a new one after changing them (the lockstep runner builds one per batch). A new ``MjData``
    is noticed and read again.

    :param env: Gymnasium's Hopper (the bare environment, ``env.unwrapped``).
    """

    def __init__(self, env: HopperEnv) -> None:
        self.env = env
        self._bind()

    def _bind(self) -> None:
        """Read the environment's constants and take views of its simulation's arrays."""
        env = self.env
        self.model, self.data = env.model, env.data
        self.qpos, self.qvel, self.ctrl = env.data.qpos, env.data.qvel, env.data.ctrl  # views, fixed with data
        self.shape, self.frame_skip = (env.model.nu,), env.frame_skip
        self.dt = env.model.opt.timestep * env.frame_skip  # HopperEnv.dt, the same product
        self.state_range = env._healthy_state_range
        self.z_range, self.angle_range = env._healthy_z_range, env._healthy_angle_range
        self.scalar_range = all(isinstance(b, float) for b in self.state_range)
        self.skip_x = env._exclude_current_positions_from_observation
        self.weights = (env._forward_reward_weight, env._healthy_reward, env._ctrl_cost_weight)
        self.terminate = env._terminate_when_unhealthy

    def healthy(self) -> bool:
        """``HopperEnv.is_healthy``: the same three range checks (comparisons only: exactly the same answer)."""
        qpos = self.qpos
        (min_state, max_state), (min_z, max_z) = self.state_range, self.z_range
        min_angle, max_angle = self.angle_range
        state = np.concatenate((qpos[2:], self.qvel))  # state_vector()[2:]
        if self.scalar_range:  # the usual case: Python's comparisons of the same doubles
            healthy_state = all(min_state < v < max_state for v in state.tolist())
        else:
            healthy_state = bool(((min_state < state) & (state < max_state)).all())
        return healthy_state and bool(min_z < qpos[1] < max_z) and bool(min_angle < qpos[2] < max_angle)

    def __call__(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        """One step: the observation, the reward and whether the episode terminated.

        :param action: the torques, shape ``(3,)``.
        """
        if self.env.data is not self.data:  # the simulation was rebuilt: take its views again
            self._bind()
        action = np.asarray(action)
        if action.shape != self.shape:
            raise ValueError(f"Action dimension mismatch. Expected {self.shape}, found {action.shape}")
        qpos = self.qpos
        x_before = qpos[0]
        self.ctrl[:] = action
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        mujoco.mj_rnePostConstraint(self.model, self.data)
        x_velocity = (qpos[0] - x_before) / self.dt
        velocity = np.minimum(np.maximum(self.qvel, -10.0), 10.0)  # np.clip(qvel, -10, 10), without its wrapper
        observation = np.concatenate((qpos[1:] if self.skip_x else qpos, velocity))
        healthy = self.healthy()
        forward_weight, healthy_reward, ctrl_weight = self.weights
        rewards = forward_weight * x_velocity + healthy * healthy_reward
        reward = rewards - ctrl_weight * np.add.reduce(np.square(action))  # np.sum's reduction
        return observation, float(reward), (not healthy) and self.terminate
