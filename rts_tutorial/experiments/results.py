"""The shipped full-run results: ``data/results/`` holds ``reproduce``'s ``summary.json`` and ``report.md``
(made by ``python -m rts_tutorial reproduce --ship``), which the notebooks and the README quote.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import DATA_DIR, ship_outputs
from rts_tutorial.errors import ArtifactError
from rts_tutorial.integrity import read_json, verify_hashes

__all__ = ["ship_results", "load_results"]

_FILES = ("summary.json", "report.md")


def ship_results(out: Path, command: str, data_dir: Path | None = None) -> Path:
    """Copy a full (not ``--quick``) run's ``summary.json``, ``report.md`` and figures into ``data/results/``.

    :param out: the ``reproduce`` output directory.
    :param command: the command that made it (recorded in ``data/results/manifest.json``).
    :param data_dir: the data directory (default: the package's ``data/``).
    """
    summary = read_json(Path(out) / "summary.json")
    if summary["config"].get("quick"):
        raise ArtifactError(f"{out}/summary.json is a --quick run; only full runs are shipped")
    figures = sorted(p.name for p in Path(out).glob("*.png"))  # the report's figures travel with it
    return ship_outputs(Path(out), [*_FILES, *figures], Path("results"), command, summary["config"]["seed"], data_dir)


def load_results(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped results, hash-checked: ``{"summary": dict, "report": str}``.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    root = Path(data_dir or DATA_DIR)
    paths = [root / "results" / name for name in _FILES]
    verify_hashes(root, paths)
    return {"summary": read_json(paths[0]), "report": paths[1].read_text(encoding="utf-8")}
