"""The shipped stress results (``data/stress/``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import DATA_DIR

__all__ = ["load_stress"]


def load_stress(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped stress results (``data/stress/stress.json``), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.integrity import read_shipped_json

    return read_shipped_json(Path(data_dir or DATA_DIR), "stress/stress.json")
