"""The environment of the course: a seeded Gymnasium MuJoCo task (``Hopper-v5`` by default).

Taught in notebook 00 (the MDP tuple of Hopper).

>>> env = make_env("Hopper-v5", seed=0)
>>> env.observation_space.shape, env.action_space.shape
((11,), (3,))
>>> env.close()
"""

from __future__ import annotations

import functools

import gymnasium as gym

from rts_tutorial.errors import bad_value

__all__ = ["DEFAULT_ENV_ID", "HOPPER_OBS_NAMES", "HOPPER_ACTION_NAMES", "make_env", "check_env_id", "episode_horizon"]

DEFAULT_ENV_ID = "Hopper-v5"

#: What each of Hopper's 11 observation dimensions means (Gymnasium docs, Hopper-v5).
HOPPER_OBS_NAMES: tuple[str, ...] = (
    "torso height (z)",
    "torso angle",
    "thigh joint angle",
    "leg joint angle",
    "foot joint angle",
    "torso x-velocity",
    "torso z-velocity",
    "torso angular velocity",
    "thigh angular velocity",
    "leg angular velocity",
    "foot angular velocity",
)

#: Hopper's three actions: torques on the hinge joints, each in [-1, 1].
HOPPER_ACTION_NAMES: tuple[str, ...] = ("thigh torque", "leg torque", "foot torque")


@functools.lru_cache(maxsize=64)
def check_env_id(env_id: str, name: str = "env_id") -> str:
    """Return ``env_id`` if it is a continuous-control task this course can run, else a clear error.

    The id must be registered, must build here, and must have vector observations and vector actions
    (``Box`` spaces), as DDPG and the RTS defender need.

    :param env_id: a Gymnasium id.
    :param name: the parameter's name, for the message.
    """
    hint = "e.g. Hopper-v5, Walker2d-v5, HalfCheetah-v5"
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise bad_value(name, env_id, f"a registered Gymnasium MuJoCo id, {hint}")
    try:
        env = gym.make(env_id)
    except Exception as e:  # noqa: BLE001 - any failure to build means it cannot run here
        raise bad_value(name, env_id, f"a task that builds on this machine ({type(e).__name__}: {e}); {hint}") from None
    ok = all(isinstance(sp, gym.spaces.Box) and len(sp.shape) == 1 for sp in (env.observation_space, env.action_space))
    env.close()
    if not ok:
        raise bad_value(name, env_id, f"a task with vector observations and actions (Box spaces), {hint}")
    return env_id


_MUJOCO_NAMES = {
    "Hopper",
    "HalfCheetah",
    "Walker2d",
    "Ant",
    "Humanoid",
    "Swimmer",
    "Reacher",
    "InvertedPendulum",
    "InvertedDoublePendulum",
    "Pusher",
    "HumanoidStandup",
}


def make_env(env_id: str = DEFAULT_ENV_ID, seed: int | None = None, render_mode: str | None = None) -> gym.Env:
    """Create a Gymnasium environment, seeded for reproducibility.

    :param env_id: any registered Gymnasium id (``Hopper-v5`` by default).
    :param seed: seeds the action and observation spaces; pass the episode seed to ``reset``.
    :param render_mode: e.g. ``"rgb_array"`` for notebooks (see :mod:`rts_tutorial.course.rendering`).
    :return: the environment, with Gymnasium's default ``TimeLimit`` (1000 steps for Hopper).
    """
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise bad_value("env_id", env_id, "a registered Gymnasium id, e.g. Hopper-v5 (see check_env_id)")
    env = gym.make(env_id, render_mode=render_mode)
    if seed is not None:
        env.action_space.seed(seed)
        env.observation_space.seed(seed)
    return env


def episode_horizon(env_id: str = DEFAULT_ENV_ID) -> int:
    """The task's episode length: its registered time limit (1,000 steps for the MuJoCo tasks).

    >>> episode_horizon("Hopper-v5")
    1000

    :param env_id: a registered Gymnasium id.
    """
    spec = gym.spec(check_env_id(env_id))
    if spec.max_episode_steps is None:
        raise bad_value("env_id", env_id, "a task with a time limit (max_episode_steps)")
    return int(spec.max_episode_steps)
