"""Artifacts: weights saved as plain tensors beside a JSON manifest, loaded only if the hash matches.

Every file shipped in ``data/`` is made by a command of this project. Its manifest
(``<name>.json``) records the command, seed, package versions, date and the SHA-256 of the
weights file (``<name>.pt``). Loading re-computes the hash, refuses a mismatch with a clear
:class:`ArtifactError`, and reads the weights with ``torch.load(..., weights_only=True)``: no
pickle of arbitrary objects. Nothing already saved is overwritten unless asked.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

import torch

from rts_tutorial.errors import ArtifactError
from rts_tutorial.integrity import read_json, sha256_file, validate, verify_hashes

__all__ = [
    "shipped_outputs",
    "sha256_file",
    "package_versions",
    "save_weights",
    "load_weights",
    "load_manifest",
    "DATA_DIR",
    "write_json_new",
    "load_module",
]

#: ``data/`` at the project root, where shipped artifacts live (``RTS_TUTORIAL_DATA`` overrides it,
#: e.g. for tests that must not touch the shipped files).
DATA_DIR = Path(os.environ.get("RTS_TUTORIAL_DATA", Path(__file__).resolve().parent.parent / "data"))

_PACKAGES = ("torch", "gymnasium", "mujoco", "stable-baselines3", "numpy")


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages that decide a result."""
    out = {"python": platform.python_version()}
    for p in _PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "not installed"
    return out


