"""Training the pools on other tasks and algorithms (:data:`~rts_tutorial.victim_pool.TASK_POOLS`).

Each run's configuration is read off its committed :class:`~rts_tutorial.victim_pool.TaskPool` by
:func:`task_pool_config`; runs train resumably in ``runs_dir/<pool>/<run>``, one per worker, through the
project's one fan-out (:func:`rts_tutorial.executors.map_ordered`), and each finished run's checkpoints
are then evaluated on the selection seeds, as the Hopper pool's are.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import DATA_DIR, load_weights, save_weights
from rts_tutorial.config import PoisonConfig, VictimConfig
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import Policy
from rts_tutorial.victim_pool import TASK_POOLS, SelectionRule, TaskPool

__all__ = ["task_pool", "task_pool_config", "train_task_pool_run", "train_task_pool", "task_pool_stem"]
__all__ += ["ship_task_pool_member", "shipped_task_pool", "load_task_pool_member"]

#: Selection episodes per checkpoint: the rule's (named here so that a test can shorten it).
RULE_EPISODES: int = SelectionRule.episodes


def task_pool(name: str) -> TaskPool:
    """The committed pool called ``name``.

    :param name: one of :data:`~rts_tutorial.victim_pool.TASK_POOLS`.
    """
    if name not in TASK_POOLS:
        raise bad_value("pool", name, f"one of {sorted(TASK_POOLS)}")
    return TASK_POOLS[name]


def task_pool_config(pool: str, run: str) -> VictimConfig:
    """The training configuration of run ``run`` of pool ``pool``.

    >>> c = task_pool_config("walker2d", "in_range_s2")
    >>> c.env_id, c.seed, c.trigger, c.poison.target_action[:2], c.trainer
    ('Walker2d-v5', 2, 'in_range_17', (-1.0, -1.0), 'jax')

    :param pool: one of :data:`~rts_tutorial.victim_pool.TASK_POOLS`.
    :param run: one of its runs (``poisoned_s1``, ``clean_s1``, ...).
    """
    p = task_pool(pool)
    runs = {name: (seed, trigger) for name, seed, trigger in p.runs()}
    if run not in runs:
        raise bad_value("run", run, f"one of pool {pool}'s runs {list(runs)}")
    seed, trigger = runs[run]
    return VictimConfig(
        env_id=p.env_id,
        total_steps=p.steps,
        seed=seed,
        poisoned=trigger is not None,
        trigger=trigger or p.trigger,  # a clean control's curve is attacked with the paper-manner trigger
        poison=PoisonConfig(target_action=p.target_action),
        algorithm=p.algorithm,
        trainer=p.trainer,
    )


def train_task_pool_run(job: tuple[str, str, str]) -> str:
    """Train (or resume) one run in ``runs_dir/pool/run``, then evaluate its checkpoints on the selection seeds.

    A module-level function of one picklable argument, so that local workers and Ray tasks can run it.

    :param job: ``(pool, run, runs_dir)``.
    :return: the run directory.
    """
    from rts_tutorial.victim.selection import evaluate_checkpoints
    from rts_tutorial.victim.training import train_victim

    pool, run, runs_dir = job
    out = Path(runs_dir) / pool / run
    train_victim(task_pool_config(pool, run), out)
    evaluate_checkpoints(out, RULE_EPISODES, progress=False)
    return str(out)


def train_task_pool(
    pool: str, runs: list[str], runs_dir: Path, workers: int = 2, executor: str = "local", ship: str | None = None
) -> list[Path]:
    """Train runs of pool ``pool`` (resumably), one per worker.

    :param pool: one of :data:`~rts_tutorial.victim_pool.TASK_POOLS`.
    :param runs: its runs to train (all of them when empty).
    :param runs_dir: where run directories go (``runs_dir/pool/run``; resumed if there).
    :param workers: local processes (``executor="local"``).
    :param executor: ``local`` or ``ray``.
    :param ship: the command, to ship each finished run with (``None``: do not ship).
    """
    from rts_tutorial.executors import check_executor, map_ordered

    check_executor(executor)
    names = [name for name, _, _ in task_pool(pool).runs()]
    bad = [r for r in runs if r not in names]
    if bad:
        raise bad_value("runs", bad, f"runs of pool {pool}: {names}")
    jobs = [(pool, r, str(runs_dir)) for r in (runs or names)]
    done = [Path(r) for r in map_ordered(train_task_pool_run, jobs, workers, executor, desc=f"{pool} runs")]
    if ship is not None:  # in this process, one after another: the hash list is written by one writer
        for run in done:
            print(f"shipped {ship_task_pool_member(pool, run, ship)}")
    return done


def task_pool_stem(pool: str, run: str, data_dir: Path | None = None) -> Path:
    """Where a shipped member lives, without suffix: ``data/victims/<pool>/<run>``.

    :param pool: the pool.
    :param run: the run.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return Path(data_dir or DATA_DIR) / "victims" / pool / run


