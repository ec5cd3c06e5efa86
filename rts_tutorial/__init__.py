"""rts-tutorial: Recover Triggered States (RTS), a defence against backdoors in RL, as a course.

The package follows the pipeline the course teaches, one subpackage per side::

    attack ──────────────► victim ──────────► defence ─────────────────────► experiments ──► report
    triggers, schedule,    DDPG training,     clean data -> dynamics model   cells of paired  summary.json,
    poisoned replay        selection,         (single / dual objective) ->   episodes,        report.md,
    buffer, test-time      shipped victims    RTS wrapper, shipped           reproduce        figures
    wrapper                                   defenders

Core modules (``paper``, ``config``, ``experiment_config``, ``fields``, ``seeds``, ``environment``,
``simulation``, ``policy``, ``counts``, ``stats``, ``cluster_bootstrap``, ``executors``, ``artifacts``,
``integrity`` and ``errors``) import none of the sides; ``episodes`` and ``lockstep`` use the attack side and
the RTS decision:

- :mod:`rts_tutorial.paper`        the paper's values and numbers (threshold 110, trigger, period 20 ...)
- :mod:`rts_tutorial.config`       every configurable default: one dataclass per stage, the CLI reads them
  (:mod:`rts_tutorial.experiment_config`: the studies' configs; :mod:`rts_tutorial.fields`: fields that
  carry their help text)
- :mod:`rts_tutorial.seeds`        episode seeds by purpose (report, curve, select, data, calibration)
- :mod:`rts_tutorial.environment`  the MDP (``Hopper-v5`` by default)
- :mod:`rts_tutorial.simulation`   one simulator step as the lockstep runner takes it (Gymnasium's, leaner)
- :mod:`rts_tutorial.policy`       the victim's actor as a plain torch module
- :mod:`rts_tutorial.counts`       what every episode counts per step (one accounting for both runners)
- :mod:`rts_tutorial.episodes`     the wrapper stack (env -> attacker -> defender -> agent) and rollouts
- :mod:`rts_tutorial.lockstep`     many episodes at once: one batched actor and model call per step
- :mod:`rts_tutorial.stats`        means, bootstrap CIs, AUROC, three-valued verdicts
- :mod:`rts_tutorial.cluster_bootstrap` CIs over victims -> model seeds -> episodes
- :mod:`rts_tutorial.executors`    local processes or a Ray cluster, results in job order
- :mod:`rts_tutorial.artifacts`    hashed, safely loaded weights and manifests
- :mod:`rts_tutorial.integrity`    ``data/SHA256SUMS``, manifest schemas, strict JSON
- :mod:`rts_tutorial.errors`       errors that name the argument, the value and what was expected

The sides:

- :mod:`rts_tutorial.attack`       ``Trigger``, ``AttackSchedule``, ``TriggerWrapper``; ``attack.registry``
  (every named attack variant); ``attack.attackers`` (replay, freeze, hijack); ``attack.poisoning``
- :mod:`rts_tutorial.victim`       ``victim.training``, ``victim.selection``, ``victim.store``, ``victim.pool``
- :mod:`rts_tutorial.defence`      ``defence.data``, ``defence.dynamics``, ``defence.calibration``,
  ``defence.operating_point``, ``defence.rts`` (the RTS step, the recovery rules, ``Screen``),
  ``defence.wrapper`` (``RTSDefender``), ``defence.store``, ``defence.tv_bound``
- :mod:`rts_tutorial.experiments`  ``cells``, ``pooling``, ``grids``, ``summary``, ``claims``, ``reproduce``,
  ``report``, ``figures``, ``results``, ``evaluate``, ``ablate`` and ``stress`` (packages, one module a job),
  ``bench``, ``notebook``
- :mod:`rts_tutorial.course`       what the notebooks import: the package's names the lessons use, and set-up;
  ``course.plots``, ``course.rendering``, ``course.notation``, one helper module per lesson topic
  (``course.breaking`` for notebook 10 ...)

The command line (:mod:`rts_tutorial.cli`, the one registry; each command a config dataclass, a spec and
a ``run`` in :mod:`rts_tutorial.commands`) is the only part that knows every side. How closely each piece follows
the paper: ``docs/fidelity.md``.
"""

import os as _os

# The course runs many small matrix products (a 32-row batch through 256-wide layers per step), in
# worker processes that already use every core: BLAS threads only contend with each other there
# (measured: 5x slower per product on 2 cores). One BLAS thread per process, unless the user chose.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
