"""What the pipeline's commands take: each one's config dataclass and the :class:`~rts_tutorial.commands.generate.Spec`.

A command's config holds its own options (where the output goes, ``--ship``, ``--json``) and the
stage configs it runs (:mod:`rts_tutorial.config`, :mod:`rts_tutorial.experiment_config`); the
parser is generated from them, so each default and its help text are written once, on the field.
This module is declarations only; each spec names its ``run`` function (in :mod:`rts_tutorial.commands`'
other modules), and :data:`rts_tutorial.cli.COMMANDS` is made from the specs' ``SPECS`` tables.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rts_tutorial.commands.arguments import EPISODES_2, Arg, lazy
from rts_tutorial.commands.generate import Group, Spec
from rts_tutorial.commands.options import POSITIVE, int_at_least, int_list, path_arg, subset_of
from rts_tutorial.config import PoisonConfig, VictimConfig
from rts_tutorial.fields import option
from rts_tutorial.victim_pool import SelectionRule

__all__ = ["TrainVictimCommand", "SelectCommand", "ShipVictimsCommand", "TrainPoolCommand", "ShipPoolCommand"]
__all__ += ["SealCommand", "TrainTaskPoolCommand", "SPECS"]


@dataclass
class TrainVictimCommand:
    """``train-victim``: train or resume a victim run."""

    out: Path = field(metadata={"help": "run directory (resumes if it holds a run)"})
    wall_limit_min: float | None = option(None, "stop (resumably) after this many minutes")
    victim: VictimConfig = field(default_factory=VictimConfig)
    poison: PoisonConfig = field(default_factory=PoisonConfig)


_VICTIM_FIELDS = ("env_id", "total_steps", "seed", "net_arch", "batch_size", "learning_starts", "poisoned", "trigger")
_VICTIM_FIELDS += ("checkpoint_every", "curve_every", "curve_episodes", "resume_every", "algorithm", "trainer")
_POISON_FIELDS = (
    *("start", "every", "per_injection", "total", "maintain_every", "maintain_per_injection", "contrast", "goal"),
)
_AT_LEAST_1 = {n: Arg(type=int_at_least(1)) for n in ("checkpoint_every", "curve_every", "curve_episodes")}
TRAIN_VICTIM = Spec(
    "train-victim",
    "train a (poisoned or clean) DDPG or TD3 victim, resumably",
    TrainVictimCommand,
    (
        Group(TrainVictimCommand, ("out",)),
        Group(
            VictimConfig,
            _VICTIM_FIELDS,
            into="victim",
            args={
                **_AT_LEAST_1,
                "total_steps": Arg(flag="--steps", type=int_at_least(1)),
                "poisoned": Arg(flag="--clean"),
                "net_arch": Arg(type=int_list(1, maximum=4096)),
                "batch_size": Arg(type=int_at_least(1, maximum=65536)),
                "resume_every": Arg(type=int_at_least(1)),
                "algorithm": Arg(choices=lazy("rts_tutorial.config", "ALGORITHMS")),
                "trainer": Arg(choices=lazy("rts_tutorial.config", "TRAINERS")),
            },
        ),
        Group(
            PoisonConfig,
            _POISON_FIELDS,
            into="poison",
            prefix="poison_",
            args={
                "contrast": Arg(flag="--no-contrast"),
                "every": Arg(type=int_at_least(1)),
                "goal": Arg(choices=lazy("rts_tutorial.config", "BACKDOOR_GOALS")),
            },
        ),
        Group(TrainVictimCommand, ("wall_limit_min",), args={"wall_limit_min": Arg(type=POSITIVE)}),
    ),
    aliases={"run_dir": "out"},
    run="pipeline.run_train_victim",
)


@dataclass
class SelectCommand:
    """``select-checkpoints``: evaluate a run's checkpoints on the selection seeds."""

    run: Path = field(metadata={"help": "a train-victim run directory with checkpoints/"})
    episodes: int = option(SelectionRule.episodes, "selection episodes per checkpoint (clean and attacked each)")


SELECT = Spec(
    "select-checkpoints",
    "evaluate a run's checkpoints on the selection seeds",
    SelectCommand,
    (Group(SelectCommand, args={"episodes": EPISODES_2}),),
    run="pipeline.run_select_checkpoints",
)


@dataclass
class ShipVictimsCommand:
    """``ship-victims``: choose the victims by the rule and ship them with their curves."""

    poisoned_runs: list[Path] = field(
        metadata={"help": "poisoned runs to choose from (early and late come from one of them)"}
    )
    clean_run: Path = field(metadata={"help": "the clean control run"})
    other_runs: list[Path] = option([], "runs whose curves ship too")
    episodes: int = option(
        SelectionRule.episodes, "selection episodes per checkpoint (at least 2: a 95% interval needs several)"
    )
    overwrite: bool = option(False, "replace shipped victims and curves")


