"""Which recipe factor makes the dual term pay: the 2^4 factorial over the recipe's four factors.

The paper and modern recipes (:data:`rts_tutorial.config.RECIPES`) differ in four factors at once:
input standardisation, predicting the state change, the learning rate (2e-4 vs 1e-3) and weight
decay (0.01 vs 0). :func:`factorial_study` trains every combination
(:data:`~rts_tutorial.experiments.factorial_design.FACTORS`, 16), both
objectives, on several model seeds and victims, on the victim's own clean data (as ``train-defenders``
collects it), calibrates each model's default threshold on the same calibration transitions, and
runs the paper's two-step attack on the same episodes for both objectives. One *point* per
(combination, model seed, victim): the paired dual - single two-step retention difference, beside the
single-objective model's held-out state and action errors.

What the points say (each factor's main effect, the trend against the single model's error, each
factor's effect on that error; per victim and pooled) is :mod:`rts_tutorial.experiments.factorial_design`.
The design and its rule were fixed (and committed) before it was run.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.config import DefenderConfig, DynamicsConfig
from rts_tutorial.errors import bad_value
from rts_tutorial.experiment_config import AblateConfig
from rts_tutorial.experiments.factorial_design import (
    FACTORS,
    effects_by_victim,
    error_effects,
    error_trend,
    factor_effects,
    factorial_jobs,
)

__all__ = ["factorial_point", "factorial_study", "run_factorial", "load_factorial"]


def factorial_point(
    job: tuple[str, dict[str, Any], int], data: dict, cfg: DefenderConfig, episodes: int, seed: int
) -> dict[str, Any]:
    """Train both objectives of one point, calibrate them, run the two-step attack on the same episodes.

    :param job: ``(victim, combination, model seed)``.
    :param data: the victim's ``train`` / ``held_out`` / ``calibration`` transitions.
    :param cfg: rates, default rule, box margin, epochs.
    :param episodes: two-step episodes per model (report seeds ``0 .. episodes-1``, and as many clean ones).
    :param seed: the run's seed.
    """
    import torch

    from rts_tutorial.attack import AttackSchedule, paper_trigger
    from rts_tutorial.defence.store import DefenderBundle, build_defender
    from rts_tutorial.lockstep import run_lockstep
    from rts_tutorial.victim.store import load_victim

    torch.set_num_threads(1)
    victim, combo, model_seed = job
    policy, _ = load_victim(victim)
    clean = float(np.mean([r.ret for r in run_lockstep(policy, range(episodes), seed)]))
    row: dict[str, Any] = {"victim": victim, **combo, "model_seed": model_seed, "clean_mean": clean}
    for objective in ("single", "dual"):
        dyn = DynamicsConfig(objective=objective, seed=model_seed, epochs=cfg.epochs, **combo)
        model, f = build_defender(policy, data["train"], data["held_out"], data["calibration"], dyn, cfg)
        d = DefenderBundle(model, f).defence()  # the default rule, as a shipped defender
        two = run_lockstep(policy, range(episodes), seed, paper_trigger(), AttackSchedule.named("two-step"), d)
        e = f["model_error_heldout"]
        row[objective] = {
            "state_l2": e["state_l2"],
            "action_l2": e["action_l2"],
            "threshold": f["threshold"],
            "returns": [round(r.ret, 2) for r in two],
        }
    diffs = np.subtract(row["dual"]["returns"], row["single"]["returns"]) / clean
    row["dual_minus_single"] = float(np.mean(diffs))
    return row


def _point_job(job: tuple) -> dict[str, Any]:
    """One point (a job of :func:`~rts_tutorial.executors.map_ordered`): ``(point, data, cfg, episodes, seed)``."""
    return factorial_point(*job)


def factorial_study(
    victims: Sequence[str],
    seeds: Sequence[int],
    episodes: int,
    seed: int = 0,
    workers: int = 1,
    executor: str = "local",
    quick: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Every point of the design, its factor effects and its error trends (``ablation/factorial.json``).

    :param victims: the victims (each with its own clean data).
    :param seeds: the model seeds.
    :param episodes: two-step (and clean) episodes per model.
    :param seed: the run's seed (episodes; the data use ``DefenderConfig``'s seed, as the shipped defenders).
    :param workers: local worker processes (results do not depend on it).
    :param executor: ``local`` or ``ray``.
    :param quick: 10K + 20K transitions and 5 epochs (a smoke run: not the shipped design).
    :param progress: show tqdm bars.
    """
    from dataclasses import replace

    from rts_tutorial.defence.training import collect_job
    from rts_tutorial.executors import map_ordered

    cfg = DefenderConfig()
    if quick:
        cfg = replace(cfg, n_transitions=10_000, calibration_transitions=20_000, epochs=5)
    fan = {"workers": workers, "executor": executor, "progress": progress}
    data = dict(zip(victims, map_ordered(collect_job, [(v, cfg) for v in victims], desc="clean data", **fan)))
    jobs = [(j, data[j[0]], cfg, episodes, seed) for j in factorial_jobs(victims, seeds)]
    rows = map_ordered(_point_job, jobs, desc="factorial points", **fan)
    return {
        "factors": {k: list(v) for k, v in FACTORS.items()},
        "victims": list(victims),
        "model_seeds": list(seeds),
        "episodes": episodes,
        "quick": quick,
        "points": rows,
        "effects": factor_effects(rows, seed=seed),
        "effects_by_victim": effects_by_victim(rows, seed=seed),
        "trends": [error_trend(rows, e, seed=seed) for e in ("state_l2", "action_l2")],
        "error_effects": error_effects(rows, seed=seed),
    }


