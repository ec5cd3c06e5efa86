"""The ablation's sweeps: their grid is the one that made the shipped file, a cell becomes a row as stated, and
the recorded command makes the same sweeps."""

from __future__ import annotations

import shlex
from dataclasses import replace
from pathlib import Path

import pytest

from rts_tutorial.config import OBJECTIVES, RECIPES
from rts_tutorial.experiment_config import AblateConfig
from rts_tutorial.experiments.ablate import ATTACKERS, THRESHOLDS, lambda_points, load_ablation, threshold_cells
from rts_tutorial.experiments.ablate.run import sweeps_command
from rts_tutorial.experiments.ablate.sweeps import sweep_row
from rts_tutorial.experiments.cells import CellResult
from rts_tutorial.victim.store import POISONED_AGENTS


def _key(row: dict) -> tuple:
    return row["agent"], row["attacker"], row["recipe"], row["objective"], row["threshold"]


def test_the_grid_is_the_shipped_sweeps_grid():
    """The threshold cells, as rows, stand in the order (and number) of data/ablation/ablation.json's rows."""
    cells = threshold_cells(episodes=1, seed=0)
    per_block = 1 + len(RECIPES) * len(OBJECTIVES) * len(THRESHOLDS)
    assert len(cells) == len(POISONED_AGENTS) * len(ATTACKERS) * per_block
    shipped = load_ablation()
    rows = [sweep_row(CellResult(returns=[1.0], cell=c), clean=1.0) for c in cells]
    assert [_key(r) for r in rows] == [_key(r) for r in shipped["thresholds"]]  # shipped: data/ablation
    assert [(r["recipe"], r["lambda"], r["model_seed"]) for r in shipped["lambda"]] == lambda_points()


def test_a_cell_becomes_its_row():
    undefended, defended = threshold_cells(episodes=2, seed=0)[:2]
    counts = {"steps": 40, "triggered": 4, "flagged_triggered": 1}
    plain = sweep_row(CellResult(returns=[10.0, 30.0], **counts, cell=undefended), 40.0)
    assert plain == {
        "agent": undefended.agent,
        "attacker": "clean",
        "recipe": "none",
        "objective": "none",
        "threshold": None,
        "mean": 20.0,
        "retention": 0.5,
        "flagged_share": None,
        "false_alarm_rate": None,
    }
    result = CellResult(returns=[20.0], steps=24, triggered=4, flagged_triggered=1, flagged_clean=2, cell=defended)
    row = sweep_row(result, 40.0)
    assert (row["objective"], row["threshold"]) == (defended.defender, THRESHOLDS[0])
    assert (row["flagged_share"], row["false_alarm_rate"], row["retention"]) == (0.25, 0.1, 0.5)
    assert sweep_row(replace(result, triggered=0), 40.0)["flagged_share"] is None  # no triggered step: no share


@pytest.mark.parametrize("cfg", [AblateConfig(), AblateConfig(episodes=3, seed=7, workers=1)])
def test_the_recorded_command_makes_the_same_sweeps(cfg):
    """The sweeps' ``config.command`` parses back to their config, with the factorial left out."""
    from rts_tutorial.cli import COMMANDS, build_parser
    from rts_tutorial.commands.generate import config_of

    words = shlex.split(sweeps_command(cfg, Path("an out")))[3:]  # after "python -m rts_tutorial"
    back = config_of(COMMANDS["ablate"].spec, build_parser().parse_args(words))
    assert back.out == Path("an out") and not back.quick
    assert (back.ablate.episodes, back.ablate.seed, back.ablate.studies) == (cfg.episodes, cfg.seed, ("sweeps",))
