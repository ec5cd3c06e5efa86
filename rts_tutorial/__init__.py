"""rts-tutorial: Recover Triggered States (RTS), a defence against backdoors in RL, as a course.

Modules, named after the course's concepts:

- :mod:`rts_tutorial.environment`  the MDP (Hopper-v5 by default)
- :mod:`rts_tutorial.triggers`     triggers, attack schedules, the trigger wrapper
- :mod:`rts_tutorial.poisoning`    the injection stage (poisoned replay buffer)
- :mod:`rts_tutorial.victim`       DDPG victim training
- :mod:`rts_tutorial.policy`       the victim's actor as a plain torch module
- :mod:`rts_tutorial.evaluation`   episodes, means, bootstrap CIs, attack success
- :mod:`rts_tutorial.artifacts`    hashed, safely loaded weights and manifests
- :mod:`rts_tutorial.victims`      the shipped victims in ``data/``, checkpoint selection
- :mod:`rts_tutorial.dynamics`     clean-rollout data, dynamics models, single / dual objectives
- :mod:`rts_tutorial.defender`     the RTS defender wrapper and threshold calibration
- :mod:`rts_tutorial.defenders`    the shipped defenders
- :mod:`rts_tutorial.tv_bound`     the total-variation bound
- :mod:`rts_tutorial.experiments`  ``reproduce`` and the notebooks' experiment helpers
- :mod:`rts_tutorial.report`, :mod:`rts_tutorial.paper`  report.md and the paper's numbers
- :mod:`rts_tutorial.plots`, :mod:`rts_tutorial.rendering`, :mod:`rts_tutorial.course`  figures, clips, notebook set-up
"""

__version__ = "0.1.0"