def run_factorial(out: Path, cfg: AblateConfig, quick: bool = False, ship: bool = False) -> dict[str, Any]:
    """``ablate``'s factorial: ``OUT/factorial.json`` and ``OUT/factorial.png`` (``--ship``: into ``data/factorial/``).

    :param out: the output directory.
    :param cfg: the victims, seeds, episodes, workers and seed.
    :param quick: the smoke run (one victim, one seed, small data: never shipped).
    :param ship: also copy the results into ``data/factorial/`` (hash-listed).
    """
    import time

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rts_tutorial.artifacts import package_versions, ship_outputs, write_json_new
    from rts_tutorial.experiments.figures import plot_factorial
    from rts_tutorial.numerics import numerics

    if quick and ship:
        raise bad_value("ship", True, "no `ship` with `quick`: the smoke run is not the design")
    t0 = time.time()
    victims, seeds = (
        (cfg.factorial_victims[:1], cfg.factorial_seeds[:1]) if quick else (cfg.factorial_victims, cfg.factorial_seeds)
    )
    episodes = min(cfg.factorial_episodes, 3) if quick else cfg.factorial_episodes
    result = factorial_study(victims, seeds, episodes, cfg.seed, cfg.workers, quick=quick)
    command = _command(cfg, quick)
    result["config"] = {"command": command, "seed": cfg.seed, "versions": package_versions(), "numerics": numerics()}
    result["config"]["wall_s"] = round(time.time() - t0, 1)
    write_json_new(Path(out) / "factorial.json", result, overwrite=True)
    fig = plot_factorial(result)
    fig.savefig(Path(out) / "factorial.png", dpi=90)
    plt.close(fig)
    if ship:
        ship_outputs(Path(out), ["factorial.json", "factorial.png"], Path("factorial"), command, cfg.seed)
    return result


def _command(cfg: AblateConfig, quick: bool) -> str:
    """The ``ablate`` command line that makes this factorial (its factorial options; for the manifest)."""
    from dataclasses import replace

    from rts_tutorial.commands.generate import command_line
    from rts_tutorial.commands.study_specs import ABLATE, AblateCommand

    options = AblateCommand(ablate=replace(cfg, studies=("factorial",)), quick=quick)
    return command_line(ABLATE, options, skip=("out", "ship", "workers", "episodes"))


def load_factorial(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped factorial (``data/factorial/factorial.json``), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.artifacts import DATA_DIR
    from rts_tutorial.integrity import read_shipped_json

    return read_shipped_json(Path(data_dir or DATA_DIR), "factorial/factorial.json")
