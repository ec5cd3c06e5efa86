"""Headless rendering of short clips (``MUJOCO_GL=osmesa``; ``apt-get install libosmesa6``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import gymnasium as gym
import numpy as np

from rts_tutorial.policy import Policy

__all__ = ["render_clip", "save_gif"]


def render_clip(policy: Policy, steps: int, seed: int, wrap: Callable[[gym.Env], gym.Env] | None = None,
                width: int = 320, height: int = 240, every: int = 2) -> tuple[list[np.ndarray], float]:
    """Frames of one episode (every ``every``-th step, at most ``steps`` steps) and its return so far."""
    os.environ.setdefault("MUJOCO_GL", "osmesa")
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    base = gym.make("Hopper-v5", render_mode="rgb_array", width=width, height=height)
    env = wrap(base) if wrap is not None else base
    frames, ret = [], 0.0
    try:
        obs, info = env.reset(seed=seed)
        for t in range(steps):
            obs, r, term, trunc, info = env.step(policy.act(obs))
            ret += float(r)
            if t % every == 0:
                frames.append(base.render())
            if term or trunc:
                break
    finally:
        env.close()
    return frames, ret


def save_gif(frames: list[np.ndarray], path: Path, fps: int = 15) -> Path:
    """Write frames as an animated GIF."""
    import imageio.v2 as imageio
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, frames, duration=1.0 / fps, loop=0)
    return path
