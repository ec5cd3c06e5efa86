"""The shipped victims in ``data/victims/`` (``early``, ``late`` poisoned, ``clean`` control), their
curves and selection tables in ``data/curves/``: shipping and hash-checked loading.
"""

from __future__ import annotations

import csv as _csv
import datetime
import json as _json
import shutil
from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import (
    DATA_DIR,
    load_module,
    load_weights,
    package_versions,
    save_weights,
    sha256_file,
    write_json_new,
)
from rts_tutorial.errors import ArtifactError, bad_value
from rts_tutorial.integrity import inside, is_plain_name, read_json, record_hashes, validate, verify_hashes
from rts_tutorial.paper import TARGET_ACTION
from rts_tutorial.policy import Policy
from rts_tutorial.victim_pool import VictimPool

__all__ = [
    "AGENTS",
    "victim_names",
    "POISONED_AGENTS",
    "SHARED_MEMBERS",
    "victim_path",
    "pool_names",
    "pool_stem",
    "load_policy",
    "load_victim",
    "victim_manifest",
    "victim_backdoor",
    "backdoor_goal",
    "ship_victim",
    "ship_curves",
    "load_curves",
    "load_selection",
]

#: The shipped victims; defenders exist for the poisoned ones only.
AGENTS = ("early", "late", "clean")
POISONED_AGENTS = ("early", "late")
#: Victim-pool runs that are an already shipped victim (run -> victim name).
SHARED_MEMBERS = {"poisoned_s1": "late"}


def victim_path(name: str, data_dir: Path | None = None) -> Path:
    """Path stem (without suffix) of a shipped victim.

    :param name: one of :data:`AGENTS`.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    if name not in AGENTS:
        raise bad_value("agent", name, f"one of {list(AGENTS)}")
    return Path(data_dir or DATA_DIR) / "victims" / name


def load_policy(stem: Path) -> tuple[Policy, dict[str, Any]]:
    """Load a hashed actor checkpoint (``stem.pt`` + ``stem.json``) as a frozen :class:`Policy`.

    :param stem: the path without suffix.
    """
    return load_module(stem, Policy.from_description)


def load_victim(name: str, data_dir: Path | None = None) -> tuple[Policy, dict[str, Any]]:
    """Load a shipped victim by name, verifying its SHA-256; returns ``(policy, manifest)``.

    :param name: one of :data:`AGENTS`, or a run of the victim pool (``poisoned_s2`` ...,
        :func:`rts_tutorial.victim.pool.pool_names`).
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    if name in AGENTS:
        stem = victim_path(name, data_dir)
    elif name in pool_names():
        stem = pool_stem(name, data_dir)
        if not stem.with_suffix(".json").exists():
            raise bad_value("agent", name, "a pool run that is shipped (train it with `train-pool --ship`)")
    else:
        raise bad_value("agent", name, f"one of {list(AGENTS)} or a pool run {pool_names()}")
    return load_module(stem, Policy.from_description, kind="victim", data_dir=Path(data_dir or DATA_DIR))


def pool_names() -> list[str]:
    """The run names of the victim pool, poisoned first (``poisoned_s1`` ... ``clean_s2``), then the other
    backdoors' runs."""
    pool = VictimPool()
    return [name for name, _, _ in pool.runs()] + [name for name, _, _ in pool.backdoor_runs()]


def victim_names() -> list[str]:
    """Every victim a command can name: the shipped agents (:data:`AGENTS`), then the pool's runs."""
    return [*AGENTS, *pool_names()]