SHIP_VICTIMS = Spec(
    "ship-victims",
    "choose a run and its checkpoints by the stated rule; copy them to data/victims",
    ShipVictimsCommand,
    (
        Group(
            ShipVictimsCommand,
            args={
                "poisoned_runs": Arg(aliases=("--poisoned-run",), type=path_arg, nargs="+"),
                "other_runs": Arg(type=path_arg, nargs="*"),
                "episodes": EPISODES_2,
            },
        ),
    ),
    run="pipeline.run_ship_victims",
)


@dataclass
class SealCommand:
    """``seal-data``: verify the data directory's files and write its hash list."""

    data_dir: Path | None = option(None, "the data directory (default: the package's data/)")


SEAL = Spec(
    "seal-data",
    "check every shipped file against its manifest, then write data/SHA256SUMS",
    SealCommand,
    (Group(SealCommand),),
    run="pipeline.run_seal_data",
)


@dataclass
class TrainPoolCommand:
    """``train-pool``: train the victim pool's runs (resumably), on local processes or a Ray cluster."""

    runs: tuple[str, ...] = field(metadata={"help": "pool runs, comma-separated (e.g. poisoned_s2,clean_s1)"})
    runs_dir: Path = option(Path("runs"), "where the runs are trained (an interrupted run resumes)")
    workers: int = option(2, "local worker processes, one run each (--executor local)")
    executor: str = option("local", "local processes, or ray: one task per run on the cluster Ray finds")
    ship: bool = option(False, "select each finished run's checkpoint and ship it into data/victims/pool/")


@dataclass
class ShipPoolCommand:
    """``ship-pool``: select a finished pool run's checkpoint and ship it."""

    run: Path = field(metadata={"help": "a finished pool run directory (named as in the pool, e.g. runs/poisoned_s2)"})
    overwrite: bool = option(False, "replace a shipped pool member")


def _pool_runs_arg(text: str) -> tuple[str, ...]:
    """An argparse type: a comma-separated subset of the pool's runs still to train.

    :param text: what the user typed.
    """
    from rts_tutorial.victim.pool import SHARED_MEMBERS, pool_names

    return subset_of([n for n in pool_names() if n not in SHARED_MEMBERS])(text)


TRAIN_POOL = Spec(
    "train-pool",
    "train the victim pool's runs (experiment_config.VictimPool), resumably, locally or on Ray",
    TrainPoolCommand,
    (Group(TrainPoolCommand, args={"runs": Arg(type=_pool_runs_arg)}),),
    run="pipeline.run_train_pool",
)
SHIP_POOL = Spec(
    "ship-pool",
    "select a finished pool run's checkpoint by the pool's rule and ship it to data/victims/pool",
    ShipPoolCommand,
    (Group(ShipPoolCommand),),
    aliases={"run_dir": "run"},
    run="pipeline.run_ship_pool",
)


@dataclass
class TrainTaskPoolCommand:
    """``train-task-pool``: train a pool on another task or algorithm (victim_pool.TASK_POOLS), resumably."""

    pool: str = field(metadata={"help": "the pool (victim_pool.TASK_POOLS): walker2d, halfcheetah, hopper_td3"})
    runs: tuple[str, ...] = option((), "its runs, comma-separated (default: every run, in the pool's order)")
    runs_dir: Path = option(Path("runs"), "where the runs are trained, as runs_dir/pool/run (resumed if there)")
    workers: int = option(2, "local worker processes, one run each (--executor local)")
    executor: str = option("local", "local processes, or ray: one task per run on the cluster Ray finds")
    ship: bool = option(False, "select each finished run's checkpoint and ship it into data/victims/<pool>/")


def _task_pool_arg(text: str) -> str:
    """An argparse type: a pool of :data:`~rts_tutorial.victim_pool.TASK_POOLS`.

    :param text: what the user typed.
    """
    import argparse

    from rts_tutorial.victim_pool import TASK_POOLS

    if text not in TASK_POOLS:
        raise argparse.ArgumentTypeError(f"expected one of {sorted(TASK_POOLS)}, got {text!r}")
    return text


TRAIN_TASK_POOL = Spec(
    "train-task-pool",
    "train a victim pool on another task or algorithm (victim_pool.TASK_POOLS), resumably, locally or on Ray",
    TrainTaskPoolCommand,
    (
        Group(
            TrainTaskPoolCommand,
            args={
                "pool": Arg(type=_task_pool_arg),
                "runs": Arg(type=lambda t: tuple(r for r in t.split(",") if r)),
                "workers": Arg(type=int_at_least(1)),
            },
        ),
    ),
    run="pipeline.run_train_task_pool",
)

#: The specs of the victim and defender pipeline, by name.
SPECS = {s.name: s for s in (TRAIN_VICTIM, SELECT, SHIP_VICTIMS, TRAIN_POOL, SHIP_POOL, TRAIN_TASK_POOL, SEAL)}
