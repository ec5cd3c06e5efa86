"""The shipped stress results (``data/stress/``; another victim's in ``data/stress/<agent>/``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rts_tutorial.artifacts import DATA_DIR

__all__ = ["load_stress"]


def load_stress(data_dir: Path | None = None, agent: str | None = None) -> dict[str, Any]:
    """The shipped stress results of ``agent`` (``data/stress/stress.json`` for the default victim), hash-checked.

    :param data_dir: the data directory (default: the package's ``data/``).
    :param agent: the victim (``None``: ``StressConfig``'s default, ``late``).
    """
    from rts_tutorial.experiment_config import StressConfig
    from rts_tutorial.experiments.stress.run import stress_dir
    from rts_tutorial.integrity import read_shipped_json

    where = stress_dir(agent or StressConfig().agent)
    return read_shipped_json(Path(data_dir or DATA_DIR), (where / "stress.json").as_posix())
