"""rts-tutorial: Recover Triggered States (RTS), a defence against backdoors in RL, as a course.

Modules, named after the course's concepts:

- :mod:`rts_tutorial.environment`  the MDP (Hopper-v5 by default)
- :mod:`rts_tutorial.triggers`     triggers, attack schedules, the trigger wrapper
- :mod:`rts_tutorial.poisoning`    the injection stage (poisoned replay buffer)
- :mod:`rts_tutorial.victim`       DDPG victim training
- :mod:`rts_tutorial.policy`       the victim's actor as a plain torch module
- :mod:`rts_tutorial.evaluation`   episodes, means, bootstrap CIs, attack success
- :mod:`rts_tutorial.artifacts`    hashed, safely loaded weights and manifests
- :mod:`rts_tutorial.victims`      the shipped victims in ``data/``
"""

__version__ = "0.1.0"