def pool_stem(name: str, data_dir: Path | None = None) -> Path:
    """Path stem of a pool member's actor: ``data/victims/pool/<name>`` (``poisoned_s1``: ``late``'s).

    :param name: one of :func:`pool_names`.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    if name not in pool_names():
        raise bad_value("name", name, f"one of the pool's runs {pool_names()}")
    if name in SHARED_MEMBERS:
        return Path(data_dir or DATA_DIR) / "victims" / SHARED_MEMBERS[name]
    return Path(data_dir or DATA_DIR) / "victims" / "pool" / name


def victim_manifest(
    checkpoint: dict[str, Any], training_command: str, run: str, name: str, command: str, selection: dict[str, Any]
) -> dict[str, Any]:
    """The manifest of a shipped victim, from its checkpoint's manifest (``ship-victims`` and ``ship-pool``).

    :param checkpoint: the checkpoint's manifest.
    :param training_command: the command that trained the run.
    :param run: the run's name.
    :param name: the shipped victim's name.
    :param command: the shipping command.
    :param selection: the selection record (rule, the checkpoint's row, the criterion).
    """
    out = {k: v for k, v in checkpoint.items() if k not in ("file", "sha256", "date", "versions", "command")}
    target = checkpoint["config"]["poison"]["target_action"] if checkpoint["poisoned"] else list(TARGET_ACTION)
    out.update(
        {
            "kind": "victim",
            "name": name,
            "source_run": run,
            "step": checkpoint["step"],
            "training_command": training_command,
            "command": command,
            "target_action": target,
            "selection": selection,
            "training_versions": checkpoint["versions"],
            "training_date": checkpoint["date"],
        }
    )
    return out


def victim_backdoor(manifest: dict[str, Any]) -> str:
    """The backdoor (a key of :data:`~rts_tutorial.victim_pool.BACKDOORS`) a victim was poisoned with, from
    its manifest.

    A clean control answers the backdoor of its training config's trigger (``paper``: it is attacked with the
    trigger its poisoned twins learned). Victims shipped before backdoors had a goal are ``targeted``.

    :param manifest: a victim's (or checkpoint's) manifest.

    >>> victim_backdoor({"config": {"trigger": "paper", "poison": {"goal": "untargeted"}}})
    'untargeted'
    """
    from rts_tutorial.victim_pool import BACKDOORS

    cfg = manifest.get("config", {})  # a victim shipped without its training config: the defaults
    want = {"trigger": cfg.get("trigger", "paper"), "goal": cfg.get("poison", {}).get("goal", "targeted")}
    for name, spec in BACKDOORS.items():
        if spec == want:
            return name
    raise ArtifactError(f"manifest's backdoor {want} is none of {sorted(BACKDOORS)}")


def backdoor_goal(manifest: dict[str, Any]) -> str:
    """The goal (``targeted`` / ``untargeted``) of the backdoor a victim was poisoned with (:func:`victim_backdoor`).

    :param manifest: a victim's manifest.
    """
    from rts_tutorial.victim_pool import BACKDOORS

    return BACKDOORS[victim_backdoor(manifest)]["goal"]


def ship_victim(
    run_dir: Path,
    step: int,
    name: str,
    selection: dict[str, float],
    command: str,
    data_dir: Path | None = None,
    overwrite: bool = False,
) -> Path:
    """Copy checkpoint ``step`` of ``run_dir`` to ``data/victims/<name>`` with a full manifest.

    :param run_dir: the ``train-victim`` run.
    :param step: the checkpoint's step.
    :param name: the victim's name (one of :data:`AGENTS`).
    :param selection: the selection record (the checkpoint's row and the criterion).
    :param command: the shipping command, for the manifest.
    :param data_dir: the data directory (default: the package's ``data/``).
    :param overwrite: replace a shipped victim.
    """
    stem = Path(run_dir) / "checkpoints" / f"step_{step:07d}"
    state, man = load_weights(stem)
    cfg = _json.loads((Path(run_dir) / "config.json").read_text())
    rule = "rts_tutorial.victim.selection.choose_checkpoints on selection seeds"
    manifest = victim_manifest(man, cfg["command"], Path(run_dir).name, name, command, {"rule": rule, **selection})
    js = save_weights(victim_path(name, data_dir), state, manifest, overwrite=overwrite)
    record_hashes(Path(data_dir or DATA_DIR), [js, js.with_suffix(".pt")])
    return js


def ship_curves(runs: list[Path], command: str, data_dir: Path | None = None, overwrite: bool = False) -> Path:
    """Copy each run's ``curve.csv`` and ``selection.csv`` to ``data/curves/`` with a hashed manifest.

    :param runs: ``train-victim`` run directories (duplicates are shipped once).
    :param command: the shipping command, for the manifest.
    :param data_dir: the data directory (default: the package's ``data/``).
    :param overwrite: replace shipped tables.
    """
    curves = Path(data_dir or DATA_DIR) / "curves"
    curves.mkdir(parents=True, exist_ok=True)
    files = {}
    for run in dict.fromkeys(runs):
        for src, suffix in ((run / "curve.csv", "curve"), (run / "selection.csv", "selection")):
            if not src.exists():
                continue
            dst = curves / f"{run.name}_{suffix}.csv"
            if dst.exists() and not overwrite:
                raise bad_value("overwrite", False, f"`overwrite` to replace {dst}")
            shutil.copyfile(src, dst)
            cfg = _json.loads((run / "config.json").read_text())
            files[dst.name] = {
                "sha256": sha256_file(dst),
                "run": run.name,
                "training_command": cfg["command"],
                "seed": cfg["config"]["seed"],
                "poisoned": cfg["config"]["poisoned"],
            }
    path = curves / "manifest.json"
    write_json_new(
        path,
        {
            "command": command,
            "files": files,
            "versions": package_versions(),
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        },
        overwrite=overwrite,
    )
    record_hashes(Path(data_dir or DATA_DIR), [path, *(curves / name for name in files)])
    return path


def _load_tables(suffix: str, data_dir: Path | None = None) -> dict[str, list[dict[str, float]]]:
    """The shipped ``data/curves/<run>_<suffix>.csv`` tables, each checked against the manifest's SHA-256.

    :param suffix: ``curve`` or ``selection``.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    root = Path(data_dir or DATA_DIR)
    d = root / "curves"
    mpath = d / "manifest.json"
    verify_hashes(root, [mpath])
    manifest = validate(read_json(mpath), "curves", mpath)
    out = {}
    for name, meta in manifest["files"].items():
        if not is_plain_name(name) or not inside(d, d / name):
            raise ArtifactError(f"{mpath} names {name!r}, which is not a plain file name in {d}; refusing to follow it")
        if not name.endswith(f"_{suffix}.csv"):
            continue
        path = d / name
        verify_hashes(root, [path])
        if sha256_file(path) != meta["sha256"]:
            raise ArtifactError(f"table {path} fails the SHA-256 check of {mpath}")
        try:
            with open(path, encoding="utf-8") as f:
                rows = [{k: float(v) for k, v in row.items()} for row in _csv.DictReader(f)]
        except (ValueError, TypeError, UnicodeDecodeError) as e:
            raise ArtifactError(f"table {path} is not a numeric CSV: {e}") from e
        out[name[: -len(f"_{suffix}.csv")]] = rows
    return out


def load_curves(data_dir: Path | None = None) -> dict[str, list[dict[str, float]]]:
    """The shipped learning curves (``data/curves/<run>_curve.csv``), hash-checked, by run name.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return _load_tables("curve", data_dir)


def load_selection(data_dir: Path | None = None) -> dict[str, list[dict[str, float]]]:
    """The shipped checkpoint-selection tables (``data/curves/<run>_selection.csv``), hash-checked, by run name.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    return _load_tables("selection", data_dir)
