"""The paper's experiments, reproduced with honest statistics: ``python -m rts_tutorial reproduce``.

For each poisoned victim (``early``, ``late``) and each attack (single-step, two-step, every 20
steps) the return under four conditions (clean, attacked, single-objective RTS, dual-objective
RTS), the clean return with the dual defender on (false-alarm cost), detection rates, the model
error table, and the clean control under the same attacks. Every return cell has >= 50 episodes
(paired: every condition uses the same episode seeds), a plain mean, a bootstrap 95% CI and the
retention ``mean / clean mean``; defended cells pool 3 dynamics-model seeds (episodes split
evenly among them) and report the per-seed means as the spread.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import package_versions, write_json_new
from rts_tutorial.attack import AttackSchedule, paper_trigger
from rts_tutorial.config import DefenderConfig
from rts_tutorial.defence.training import train_baselines, train_defenders
from rts_tutorial.errors import bad_value
from rts_tutorial.executors import FanOut
from rts_tutorial.experiment_config import BaselineConfig, ReproduceConfig
from rts_tutorial.experiments.backdoor_claims import backdoor_claims
from rts_tutorial.experiments.backdoors_study import (
    BACKDOOR_RECIPE,
    BACKDOOR_STUDY_SEED,
    backdoor_effects,
    backdoor_grid,
    backdoors_table,
    frontier_table,
)
from rts_tutorial.experiments.baselines_study import (
    BASELINE_POINT,
    BASELINE_RECIPE,
    baseline_claims,
    baseline_grid,
    baselines_table,
    with_baselines,
)
from rts_tutorial.experiments.cells import Cell, CellResult, run_cells, split_episodes
from rts_tutorial.experiments.grids import OPERATING_POINTS, beyond_grid, paper_grid
from rts_tutorial.experiments.pool_claims import pool_claims
from rts_tutorial.experiments.report import write_report
from rts_tutorial.experiments.summary import summarize
from rts_tutorial.experiments.victim_study import (
    POOL_STUDY_SEED,
    clean_means,
    pool_grid,
    pool_victims,
    with_defenders,
)
from rts_tutorial.lockstep import WIDTH
from rts_tutorial.numerics import numerics
from rts_tutorial.victim.pool import POOL, backdoor_victims
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = ["reproduce", "check_out_dir"]


def check_out_dir(out: Path, overwrite: bool, name: str = "out") -> Path:
    """Refuse an output directory that is a file, or that holds a previous ``summary.json``.

    :param out: the directory.
    :param overwrite: allow replacing a previous summary.
    :param name: the parameter's name in the message (the CLI translates it to its flag).
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise bad_value(name, str(out), "a directory (this is a file)")
    if (out / "summary.json").exists() and not overwrite:
        raise bad_value(name, str(out), "a directory without a previous summary.json (or pass `overwrite`)")
    return out


#: ``--quick``: the model seeds its grids run (the first), and those it trains when it retrains (an ensemble
#: baseline needs two members).
QUICK_SEEDS, QUICK_TRAINED_SEEDS = 1, 2


def _seeds(cfg: ReproduceConfig, base: tuple[int, ...], quick: bool, keep: int = QUICK_SEEDS) -> tuple[int, ...]:
    """This run's model seeds of ``base`` (:meth:`ReproduceConfig.model_seeds`); ``quick``: the first ``keep``."""
    seeds = cfg.model_seeds(base)
    return seeds[:keep] if quick else seeds


