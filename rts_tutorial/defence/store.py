"""Trained RTS defenders: build them from a victim, ship them in ``data/defenders/``, load them safely.

A defender artifact is a dynamics model's weights plus a manifest holding everything the wrapper
needs that was fitted on clean data: the threshold calibrated on *held-out* clean transitions for
a stated false-positive rate, the plausible observation box, the mean initial state, and the
model's held-out errors.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from rts_tutorial.artifacts import DATA_DIR, load_manifest, load_module, save_weights
from rts_tutorial.config import OBJECTIVES, DefenderConfig, DynamicsConfig, default_of
from rts_tutorial.defence.data import Transitions, collect_transitions
from rts_tutorial.defence.dynamics import DynamicsModel, model_errors, train_dynamics
from rts_tutorial.defence.rts import ObservationBox, RTSDefender, calibrate_threshold, one_step_sq_errors
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.paper import PAPER_THRESHOLD
from rts_tutorial.policy import Policy

__all__ = [
    "DefenderBundle",
    "defender_stem",
    "build_defender",
    "save_defender",
    "load_defender",
    "defender_wrapper",
    "train_defenders",
    "Threshold",
]

#: A threshold choice: ``None`` (the calibrated one), ``"paper"`` (110) or a number.
Threshold = float | str | None


class DefenderBundle:
    """A loaded dynamics model with its fitted calibration (threshold, box, initial state).

    :param model: the dynamics model.
    :param manifest: its manifest (``threshold``, ``box_low``, ``box_high``, ``initial_state`` ...).
    """

    def __init__(self, model: DynamicsModel, manifest: dict[str, Any]) -> None:
        self.model, self.manifest = model, manifest
        self.threshold = float(manifest["threshold"])
        self.box = ObservationBox(np.asarray(manifest["box_low"]), np.asarray(manifest["box_high"]))
        self.initial_state = np.asarray(manifest["initial_state"])

    def resolve_threshold(self, threshold: Threshold = None) -> float:
        """The squared-L2 threshold for a choice: ``None`` (calibrated), ``"paper"`` (110) or a number.

        :param threshold: the choice.
        """
        if threshold is None:
            return self.threshold
        if threshold == "paper":
            return PAPER_THRESHOLD
        return float(threshold)

    def wrap(self, env: gym.Env, threshold: Threshold = None) -> RTSDefender:
        """Wrap ``env`` in the RTS defender.

        :param env: the (possibly attacked) environment.
        :param threshold: ``None`` (calibrated), ``"paper"`` (110) or a number.
        """
        return RTSDefender(env, self.model, self.resolve_threshold(threshold), self.box, self.initial_state)


def defender_stem(agent: str, objective: str, seed: int, data_dir: Path | None = None) -> Path:
    """Path stem (without suffix) of a shipped defender.

    :param agent: the victim it defends (``early`` or ``late``).
    :param objective: ``single`` or ``dual``.
    :param seed: the model seed.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    if objective not in OBJECTIVES:
        raise bad_value("objective", objective, f"one of {list(OBJECTIVES)}")
    return Path(data_dir or DATA_DIR) / "defenders" / f"{agent}_{objective}_s{seed}"


def build_defender(
    policy: Policy,
    train: Transitions,
    held_out: Transitions,
    config: DynamicsConfig,
    fpr: float = default_of(DefenderConfig, "target_fpr"),
    progress: bool = False,
) -> tuple[DynamicsModel, dict[str, Any]]:
    """Train a model on ``train`` and calibrate it on ``held_out``; return it and its manifest fields.

    :param policy: the victim (frozen; the dual objective differentiates through it).
    :param train: training transitions.
    :param held_out: held-out clean transitions (threshold and model error).
    :param config: the dynamics model's training configuration.
    :param fpr: target false-positive rate of the threshold on ``held_out``.
    :param progress: show tqdm bars.
    """
    t0 = time.time()
    model, history = train_dynamics(train, config, policy, progress=progress)
    errs = one_step_sq_errors(model, held_out)
    box = ObservationBox.from_data(train)
    fields = {
        "kind": "rts_defender",
        "architecture": model.describe(),
        "config": config.to_dict(),
        "threshold": calibrate_threshold(errs, fpr),
        "target_fpr": fpr,
        "heldout_fpr_at_threshold": None,
        "paper_threshold": PAPER_THRESHOLD,
        "box_low": box.low.tolist(),
        "box_high": box.high.tolist(),
        "initial_state": train.initial_states.mean(0).tolist(),
        "model_error_heldout": model_errors(model, policy, held_out),
        "train_transitions": len(train),
        "heldout_transitions": len(held_out),
        "history": history,
        "train_wall_s": round(time.time() - t0, 1),
    }
    fields["heldout_fpr_at_threshold"] = float(np.mean(errs > fields["threshold"]))
    return model, fields


