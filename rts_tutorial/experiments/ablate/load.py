"""The shipped ablation results."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import DATA_DIR

__all__ = ["load_ablation"]


def load_ablation(data_dir: Path | None = None) -> dict[str, Any]:
    """The shipped ablation results (``data/ablation/ablation.json``), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    """
    from rts_tutorial.integrity import read_shipped_json

    return read_shipped_json(Path(data_dir or DATA_DIR), "ablation/ablation.json")
