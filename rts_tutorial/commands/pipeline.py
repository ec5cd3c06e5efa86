"""The pipeline's commands: ``train-victim``, ``select-checkpoints``, ``ship-victims``, ``seal-data``,
``train-defenders``, ``train-baselines``.

Each ``run_*`` takes its command's config (:mod:`rts_tutorial.commands.specs`), checks what it can
before long work starts, and returns the exit code. Errors name the parameter; the CLI shows its flag.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

from rts_tutorial.commands.defender_specs import TrainBaselinesCommand, TrainDefendersCommand
from rts_tutorial.commands.options import check_writable_dir
from rts_tutorial.commands.specs import (
    SealCommand,
    SelectCommand,
    ShipPoolCommand,
    ShipVictimsCommand,
    TrainPoolCommand,
    TrainTaskPoolCommand,
    TrainVictimCommand,
)
from rts_tutorial.errors import RTSInputError, bad_value

__all__ = ["run_train_victim", "run_select_checkpoints", "run_ship_victims", "run_train_pool", "run_ship_pool"]
__all__ += ["run_train_task_pool"]
__all__ += ["run_seal_data", "run_train_defenders", "run_train_baselines", "shipped_victims"]


def run_train_victim(c: TrainVictimCommand) -> int:
    """``train-victim``: train or resume a victim run; prints its summary as JSON.

    :param c: the command's options.
    """
    from rts_tutorial.environment import check_env_id
    from rts_tutorial.victim.training import train_victim

    check_env_id(c.victim.env_id)
    check_writable_dir(c.out, "out")
    cfg = dataclasses.replace(c.victim, poison=c.poison)
    summary = train_victim(cfg, c.out, wall_limit_s=None if c.wall_limit_min is None else 60 * c.wall_limit_min)
    print(json.dumps(summary))
    return 0


def _check_run(name: str, run: Path) -> None:
    if not (Path(run) / "checkpoints").is_dir():
        raise bad_value(name, str(run), "a train-victim run directory with checkpoints/")


def run_select_checkpoints(c: SelectCommand) -> int:
    """``select-checkpoints``: evaluate a run's checkpoints on the selection seeds; one JSON line each.

    :param c: the command's options.
    """
    from rts_tutorial.victim.selection import evaluate_checkpoints

    _check_run("run", c.run)
    for row in evaluate_checkpoints(c.run, c.episodes):
        print(json.dumps(row))
    return 0


def run_ship_victims(c: ShipVictimsCommand) -> int:
    """``ship-victims``: choose the victims by the rule and ship them with their curves.

    :param c: the command's options.
    """
    from rts_tutorial.victim.selection import select_and_ship

    for name, runs in (("poisoned_runs", c.poisoned_runs), ("clean_run", [c.clean_run]), ("other_runs", c.other_runs)):
        for run in runs:
            _check_run(name, run)
    if len({run.name for run in [*c.poisoned_runs, c.clean_run]}) != len(c.poisoned_runs) + 1:
        raise bad_value(
            "poisoned_runs",
            [str(r) for r in c.poisoned_runs],
            "runs with distinct directory names, none the clean run",
        )
    command = "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else "ship-victims"
    select_and_ship(c.poisoned_runs, c.clean_run, c.other_runs, c.episodes, command, overwrite=c.overwrite)
    return 0


def _this_command() -> str:
    return "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else "python -m rts_tutorial"


def run_train_pool(c: TrainPoolCommand) -> int:
    """``train-pool``: train the pool's runs (resumably), locally or on Ray; optionally ship each.

    :param c: the command's options.
    """
    from rts_tutorial.victim.pool import train_pool

    check_writable_dir(c.runs_dir, "runs_dir")
    train_pool(list(c.runs), c.runs_dir, _this_command(), c.workers, c.executor, c.ship)
    return 0


def run_train_task_pool(c: TrainTaskPoolCommand) -> int:
    """``train-task-pool``: train runs of a pool on another task or algorithm (resumably), locally or on Ray.

    :param c: the command's options.
    """
    from rts_tutorial.victim.task_pool import train_task_pool

    check_writable_dir(c.runs_dir, "runs_dir")
    ship = _this_command() if c.ship else None
    for run in train_task_pool(c.pool, list(c.runs), c.runs_dir, c.workers, c.executor, ship):
        print(f"trained and evaluated {run}")
    return 0


def run_ship_pool(c: ShipPoolCommand) -> int:
    """``ship-pool``: select a finished pool run's checkpoint and ship it.

    :param c: the command's options.
    """
    from rts_tutorial.victim.pool import ship_pool_member

    _check_run("run", c.run)
    print(f"shipped {ship_pool_member(c.run, _this_command(), overwrite=c.overwrite)}")
    return 0


def run_seal_data(c: SealCommand) -> int:
    """``seal-data``: verify the data directory's files and write its hash list.

    :param c: the command's options.
    """
    from rts_tutorial.artifacts import seal_data

    if c.data_dir is not None and not Path(c.data_dir).is_dir():
        raise bad_value("data_dir", str(c.data_dir), "an existing data directory")
    path = seal_data(c.data_dir)
    print(f"wrote {path} ({len(path.read_text().splitlines())} files)")
    return 0


def run_train_defenders(c: TrainDefendersCommand) -> int:
    """``train-defenders``: collect clean data per agent, train and ship single / dual defenders.

    :param c: the command's options.
    """
    from rts_tutorial.config import OBJECTIVES
    from rts_tutorial.defence.store import defender_stem
    from rts_tutorial.defence.training import train_defenders
    from rts_tutorial.executors import FanOut

    cfg, agents = c.defender, shipped_victims(c.agents)
    if c.out is not None:
        check_writable_dir(c.out, "out")
    if not c.overwrite:
        stems = [
            defender_stem(ag, obj, s, c.out, r)
            for r in cfg.recipes
            for ag in agents
            for obj in OBJECTIVES
            for s in cfg.model_seeds
        ]
        existing = [p for p in (stem.with_suffix(".json") for stem in stems) if p.exists()]
        if existing:
            raise bad_value("overwrite", False, f"`overwrite` to replace {existing[0]} and {len(existing) - 1} more")
    train_defenders(agents, cfg, c.out, c.overwrite, FanOut(c.workers, c.executor))
    return 0


def shipped_victims(agents: tuple[str, ...] | None, name: str = "agents") -> tuple[str, ...]:
    """``agents`` (default: ``early`` and ``late``), refused (naming ``name``) unless every one is shipped.

    :param agents: what the user asked for.
    :param name: the parameter they were given as.
    """
    from rts_tutorial.victim.pool import shipped_poisoned
    from rts_tutorial.victim.store import POISONED_AGENTS

    agents = agents or POISONED_AGENTS
    shipped = shipped_poisoned()
    missing = [a for a in agents if a not in shipped]  # a pool run not yet shipped fails before any work
    if missing:
        raise bad_value(name, ",".join(missing), f"shipped poisoned victims, a subset of {shipped}")
    return tuple(agents)


def run_train_baselines(c: TrainBaselinesCommand) -> int:
    """``train-baselines``: the ridge model, the ensembles and the activation detector of each victim (those
    ``--fit`` names), shipped beside its defenders; refuses to replace a shipped one before any work.

    :param c: the command's options.
    """
    from rts_tutorial.config import LINEAR_RECIPE
    from rts_tutorial.defence.activation import activation_stem
    from rts_tutorial.defence.baseline_store import ensemble_stem
    from rts_tutorial.defence.store import check_shipped, defender_stem
    from rts_tutorial.defence.training import train_baselines
    from rts_tutorial.executors import FanOut

    b, agents = c.baselines, shipped_victims(c.agents)
    if c.out is not None:
        check_writable_dir(c.out, "out")
    for agent in agents:
        for recipe in b.recipes:
            for seed in b.members:
                try:
                    check_shipped(agent, "single", seed, c.out, recipe)
                except RTSInputError:
                    raise bad_value("members", list(b.members), f"shipped {recipe} model seeds of {agent}") from None
    if not c.overwrite:
        stems = [defender_stem(a, "single", 0, c.out, LINEAR_RECIPE) for a in agents if "linear" in b.fit]
        stems += [ensemble_stem(a, r, c.out) for a in agents for r in b.recipes if "ensemble" in b.fit]
        stems += [activation_stem(a, c.out) for a in agents if "activation" in b.fit]
        existing = [p for p in (stem.with_suffix(".json") for stem in stems) if p.exists()]
        if existing:
            raise bad_value("overwrite", False, f"`overwrite` to replace {existing[0]} and {len(existing) - 1} more")
    train_baselines(agents, b, None, c.out, c.overwrite, FanOut(c.workers, c.executor))
    return 0
