"""Artifacts: weights saved as plain tensors beside a JSON manifest, loaded only if the hash matches.

Every file shipped in ``data/`` is made by a command of this project. Its manifest
(``<name>.json``) records the command, seed, package versions, date and the SHA-256 of the
weights file (``<name>.pt``). Loading re-computes the hash, refuses a mismatch with a clear
:class:`ArtifactError`, and reads the weights with ``torch.load(..., weights_only=True)``: no
pickle of arbitrary objects. Nothing already saved is overwritten unless asked.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any, Callable

import torch

from rts_tutorial.errors import ArtifactError

__all__ = ["sha256_file", "package_versions", "save_weights", "load_weights", "load_manifest", "DATA_DIR", "write_json_new", "load_module"]

#: ``data/`` at the project root, where shipped artifacts live (``RTS_TUTORIAL_DATA`` overrides it,
#: e.g. for tests that must not touch the shipped files).
DATA_DIR = Path(os.environ.get("RTS_TUTORIAL_DATA", Path(__file__).resolve().parent.parent / "data"))

_PACKAGES = ("torch", "gymnasium", "mujoco", "stable-baselines3", "numpy")


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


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


def save_weights(stem: Path, state_dict: dict[str, torch.Tensor], manifest: dict[str, Any], overwrite: bool = False) -> Path:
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
    full.update({
        "file": pt.name,
        "sha256": sha256_file(pt),
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "versions": package_versions(),
    })
    full.setdefault("command", " ".join(["python", "-m", "rts_tutorial"] + sys.argv[1:]) if sys.argv and "rts_tutorial" in sys.argv[0] else None)
    write_json_new(js, full, overwrite=overwrite)
    return js


def load_manifest(stem: Path) -> dict[str, Any]:
    """Read ``stem.json``; a missing or unreadable manifest is an :class:`ArtifactError`."""
    js = Path(stem).with_suffix(".json")
    if not js.exists():
        raise ArtifactError(f"artifact manifest {js} is missing (train it, or restore data/ from git)")
    try:
        return json.loads(js.read_text())
    except json.JSONDecodeError as e:
        raise ArtifactError(f"artifact manifest {js} is not valid JSON: {e}") from e


def load_weights(stem: Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Load ``stem.pt`` after checking it against the SHA-256 in ``stem.json``.

    :raises ArtifactError: when either file is missing, or the hash differs (tampered or corrupted).
    """
    manifest = load_manifest(stem)
    pt = Path(stem).with_suffix(".pt")
    if not pt.exists():
        raise ArtifactError(f"artifact weights {pt} are missing")
    digest = sha256_file(pt)
    if digest != manifest.get("sha256"):
        raise ArtifactError(
            f"artifact {pt} failed its integrity check: SHA-256 is {digest}, the manifest expects "
            f"{manifest.get('sha256')}; the file was modified or corrupted, refusing to load it")
    try:
        state = torch.load(pt, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any failure to parse is an artifact error
        raise ArtifactError(f"artifact {pt} could not be read safely: {e}") from e
    return state, manifest


def load_module(stem: Path, build: Callable[[dict[str, Any]], torch.nn.Module]) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Load hashed weights into ``build(manifest["architecture"])``, frozen and in eval mode.

    :raises ArtifactError: on a failed hash, a manifest without ``architecture``, or weights that
        do not fit the architecture.
    """
    state, manifest = load_weights(stem)
    if "architecture" not in manifest:
        raise ArtifactError(f"manifest of {stem} has no 'architecture'; it does not describe a model")
    module = build(manifest["architecture"])
    try:
        module.load_state_dict(state)
    except RuntimeError as e:
        raise ArtifactError(f"weights of {stem} do not match the architecture in its manifest: {e}") from e
    module.eval()
    for p in module.parameters():
        p.requires_grad_(False)
    return module, manifest
