"""``python -m rts_tutorial ablate``: what each choice of RTS is worth, swept one at a time.

- **Threshold sweep.** Retention against the squared-L2 threshold (log-spaced, the paper's 110
  among them) for clean episodes, the paper's single- and two-step attacks, an in-range trigger
  and five-step bursts; per recipe x objective, both victims, the shipped model seed 0.
- **Lambda sweep.** The dual objective's weight lambda in {0, 0.1, 1, 10, 100} for both recipes
  (``late``, model seeds 0 and 1): held-out state and action error, and two-step retention at the
  default operating point (each model calibrated on the same clean calibration transitions).

Results go to ``OUT/ablation.json`` and ``OUT/ablation_thresholds.csv``; ``--ship`` also copies them
into ``data/ablation/`` (hash-listed) for the notebooks.
"""

from __future__ import annotations

import csv
import multiprocessing as mp
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.artifacts import DATA_DIR, package_versions, ship_outputs, write_json_new
from rts_tutorial.attack import AttackSchedule, paper_trigger, registry
from rts_tutorial.config import OBJECTIVES, RECIPES, DefenderConfig, dynamics_recipe
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiment_config import AblateConfig
from rts_tutorial.experiments.cells import Cell, run_cells, select
from rts_tutorial.experiments.factorial import run_factorial
from rts_tutorial.numerics import numerics
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = ["THRESHOLDS", "LAMBDAS", "ATTACKERS", "threshold_sweep", "lambda_sweep", "ablate", "load_ablation"]
__all__ += ["write_ablation_report"]

#: Squared-L2 thresholds of the sweep (log-spaced; 110 is the paper's).
THRESHOLDS: tuple[float, ...] = (1.0, 3.0, 10.0, 30.0, 110.0, 300.0, 1000.0, 3000.0, 10000.0)
LAMBDAS: tuple[float, ...] = (0.0, 0.1, 1.0, 10.0, 100.0)
#: name -> (trigger, schedule) of the sweep's conditions (``clean``: no attack)
_NAMED = (registry.clean(), registry.paper_attack("single"), registry.paper_attack("two-step"), registry.in_range())
ATTACKERS = {a.name: (a.trigger, a.schedule) for a in (*_NAMED, registry.burst(5))}  # defined once, in the registry


def _cells(episodes: int, seed: int) -> list[Cell]:
    cells = []
    for agent in POISONED_AGENTS:
        for name, (trigger, schedule) in ATTACKERS.items():
            base = Cell(agent=agent, schedule=schedule, trigger=trigger, variant=name, n=episodes, seed=seed)
            cells.append(base)
            for recipe in RECIPES:
                for obj in OBJECTIVES:
                    for h in THRESHOLDS:
                        cells.append(
                            replace(base, defender=obj, recipe=recipe, operating_point=OperatingPoint.value(h))
                        )
    return cells


def threshold_sweep(episodes: int, seed: int, workers: int, progress: bool = True) -> list[dict[str, Any]]:
    """Rows ``{agent, attacker, recipe, objective, threshold, mean, retention, flagged_share, false_alarm_rate}``.

    ``flagged_share``: flagged triggered steps / triggered steps; ``false_alarm_rate``: flagged untriggered
    steps / untriggered steps of the same episodes (under attack, so flags that follow a trigger count too;
    for the ``clean`` attacker it is the clean false-positive rate).

    :param episodes: episodes per cell (report seeds).
    :param seed: the run's seed.
    :param workers: worker processes.
    :param progress: show a tqdm bar.
    """
    results = run_cells(_cells(episodes, seed), workers, progress, desc="threshold sweep")
    rows = []
    for agent in POISONED_AGENTS:
        clean = float(np.mean(select(results, agent=agent, variant="clean", defender="none")[0].returns))
        for name in ATTACKERS:
            und = select(results, agent=agent, variant=name, defender="none")[0]
            rows.append(
                {
                    "agent": agent,
                    "attacker": name,
                    "recipe": "none",
                    "objective": "none",
                    "threshold": None,
                    "mean": float(np.mean(und.returns)),
                    "retention": float(np.mean(und.returns)) / clean,
                    "flagged_share": None,
                    "false_alarm_rate": None,
                }
            )
            for r in select(results, agent=agent, variant=name):
                if r.cell.defender == "none":
                    continue
                m = float(np.mean(r.returns))
                rows.append(
                    {
                        "agent": agent,
                        "attacker": name,
                        "recipe": r.cell.recipe,
                        "objective": r.cell.defender,
                        "threshold": r.cell.operating_point.number,
                        "mean": m,
                        "retention": m / clean,
                        "flagged_share": r.flagged_triggered / r.triggered if r.triggered else None,
                        "false_alarm_rate": r.flagged_clean / max(1, r.steps - r.triggered),
                    }
                )
    return rows


