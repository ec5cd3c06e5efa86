"""``python -m rts_tutorial stress``: breaking RTS, and a recovery rule that resynchronises (notebook 10).

Against one victim (``StressConfig.agent``, default ``late``; the paper's attacks fire its own backdoor's
trigger), on the report seeds, every point runs its conditions on the same
episode seeds: undefended, single-objective RTS (the paper's recovery rule; the headline also with
``resync``) and dual-objective RTS with the paper's rule and with ``resync``
(:class:`rts_tutorial.defence.rts.Recovery`). :class:`~rts_tutorial.experiment_config.StressConfig` holds the grid's
parameters, :data:`~.grid.GRID` its table:

- **headline**: clean, the paper's single- and two-step attacks, and the one-shot perturbation
  (``+one_shot_value`` on the joint angles at step 20), ``headline_episodes`` over every shipped
  defender seed, at the default operating point; **headline_tight**: the same at ``tight_rule``
  (dual only);
- **bursts**: the paper's trigger for k consecutive steps every 20 (where does recovery by
  prediction break?);
- **one_shot**: one additive perturbation of the joint angles at step 20, by magnitude and
  operating point (the lock-out curve);
- **stealth_positions**, **stealth_velocities**: an additive trigger every 20 steps on two
  dimension groups, by magnitude: the share flagged and the return kept (the stealth frontier);
- **attackers**: replay (the true observation of 20 steps earlier), a sensor frozen for 5 steps,
  the in-range trigger and the box-aware one (``box_aware``: threshold-aware, capped to the box);
- **adaptive**: attackers who know the defender: a threshold- and box-aware one-shot, the same
  repeated every ``window + 2`` steps (so ``resync`` is re-locked each time it resynchronises),
  and the hijacker who writes the defender's own predictions (with and without a nudge);
- **windows**: the ``resync`` window (a sensitivity check; the default was fixed first);
- **baselines** (with ``with_baselines`` only): every baseline defender under the headline attacks, a
  5-step burst, the in-range trigger, replay and the two adaptive one-shots (:data:`~.grid.BASELINES`).

An attacker who knows the defender adds ``sqrt(share * h / len(dims))`` per dim, capped at a quarter of
the range box's width so that it stays inside the box (:mod:`rts_tutorial.attack.registry`; it knows
the defender it expects: the cell's, or the dual one of its model seed when undefended or a baseline).
Sweep points run ``episodes`` over ``sweep_model_seeds``. The ROC curve and AUROC of the distance score
per attack (dual, paper rule; negatives: the clean episodes' steps). ``OUT/stress.json``, ``OUT/stress.md`` and figures;
``--ship`` copies them into ``data/stress/`` (another victim's into ``data/stress/<agent>/``; hash-listed,
with a manifest) for the notebook.

The study's jobs, one module each: :mod:`.grid` (the table, :func:`stress_points`), :mod:`.rows`
(cells, rows), :mod:`.run` (:func:`stress`), :mod:`.checks`, :mod:`.roc`, :mod:`.report`,
:mod:`.figures`, :mod:`.load`. The recipe (``RECIPE = "modern"``) is a constant of :mod:`.grid`.
"""

from rts_tutorial.experiments.stress.checks import stress_checks
from rts_tutorial.experiments.stress.figures import SWEEP_AXES, plot_lockout, plot_roc, plot_sweeps
from rts_tutorial.experiments.stress.grid import (
    BASELINES,
    CONDITIONS,
    DUAL,
    GRID,
    RECIPE,
    SWEEP,
    Block,
    Point,
    Row,
    condition_name,
    headline_seeds,
    own_trigger,
    stress_points,
)
from rts_tutorial.experiments.stress.load import load_stress
from rts_tutorial.experiments.stress.report import stress_baselines_table, stress_table, write_stress_report
from rts_tutorial.experiments.stress.roc import point_key
from rts_tutorial.experiments.stress.rows import row_of, rows_of
from rts_tutorial.experiments.stress.run import check_stress_victim, stress, stress_dir

__all__ = ["RECIPE", "CONDITIONS", "SWEEP", "DUAL", "GRID", "BASELINES", "Block", "Row", "Point", "stress_points"]
__all__ += ["own_trigger", "headline_seeds", "check_stress_victim", "stress_dir"]
__all__ += [
    "stress_baselines_table",
    "stress",
    "rows_of",
    "row_of",
    "point_key",
    "load_stress",
    "stress_checks",
    "condition_name",
]
__all__ += ["stress_table", "write_stress_report", "SWEEP_AXES", "plot_sweeps", "plot_lockout", "plot_roc"]
