"""The capstone's helpers (rts_tutorial.course.capstone): the model notebook 02 saves is the model notebook 12 loads,
the student's folder is found from either notebook folder, and the table's numbers follow from the episodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from rts_tutorial.course.capstone import (
    CAPSTONE_ATTACKS,
    LOCKOUT_RULE,
    algorithm_1,
    defended_live,
    my_work_dir,
    retention_rows,
    save_student_model,
    student_model,
)
from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.defence.wrapper import RTSDefender
from rts_tutorial.environment import make_env
from rts_tutorial.episodes import EpisodeResult
from rts_tutorial.experiment_config import StressConfig


def test_saved_model_is_loaded_bit_for_bit(tmp_path: Path) -> None:
    """save_student_model -> student_model gives the same weights and the same predictions, and says where."""
    torch.manual_seed(0)
    model = DynamicsModel(11, 3, hidden=(8,), normalize=True, predict_delta=True)
    with torch.no_grad():
        model.in_mean += 0.5
    said = save_student_model(model, tmp_path)
    assert said == "saved 02_modern_dual.pt"  # outside notebooks/: the file name only (no machine path)
    loaded, origin = student_model(policy=None, seed=0, folder=tmp_path)  # type: ignore[arg-type]
    assert origin.startswith("loaded from")
    s, a = np.random.default_rng(0).normal(size=(5, 11)), np.random.default_rng(1).normal(size=(5, 3))
    assert np.array_equal(loaded.predict(s, a), model.predict(s, a))
    assert not list(tmp_path.glob(".*.tmp")), "the atomic write left its temporary file"


def test_a_saved_model_is_kept_unless_overwrite(tmp_path: Path) -> None:
    """Re-running notebook 02 (or the tests) never replaces the student's model silently; a foreign file is
    refused with a message naming it."""
    first, second = DynamicsModel(11, 3, hidden=(8,)), DynamicsModel(11, 3, hidden=(4,))
    save_student_model(first, tmp_path)
    assert save_student_model(second, tmp_path).startswith("kept the model saved earlier")
    assert student_model(None, 0, tmp_path)[0].hidden == (8,)  # type: ignore[arg-type]
    assert save_student_model(second, tmp_path, overwrite=True) == "saved 02_modern_dual.pt"
    assert student_model(None, 0, tmp_path)[0].hidden == (4,)  # type: ignore[arg-type]
    (tmp_path / "02_modern_dual.pt").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="02_modern_dual.pt is not a model notebook 02 saved"):
        student_model(None, 0, tmp_path)  # type: ignore[arg-type]


def test_bad_input_is_named() -> None:
    """An unknown attack, or runs without the undefended baseline, are refused naming the argument."""
    with pytest.raises(ValueError, match="attacks"):
        defended_live(None, lambda env: env, 1, 0, ("two-steps",))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="undefended"):
        retention_rows({"yours": {}}, clean_mean=1.0)


def test_my_work_is_found_from_either_notebook_folder(tmp_path: Path) -> None:
    """From notebooks/ and from notebooks/solutions/ the student's folder is notebooks/my_work."""
    nb = tmp_path / "notebooks"
    (nb / "solutions").mkdir(parents=True)
    assert my_work_dir(nb) == nb / "my_work" == my_work_dir(nb / "solutions")
    assert my_work_dir(tmp_path) == tmp_path / "my_work"


def test_attacks_and_rule_come_from_the_stress_config() -> None:
    """One source: the lock-out one-shot and its operating point are StressConfig's."""
    cfg = StressConfig()
    shot = CAPSTONE_ATTACKS["one-shot"]
    assert shot.trigger.dims == cfg.one_shot_dims and set(shot.trigger.values) == {cfg.one_shot_value}
    assert shot.schedule.offset == cfg.one_shot_step and shot.schedule.repeats == 1
    assert LOCKOUT_RULE == cfg.tight_rule


def test_algorithm_1_is_the_wrapper_without_its_range_check() -> None:
    """The reference the capstone falls back on is the package's wrapper, range check off."""
    env = algorithm_1(make_env(), DynamicsModel(11, 3, hidden=(8,)), threshold=5.0)
    assert isinstance(env, RTSDefender) and env.box is None and env.threshold == 5.0  # exact: what it was given
    env.close()


def _eps(returns: list[float], triggered: int = 0, flagged_triggered: int = 0, flagged_clean: int = 0) -> list:
    counts = {"triggered": triggered, "flagged_triggered": flagged_triggered, "flagged_clean": flagged_clean}
    return [EpisodeResult(ret=r, length=1000, **counts) for r in returns]


def test_retention_rows_follow_from_the_episodes() -> None:
    """Retention over the undefended clean mean, detection over triggered steps, the paired difference."""
    runs = {
        "undefended": {"clean": _eps([100.0, 300.0]), "two-step": _eps([2.0, 2.0], triggered=10)},
        "yours": {"two-step": _eps([198.0, 202.0], triggered=10, flagged_triggered=10, flagged_clean=3)},
    }
    rows = retention_rows(runs, clean_mean=200.0)
    r = rows["yours", "two-step"]
    assert r["retention"] == pytest.approx(1.0)  # exact: (198 + 202) / 2 / 200
    assert r["detected"] == 1.0 and r["untriggered_flags_per_episode"] == 3.0  # exact: counts by construction
    assert r["vs_undefended"]["mean"] == pytest.approx(0.99)  # exact: ((196 + 200) / 2) / 200
    assert rows["undefended", "clean"]["detected"] is None and rows["undefended", "clean"]["vs_undefended"] is None
