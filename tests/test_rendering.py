"""Rendering picks its backend only when asked; with none available, everything else still runs."""

from pathlib import Path

import numpy as np
import pytest

from rts_tutorial.course import rendering
from rts_tutorial.environment import make_env
from rts_tutorial.episodes import run_episodes
from rts_tutorial.policy import Policy

FIGURES = Path(__file__).resolve().parent.parent / "notebooks" / "figures"


@pytest.fixture
def no_backend(monkeypatch):
    """Simulate a machine where no OpenGL backend works (and the user set none)."""
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(rendering, "BACKENDS", ())
    monkeypatch.setattr(rendering, "_chosen", None)


def test_without_a_backend_rendering_raises_one_clear_error(no_backend):
    with pytest.raises(rendering.RenderingUnavailable, match="apt-get install -y libosmesa6"):
        rendering.render_frame(0)


def test_without_a_backend_everything_else_runs(no_backend):
    env = make_env(seed=0)
    obs, _ = env.reset(seed=0)
    env.close()
    pol = Policy(11, 3, (8,), -np.ones(3), np.ones(3))
    assert obs.shape == (11,) and run_episodes(pol, 1, seed=0)[0].length > 0


def test_without_a_backend_the_notebook_shows_the_shipped_frame(no_backend, capsys):
    frame = rendering.frame_or_shipped(0, FIGURES / "hopper_reset_seed0.png")
    assert frame.ndim == 3 and frame.shape[2] == 3
    assert "shipped frame" in capsys.readouterr().out


def test_a_backend_the_user_set_is_respected(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(rendering, "BACKENDS", ())
    assert rendering.choose_backend() == "osmesa"


def test_a_live_frame_matches_the_shipped_one():
    try:
        frame = rendering.render_frame(0)
    except rendering.RenderingUnavailable as e:
        pytest.skip(f"no OpenGL backend on this machine: {e}")
    import imageio.v2 as imageio

    shipped = np.asarray(imageio.imread(FIGURES / "hopper_reset_seed0.png"))[..., :3]
    assert frame.shape == shipped.shape
    assert np.abs(frame.astype(int) - shipped.astype(int)).mean() < 8, "the shipped frame shows another state"
