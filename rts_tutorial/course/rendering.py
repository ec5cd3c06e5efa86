"""Headless rendering of frames and short clips, with an OpenGL backend chosen only when asked for.

Creating and stepping environments never touches OpenGL. The first time something is rendered,
:func:`choose_backend` respects a ``MUJOCO_GL`` the user set, or else tries EGL, OSMesa and GLFW in
turn (each in a short subprocess, because PyOpenGL fixes its platform at its first import) and
keeps the first that works. If none works, rendering raises :class:`RenderingUnavailable`, whose
message says how to fix it; nothing else in the course needs rendering.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from rts_tutorial.environment import DEFAULT_ENV_ID, check_env_id
from rts_tutorial.episodes import stack_wrappers
from rts_tutorial.policy import Policy

__all__ = ["BACKENDS", "RenderingUnavailable", "choose_backend", "render_frame", "render_clip", "save_gif"]

#: Backends tried, in order, when ``MUJOCO_GL`` is not set.
BACKENDS: tuple[str, ...] = ("egl", "osmesa", "glfw")

_FIX = (
    "no OpenGL backend works for headless MuJoCo rendering. Install one: on Debian/Ubuntu "
    "`apt-get install -y libegl1` (EGL) or `apt-get install -y libosmesa6` (OSMesa); on a desktop, "
    "GLFW works with a display. Or set MUJOCO_GL to a backend that works here. Everything except "
    "rendering runs without one."
)

_PROBE = (
    "import mujoco, gymnasium as gym; env = gym.make('Hopper-v5', render_mode='rgb_array', width=16, height=16); "
    "env.reset(seed=0); frame = env.render(); env.close(); assert frame.shape == (16, 16, 3)"
)

_chosen: str | None = None


class RenderingUnavailable(RuntimeError):
    """No OpenGL backend can render here; the message names the fix."""


def _works(backend: str) -> bool:
    """Whether ``backend`` renders a Hopper frame, tried in a fresh subprocess (no state leaks in)."""
    env = dict(os.environ, MUJOCO_GL=backend)
    if backend in ("egl", "osmesa"):
        env["PYOPENGL_PLATFORM"] = backend
    try:
        done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def choose_backend() -> str:
    """The OpenGL backend for rendering: the user's ``MUJOCO_GL``, else the first of :data:`BACKENDS` that works.

    Sets ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM`` for EGL / OSMesa) in this process.

    :raises RenderingUnavailable: when no backend works.
    """
    global _chosen
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    if _chosen is None:
        _chosen = next((b for b in BACKENDS if _works(b)), "")
    if not _chosen:
        raise RenderingUnavailable(_FIX)
    os.environ["MUJOCO_GL"] = _chosen
    if _chosen in ("egl", "osmesa"):
        os.environ.setdefault("PYOPENGL_PLATFORM", _chosen)
    return _chosen


def _render_env(env_id: str, width: int, height: int) -> gym.Env:
    choose_backend()
    check_env_id(env_id)
    return gym.make(env_id, render_mode="rgb_array", width=width, height=height)


def _render(env: gym.Env) -> np.ndarray:
    try:
        return env.render()
    except Exception as e:  # noqa: BLE001 - any GL failure means rendering is unavailable here
        raise RenderingUnavailable(
            f"rendering with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} failed ({e}); {_FIX}"
        ) from e


def render_frame(seed: int = 0, env_id: str = DEFAULT_ENV_ID, width: int = 320, height: int = 240) -> np.ndarray:
    """One RGB frame of the state ``reset(seed)`` returns.

    :param seed: the reset seed.
    :param env_id: the Gymnasium task.
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    """
    env = _render_env(env_id, width, height)
    try:
        env.reset(seed=seed)
        return _render(env)
    finally:
        env.close()


def render_clip(
    policy: Policy,
    steps: int,
    seed: int,
    wrap: Callable[[gym.Env], gym.Env] | None = None,
    width: int = 320,
    height: int = 240,
    every: int = 2,
) -> tuple[list[np.ndarray], float]:
    """Frames of one episode (every ``every``-th step, at most ``steps`` steps) and its return so far.

    :param policy: the agent.
    :param steps: at most this many steps.
    :param seed: the reset seed.
    :param wrap: the attacker / defender stack around the rendered env
        (see :func:`~rts_tutorial.episodes.stack_wrappers`).
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param every: keep every ``every``-th frame.
    """
    base = _render_env(DEFAULT_ENV_ID, width, height)
    env = stack_wrappers(base, wrap=wrap)
    frames, ret = [], 0.0
    try:
        obs, info = env.reset(seed=seed)
        for t in range(steps):
            obs, r, term, trunc, info = env.step(policy.act(obs))
            ret += float(r)
            if t % every == 0:
                frames.append(_render(base))
            if term or trunc:
                break
    finally:
        env.close()
    return frames, ret


def save_gif(frames: list[np.ndarray], path: Path, fps: int = 15) -> Path:
    """Write frames as an animated GIF.

    :param frames: RGB frames of equal size.
    :param path: the file to write.
    :param fps: frames per second.
    """
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, frames, duration=1.0 / fps, loop=0)
    return path
