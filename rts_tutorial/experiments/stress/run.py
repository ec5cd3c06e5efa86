"""``stress``: the grid -> cells -> pools -> rows, paired differences, ROC -> checks -> ``stress.json``, report."""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.artifacts import package_versions, ship_outputs, write_json_new
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.experiments.cells import cached_defender, run_cells
from rts_tutorial.experiments.pooling import Pool, pooled
from rts_tutorial.experiments.stress.checks import stress_checks
from rts_tutorial.experiments.stress.grid import RECIPE, Point, condition_name, headline_seeds, stress_points
from rts_tutorial.experiments.stress.report import write_stress_report
from rts_tutorial.experiments.stress.roc import stress_roc
from rts_tutorial.experiments.stress.rows import point_cells, row
from rts_tutorial.numerics import numerics
from rts_tutorial.stats import paired_difference

__all__ = ["stress", "run_points", "check_stress_victim", "stress_dir"]

_FILES = ("stress.json", "stress.md")
#: The sections whose points get a paired difference ``dual/resync - dual/paper``.
_PAIRED = ("headline", "headline_tight")


def check_stress_victim(cfg: StressConfig) -> None:
    """Refuse (naming ``agent``) a victim that is not a shipped poisoned one with its RTS defenders (and, with
    ``with_baselines``, its baselines), before any episode runs.

    :param cfg: the grid's configuration.
    """
    from rts_tutorial.config import BASELINE_DEFENDERS, OBJECTIVES
    from rts_tutorial.defence.baseline_store import check_defender_shipped
    from rts_tutorial.errors import RTSInputError, bad_value
    from rts_tutorial.victim.pool import shipped_poisoned

    shipped = shipped_poisoned()
    if cfg.agent not in shipped:
        raise bad_value("agent", cfg.agent, f"a shipped poisoned victim, one of {shipped}")
    seeds = sorted({*headline_seeds(cfg.agent), *cfg.sweep_model_seeds})
    need = [(objective, ms) for ms in seeds for objective in OBJECTIVES]
    need += [(name, 0) for name in (BASELINE_DEFENDERS if cfg.with_baselines else ())]
    for defender, ms in need:
        try:
            check_defender_shipped(cfg.agent, defender, ms, None, RECIPE)
        except RTSInputError as e:
            what = f"a victim with its {RECIPE} {defender} defender of model seed {ms} shipped ({e})"
            raise bad_value("agent", cfg.agent, what) from None


def stress_dir(agent: str) -> Path:
    """Where a stress run of ``agent`` ships, inside ``data/``: ``stress`` for the default victim, else
    ``stress/<agent>``.

    :param agent: the victim.
    """
    return Path("stress") if agent == StressConfig().agent else Path("stress") / agent


def run_points(
    points: list[Point], cfg: StressConfig, progress: bool = True
) -> tuple[list[tuple[int, tuple[str, str]]], dict[tuple[int, str], Pool]]:
    """Run every point's cells; the (point index, condition) groups in order, and each group's pool.

    :param points: the grid's points.
    :param cfg: the grid's configuration (``seed``, ``workers``).
    :param progress: show a progress bar.
    :return: ``(groups, pools)``; ``pools`` is keyed by ``(point index, condition name)``.
    """
    groups = [(i, c, cells) for i, p in enumerate(points) for c, cells in zip(p.conditions, point_cells(p, cfg.seed))]
    flat = [cell for _, _, cells in groups for cell in cells]
    results = iter(run_cells(flat, cfg.workers, progress=progress, desc="stress cells", executor=cfg.executor))
    pools = {(i, condition_name(*c)): pooled([next(results) for _ in cells]) for i, c, cells in groups}
    return [(i, c) for i, c, _ in groups], pools


def _paired(points: list[Point], pools: dict[tuple[int, str], Pool], clean_mean: float, seed: int) -> dict:
    """``dual/resync - dual/paper`` on the same episodes, per attack of the headline sections."""
    paired: dict[str, dict[str, Any]] = {s: {} for s in _PAIRED}
    for i, p in enumerate(points):
        if p.section in paired:
            a, b = pools[(i, "dual/resync")].returns, pools[(i, "dual/paper")].returns
            paired[p.section][p.label] = paired_difference(a, b, scale=clean_mean, seed=seed)
    return paired


def _command(cfg: StressConfig, out: Path) -> str:
    """The command line that runs this grid again (every option of ``stress`` that changes its results:
    a run with other episode counts said only ``--out`` and ``--seed`` before)."""
    from rts_tutorial.commands.generate import command_line
    from rts_tutorial.commands.study_specs import STRESS, StressCommand

    return command_line(STRESS, StressCommand(out=out, stress=cfg), skip=("workers", "executor", "overwrite", "ship"))


def _config(cfg: StressConfig, out: Path) -> dict[str, Any]:
    """``result["config"]``: the grid, the victim, every shipped defender's thresholds, versions."""
    model_seeds = headline_seeds(cfg.agent)
    thresholds = {
        f"{obj}_s{ms}": {
            rule: cached_defender(cfg.agent, obj, ms, None, RECIPE).threshold_at(rule) for rule in cfg.one_shot_rules
        }
        for obj in ("single", "dual")
        for ms in model_seeds
    }
    return {
        **{k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()},
        "headline_model_seeds": list(model_seeds),
        "default_rule": OperatingPoint.default().rule,
        "thresholds": thresholds,
        "versions": package_versions(),
        "numerics": numerics(),
        "command": _command(cfg, out),
        "wall_s": None,
    }


def stress(out: Path, cfg: StressConfig | None = None, ship: bool = False, progress: bool = True) -> dict[str, Any]:
    """Run the grid; write ``stress.json``, ``stress.md`` and the figures into ``out`` (and ship them).

    :param out: the output directory (created; a previous ``stress.json`` is replaced).
    :param cfg: the grid (default: :class:`~rts_tutorial.experiment_config.StressConfig`).
    :param ship: also copy the results into ``data/`` + :func:`stress_dir` (hash-listed).
    :param progress: show a progress bar.
    """
    cfg = cfg or StressConfig()
    check_stress_victim(cfg)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    points = stress_points(cfg)
    groups, pools = run_points(points, cfg, progress)
    clean_i = next(i for i, p in enumerate(points) if (p.section, p.label) == ("headline", "clean"))
    clean = pools[(clean_i, "undefended")].returns
    rows = [row(points[i], c, pools[(i, condition_name(*c))], clean, cfg.seed) for i, c in groups]
    clean_mean = float(np.mean(clean))
    paired = _paired(points, pools, clean_mean, cfg.seed)
    result = {
        "rows": rows,
        "paired_resync_minus_paper": paired,
        "roc": stress_roc(points, pools, (clean_i, "dual/paper")),
        "clean_reference": {"n": len(clean), "mean": clean_mean},
        "checks": stress_checks(rows, paired, cfg),
        "config": _config(cfg, out),
    }
    result["config"]["wall_s"] = round(time.time() - t0, 1)
    write_json_new(out / "stress.json", result, overwrite=True)
    figures = write_stress_report(result, out)
    if ship:
        ship_outputs(out, [*_FILES, *figures], stress_dir(cfg.agent), result["config"]["command"], cfg.seed)
    return result