def load_defender(agent: str, objective: str, seed: int = 0, data_dir: Path | None = None) -> DefenderBundle:
    """Load a shipped defender, verifying its SHA-256.

    :param agent: the victim it defends (``early`` or ``late``).
    :param objective: ``single`` or ``dual``.
    :param seed: the model seed.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    stem = defender_stem(agent, objective, seed, data_dir)
    model, manifest = load_module(
        stem, DynamicsModel.from_description, kind="rts_defender", data_dir=Path(data_dir or DATA_DIR)
    )
    if manifest["architecture"]["obs_dim"] != len(manifest["box_low"]):
        raise ArtifactError(f"{stem}.json is not a consistent RTS defender manifest")
    return DefenderBundle(model, manifest)


def load_defender_manifest(agent: str, objective: str, seed: int = 0, data_dir: Path | None = None) -> dict[str, Any]:
    """The manifest of a shipped defender (hash-listed and schema-checked), without its weights.

    :param agent: the victim it defends (``early`` or ``late``).
    :param objective: ``single`` or ``dual``.
    :param seed: the model seed.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return load_manifest(defender_stem(agent, objective, seed, data_dir), "rts_defender", Path(data_dir or DATA_DIR))


def save_defender(
    model: DynamicsModel,
    fields: dict[str, Any],
    agent: str,
    objective: str,
    seed: int,
    extra: dict[str, Any],
    data_dir: Path | None = None,
    overwrite: bool = False,
) -> Path:
    """Ship a defender to ``data/defenders/`` with its manifest; returns the manifest's path.

    :param model: the trained dynamics model.
    :param fields: what :func:`build_defender` returned beside it.
    :param agent: the victim it defends.
    :param objective: ``single`` or ``dual``.
    :param seed: the model seed.
    :param extra: more manifest entries (the data and the command).
    :param data_dir: the data directory (default: the package's ``data/``).
    :param overwrite: replace a shipped defender.
    """
    manifest = dict(fields)
    manifest.update(extra)
    manifest.update({"agent": agent, "objective": objective, "seed": seed})
    return save_weights(
        defender_stem(agent, objective, seed, data_dir), model.state_dict(), manifest, overwrite=overwrite
    )


def defender_wrapper(bundle: DefenderBundle | None, threshold: Threshold = None) -> Callable[[gym.Env], gym.Env] | None:
    """A ``wrap(env)`` callable for :func:`rts_tutorial.experiments.run_episodes` (``None``: no defence).

    :param bundle: a loaded defender, or ``None``.
    :param threshold: ``None`` (calibrated), ``"paper"`` (110) or a number.
    """
    if bundle is None:
        return None
    return lambda env: bundle.wrap(env, threshold)


def _train_command(agents: tuple[str, ...], cfg: DefenderConfig) -> str:
    return (
        f"python -m rts_tutorial train-defenders --agents {','.join(agents)} "
        f"--seeds {','.join(map(str, cfg.model_seeds))} --transitions {cfg.n_transitions} "
        f"--noise-prob {cfg.noise_prob} --fpr {cfg.target_fpr} --data-seed {cfg.data_seed} --epochs {cfg.epochs}"
    )


def train_defenders(
    agents: tuple[str, ...],
    config: DefenderConfig | None = None,
    out_dir: Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
) -> list[Path]:
    """Collect clean data for each victim, train single and dual models per model seed, ship them.

    :param agents: the victims (``early``, ``late``).
    :param config: data, split, calibration and seeds (default: :class:`DefenderConfig`).
    :param out_dir: the data directory to ship into (default: the package's ``data/``).
    :param overwrite: replace shipped defenders.
    :param progress: show tqdm bars.
    :return: the manifests written.
    """
    import torch

    from rts_tutorial.victim.store import load_victim

    cfg = config or DefenderConfig()
    torch.set_num_threads(1)
    written = []
    for agent in agents:
        policy, _ = load_victim(agent)
        data = collect_transitions(
            policy,
            cfg.n_transitions,
            noise_prob=cfg.noise_prob,
            noise_std=cfg.noise_std,
            seed=cfg.data_seed,
            progress=progress,
        )
        train, held = data.split_by_episode(cfg.held_out, seed=cfg.data_seed)
        extra = {
            "data": {
                "n_transitions": cfg.n_transitions,
                "noise_prob": cfg.noise_prob,
                "noise_std": cfg.noise_std,
                "data_seed": cfg.data_seed,
                "split": f"by episode, {100 * cfg.held_out:g}% held out",
                "episodes": int(np.unique(data.episode).size),
            },
            "command": _train_command(agents, cfg),
        }
        for seed in cfg.model_seeds:
            for objective in OBJECTIVES:
                dyn = DynamicsConfig(objective=objective, seed=seed, epochs=cfg.epochs)
                model, fields = build_defender(policy, train, held, dyn, fpr=cfg.target_fpr, progress=progress)
                written.append(save_defender(model, fields, agent, objective, seed, extra, out_dir, overwrite))
                e = fields["model_error_heldout"]
                print(
                    f"{agent} {objective} s{seed}: state L2 {e['state_l2']:.3f} action L2 {e['action_l2']:.3f} "
                    f"threshold {fields['threshold']:.3f} ({fields['train_wall_s']}s)",
                    flush=True,
                )
    return written