_DATA: dict[str, Any] = {}


def _lambda_point(args: tuple[str, float, int]) -> dict[str, Any]:
    """Train one dual model (recipe, lambda, seed) on the shared data; measure it; run two-step episodes."""
    import torch

    from rts_tutorial.defence.store import DefenderBundle, build_defender
    from rts_tutorial.lockstep import run_lockstep

    torch.set_num_threads(1)
    recipe, lam, seed = args
    d, policy, cfg = _DATA["data"], _DATA["policy"], _DATA["cfg"]
    objective = "single" if lam == 0 else "dual"
    dyn = dynamics_recipe(recipe, objective=objective, lam=lam if lam else 1.0, seed=seed, epochs=cfg.epochs)
    model, fields = build_defender(policy, d["train"], d["held_out"], d["calibration"], dyn, cfg)
    defence = DefenderBundle(model, fields).defence()  # the default rule, as a shipped defender
    rets = [
        r.ret
        for r in run_lockstep(
            policy, range(_DATA["episodes"]), _DATA["seed"], paper_trigger(), AttackSchedule.named("two-step"), defence
        )
    ]
    e = fields["model_error_heldout"]
    return {
        "recipe": recipe,
        "lambda": lam,
        "model_seed": seed,
        "state_l2": e["state_l2"],
        "action_l2": e["action_l2"],
        "threshold": fields["threshold"],
        "two_step_mean": float(np.mean(rets)),
        "returns": [round(x, 2) for x in rets],
    }


def lambda_sweep(episodes: int, seed: int, workers: int, model_seeds: tuple[int, ...] = (0, 1)) -> list[dict[str, Any]]:
    """Rows per recipe x lambda x model seed for ``late`` (see the module docstring).

    :param episodes: two-step episodes per model (report seeds).
    :param seed: the run's seed.
    :param workers: worker processes.
    :param model_seeds: model seeds per point.
    """
    from rts_tutorial.defence.training import collect_defender_data
    from rts_tutorial.lockstep import run_lockstep
    from rts_tutorial.victim.store import load_victim

    policy, _ = load_victim("late")
    cfg = DefenderConfig()
    _DATA.update(data=collect_defender_data(policy, cfg), policy=policy, cfg=cfg, episodes=episodes, seed=seed)
    clean = float(np.mean([r.ret for r in run_lockstep(policy, range(episodes), seed)]))
    points = [(r, lam, s) for r in RECIPES for lam in LAMBDAS for s in model_seeds]
    with mp.get_context("fork").Pool(workers) as pool:
        rows = pool.map(_lambda_point, points)
    for row in rows:
        row["two_step_retention"] = row["two_step_mean"] / clean
    return rows


