"""Integrity of the shipped data: one hash list for every file, manifests checked against a schema.

``data/SHA256SUMS`` lists the SHA-256 of every shipped file (weights, manifests, curves, tables) in
``sha256sum`` format, so ``cd data && sha256sum -c SHA256SUMS`` checks it too. The shipping commands
rewrite it; every load checks the files it reads against it, and validates each manifest against a
JSON schema (types, lengths, finite numbers) before any value is used. Names read from a manifest
never lead out of the data directory.

What this protects against: corruption, accidental edits, a file swapped for another (a victim for
another victim, a raised threshold in a manifest). What it does not: someone who can rewrite the
hash list as well; that needs a signature or a hash published somewhere the attacker cannot write.

>>> is_plain_name("late_curve.csv"), is_plain_name("../outside.csv")
(True, False)
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import jsonschema

from rts_tutorial.errors import ArtifactError
from rts_tutorial.manifest_schemas import LENGTHS, SCHEMAS

__all__ = [
    "SUMS_NAME",
    "sha256_file",
    "read_json",
    "validate",
    "is_plain_name",
    "inside",
    "record_hashes",
    "verify_hashes",
    "read_shipped_json",
    "SCHEMAS",
]

SUMS_NAME = "SHA256SUMS"


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's bytes.

    :param path: the file.
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _no_constants(name: str) -> Any:
    raise ValueError(f"non-finite number {name} (JSON has no NaN or Infinity)")


def read_json(path: Path) -> Any:
    """Parse a JSON file strictly: UTF-8, no NaN / Infinity; any failure is an :class:`ArtifactError`.

    :param path: the file.
    """
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"{path} is missing or not a file (train it, or restore data/ from git)")
    try:
        return json.loads(path.read_bytes().decode("utf-8"), parse_constant=_no_constants)
    except (UnicodeDecodeError, ValueError) as e:
        raise ArtifactError(f"{path} is not valid JSON (UTF-8, no NaN or Infinity): {e}") from e


def _get(obj: dict[str, Any], dotted: str) -> Any:
    for key in dotted.split("."):
        obj = obj[key]
    return obj


@functools.cache
def _validator(kind: str) -> Any:
    """The validator of ``kind``'s schema, the schema itself checked once (``jsonschema.validate`` checks it
    on every call, most of a manifest's load time)."""
    schema = SCHEMAS[kind]
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def validate(manifest: Any, kind: str, where: Path) -> dict[str, Any]:
    """Check a manifest against the schema of ``kind``; return it, or raise a clear :class:`ArtifactError`.

    :param manifest: the parsed JSON.
    :param kind: ``victim``, ``rts_defender`` or ``curves``.
    :param where: the manifest's path, for the message.
    """
    e = jsonschema.exceptions.best_match(_validator(kind).iter_errors(manifest))  # jsonschema.validate's choice
    if e is not None:
        field = ".".join(str(p) for p in e.absolute_path) or "(top level)"
        raise ArtifactError(f"manifest {where} is malformed at {field}: {e.message}") from None
    arch = manifest.get("architecture", {})
    for dotted, dim in LENGTHS[kind]:
        if len(_get(manifest, dotted)) != arch[dim]:
            raise ArtifactError(
                f"manifest {where} is malformed at {dotted}: expected {arch[dim]} values ({dim}), "
                f"found {len(_get(manifest, dotted))}"
            )
    if kind == "rts_defender" and any(lo > hi for lo, hi in zip(manifest["box_low"], manifest["box_high"])):
        raise ArtifactError(f"manifest {where} is malformed at box_low/box_high: a lower bound above its upper bound")
    return manifest


def is_plain_name(name: str) -> bool:
    """Whether ``name`` is a bare file name (no directory part, not ``.`` or ``..``).

    :param name: a file name read from a manifest.
    """
    return bool(re.fullmatch(r"[A-Za-z0-9_.\-]+", name)) and name not in (".", "..")


def inside(root: Path, path: Path) -> bool:
    """Whether ``path`` resolves to a place inside ``root``.

    :param root: the data directory.
    :param path: a path built from manifest contents.
    """
    return Path(path).resolve().is_relative_to(Path(root).resolve())


def _read_sums(data_dir: Path) -> dict[str, str]:
    path = Path(data_dir) / SUMS_NAME
    if not path.is_file():
        return {}
    sums = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        digest, _, name = line.partition("  ")
        if re.fullmatch(r"[0-9a-f]{64}", digest) and name:
            sums[name] = digest
    return sums


def record_hashes(data_dir: Path, files: Iterable[Path]) -> Path:
    """Add (or update) ``files`` in ``data_dir/SHA256SUMS``; entries for missing files are dropped.

    :param data_dir: the data directory.
    :param files: files inside it, just written by a shipping command.
    """
    import fcntl

    data_dir = Path(data_dir)
    data_dir.mkdir(parents=True, exist_ok=True)
    lock_path = (
        Path(tempfile.gettempdir())
        / f"rts_tutorial_{hashlib.sha256(str(data_dir.resolve()).encode()).hexdigest()[:16]}.lock"
    )
    with open(lock_path, "w") as lock:  # two shipping processes may write at once
        fcntl.flock(lock, fcntl.LOCK_EX)
        sums = _read_sums(data_dir)
        for f in files:
            if not inside(data_dir, f):
                raise ArtifactError(f"{f} is outside the data directory {data_dir}")
            sums[Path(f).resolve().relative_to(data_dir.resolve()).as_posix()] = sha256_file(f)
        sums = {name: d for name, d in sums.items() if (data_dir / name).is_file()}
        path = data_dir / SUMS_NAME
        tmp = path.with_suffix(".tmp")
        tmp.write_text("".join(f"{d}  {name}\n" for name, d in sorted(sums.items())), encoding="utf-8")
        tmp.replace(path)
    return path


def verify_hashes(data_dir: Path, files: Iterable[Path]) -> None:
    """Check ``files`` against ``data_dir/SHA256SUMS``; raise :class:`ArtifactError` on any mismatch.

    :param data_dir: the data directory.
    :param files: the files about to be read (inside it).
    """
    data_dir = Path(data_dir)
    sums = _read_sums(data_dir)
    if not sums:
        raise ArtifactError(
            f"{data_dir / SUMS_NAME} is missing or empty: the data directory's files cannot be "
            "checked (re-ship them with the project's commands, or restore data/ from git)"
        )
    for f in files:
        if not inside(data_dir, f):
            raise ArtifactError(f"{f} is outside the data directory {data_dir}; refusing to read it")
        name = Path(f).resolve().relative_to(data_dir.resolve()).as_posix()
        if name not in sums:
            raise ArtifactError(f"{f} is not listed in {data_dir / SUMS_NAME}; refusing to load it")
        if not Path(f).is_file() or sha256_file(f) != sums[name]:
            raise ArtifactError(
                f"{f} failed its integrity check against {data_dir / SUMS_NAME} (modified, corrupted "
                "or swapped); refusing to load it"
            )


def read_shipped_json(data_dir: Path, relative: str) -> Any:
    """A shipped JSON result (e.g. ``stress/stress.json``): its hash checked against the hash list, then
    parsed strictly (:func:`read_json`).

    :param data_dir: the data directory.
    :param relative: the file's path inside it.
    """
    path = Path(data_dir) / relative
    verify_hashes(Path(data_dir), [path])
    return read_json(path)