def _retrain(out: Path, cfg: ReproduceConfig, quick: bool, overwrite: bool) -> tuple[str, tuple[int, ...]]:
    """Train this run's defenders into ``out`` (every random choice follows ``cfg.seed``): ``early`` and
    ``late`` on every model seed, the pool's other poisoned victims (and the other backdoors') on the pool's
    (fewer) seeds; ``quick``: two seeds each (the ensemble's members). Returns the directory and the paper
    grid's model seeds."""
    base = DefenderConfig()
    dcfg = replace(
        base,
        model_seeds=_seeds(cfg, base.model_seeds, quick, QUICK_TRAINED_SEEDS),
        data_seed=cfg.seed,
        epochs=5 if quick else base.epochs,
        n_transitions=10_000 if quick else base.n_transitions,
        calibration_transitions=20_000 if quick else base.calibration_transitions,
    )
    ship = {"out_dir": out, "overwrite": overwrite, "fan": FanOut(cfg.workers, cfg.executor, progress=False)}
    train_defenders(POISONED_AGENTS, dcfg, **ship)
    victims = pool_victims()[0][: 2 if quick else None]  # --quick: the two victims its study runs
    victims += [a for agents in backdoor_victims().values() for a in agents[: 1 if quick else None]]
    others = [a for a in victims if a not in POISONED_AGENTS]
    members = _seeds(cfg, POOL.model_seeds, quick, QUICK_TRAINED_SEEDS)
    if others:
        train_defenders(tuple(others), replace(dcfg, model_seeds=members), **ship)
    train_baselines(tuple(victims), BaselineConfig(members=members), dcfg, **ship)
    return str(out), _seeds(cfg, base.model_seeds, quick)


def _pool_cells(
    cfg: ReproduceConfig, episodes: int, defender_dir: str | None, quick: bool = False
) -> tuple[list[Cell], dict[str, Any]]:
    """The victim study's cells and what its summary records about them (``quick``: two poisoned victims
    and one clean control, a smoke run of every path)."""
    seeds, recipes = _seeds(cfg, POOL.model_seeds, quick), DefenderConfig().recipes
    shipped, clean = pool_victims()
    poisoned, waiting = with_defenders(shipped, recipes, seeds, defender_dir)
    if quick:
        poisoned, clean = poisoned[:2], clean[:1]
    per_seed, total = split_episodes(episodes, seeds)
    cells = pool_grid(per_seed, cfg.seed, poisoned, clean, recipes, OPERATING_POINTS, seeds, defender_dir)
    compared, unfitted = with_baselines(poisoned, defender_dir)
    cells += baseline_grid(per_seed, cfg.seed, compared, seeds, defender_dir)
    info = {
        "victims": {"poisoned": poisoned, "clean": clean, "without_defenders": waiting},
        "baseline_victims": {"compared": compared, "without_baselines": unfitted},
        "episodes_per_condition": total,
        "model_seeds": list(seeds),
        "episode_seed": cfg.seed + POOL_STUDY_SEED,
    }
    return cells, info


def _backdoor_cells(
    cfg: ReproduceConfig, episodes: int, defender_dir: str | None, quick: bool = False
) -> tuple[list[Cell], dict[str, Any]]:
    """The study of the other backdoors' victims (:mod:`.backdoors_study`) and what its summary records
    about them (``quick``: the first victim of each backdoor)."""
    seeds, groups = _seeds(cfg, POOL.model_seeds, quick), backdoor_victims()
    shipped = [a for agents in groups.values() for a in agents[: 1 if quick else None]]
    controls = pool_victims()[1][: 1 if quick else None]
    ready, waiting = with_defenders(shipped, (BACKDOOR_RECIPE,), seeds, defender_dir)
    compared, _ = with_baselines(ready, defender_dir)
    per_seed, total = split_episodes(episodes, seeds)
    info = {
        "victims": {b: [a for a in agents if a in ready] for b, agents in groups.items()},
        "without_defenders": waiting,
        "with_baselines": compared,
        "controls": controls,
        "episodes_per_condition": total,
        "model_seeds": list(seeds),
        "episode_seed": cfg.seed + BACKDOOR_STUDY_SEED,
    }
    return backdoor_grid(per_seed, cfg.seed, ready, seeds, compared, defender_dir, controls), info


def _backdoor_summary(results: list[CellResult], info: dict[str, Any], seed: int) -> dict[str, Any]:
    """``summary["backdoors"]``: each victim's backdoor effect, every defender's table, the stealth frontier
    and the untargeted claim (empty tables while no such victim is shipped with its defenders)."""
    groups = info["victims"]
    victims = [a for agents in groups.values() for a in agents]
    return {
        **info,
        "effects": backdoor_effects(results, victims, seed, info["controls"]),
        "table": backdoors_table(results, groups, seed),
        "frontier": frontier_table(results, victims),
        "claims": backdoor_claims(results, groups, info["controls"], seed),
    }


