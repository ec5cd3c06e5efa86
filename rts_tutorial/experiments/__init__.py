"""The experiments: cells of paired episodes, ``reproduce``, its summary and report, notebook helpers.

- :mod:`~rts_tutorial.experiments.cells`      :class:`Cell`, running cells in workers
- :mod:`~rts_tutorial.experiments.grids`      ``reproduce``'s grid (the paper's cells, the attackers beyond it)
- :mod:`~rts_tutorial.experiments.pooling`    :func:`pooled`: one pooling of results for every study
- :mod:`~rts_tutorial.experiments.summary`    pooled return cells, detection, checks -> ``summary.json``
- :mod:`~rts_tutorial.experiments.reproduce`  ``python -m rts_tutorial reproduce``
- :mod:`~rts_tutorial.experiments.report`     ``report.md`` and its figures
- :mod:`~rts_tutorial.experiments.notebook`   :func:`attack_table`, :func:`record_episodes` for the notebooks
- :mod:`~rts_tutorial.experiments.stress`     ``python -m rts_tutorial stress``: attacks beyond the paper (notebook 10);
  a package, one module per job (grid table, rows, run, checks, ROC, report, figures, load)

Every study has one shape: a grid (a table of rows, data) -> cells (:mod:`.cells`) -> pools
(:func:`~rts_tutorial.experiments.pooling.pooled`) -> checks -> report and figures; its attacks are
named in :mod:`rts_tutorial.attack.registry`, its operating points are
:class:`~rts_tutorial.defence.operating_point.OperatingPoint` s.

Episodes and statistics themselves are :mod:`rts_tutorial.episodes` and :mod:`rts_tutorial.stats`,
re-exported here for the notebooks.
"""

from rts_tutorial.episodes import (
    backdoor_distance,
    collect_clean_states,
    run_episode,
    run_episodes,
    stack_wrappers,
)
from rts_tutorial.experiments.cells import Cell, run_cells, select
from rts_tutorial.experiments.notebook import attack_table, record_episodes, table_beside_paper
from rts_tutorial.experiments.reproduce import reproduce
from rts_tutorial.seeds import SEED_BASE
from rts_tutorial.stats import auroc, bootstrap_ci, summarize_returns

__all__ = [
    "SEED_BASE",
    "backdoor_distance",
    "collect_clean_states",
    "run_episode",
    "run_episodes",
    "stack_wrappers",
    "Cell",
    "run_cells",
    "select",
    "attack_table",
    "record_episodes",
    "table_beside_paper",
    "reproduce",
    "auroc",
    "bootstrap_ci",
    "summarize_returns",
]