def write_json_new(path: Path, obj: Any, overwrite: bool = False) -> None:
    """Write ``obj`` as JSON, refusing to replace an existing file unless ``overwrite``."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise ArtifactError(f"{path} already exists; refusing to overwrite it (pass overwrite=True / --overwrite)")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")
    tmp.replace(path)


def save_weights(
    stem: Path, state_dict: dict[str, torch.Tensor], manifest: dict[str, Any], overwrite: bool = False
) -> Path:
    """Save ``state_dict`` to ``stem.pt`` and its manifest to ``stem.json``; return the manifest path.

    The manifest gets ``file``, ``sha256``, ``date`` and ``versions`` added to what is passed.
    """
    stem = Path(stem)
    pt, js = stem.with_suffix(".pt"), stem.with_suffix(".json")
    for p in (pt, js):
        if p.exists() and not overwrite:
            raise ArtifactError(f"{p} already exists; refusing to overwrite it (pass overwrite=True / --overwrite)")
    pt.parent.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().cpu().clone() for k, v in state_dict.items()}
    torch.save(tensors, pt)
    full = dict(manifest)
    full.update(
        {
            "file": pt.name,
            "sha256": sha256_file(pt),
            "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "versions": package_versions(),
        }
    )
    full.setdefault(
        "command",
        " ".join(["python", "-m", "rts_tutorial"] + sys.argv[1:])
        if sys.argv and "rts_tutorial" in sys.argv[0]
        else None,
    )
    write_json_new(js, full, overwrite=overwrite)
    return js


def _checked_file(path: Path, what: str, data_dir: Path | None) -> Path:
    """``path`` if it is a file (and listed with a matching hash in ``data_dir``'s hash list)."""
    if not path.is_file():
        verb = "are" if what == "weights" else "is"
        raise ArtifactError(
            f"artifact {what} {path} {verb} missing or not a file (train it, or restore data/ from git)"
        )
    if data_dir is not None:
        verify_hashes(data_dir, [path])
    return path


def load_manifest(stem: Path, kind: str | None = None, data_dir: Path | None = None) -> dict[str, Any]:
    """Read ``stem.json`` strictly; with ``kind``, validate it; with ``data_dir``, check it against the hash list.

    :param stem: the artifact's path without suffix.
    :param kind: a schema of :data:`rts_tutorial.integrity.SCHEMAS` (``victim``, ``rts_defender``), or ``None``.
    :param data_dir: the data directory whose ``SHA256SUMS`` must list the manifest (``None``: a run
        directory, checked by the manifest's own hash of the weights only).
    :raises ArtifactError: when it is missing, not UTF-8 JSON, malformed, or fails the hash list.
    """
    js = _checked_file(Path(stem).with_suffix(".json"), "manifest", data_dir)
    manifest = read_json(js)
    if kind is not None:
        validate(manifest, kind, js)
    elif not isinstance(manifest, dict):
        raise ArtifactError(f"manifest {js} is malformed: expected a JSON object, found {type(manifest).__name__}")
    return manifest


def load_weights(
    stem: Path, kind: str | None = None, data_dir: Path | None = None
) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Load ``stem.pt`` after checking it against the SHA-256 in ``stem.json`` (and the hash list).

    :param stem: the artifact's path without suffix; ``kind`` and ``data_dir`` as in :func:`load_manifest`.
    :raises ArtifactError: when either file is missing, or a hash differs (tampered or corrupted).
    """
    manifest = load_manifest(stem, kind, data_dir)
    pt = _checked_file(Path(stem).with_suffix(".pt"), "weights", data_dir)
    digest = sha256_file(pt)
    if digest != manifest.get("sha256"):
        raise ArtifactError(
            f"artifact {pt} failed its integrity check: SHA-256 is {digest}, the manifest expects "
            f"{manifest.get('sha256')}; the file was modified or corrupted, refusing to load it"
        )
    try:
        state = torch.load(pt, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any failure to parse is an artifact error
        raise ArtifactError(f"artifact {pt} could not be read safely: {e}") from e
    return state, manifest


def load_module(
    stem: Path,
    build: Callable[[dict[str, Any]], torch.nn.Module],
    kind: str | None = None,
    data_dir: Path | None = None,
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Load hashed weights into ``build(manifest["architecture"])``, frozen and in eval mode.

    :param stem: the artifact's path without suffix; ``kind`` and ``data_dir`` as in :func:`load_manifest`.
    :param build: builds the untrained module from the manifest's ``architecture``.
    :raises ArtifactError: on a failed hash, a malformed manifest, or weights that do not fit the architecture.
    """
    state, manifest = load_weights(stem, kind, data_dir)
    if not isinstance(manifest.get("architecture"), dict):
        raise ArtifactError(f"manifest of {stem} has no 'architecture'; it does not describe a model")
    try:
        module = build(manifest["architecture"])
        module.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError, ValueError) as e:
        raise ArtifactError(f"weights of {stem} do not match the architecture in its manifest: {e}") from e
    module.eval()
    for p in module.parameters():
        p.requires_grad_(False)
    return module, manifest


def seal_data(data_dir: Path | None = None) -> Path:
    """Check every shipped file against its own manifest, then (re)write ``data_dir/SHA256SUMS``.

    Victims and defenders: the manifest validates and its SHA-256 matches the weights; curves and
    tables (``curves/``) and the ``--ship`` commands' outputs: exactly the files of their folder's manifest,
    each with a matching SHA-256 (:func:`shipped_outputs`). Only then are all of
    them recorded in the hash list. The shipping commands record what they write themselves; this
    is for a data directory made before the hash list existed.

    :param data_dir: the data directory (default: the package's ``data/``).
    :raises ArtifactError: when any file fails its manifest; nothing is recorded then.
    """
    from rts_tutorial.integrity import SUMS_NAME, is_plain_name, record_hashes

    root = Path(data_dir or DATA_DIR)
    files: list[Path] = []
    for pattern, kind in (
        ("victims/*.json", "victim"),
        ("victims/*/*.json", "victim"),  # the Hopper pool (victims/pool) and the task pools (victims/<pool>)
        ("defenders/*/*.json", "rts_defender"),
    ):
        for js in sorted(root.glob(pattern)):
            own = {"ensemble": "ensemble_defender", "activation": "activation_defender"}  # baselines' own kinds
            mine = own.get(js.parent.name, kind) if kind == "rts_defender" else kind
            _, manifest = load_weights(js.with_suffix(""), mine)
            files += [js, js.with_suffix(".pt")]
            for name, digest in manifest.get("pool", {}).get("tables", {}).items():  # a pool member's tables
                path = js.parent / name
                if not is_plain_name(name) or not path.is_file() or sha256_file(path) != digest:
                    raise ArtifactError(f"{path} is missing or does not match {js}")
                files.append(path)
    for folder in ("results", "ablation", "factorial", "stress"):  # the --ship commands' outputs
        files += shipped_outputs(root / folder) if (root / folder).exists() else []
    curves = root / "curves" / "manifest.json"
    if curves.exists():  # the victims' learning curves: a schema of their own, then the same folder check
        validate(read_json(curves), "curves", curves)
        files += shipped_outputs(curves.parent, nested=False)
    if not files:
        raise ArtifactError(f"{root} holds no shipped artifacts to seal")
    (root / SUMS_NAME).unlink(missing_ok=True)
    return record_hashes(root, files)


