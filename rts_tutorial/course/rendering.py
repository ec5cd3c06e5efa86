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
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from rts_tutorial.environment import DEFAULT_ENV_ID, check_env_id
from rts_tutorial.episodes import stack_wrappers
from rts_tutorial.policy import Policy

__all__ = [
    "BACKENDS",
    "RenderingUnavailable",
    "choose_backend",
    "render_frame",
    "RenderedEpisode",
    "render_episode",
    "labelled_panels",
    "frame_or_shipped",
    "save_gif",
]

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


@dataclass
class RenderedEpisode:
    """Frames of one episode and what happened on them.

    :param frames: RGB frames (every ``every``-th step).
    :param ret: the return over the rendered steps.
    :param length: steps rendered.
    :param triggered: per frame, whether the attacker triggered that step.
    :param flagged: per frame, whether the defender flagged it.
    :param fell: whether the episode terminated (the hopper fell) within the rendered steps.
    """

    frames: list[np.ndarray]
    ret: float
    length: int
    triggered: list[bool]
    flagged: list[bool]
    fell: bool


def render_episode(
    policy: Policy,
    steps: int,
    seed: int,
    wrap: Callable[[gym.Env], gym.Env] | None = None,
    width: int = 320,
    height: int = 240,
    every: int = 2,
) -> RenderedEpisode:
    """Render one episode (at most ``steps`` steps) with the attacker / defender stack ``wrap``.

    :param policy: the agent.
    :param steps: at most this many steps.
    :param seed: the reset seed.
    :param wrap: the attacker / defender stack around the rendered env
        (see :func:`~rts_tutorial.episodes.stack_wrappers`).
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param every: keep every ``every``-th frame (triggered and flagged marks cover the skipped steps).
    """
    base = _render_env(DEFAULT_ENV_ID, width, height)
    env = stack_wrappers(base, wrap=wrap)
    out = RenderedEpisode([], 0.0, 0, [], [], False)
    trig = flag = False
    try:
        obs, info = env.reset(seed=seed)
        for t in range(steps):
            trig, flag = trig or bool(info.get("triggered")), flag or bool(info.get("flagged"))
            obs, r, term, trunc, info = env.step(policy.act(obs))
            out.ret += float(r)
            out.length += 1
            if t % every == 0:
                out.frames.append(_render(base))
                out.triggered.append(trig)
                out.flagged.append(flag)
                trig = flag = False
            if term or trunc:
                out.fell = bool(term)
                break
    finally:
        env.close()
    return out


def labelled_panels(episodes: dict[str, RenderedEpisode]) -> list[np.ndarray]:
    """Side-by-side frames, one panel per episode, each titled and marked.

    Each panel carries its label and return; a red bar marks frames on which the attacker triggered,
    a green bar frames the defender flagged; a panel whose episode ended holds its last frame and
    says "fell".

    :param episodes: label -> rendered episode (same size frames).
    """
    from PIL import Image, ImageDraw

    n = max(len(ep.frames) for ep in episodes.values())
    out = []
    for i in range(n):
        panels = []
        for label, ep in episodes.items():
            j = min(i, len(ep.frames) - 1)
            img = Image.fromarray(ep.frames[j])
            draw = ImageDraw.Draw(img)
            done = i >= len(ep.frames) - 1 and ep.fell
            draw.rectangle([0, 0, img.width, 14], fill=(255, 255, 255))
            draw.text((3, 2), f"{label}: return {ep.ret:.0f}" + ("  (fell)" if done else ""), fill=(0, 0, 0))
            if ep.triggered[j] and i < len(ep.frames):
                draw.rectangle([0, img.height - 8, img.width // 2, img.height], fill=(220, 30, 30))
            if ep.flagged[j] and i < len(ep.frames):
                draw.rectangle([img.width // 2, img.height - 8, img.width, img.height], fill=(30, 160, 60))
            panels.append(np.asarray(img))
        out.append(np.concatenate(panels, axis=1))
    return out


def frame_or_shipped(seed: int, shipped: Path) -> np.ndarray:
    """A live frame of ``reset(seed)``; where no backend works, the shipped one, with a note.

    :param seed: the reset seed.
    :param shipped: a PNG made by ``tools/render_figures.py`` with the same seed.
    """
    try:
        return render_frame(seed)
    except RenderingUnavailable as e:
        import imageio.v2 as imageio

        print(f"note: showing the shipped frame {Path(shipped).name}; {e}")
        return np.asarray(imageio.imread(shipped))[..., :3]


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
