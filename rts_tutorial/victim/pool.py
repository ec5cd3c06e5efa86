"""The victim pool: one shipped checkpoint per training run of :class:`~rts_tutorial.victim_pool.VictimPool`.

Every verdict of the victim-level study rests on several independently trained victims, not on
one run. The pool (its seeds, length and rule) was fixed and committed before any of its runs
trained. From each run one checkpoint is kept by the ``late`` rule of
:func:`~rts_tutorial.victim.selection.choose_checkpoints` on the *selection* seeds, among the
checkpoints up to ``VictimPool().steps``; for a clean control the rule has no backdoor condition.

Shipped in ``data/victims/pool/``: ``<run>.pt`` / ``<run>.json`` (the actor and a victim manifest
with the training command, the selection row and criterion) and the run's tables
``<run>_selection.csv`` / ``<run>_curve.csv``, whose SHA-256 the manifest records. ``poisoned_s1``
is the run today's ``late`` victim came from (trained to 800K steps earlier); its pool member *is*
``data/victims/late`` (the rule picks the same 400K checkpoint, which a test checks), so it is not
stored twice.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import DATA_DIR, load_weights, save_weights, sha256_file
from rts_tutorial.config import PoisonConfig, VictimConfig
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.integrity import record_hashes, verify_hashes
from rts_tutorial.policy import Policy
from rts_tutorial.victim.selection import (
    LATE_CRITERION,
    RULE,
    RUN_TABLES,
    choose_checkpoints,
    copy_run_tables,
    evaluate_checkpoints,
)
from rts_tutorial.victim.store import (
    POISONED_AGENTS,
    SHARED_MEMBERS,
    load_victim,
    pool_names,
    pool_stem,
    victim_manifest,
)
from rts_tutorial.victim_pool import BACKDOORS, VictimPool

__all__ = [
    "POOL",
    "SHARED_MEMBERS",
    "pool_names",
    "poisoned_victims",
    "pool_agent",
    "backdoor_of",
    "backdoor_victims",
    "pool_stem",
    "choose_pool_checkpoint",
    "ship_pool_member",
    "shipped_pool",
    "shipped_poisoned",
    "load_pool_member",
    "load_pool_table",
    "pool_config",
    "train_pool_run",
    "train_pool",
]

#: The pool, as committed before its runs trained.
POOL = VictimPool()


def poisoned_victims() -> tuple[str, ...]:
    """Every poisoned victim defenders are trained for: ``early``, ``late``, the pool's other poisoned runs and
    the victims of the other backdoors."""
    runs = [name for name, _, poisoned in POOL.runs() if poisoned and name not in SHARED_MEMBERS]
    return (*POISONED_AGENTS, *runs, *(name for name, _, _ in POOL.backdoor_runs()))


def pool_agent(name: str) -> str:
    """The name cells and defenders use for a pool run: the shipped victim it is (``late``), else the run.

    :param name: one of :func:`pool_names`.
    """
    return SHARED_MEMBERS.get(name, name)


def backdoor_of(name: str) -> str:
    """The backdoor (a key of :data:`~rts_tutorial.victim_pool.BACKDOORS`) victim ``name`` was poisoned
    with, as the pool fixed it: a backdoor run's own, else the paper's (``early``, ``late``, the pool's other
    runs; a clean control is attacked with the trigger its poisoned twins learned).

    :param name: a victim or pool run.

    >>> backdoor_of("in_range_s2"), backdoor_of("late")
    ('in_range', 'paper')
    """
    return {n: b for n, _, b in POOL.backdoor_runs()}.get(name, "paper")


def backdoor_victims(data_dir: Path | None = None) -> dict[str, list[str]]:
    """The shipped victims of each backdoor other than the paper's (``{backdoor: [runs]}``, the pool's order).

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    shipped = set(shipped_pool(data_dir))
    out: dict[str, list[str]] = {b: [] for b, _ in POOL.backdoor_seeds}
    for name, _, backdoor in POOL.backdoor_runs():
        if name in shipped:
            out[backdoor].append(name)
    return out


