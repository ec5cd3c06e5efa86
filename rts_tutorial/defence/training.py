"""From a victim to shipped defenders: collect clean data, train every recipe x objective x model seed,
calibrate every threshold rule, ship (``python -m rts_tutorial train-defenders``); and the baselines
fitted on the same data (``train-baselines``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.config import OBJECTIVES, DefenderConfig, dynamics_recipe
from rts_tutorial.defence.activation import activation_fields, activation_stem
from rts_tutorial.defence.baseline_store import (
    ensemble_fields,
    ensemble_stem,
    linear_fields,
    save_baseline,
)
from rts_tutorial.defence.data import Transitions, collect_transitions
from rts_tutorial.defence.store import build_defender, save_defender
from rts_tutorial.errors import bad_value
from rts_tutorial.executors import ONE_PROCESS, FanOut
from rts_tutorial.experiment_config import BaselineConfig
from rts_tutorial.policy import Policy

__all__ = ["collect_defender_data", "collect_job", "train_defenders", "train_baselines"]


def _train_command(agents: tuple[str, ...], cfg: DefenderConfig) -> str:
    """The ``train-defenders`` command line that trains these defenders (for their manifests).

    :param agents: the victims.
    :param cfg: data, calibration, recipes and seeds.
    """
    from rts_tutorial.commands.defender_specs import TRAIN_DEFENDERS, TrainDefendersCommand
    from rts_tutorial.commands.generate import command_line

    options = TrainDefendersCommand(agents=tuple(agents), defender=cfg)
    return command_line(TRAIN_DEFENDERS, options, skip=("out", "overwrite", "workers", "executor"))


def collect_defender_data(policy: Policy, cfg: DefenderConfig, progress: bool = False) -> dict[str, Transitions]:
    """The clean data of one victim: ``train`` and ``held_out`` (split by episode) and ``calibration``.

    :param policy: the victim.
    :param cfg: sizes, noise and seed.
    :param progress: show tqdm bars.
    """
    kw = {"noise_prob": cfg.noise_prob, "noise_std": cfg.noise_std, "seed": cfg.data_seed, "progress": progress}
    data = collect_transitions(policy, cfg.n_transitions, **kw)
    train, held = data.split_by_episode(cfg.held_out, seed=cfg.data_seed)
    calibration = collect_transitions(policy, cfg.calibration_transitions, purpose="calibration", **kw)
    return {"train": train, "held_out": held, "calibration": calibration}


def collect_job(job: tuple[str, DefenderConfig]) -> dict[str, Transitions]:
    """One victim's clean data (a job of :func:`~rts_tutorial.executors.map_ordered`).

    :param job: ``(agent, config)``.
    """
    import torch

    from rts_tutorial.victim.store import load_victim

    torch.set_num_threads(1)
    agent, cfg = job
    return collect_defender_data(load_victim(agent)[0], cfg)


def _train_job(job: tuple[str, str, str, int, DefenderConfig, dict[str, Transitions]]) -> tuple[Any, dict[str, Any]]:
    """One defender: ``(state_dict, fields)`` of its dynamics model (a job of ``map_ordered``).

    :param job: ``(agent, recipe, objective, model seed, config, the agent's data)``.
    """
    import torch

    from rts_tutorial.victim.store import load_victim

    torch.set_num_threads(1)
    agent, recipe, objective, seed, cfg, d = job
    dyn = dynamics_recipe(recipe, objective=objective, seed=seed, epochs=cfg.epochs)
    model, fields = build_defender(load_victim(agent)[0], d["train"], d["held_out"], d["calibration"], dyn, cfg)
    return model, fields


def _data_fields(cfg: DefenderConfig, d: dict[str, Transitions] | None) -> dict[str, Any]:
    """The manifest's ``data`` entry: sizes, noise, seed, split and episode counts of one victim's data
    (``d`` ``None``: without the counts)."""
    counts = (
        {
            "episodes": int(np.unique(d["train"].episode).size + np.unique(d["held_out"].episode).size),
            "calibration_episodes": int(np.unique(d["calibration"].episode).size),
        }
        if d is not None
        else {}
    )
    return {
        "n_transitions": cfg.n_transitions,
        "calibration_transitions": cfg.calibration_transitions,
        "noise_prob": cfg.noise_prob,
        "noise_std": cfg.noise_std,
        "data_seed": cfg.data_seed,
        "split": f"by episode, {100 * cfg.held_out:g}% held out",
        **counts,
    }


def train_defenders(
    agents: tuple[str, ...],
    config: DefenderConfig | None = None,
    out_dir: Path | None = None,
    overwrite: bool = False,
    fan: FanOut = ONE_PROCESS,
) -> list[Path]:
    """For each victim: collect clean data, train every recipe x objective x model seed, ship them.

    The victims' data collections, then the defenders, are independent jobs fanned out by
    :func:`~rts_tutorial.executors.map_ordered` (every job one thread; the defenders are shipped by
    this process, in order), so the files are the same whatever ``workers`` and ``executor``.

    :param agents: the victims (``early``, ``late``, or poisoned pool runs such as ``poisoned_s2``).
    :param config: data, calibration, recipes and seeds (default: :class:`DefenderConfig`).
    :param out_dir: the data directory to ship into (default: the package's ``data/``).
    :param overwrite: replace shipped defenders.
    :param fan: workers, executor and progress bars (results do not depend on them).
    :return: the manifests written.
    """
    cfg = config or DefenderConfig()
    agents = tuple(agents)
    data = dict(zip(agents, fan.map(collect_job, [(a, cfg) for a in agents], desc="clean data")))
    jobs = [
        (agent, recipe, objective, seed, cfg, data[agent])
        for agent in agents
        for recipe in cfg.recipes
        for seed in cfg.model_seeds
        for objective in OBJECTIVES
    ]
    command = _train_command(agents, cfg)
    written = []
    for job, (model, fields) in zip(jobs, fan.map(_train_job, jobs, desc="defenders")):
        agent, recipe, objective, seed = job[:4]
        extra = {"data": _data_fields(cfg, data[agent]), "command": command}
        written.append(save_defender(model, fields, (recipe, agent, objective, seed), extra, out_dir, overwrite))
        e = fields["model_error_heldout"]
        print(
            f"{recipe} {agent} {objective} s{seed}: state L2 {e['state_l2']:.3f} action L2 "
            f"{e['action_l2']:.3f} thresholds {[round(h, 2) for h in fields['thresholds'].values()]} "
            f"({fields['train_wall_s']}s)",
            flush=True,
        )
    return written


def train_baselines(
    agents: tuple[str, ...],
    baselines: BaselineConfig | None = None,
    config: DefenderConfig | None = None,
    out_dir: Path | None = None,
    overwrite: bool = False,
    fan: FanOut = ONE_PROCESS,
) -> list[Path]:
    """For each victim: collect the clean data of its defenders again, fit the ridge model, calibrate the
    ensembles of its shipped members and fit the activation detector (those ``baselines.fit`` names); ship
    them (:mod:`~rts_tutorial.defence.baseline_store`).

    The data are made as ``config`` says, which must be how the members were trained and calibrated;
    a member trained on other data is refused before any work.

    :param agents: the victims (with their RTS defenders shipped).
    :param baselines: ridge penalties, members, recipes, floor (default: :class:`BaselineConfig`).
    :param config: the data, rates and box margin (default: :class:`DefenderConfig`, the shipped defenders').
    :param out_dir: the data directory (default: the package's ``data/``).
    :param overwrite: replace shipped baselines.
    :param fan: workers, executor and progress bars of the data collection (results do not depend on them).
    :return: the manifests written.
    """
    from rts_tutorial.defence.store import load_defender_manifest

    cfg, bcfg, agents = config or DefenderConfig(), baselines or BaselineConfig(), tuple(agents)
    how = _data_fields(cfg, None)  # how the data are made, without the episode counts
    for agent in agents:  # members trained on other data are refused before any work
        for m in [load_defender_manifest(agent, "single", s, out_dir, r) for r in bcfg.recipes for s in bcfg.members]:
            if {k: m.get("data", {}).get(k) for k in how} != how:
                raise bad_value("agents", agent, f"victims whose defenders were trained on the default data {how}")
    data = fan.map(collect_job, [(a, cfg) for a in agents], desc="clean data")
    command = _baselines_command(agents, bcfg)
    written = []
    for agent, d in zip(agents, data):
        extra = {"data": _data_fields(cfg, d), "command": command, "seed": cfg.data_seed}
        written += _ship_baselines(agent, d, cfg, bcfg, extra, out_dir, overwrite)
    return written


def _ship_baselines(
    agent: str,
    d: dict[str, Transitions],
    cfg: DefenderConfig,
    bcfg: BaselineConfig,
    extra: dict[str, Any],
    out_dir: Path | None,
    overwrite: bool,
) -> list[Path]:
    """Fit and ship one victim's baselines (``bcfg.fit``) from its clean data ``d``; the manifests written."""
    from rts_tutorial.config import LINEAR_RECIPE
    from rts_tutorial.defence.store import defender_stem
    from rts_tutorial.victim.store import load_victim

    policy, victim = load_victim(agent)
    written = []
    if "linear" in bcfg.fit:
        model, fields = linear_fields(policy, d, cfg, bcfg)
        manifest = {**fields, **extra, "recipe": LINEAR_RECIPE, "agent": agent, "objective": "single", "seed": 0}
        stem = defender_stem(agent, "single", 0, out_dir, LINEAR_RECIPE)
        written.append(save_baseline(stem, model.state_dict(), manifest, out_dir, overwrite))
        print(f"linear {agent}: alpha {fields['config']['alpha']:g}, thresholds {fields['thresholds']}", flush=True)
    if "activation" in bcfg.fit:
        tensors, fields = activation_fields(agent, policy, victim["sha256"], d, cfg, bcfg, out_dir)
        written.append(save_baseline(activation_stem(agent, out_dir), tensors, {**fields, **extra}, out_dir, overwrite))
        print(f"activation {agent}: thresholds {fields['thresholds']}", flush=True)
    for recipe in bcfg.recipes if "ensemble" in bcfg.fit else ():
        tensors, fields = ensemble_fields(agent, recipe, d["calibration"], cfg, bcfg, out_dir)
        stem = ensemble_stem(agent, recipe, out_dir)
        written.append(save_baseline(stem, tensors, {**fields, **extra}, out_dir, overwrite))
        print(f"ensemble {recipe} {agent}: floor {fields['floor']:.3g}, thresholds {fields['thresholds']}", flush=True)
    return written


def _baselines_command(agents: tuple[str, ...], bcfg: BaselineConfig) -> str:
    """The ``train-baselines`` command line that makes these baselines (for their manifests)."""
    from rts_tutorial.commands.defender_specs import TRAIN_BASELINES, TrainBaselinesCommand
    from rts_tutorial.commands.generate import command_line

    options = TrainBaselinesCommand(agents=tuple(agents), baselines=bcfg)
    return command_line(TRAIN_BASELINES, options, skip=("out", "overwrite", "workers", "executor"))