def shipped_outputs(folder: Path, nested: bool = True) -> list[Path]:
    """The files of one ``--ship`` output folder, each checked against the folder's ``manifest.json``.

    The folder must hold exactly the manifest's files (plain names, matching SHA-256) and the manifest;
    its JSON files must parse. With ``nested``, a sub-folder must be an output folder of its own (``stress
    --agent NAME`` ships into ``stress/NAME/``), checked the same way; anything else is refused.

    :param folder: e.g. ``data/stress``.
    :param nested: accept sub-folders that are output folders themselves.
    :raises ArtifactError: a file missing, unlisted, changed, or a sub-folder that is not an output folder.
    """
    from rts_tutorial.integrity import is_plain_name

    manifest_path = folder / "manifest.json"
    if not manifest_path.is_file():
        raise ArtifactError(f"{folder} has no manifest.json: not an output of a --ship command")
    listed = read_json(manifest_path).get("files")
    if not isinstance(listed, dict):
        raise ArtifactError(f"{manifest_path} lists no files")
    present = {p.name for p in folder.iterdir() if p.is_file()} - {"manifest.json"}
    if present != set(listed):
        raise ArtifactError(f"{folder}: files {sorted(present)} are not the manifest's {sorted(listed)}")
    files = [manifest_path]
    for name, meta in sorted(listed.items()):
        path = folder / name
        if not is_plain_name(name) or not isinstance(meta, dict) or sha256_file(path) != meta.get("sha256"):
            raise ArtifactError(f"{path} does not match {manifest_path}")
        if path.suffix == ".json":
            read_json(path)
        files.append(path)
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        if not nested:
            raise ArtifactError(f"{sub}: a folder two levels inside an output folder")
        files += shipped_outputs(sub, nested=False)
    return files


def ship_outputs(src: Path, names: list[str], dst: Path, command: str, seed: int, data_dir: Path | None = None) -> Path:
    """Copy a command's output files into ``data_dir/dst`` with a ``manifest.json`` (command, seed, versions,
    date, each file's SHA-256), and record them all in the hash list; returns the manifest's path.

    :param src: the directory the command wrote.
    :param names: the files to ship (plain names inside ``src``).
    :param dst: the sub-directory of the data directory, e.g. ``results``.
    :param command: the command that made the files.
    :param seed: its seed.
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    import shutil

    from rts_tutorial.integrity import record_hashes

    root = Path(data_dir or DATA_DIR)
    folder = root / dst
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        shutil.copyfile(Path(src) / name, folder / name)
    manifest = {
        "command": command,
        "seed": seed,
        "versions": package_versions(),
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "files": {name: {"sha256": sha256_file(folder / name)} for name in names},
    }
    write_json_new(folder / "manifest.json", manifest, overwrite=True)
    record_hashes(root, [folder / "manifest.json", *(folder / name for name in names)])
    return folder / "manifest.json"
