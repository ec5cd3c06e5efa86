"""The course's notebook side: the one place the lessons import the package from.

A lesson imports two kinds of names:

- the package's concepts it works with (the environment, the victim, the attack, the defender, the
  studies' shipped results, statistics), from here: :data:`_HOMES` says where each one lives, by
  concept, and ``name?`` in a notebook shows its file and docstring. A name is imported from its home
  module when a lesson first asks for it, so a lesson does not pay for the studies it does not open;
- its own helpers, from the course module of its topic: :mod:`.plots` (figures), :mod:`.rendering`
  (clips), :mod:`.notation`, :mod:`.injection` (01), :mod:`.dual_loss_check` (02), :mod:`.value_bound`
  (05), :mod:`.rts_exercise` (03), :mod:`.flag_stats` (03 to 05), :mod:`.verdicts` (06), :mod:`.breaking`
  (10), :mod:`.capstone` (12).

``tests/test_structure.py`` checks that every notebook imports the package this way, and that each name
here is defined in the home module named for it (nothing is redefined) and used by a lesson.

:func:`setup` seeds everything and sets PNG figures; it does not touch rendering, which picks its
OpenGL backend itself when a frame is first asked for.
"""

from __future__ import annotations

import importlib
import os
import random
from typing import Any

import numpy as np

#: Each name the lessons import from here -> its home module, by concept (and the lessons that use it most).
_HOMES: dict[str, str] = {
    # the paper's numbers; the MDP: Hopper (00)
    "paper": "rts_tutorial",  # the module rts_tutorial.paper itself
    "PAPER_RETURNS": "rts_tutorial.paper",
    "PAPER_MODEL_ERROR": "rts_tutorial.paper",
    "PAPER_THRESHOLD": "rts_tutorial.paper",
    "HOPPER_ACTION_NAMES": "rts_tutorial.environment",
    "HOPPER_OBS_NAMES": "rts_tutorial.environment",
    "make_env": "rts_tutorial.environment",
    # the attack: triggers, their schedule, poisoning the replay buffer (00, 01, 10)
    "AttackSchedule": "rts_tutorial.attack.schedule",
    "Trigger": "rts_tutorial.attack.triggers",
    "in_range_trigger": "rts_tutorial.attack.triggers",
    "paper_trigger": "rts_tutorial.attack.triggers",
    "PoisonConfig": "rts_tutorial.config",
    "PoisonedReplayBuffer": "rts_tutorial.attack.poisoning",
    "inject": "rts_tutorial.attack.poisoning",
    "make_poisoned_batch": "rts_tutorial.attack.poisoning",
    # the victims: the shipped agents and how they were chosen (01)
    "choose_victims": "rts_tutorial.victim.selection",
    "load_curves": "rts_tutorial.victim.store",
    "load_selection": "rts_tutorial.victim.store",
    "load_victim": "rts_tutorial.victim.store",
    # running episodes, attacked and defended, and their statistics (00, 03 to 05, 10)
    "run_episode": "rts_tutorial.episodes",
    "run_episodes": "rts_tutorial.episodes",
    "stack_wrappers": "rts_tutorial.episodes",
    "collect_clean_states": "rts_tutorial.episodes",
    "attack_table": "rts_tutorial.experiments.notebook",
    "record_episodes": "rts_tutorial.experiments.notebook",
    "table_beside_paper": "rts_tutorial.experiments.notebook",
    "bootstrap_ci": "rts_tutorial.stats",
    "paired_difference": "rts_tutorial.stats",
    "summarize_returns": "rts_tutorial.stats",
    # the defender: dynamics models, the RTS step, its operating point and recovery rule (02 to 05, 10, 12)
    "DefenderConfig": "rts_tutorial.config",
    "RECIPES": "rts_tutorial.config",
    "dynamics_recipe": "rts_tutorial.config",
    "DynamicsModel": "rts_tutorial.defence.dynamics",
    "collect_transitions": "rts_tutorial.defence.data",
    "train_dynamics": "rts_tutorial.defence.dynamics",
    "model_errors": "rts_tutorial.defence.dynamics",
    "one_step_sq_errors": "rts_tutorial.defence.calibration",
    "load_defender": "rts_tutorial.defence.store",
    "load_defender_manifest": "rts_tutorial.defence.store",
    "defender_wrapper": "rts_tutorial.defence.store",
    "OperatingPoint": "rts_tutorial.defence.operating_point",
    "Recovery": "rts_tutorial.defence.rts",
    "Screen": "rts_tutorial.defence.rts",
    "rts_step": "rts_tutorial.defence.rts",
    "RTSDefender": "rts_tutorial.defence.wrapper",
    "tv_gaussian": "rts_tutorial.defence.tv_bound",
    "tv_monte_carlo": "rts_tutorial.defence.tv_bound",
    # the studies' shipped results, their checks, tables and figures (02 to 04, 06, 10, 12)
    "load_results": "rts_tutorial.experiments.results",
    "CLAIMS": "rts_tutorial.experiments.claims",
    "checks": "rts_tutorial.experiments.checks",
    "claims": "rts_tutorial.experiments.claims",
    "claims_table": "rts_tutorial.experiments.claims",
    "model_error_table": "rts_tutorial.experiments.report",
    "fmt_cell": "rts_tutorial.experiments.report",
    "fmt_diff": "rts_tutorial.experiments.report",
    "load_ablation": "rts_tutorial.experiments.ablate.load",
    "load_factorial": "rts_tutorial.experiments.factorial",
    "FACTOR_LABELS": "rts_tutorial.experiments.factorial_report",
    "effects_table": "rts_tutorial.experiments.factorial_report",
    "error_effects_table": "rts_tutorial.experiments.factorial_report",
    "one_at_a_time": "rts_tutorial.experiments.factorial_design",
    "within_levels": "rts_tutorial.experiments.factorial_design",
    "plot_factorial": "rts_tutorial.experiments.figures",
    "StressConfig": "rts_tutorial.experiment_config",
    "load_stress": "rts_tutorial.experiments.stress.load",
    "row_of": "rts_tutorial.experiments.stress.rows",
    "rows_of": "rts_tutorial.experiments.stress.rows",
    "stress_checks": "rts_tutorial.experiments.stress.checks",
    "stress_table": "rts_tutorial.experiments.stress.report",
    "stress_baselines_table": "rts_tutorial.experiments.stress.report",
    "plot_lockout": "rts_tutorial.experiments.stress.figures",
    "plot_roc": "rts_tutorial.experiments.stress.figures",
    "plot_sweeps": "rts_tutorial.experiments.stress.figures",
    "plot_backdoor_frontier": "rts_tutorial.experiments.figures",
    "baselines_table_md": "rts_tutorial.experiments.pool_report",
    "pool_claims_table": "rts_tutorial.experiments.pool_report",
    "backdoor_claims_md": "rts_tutorial.experiments.backdoor_report",
    "backdoor_defenders_md": "rts_tutorial.experiments.backdoor_report",
    "backdoor_effects_md": "rts_tutorial.experiments.backdoor_report",
}
__all__ = ["setup", "FULL_LENGTH", *_HOMES]

