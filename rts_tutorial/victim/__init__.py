"""The victim: DDPG training with a poisoned replay buffer, checkpoint selection, the shipped victims.

- :mod:`~rts_tutorial.victim.training`   :func:`train_victim` and its SB3 callbacks
- :mod:`~rts_tutorial.victim.selection`  the selection rule over checkpoints (selection seeds only)
- :mod:`~rts_tutorial.victim.store`      shipping and hash-checked loading of victims, curves, tables
"""

from rts_tutorial.victim.selection import choose_checkpoints, choose_run, choose_victims, evaluate_checkpoints
from rts_tutorial.victim.store import (
    AGENTS,
    POISONED_AGENTS,
    load_curves,
    load_policy,
    load_selection,
    load_victim,
    ship_victim,
    victim_path,
)
from rts_tutorial.victim.training import read_curve, train_victim

__all__ = [
    "choose_checkpoints",
    "choose_run",
    "choose_victims",
    "evaluate_checkpoints",
    "AGENTS",
    "POISONED_AGENTS",
    "load_curves",
    "load_policy",
    "load_selection",
    "load_victim",
    "ship_victim",
    "victim_path",
    "read_curve",
    "train_victim",
]