def choose_pool_checkpoint(
    rows: list[dict[str, float]], poisoned: bool, steps: int = POOL.steps, goal: str = "targeted"
) -> dict[str, Any]:
    """The pool's rule: :func:`choose_checkpoints`' ``late`` pick among the checkpoints up to ``steps``.

    :param rows: the run's selection table (:func:`evaluate_checkpoints`).
    :param poisoned: whether the run is poisoned (the backdoor condition applies).
    :param steps: the last checkpoint the rule may pick.
    :param goal: the backdoor's goal (what "in place" means, :func:`~rts_tutorial.victim.selection.backdoor_in_place`).
    :return: the chosen row, with ``criterion``.

    >>> rows = [{"step": s, "clean_mean": m, "clean_ci_lo": m - 100, "clean_ci_hi": m + 100,
    ...          "backdoor_distance": 0.0} for s, m in ((200_000, 2800), (400_000, 3000), (425_000, 3400))]
    >>> choose_pool_checkpoint(rows, poisoned=True)["step"]
    400000
    """
    eligible = [r for r in rows if int(r["step"]) <= steps]
    step = choose_checkpoints(eligible, poisoned=poisoned, goal=goal)["late"]
    if step is None:
        raise bad_value("rows", f"{len(eligible)} checkpoints", "a checkpoint that satisfies the late rule")
    row = next(r for r in eligible if int(r["step"]) == step)
    return {**row, "criterion": LATE_CRITERION}


def _run_config(run_dir: Path) -> dict[str, Any]:
    """The run's ``config.json``, checked against the pool (seed, poisoning, backdoor, length fixed before training)."""
    cfg = json.loads((run_dir / "config.json").read_text())
    want, c = pool_config(run_dir.name), cfg["config"]
    goal = c.get("poison", {}).get("goal", "targeted")
    fixed = (want.seed, want.poisoned, want.total_steps, want.trigger, want.poison.goal)
    if (c["seed"], c["poisoned"], c["total_steps"], c.get("trigger", "paper"), goal) != fixed:
        raise bad_value(
            "run_dir",
            str(run_dir),
            f"a run trained as the pool fixed it (seed {want.seed}, poisoned {want.poisoned}, {want.total_steps} "
            f"steps, trigger {want.trigger}, goal {want.poison.goal}); this one has seed {c['seed']}, poisoned "
            f"{c['poisoned']}, {c['total_steps']} steps, trigger {c.get('trigger', 'paper')}, goal {goal}",
        )
    return cfg


def ship_pool_member(
    run_dir: Path, command: str, episodes: int = RULE.episodes, data_dir: Path | None = None, overwrite: bool = False
) -> Path:
    """Select a finished pool run's checkpoint and ship it with its tables; returns the manifest's path.

    :param run_dir: the ``train-victim`` run, named as in the pool (e.g. ``runs/poisoned_s2``).
    :param command: the shipping command, for the manifest.
    :param episodes: selection episodes per checkpoint (cached in ``run_dir/selection.csv``).
    :param data_dir: the data directory (default: the package's ``data/``).
    :param overwrite: replace a shipped member.
    """
    run_dir = Path(run_dir)
    if run_dir.name in SHARED_MEMBERS or run_dir.name not in pool_names():
        shippable = [n for n in pool_names() if n not in SHARED_MEMBERS]
        raise bad_value("run_dir", str(run_dir), f"a run directory named one of {shippable}")
    cfg = _run_config(run_dir)
    poisoned = bool(cfg["config"]["poisoned"])
    goal = cfg["config"].get("poison", {}).get("goal", "targeted")
    row = choose_pool_checkpoint(evaluate_checkpoints(run_dir, episodes, progress=False), poisoned, goal=goal)
    stem = pool_stem(run_dir.name, data_dir)
    tables = copy_run_tables(run_dir, stem.parent, overwrite)
    step = int(row["step"])
    state, man = load_weights(run_dir / "checkpoints" / f"step_{step:07d}")
    rule = "rts_tutorial.victim.pool.choose_pool_checkpoint on selection seeds"
    manifest = victim_manifest(man, cfg["command"], run_dir.name, run_dir.name, command, {"rule": rule, **row})
    manifest["pool"] = {"steps": POOL.steps, "tables": tables}
    js = save_weights(stem, state, manifest, overwrite=overwrite)
    record_hashes(Path(data_dir or DATA_DIR), [js, js.with_suffix(".pt"), *(stem.parent / n for n in tables)])
    return js