def ship_task_pool_member(
    pool: str, run_dir: Path, command: str, data_dir: Path | None = None, overwrite: bool = False
) -> Path:
    """Select a finished run's checkpoint by the pool rule and ship it with its tables; returns the manifest's path.

    The run must have been trained exactly as the committed rule says (its ``config.json`` equals
    :func:`task_pool_config`), and to its full length.

    :param pool: the pool.
    :param run_dir: the run directory (``runs/<pool>/<run>``).
    :param command: the shipping command, for the manifest.
    :param data_dir: the data directory (default: the package's ``data/``).
    :param overwrite: replace a shipped member.
    """
    from rts_tutorial.integrity import record_hashes
    from rts_tutorial.victim.pool import choose_pool_checkpoint
    from rts_tutorial.victim.selection import copy_run_tables, evaluate_checkpoints
    from rts_tutorial.victim.store import victim_manifest

    run_dir = Path(run_dir)
    want = task_pool_config(pool, run_dir.name)
    cfg = json.loads((run_dir / "config.json").read_text())
    if VictimConfig(**cfg["config"]).to_dict() != want.to_dict():
        raise bad_value("run_dir", str(run_dir), f"a run trained as pool {pool}'s rule fixes {run_dir.name}")
    status = json.loads((run_dir / "status.json").read_text()) if (run_dir / "status.json").exists() else {}
    if not status.get("finished"):
        raise bad_value("run_dir", str(run_dir), f"a finished run ({want.total_steps} steps)")
    rows = evaluate_checkpoints(run_dir, RULE_EPISODES, progress=False)
    row = choose_pool_checkpoint(rows, want.poisoned, steps=want.total_steps, goal=want.poison.goal)
    stem = task_pool_stem(pool, run_dir.name, data_dir)
    tables = copy_run_tables(run_dir, stem.parent, overwrite)
    state, man = load_weights(run_dir / "checkpoints" / f"step_{int(row['step']):07d}")
    rule = "rts_tutorial.victim.pool.choose_pool_checkpoint on selection seeds"
    manifest = victim_manifest(man, cfg["command"], run_dir.name, run_dir.name, command, {"rule": rule, **row})
    manifest["target_action"] = list(want.poison.target_action)  # a clean control's too: its task's target
    manifest["pool"] = {"name": pool, "steps": want.total_steps, "tables": tables, "wall_s": status.get("wall_s")}
    js = save_weights(stem, state, manifest, overwrite=overwrite)
    record_hashes(Path(data_dir or DATA_DIR), [js, js.with_suffix(".pt"), *(stem.parent / n for n in tables)])
    return js


def shipped_task_pool(pool: str, data_dir: Path | None = None) -> list[str]:
    """The members of ``pool`` shipped in ``data_dir``, in the pool's order.

    :param pool: the pool.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    names = [name for name, _, _ in task_pool(pool).runs()]
    return [n for n in names if task_pool_stem(pool, n, data_dir).with_suffix(".json").exists()]


def load_task_pool_member(pool: str, run: str, data_dir: Path | None = None) -> tuple[Policy, dict[str, Any]]:
    """A shipped member's actor and manifest, hash-checked.

    :param pool: the pool.
    :param run: the run.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.artifacts import load_module

    stem = task_pool_stem(pool, run, data_dir)
    if not stem.with_suffix(".json").exists():
        raise bad_value("run", run, f"a shipped member of pool {pool}: {shipped_task_pool(pool, data_dir)}")
    return load_module(stem, Policy.from_description, kind="victim", data_dir=Path(data_dir or DATA_DIR))
