"""``python -m rts_tutorial ablate``: what each choice of RTS is worth, swept one at a time; and the recipe factorial.

- **Threshold sweep.** Retention against the squared-L2 threshold (log-spaced, the paper's 110
  among them) for clean episodes, the paper's single- and two-step attacks, an in-range trigger
  and five-step bursts; per recipe x objective, both victims, the shipped model seed 0.
- **Lambda sweep.** The dual objective's weight lambda in {0, 0.1, 1, 10, 100} for both recipes
  (``late``, model seeds 0 and 1): held-out state and action error, and two-step retention at the
  default operating point (each model calibrated on the same clean calibration transitions).
- **Factorial** (:mod:`rts_tutorial.experiments.factorial`): which of the recipes' four factors makes the
  dual term pay.

Results go to ``OUT/ablation.json`` and ``OUT/ablation_thresholds.csv``; ``--ship`` also copies them
into ``data/ablation/`` (hash-listed) for the notebooks.

The study's jobs, one module each, as for ``stress`` and ``reproduce``: :mod:`.grid` (the sweeps' tables:
the cells and the lambda points), :mod:`.sweeps` (run them, pool each cell into a row), :mod:`.run`
(:func:`ablate`: the studies, the files, shipping), :mod:`.report` (figures and ``ablation.md``),
:mod:`.load`. The sweeps state no claims of their own; the notebooks and ``reproduce`` check theirs.
"""

from rts_tutorial.experiments.ablate.grid import (
    ATTACKERS,
    LAMBDA_SEEDS,
    LAMBDAS,
    THRESHOLDS,
    lambda_points,
    threshold_cells,
)
from rts_tutorial.experiments.ablate.load import load_ablation
from rts_tutorial.experiments.ablate.report import write_ablation_report
from rts_tutorial.experiments.ablate.run import ablate
from rts_tutorial.experiments.ablate.sweeps import lambda_sweep, threshold_sweep

__all__ = ["THRESHOLDS", "LAMBDAS", "LAMBDA_SEEDS", "ATTACKERS", "threshold_cells", "lambda_points"]
__all__ += ["threshold_sweep", "lambda_sweep", "ablate", "write_ablation_report", "load_ablation"]