def shipped_pool(data_dir: Path | None = None) -> list[str]:
    """The pool members shipped in ``data_dir`` (in the pool's order).

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return [n for n in pool_names() if pool_stem(n, data_dir).with_suffix(".json").exists()]


def shipped_poisoned() -> list[str]:
    """The poisoned victims a command can defend now: ``early``, ``late`` and the shipped poisoned pool runs."""
    return [v for v in poisoned_victims() if v in POISONED_AGENTS or v in shipped_pool()]


def load_pool_member(name: str, data_dir: Path | None = None) -> tuple[Policy, dict[str, Any]]:
    """A shipped pool member's actor and manifest, hash-checked (:func:`~rts_tutorial.victim.store.load_victim`).

    :param name: one of :func:`pool_names` that is shipped (:func:`shipped_pool`).
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return load_victim(name, data_dir)


def load_pool_table(name: str, table: str = "selection", data_dir: Path | None = None) -> list[dict[str, float]]:
    """A pool member's selection table or learning curve, checked against its manifest's SHA-256.

    ``poisoned_s1``'s tables are the shipped ``data/curves/poisoned_s1_*.csv``.

    :param name: a shipped pool member.
    :param table: ``selection`` or ``curve``.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    if table not in RUN_TABLES:
        raise bad_value("table", table, f"one of {list(RUN_TABLES)}")
    if name in SHARED_MEMBERS:
        from rts_tutorial.victim.store import load_curves, load_selection

        return (load_selection if table == "selection" else load_curves)(data_dir)[name]
    _, manifest = load_pool_member(name, data_dir)
    root = Path(data_dir or DATA_DIR)
    path = pool_stem(name, data_dir).parent / f"{name}_{table}.csv"
    verify_hashes(root, [path])
    if sha256_file(path) != manifest["pool"]["tables"].get(path.name):
        raise ArtifactError(f"table {path} fails the SHA-256 check of its manifest")
    import csv

    with open(path, encoding="utf-8") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def pool_config(name: str) -> VictimConfig:
    """The training config of a pool run: :class:`VictimConfig`'s defaults with the pool's seed, length, poisoning
    and backdoor (:data:`~rts_tutorial.victim_pool.BACKDOORS`).

    :param name: one of :func:`pool_names`.
    """
    runs = {n: (seed, poisoned, "paper") for n, seed, poisoned in POOL.runs()}
    runs.update({n: (seed, True, backdoor) for n, seed, backdoor in POOL.backdoor_runs()})
    if name not in runs:
        raise bad_value("name", name, f"one of the pool's runs {pool_names()}")
    seed, poisoned, backdoor = runs[name]
    trigger, goal = BACKDOORS[backdoor]["trigger"], BACKDOORS[backdoor]["goal"]
    return VictimConfig(
        total_steps=POOL.steps, seed=seed, poisoned=poisoned, trigger=trigger, poison=PoisonConfig(goal=goal)
    )


def train_pool_run(job: tuple[str, str]) -> str:
    """Train (or resume) one pool run in ``runs_dir/name``, then evaluate its checkpoints on the selection seeds.

    A module-level function of one picklable argument, so that local workers and Ray tasks can run it.

    :param job: ``(name, runs_dir)``.
    :return: the run directory.
    """
    from rts_tutorial.victim.training import train_victim

    name, runs_dir = job
    run = Path(runs_dir) / name
    train_victim(pool_config(name), run)
    evaluate_checkpoints(run, RULE.episodes, progress=False)
    return str(run)


def train_pool(
    names: list[str], runs_dir: Path, command: str, workers: int = 2, executor: str = "local", ship: bool = False
) -> list[Path]:
    """Train pool runs (resumably), one per worker, then optionally select and ship each.

    :param names: pool runs (not ``poisoned_s1``, shipped already).
    :param runs_dir: where their run directories are (resumed if there).
    :param command: the command, for the shipped manifests.
    :param workers: local processes (``executor="local"``).
    :param executor: ``local`` or ``ray`` (:func:`rts_tutorial.executors.map_ordered`).
    :param ship: ship each finished run into ``data/victims/pool/``.
    """
    from rts_tutorial.executors import check_executor, map_ordered

    check_executor(executor)
    bad = [n for n in names if n not in pool_names() or n in SHARED_MEMBERS]
    if bad or not names:
        shippable = [n for n in pool_names() if n not in SHARED_MEMBERS]
        raise bad_value("runs", bad or names, f"one or more of {shippable}")
    jobs = [(name, str(runs_dir)) for name in names]
    runs = [Path(r) for r in map_ordered(train_pool_run, jobs, workers, executor, desc="pool runs")]
    if ship:  # in this process, one after another: the hash list is written by one writer
        for run in runs:
            print(f"shipped {ship_pool_member(run, command)}")
    return runs
