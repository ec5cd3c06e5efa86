"""The sweeps run: the threshold sweep's cells, each pooled into a row; the lambda sweep's models, each
trained, measured and attacked (:mod:`.grid` holds their tables)."""

from __future__ import annotations

from typing import Any

import numpy as np

from rts_tutorial.attack import AttackSchedule, paper_trigger
from rts_tutorial.config import DefenderConfig, dynamics_recipe
from rts_tutorial.executors import map_ordered
from rts_tutorial.experiments.ablate.grid import LAMBDA_SEEDS, lambda_points, threshold_cells
from rts_tutorial.experiments.cells import CellResult, run_cells, select
from rts_tutorial.experiments.pooling import rate
from rts_tutorial.victim.store import POISONED_AGENTS

__all__ = ["threshold_sweep", "sweep_row", "lambda_sweep"]


def sweep_row(result: CellResult, clean: float) -> dict[str, Any]:
    """One cell of the threshold sweep as a row (an undefended cell has no recipe, threshold or rates).

    :param result: the cell's result.
    :param clean: its victim's mean clean return (undefended, unattacked), which retention divides by.
    """
    cell, mean = result.cell, float(np.mean(result.returns))
    defended = cell.defender != "none"
    return {
        "agent": cell.agent,
        "attacker": cell.variant,
        "recipe": cell.recipe if defended else "none",
        "objective": cell.defender,
        "threshold": cell.operating_point.number if defended else None,
        "mean": mean,
        "retention": mean / clean,
        "flagged_share": rate(result.flagged_triggered, result.triggered) if defended else None,
        "false_alarm_rate": result.flagged_clean / max(1, result.steps - result.triggered) if defended else None,
    }


def threshold_sweep(episodes: int, seed: int, workers: int, progress: bool = True) -> list[dict[str, Any]]:
    """Rows ``{agent, attacker, recipe, objective, threshold, mean, retention, flagged_share, false_alarm_rate}``,
    one per cell of :func:`~.grid.threshold_cells`, in its order.

    ``flagged_share``: flagged triggered steps / triggered steps; ``false_alarm_rate``: flagged untriggered
    steps / untriggered steps of the same episodes (under attack, so flags that follow a trigger count too;
    for the ``clean`` attacker it is the clean false-positive rate).

    :param episodes: episodes per cell (report seeds).
    :param seed: the run's seed.
    :param workers: worker processes.
    :param progress: show a tqdm bar.
    """
    results = run_cells(threshold_cells(episodes, seed), workers, progress, desc="threshold sweep")
    clean = {
        agent: float(np.mean(select(results, agent=agent, variant="clean", defender="none")[0].returns))
        for agent in POISONED_AGENTS
    }
    return [sweep_row(r, clean[r.cell.agent]) for r in results]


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


def lambda_sweep(
    episodes: int, seed: int, workers: int, model_seeds: tuple[int, ...] = LAMBDA_SEEDS
) -> list[dict[str, Any]]:
    """Rows per recipe x lambda x model seed for ``late`` (:mod:`rts_tutorial.experiments.ablate` says what each holds).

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
    rows = map_ordered(_lambda_point, lambda_points(model_seeds), workers, progress=False)  # forked: _DATA shared
    for row in rows:
        row["two_step_retention"] = row["two_step_mean"] / clean
    return rows
