"""Trained RTS defenders: build them from a victim, ship them in ``data/defenders/``, load them safely.

A defender artifact is a dynamics model's weights plus a manifest holding everything the wrapper
needs that was fitted on clean data: the threshold calibrated on *held-out* clean transitions for
a stated false-positive rate, the plausible observation box, the mean initial state, and the
model's held-out errors.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from rts_tutorial.artifacts import DATA_DIR, load_module, save_weights
from rts_tutorial.defender import PAPER_THRESHOLD, ObservationBox, RTSDefender, calibrate_threshold, one_step_sq_errors
from rts_tutorial.dynamics import DynamicsConfig, DynamicsModel, Transitions, model_errors, train_dynamics
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.policy import Policy

__all__ = ["OBJECTIVES", "build_defender", "defender_stem", "load_defender", "defender_wrapper", "DefenderBundle"]

OBJECTIVES = ("single", "dual")


class DefenderBundle:
    """A loaded dynamics model with its fitted calibration (threshold, box, initial state)."""

    def __init__(self, model: DynamicsModel, manifest: dict[str, Any]) -> None:
        self.model, self.manifest = model, manifest
        self.threshold = float(manifest["threshold"])
        self.box = ObservationBox(np.asarray(manifest["box_low"]), np.asarray(manifest["box_high"]))
        self.initial_state = np.asarray(manifest["initial_state"])

    def wrap(self, env: gym.Env, threshold: float | str | None = None) -> RTSDefender:
        """Wrap ``env``; ``threshold`` = ``None`` (calibrated), ``"paper"`` (110) or a number."""
        if threshold is None:
            h = self.threshold
        elif threshold == "paper":
            h = PAPER_THRESHOLD
        else:
            h = float(threshold)
        return RTSDefender(env, self.model, h, self.box, self.initial_state)


def defender_stem(agent: str, objective: str, seed: int, data_dir: Path | None = None) -> Path:
    if objective not in OBJECTIVES:
        raise bad_value("objective", objective, f"one of {list(OBJECTIVES)}")
    return Path(data_dir or DATA_DIR) / "defenders" / f"{agent}_{objective}_s{seed}"


def build_defender(policy: Policy, train: Transitions, held_out: Transitions, config: DynamicsConfig,
                   fpr: float = 0.005, progress: bool = False) -> tuple[DynamicsModel, dict[str, Any]]:
    """Train a model on ``train`` and calibrate it on ``held_out``; return it and its manifest fields."""
    t0 = time.time()
    model, history = train_dynamics(train, config, policy, progress=progress)
    errs = one_step_sq_errors(model, held_out)
    fields = {
        "kind": "rts_defender", "architecture": model.describe(), "config": config.to_dict(),
        "threshold": calibrate_threshold(errs, fpr), "target_fpr": fpr,
        "heldout_fpr_at_threshold": None, "paper_threshold": PAPER_THRESHOLD,
        "box_low": ObservationBox.from_data(train).low.tolist(), "box_high": ObservationBox.from_data(train).high.tolist(),
        "initial_state": train.initial_states.mean(0).tolist(),
        "model_error_heldout": model_errors(model, policy, held_out),
        "train_transitions": len(train), "heldout_transitions": len(held_out),
        "history": history, "train_wall_s": round(time.time() - t0, 1),
    }
    fields["heldout_fpr_at_threshold"] = float(np.mean(errs > fields["threshold"]))
    return model, fields


def load_defender(agent: str, objective: str, seed: int = 0, data_dir: Path | None = None) -> DefenderBundle:
    """Load a shipped defender, verifying its SHA-256."""
    stem = defender_stem(agent, objective, seed, data_dir)
    model, manifest = load_module(stem, DynamicsModel.from_description)
    if manifest.get("kind") != "rts_defender":
        raise ArtifactError(f"{stem}.json is not an RTS defender manifest")
    return DefenderBundle(model, manifest)


def save_defender(model: DynamicsModel, fields: dict[str, Any], agent: str, objective: str, seed: int,
                  extra: dict[str, Any], data_dir: Path | None = None, overwrite: bool = False) -> Path:
    """Ship a defender to ``data/defenders/`` with its manifest."""
    manifest = dict(fields)
    manifest.update(extra)
    manifest.update({"agent": agent, "objective": objective, "seed": seed})
    return save_weights(defender_stem(agent, objective, seed, data_dir), model.state_dict(), manifest, overwrite=overwrite)


def defender_wrapper(bundle: DefenderBundle | None, threshold: float | str | None = None):
    """A ``wrap(env)`` callable for :func:`rts_tutorial.evaluation.run_episodes` (``None``: no defence)."""
    if bundle is None:
        return None
    return lambda env: bundle.wrap(env, threshold)
