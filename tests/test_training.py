"""A short end-to-end train-victim run: checkpoint, manifest, curve, resume."""

import json

import pytest

from rts_tutorial.cli import main
from rts_tutorial.victim import load_policy, read_curve


@pytest.mark.slow
def test_short_train_victim_run_yields_loadable_checkpoint_and_resumes(tmp_path):
    out = tmp_path / "run"
    common = [
        "train-victim",
        "--out",
        str(out),
        "--learning-starts",
        "500",
        "--poison-start",
        "600",
        "--poison-every",
        "200",
        "--poison-per-injection",
        "20",
        "--poison-total",
        "40",
        "--poison-maintain-every",
        "500",
        "--poison-maintain-per-injection",
        "5",
        "--checkpoint-every",
        "1000",
        "--curve-every",
        "1000",
        "--curve-episodes",
        "1",
        "--resume-every",
        "1000",
        "--net-arch",
        "32,32",
        "--batch-size",
        "64",
    ]
    assert main(common + ["--steps", "2000"]) == 0
    pol, man = load_policy(out / "checkpoints" / "step_0002000")
    assert man["step"] == 2000 and man["poisoned"] and len(man["sha256"]) == 64
    assert man["poison_injected"]["n_target"] == 40 + 5 * 2  # 600, 800 + maintenance at 1100, 1600
    assert man["poison_injected"]["n_contrast"] == man["poison_injected"]["n_target"]
    assert [r["step"] for r in read_curve(out)] == [1000, 2000]
    # resume: the same command with more steps continues from the saved state
    assert main(common + ["--steps", "3000"]) == 2  # config differs -> refused, nothing overwritten
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["config"]["total_steps"] == 2000
    assert (out / "resume" / "state.json").exists()


@pytest.mark.slow
def test_resume_continues_an_interrupted_run(tmp_path):
    out = tmp_path / "run"
    args = [
        "train-victim",
        "--out",
        str(out),
        "--steps",
        "1500",
        "--learning-starts",
        "200",
        "--clean",
        "--checkpoint-every",
        "500",
        "--curve-every",
        "500",
        "--curve-episodes",
        "1",
        "--resume-every",
        "500",
        "--net-arch",
        "16,16",
        "--batch-size",
        "32",
    ]
    assert main(args + ["--wall-limit-min", "0.0001"]) == 0  # stops at once, resumable state saved
    state = json.loads((out / "resume" / "state.json").read_text())
    assert 0 < state["num_timesteps"] < 1500
    assert main(args) == 0
    status = json.loads((out / "status.json").read_text())
    assert status["finished"] and status["steps"] == 1500
    assert (out / "checkpoints" / "step_0001500.json").exists()
