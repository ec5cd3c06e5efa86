"""``ablate`` itself: the studies it runs, the files it writes, what it ships."""

from __future__ import annotations

import csv
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import package_versions, ship_outputs, write_json_new
from rts_tutorial.config import DefenderConfig
from rts_tutorial.experiment_config import AblateConfig
from rts_tutorial.experiments.ablate.grid import LAMBDAS, THRESHOLDS
from rts_tutorial.experiments.ablate.report import write_ablation_report
from rts_tutorial.experiments.ablate.sweeps import lambda_sweep, threshold_sweep
from rts_tutorial.experiments.factorial import run_factorial
from rts_tutorial.numerics import numerics

__all__ = ["SWEEP_FILES", "ablate", "run_sweeps", "sweeps_command"]


#: What the sweeps write (and ship, into ``data/ablation/``).
SWEEP_FILES = ("ablation.json", "ablation_thresholds.csv")


def ablate(out: Path, config: AblateConfig | None = None, *, ship: bool = False, quick: bool = False) -> dict:
    """Run the studies: the sweeps write ``ablation.json`` and ``ablation_thresholds.csv``, the factorial
    ``factorial.json`` and its figure, into ``out`` (and ship them). Returns the sweeps' result.

    :param out: the output directory.
    :param config: episodes per cell, the run's seed, worker processes, studies (default: :class:`AblateConfig`).
    :param ship: also copy the results into ``data/ablation/`` (hash-listed).
    :param quick: the factorial's smoke run only (:func:`~rts_tutorial.experiments.factorial.run_factorial`).
    """
    cfg = config or AblateConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done: dict[str, Any] = {}
    if "factorial" in cfg.studies:
        done["factorial"] = run_factorial(out, cfg, quick=quick, ship=ship)
    if "sweeps" not in cfg.studies or quick:  # the smoke run is the factorial's only
        return done
    result = run_sweeps(out, cfg)
    if ship:
        ship_outputs(out, list(SWEEP_FILES), Path("ablation"), result["config"]["command"], cfg.seed)
    return {**result, **done}


def run_sweeps(out: Path, cfg: AblateConfig) -> dict[str, Any]:
    """The threshold and lambda sweeps, written to ``out`` (:data:`SWEEP_FILES` and ``ablation.md``).

    :param out: the output directory.
    :param cfg: episodes per cell, the run's seed, worker processes.
    """
    t0 = time.time()
    rows = threshold_sweep(cfg.episodes, cfg.seed, cfg.workers)
    lam = lambda_sweep(cfg.episodes, cfg.seed, cfg.workers)
    result = {
        "thresholds": rows,
        "lambda": lam,
        "config": {
            "episodes": cfg.episodes,
            "seed": cfg.seed,
            "threshold_values": list(THRESHOLDS),
            "lambdas": list(LAMBDAS),
            "default_rule": DefenderConfig().default_rule,
            "versions": package_versions(),
            "numerics": numerics(),
            "command": sweeps_command(cfg, out),
            "wall_s": round(time.time() - t0, 1),
        },
    }
    write_json_new(out / "ablation.json", result, overwrite=True)
    with open(out / "ablation_thresholds.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    write_ablation_report(result, out)
    return result


def sweeps_command(cfg: AblateConfig, out: Path) -> str:
    """The ``ablate`` command line that makes these sweeps (for the manifest; the options that change no
    sweep's result are left out).

    :param cfg: the run's config.
    :param out: where it writes.
    """
    from rts_tutorial.commands.generate import command_line
    from rts_tutorial.commands.study_specs import ABLATE, AblateCommand

    options = AblateCommand(out=out, ablate=replace(cfg, studies=("sweeps",)))
    factorial = tuple(name for name in vars(cfg) if name.startswith("factorial_"))
    return command_line(ABLATE, options, skip=("ship", "workers", *factorial))