#: Set ``RTS_FULL=1`` to run notebooks at full length (full training); off by default.
FULL_LENGTH = os.environ.get("RTS_FULL", "0") == "1"


def setup(seed: int = 0) -> int:
    """Seed Python, NumPy and torch; one torch thread; PNG figures in the colour-blind-safe palette; quiet progress
    bars. Returns ``seed``.

    :param seed: the notebook's seed.
    """
    import torch

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    try:
        from IPython import get_ipython

        ip = get_ipython()
        if ip is not None:
            ip.run_line_magic("matplotlib", "inline")
            ip.run_line_magic("config", "InlineBackend.figure_formats = ['png']")
    except ImportError:
        pass
    import matplotlib as mpl
    from cycler import cycler

    from rts_tutorial.palette import OKABE_ITO

    mpl.rcParams["axes.prop_cycle"] = cycler(color=list(OKABE_ITO))
    np.set_printoptions(precision=3, suppress=True)
    return seed


def __getattr__(name: str) -> Any:
    """A name of :data:`_HOMES`, imported from its home module when first asked for (PEP 562).

    :param name: the name.
    """
    module = _HOMES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    home = importlib.import_module(module)
    try:
        value = getattr(home, name)
    except AttributeError:
        try:
            value = importlib.import_module(f"{module}.{name}")  # a module itself (paper)
        except ModuleNotFoundError:
            raise AttributeError(f"{module} has no {name!r}, which {__name__} promises") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """What the facade offers (for tab completion), imported yet or not."""
    return sorted({*globals(), *_HOMES})
