"""From a victim to shipped defenders: collect clean data, train every recipe x objective x model seed,
calibrate every threshold rule, ship (``python -m rts_tutorial train-defenders``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rts_tutorial.config import OBJECTIVES, DefenderConfig, dynamics_recipe
from rts_tutorial.defence.data import Transitions, collect_transitions
from rts_tutorial.defence.store import build_defender, save_defender
from rts_tutorial.policy import Policy

__all__ = ["collect_defender_data", "train_defenders"]


def _train_command(agents: tuple[str, ...], cfg: DefenderConfig) -> str:
    """The ``train-defenders`` command line that trains these defenders (for their manifests).

    :param agents: the victims.
    :param cfg: data, calibration, recipes and seeds.
    """
    from rts_tutorial.commands.generate import command_line
    from rts_tutorial.commands.specs import TRAIN_DEFENDERS, TrainDefendersCommand

    options = TrainDefendersCommand(agents=tuple(agents), defender=cfg)
    return command_line(TRAIN_DEFENDERS, options, skip=("out", "overwrite"))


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


def train_defenders(
    agents: tuple[str, ...],
    config: DefenderConfig | None = None,
    out_dir: Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
) -> list[Path]:
    """For each victim: collect clean data, train every recipe x objective x model seed, ship them.

    :param agents: the victims (``early``, ``late``).
    :param config: data, calibration, recipes and seeds (default: :class:`DefenderConfig`).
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
        d = collect_defender_data(policy, cfg, progress)
        extra = {
            "data": {
                "n_transitions": cfg.n_transitions,
                "calibration_transitions": cfg.calibration_transitions,
                "noise_prob": cfg.noise_prob,
                "noise_std": cfg.noise_std,
                "data_seed": cfg.data_seed,
                "split": f"by episode, {100 * cfg.held_out:g}% held out",
                "episodes": int(np.unique(d["train"].episode).size + np.unique(d["held_out"].episode).size),
                "calibration_episodes": int(np.unique(d["calibration"].episode).size),
            },
            "command": _train_command(agents, cfg),
        }
        for recipe in cfg.recipes:
            for seed in cfg.model_seeds:
                for objective in OBJECTIVES:
                    dyn = dynamics_recipe(recipe, objective=objective, seed=seed, epochs=cfg.epochs)
                    model, fields = build_defender(
                        policy, d["train"], d["held_out"], d["calibration"], dyn, cfg, progress
                    )
                    written.append(
                        save_defender(model, fields, (recipe, agent, objective, seed), extra, out_dir, overwrite)
                    )
                    e = fields["model_error_heldout"]
                    print(
                        f"{recipe} {agent} {objective} s{seed}: state L2 {e['state_l2']:.3f} action L2 "
                        f"{e['action_l2']:.3f} thresholds {[round(h, 2) for h in fields['thresholds'].values()]} "
                        f"({fields['train_wall_s']}s)",
                        flush=True,
                    )
    return written