def _pool_summary(results: list[CellResult], info: dict[str, Any], seed: int) -> dict[str, Any]:
    """``summary["pool"]``: the victims' clean returns and the claims over the pool."""
    poisoned, clean = info["victims"]["poisoned"], info["victims"]["clean"]
    recipes = DefenderConfig().recipes
    return {
        **info,
        "clean_return": clean_means(results, [*poisoned, *clean]),
        "claims": pool_claims(results, poisoned, clean, recipes, OPERATING_POINTS, seed),
        "baselines": _baselines_summary(results, info["baseline_victims"]["compared"], seed),
    }


def _baselines_summary(results: list[CellResult], compared: list[str], seed: int) -> dict[str, Any] | None:
    """``summary["pool"]["baselines"]``: every defender's retention and detection, and the claims against
    box + hold, over the victims with baselines (``None`` without any)."""
    if not compared:
        return None
    return {
        "recipe": BASELINE_RECIPE,
        "operating_point": BASELINE_POINT.key,
        "table": baselines_table(results, compared, seed),
        "claims": baseline_claims(results, compared, seed),
    }


def reproduce(
    out: Path,
    config: ReproduceConfig | None = None,
    quick: bool = False,
    retrain: bool = False,
    overwrite: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Run every cell, write ``summary.json``, ``report.md`` and figures into ``out``.

    :param out: the output directory (created).
    :param config: seed, episodes per cell and workers (default: :class:`ReproduceConfig`).
    :param quick: a smoke run of every path in about a minute: the first model seed only, ``config.quick_episodes``
        episodes a condition (one in the victim and backdoor studies); if it retrains, 10K transitions and 5 epochs.
    :param retrain: retrain the defenders into ``out`` instead of loading ``data/`` (always when seed != 0).
    :param overwrite: replace a previous ``summary.json`` in ``out``.
    :param progress: show a tqdm bar.
    :return: the summary written.
    """
    cfg = config or ReproduceConfig()
    out = check_out_dir(out, overwrite)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    episodes = max(2, min(cfg.episodes, cfg.quick_episodes)) if quick else cfg.episodes  # a paired CI needs 2
    defender_dir, model_seeds = None, _seeds(cfg, DefenderConfig().model_seeds, quick)
    if retrain or cfg.seed != 0:
        defender_dir, model_seeds = _retrain(out, cfg, quick, overwrite)
    recipes = DefenderConfig().recipes
    cells = paper_grid(episodes, cfg.seed, model_seeds, defender_dir, recipes=recipes) + beyond_grid(
        split_episodes(episodes, model_seeds)[1], cfg.seed, model_seeds, defender_dir
    )
    pool_episodes = 1 if quick else cfg.pool_episodes  # --quick: one episode (on one model seed)
    pool_cells, pool_info = _pool_cells(cfg, pool_episodes, defender_dir, quick)
    backdoor_cells, backdoor_info = _backdoor_cells(cfg, pool_episodes, defender_dir, quick)
    every = cells + pool_cells + backdoor_cells
    results = run_cells(every, cfg.workers, progress, desc="reproduce cells", executor=cfg.executor)
    n, m = len(cells), len(cells) + len(pool_cells)
    results, pool_results, backdoor_results = results[:n], results[n:m], results[m:]
    schedule = AttackSchedule.named("single")
    run_config = {
        "seed": cfg.seed,
        "episodes_per_cell": split_episodes(episodes, model_seeds)[1],
        "model_seeds": list(model_seeds),
        "quick": quick,
        "retrained_defenders": defender_dir is not None,
        "defender_dir": defender_dir,
        "recipes": list(recipes),
        "lockstep_width": WIDTH,
        "attack": {"trigger": paper_trigger().to_dict(), "period": schedule.period, "offset": schedule.offset},
        "versions": package_versions(),
        "numerics": numerics(),
        "wall_s": None,
    }
    summary = summarize(results, run_config)
    summary["pool"] = _pool_summary(pool_results, pool_info, cfg.seed)
    summary["backdoors"] = _backdoor_summary(backdoor_results, backdoor_info, cfg.seed)
    summary["config"]["wall_s"] = round(time.time() - t0, 1)
    write_json_new(out / "summary.json", summary, overwrite=overwrite)
    write_report(summary, out)
    return summary