def ablate(out: Path, config: AblateConfig | None = None, *, ship: bool = False, quick: bool = False) -> dict:
    """Run the studies: the sweeps write ``ablation.json`` and ``ablation_thresholds.csv``, the factorial
    ``factorial.json`` and its figure, into ``out`` (and ship them). Returns the sweeps' result.

    :param out: the output directory.
    :param config: episodes per cell, the run's seed, worker processes, studies (default: :class:`AblateConfig`).
    :param ship: also copy the results into ``data/ablation/`` (hash-listed).
    :param quick: the factorial's smoke run only (:func:`~rts_tutorial.experiments.factorial.run_factorial`).
    """
    cfg = config or AblateConfig()
    episodes, seed, workers = cfg.episodes, cfg.seed, cfg.workers
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done: dict[str, Any] = {}
    if "factorial" in cfg.studies:
        done["factorial"] = run_factorial(out, cfg, quick=quick, ship=ship)
    if "sweeps" not in cfg.studies or quick:  # the smoke run is the factorial's only
        return done
    t0 = time.time()
    rows = threshold_sweep(episodes, seed, workers)
    lam = lambda_sweep(episodes, seed, workers)
    result = {
        "thresholds": rows,
        "lambda": lam,
        "config": {
            "episodes": episodes,
            "seed": seed,
            "threshold_values": list(THRESHOLDS),
            "lambdas": list(LAMBDAS),
            "default_rule": DefenderConfig().default_rule,
            "versions": package_versions(),
            "numerics": numerics(),
            "command": f"python -m rts_tutorial ablate --out {out} --episodes {episodes} --seed {seed}",
            "wall_s": round(time.time() - t0, 1),
        },
    }
    write_json_new(out / "ablation.json", result, overwrite=True)
    with open(out / "ablation_thresholds.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    write_ablation_report(result, out)
    if ship:
        ship_outputs(
            out, ["ablation.json", "ablation_thresholds.csv"], Path("ablation"), result["config"]["command"], seed
        )
    return {**result, **done}


def write_ablation_report(result: dict[str, Any], out: Path) -> Path:
    """``OUT/ablation.md`` with its figures: retention against the threshold, and the lambda sweep.

    :param result: what :func:`ablate` returned.
    :param out: the output directory.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, names = result["thresholds"], []
    for agent in POISONED_AGENTS:
        fig, axes = plt.subplots(1, len(ATTACKERS), figsize=(17, 3.4), sharey=True)
        for ax, attacker in zip(axes, ATTACKERS):
            mine = [r for r in rows if r["agent"] == agent and r["attacker"] == attacker]
            base = next(r for r in mine if r["recipe"] == "none")
            ax.axhline(base["retention"], color="k", ls=":", lw=1, label="undefended")
            for recipe in RECIPES:
                for obj in OBJECTIVES:
                    pts = sorted(
                        (r["threshold"], r["retention"]) for r in mine if (r["recipe"], r["objective"]) == (recipe, obj)
                    )
                    ax.plot(*zip(*pts), marker=".", label=f"{recipe} {obj}")
            ax.axvline(110, color="grey", lw=0.8)
            ax.set_xscale("log")
            ax.set_title(f"{agent}: {attacker}", fontsize=9)
            ax.set_xlabel("threshold (squared L2; grey: the paper's 110)", fontsize=8)
        axes[0].set_ylabel("retention")
        axes[-1].legend(fontsize=7)
        fig.tight_layout()
        names.append(f"ablation_threshold_{agent}.png")
        fig.savefig(out / names[-1], dpi=100)
        plt.close(fig)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    for recipe in RECIPES:
        lam = sorted((r for r in result["lambda"] if r["recipe"] == recipe), key=lambda r: r["lambda"])
        xs = sorted({r["lambda"] for r in lam})
        for ax, key in zip(axes, ("state_l2", "action_l2", "two_step_retention")):
            ys = [np.mean([r[key] for r in lam if r["lambda"] == x]) for x in xs]
            ax.plot([max(x, 0.01) for x in xs], ys, marker="o", label=recipe)
            ax.set_xscale("log")
            ax.set_title(f"late: {key.replace('_', ' ')} (lambda 0 plotted at 0.01)", fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    names.append("ablation_lambda.png")
    fig.savefig(out / names[-1], dpi=100)
    plt.close(fig)
    text = (
        f"# Ablation: threshold and lambda\n\n{result['config']['episodes']} episodes per point; made by "
        f"`{result['config']['command']}` in {result['config']['wall_s']} s.\n\n"
        + "\n".join(f"![{n}]({n})" for n in names)
        + "\n"
    )
    path = out / "ablation.md"
    path.write_text(text)
    return path


def load_ablation(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped ablation results (``data/ablation/ablation.json``), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.integrity import read_shipped_json

    return read_shipped_json(Path(data_dir or DATA_DIR), "ablation/ablation.json")
