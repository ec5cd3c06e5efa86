"""``stress``: the grid is what its docstring says, a small run writes every output, and the shipped
results are the default grid's, with verdicts that follow from their own rows."""

from dataclasses import asdict
from pathlib import Path

import pytest

from rts_tutorial.artifacts import DATA_DIR
from rts_tutorial.attack import get_trigger, paper_trigger
from rts_tutorial.config import BASELINE_DEFENDERS, DefenderConfig
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.experiments.cells import cached_defender
from rts_tutorial.experiments.stress import (
    CONDITIONS,
    RECIPE,
    SWEEP,
    check_stress_victim,
    condition_name,
    load_stress,
    own_trigger,
    row_of,
    rows_of,
    stress,
    stress_baselines_table,
    stress_checks,
    stress_dir,
    stress_points,
)
from rts_tutorial.experiments.stress.rows import point_cells
from rts_tutorial.victim_pool import VictimPool


def test_the_default_grid_covers_every_sweep_the_issue_asks_for():
    cfg = StressConfig()
    pts = stress_points(cfg)
    sections = {p.section for p in pts}
    assert sections == {
        "headline",
        "headline_tight",
        "bursts",
        "one_shot",
        "stealth_positions",
        "stealth_velocities",
        "attackers",
        "adaptive",
        "windows",
    }
    assert sorted(p.x for p in pts if p.section == "bursts") == list(range(1, 11))
    head = [p for p in pts if p.section == "headline"]
    assert {p.label for p in head} == {"clean", "single", "two-step", "one-shot"}
    assert all(
        p.conditions == CONDITIONS and p.n == cfg.headline_episodes and p.operating_point == OperatingPoint.default()
        for p in head
    )
    assert all(p.conditions == SWEEP for p in pts if p.section.startswith(("bursts", "stealth")))
    shots = [p for p in pts if p.section == "one_shot"]
    assert {p.operating_point for p in shots} == {
        OperatingPoint.default(),
        *map(OperatingPoint.parse, cfg.one_shot_rules),
    }
    assert {p.label for p in pts if p.section == "attackers"} == {"replay", "freeze5", "in_range", "box_aware"}
    assert {p.label for p in pts if p.section == "adaptive"} >= {"hijack", "relock", "aware_one_shot"}


def test_another_victim_is_attacked_with_its_own_trigger_over_its_shipped_seeds():
    pts = stress_points(StressConfig(agent="in_range_s1"))
    head = {p.label: p for p in pts if p.section == "headline"}
    assert {p.agent for p in pts} == {"in_range_s1"}
    assert head["single"].attack.trigger == own_trigger("in_range_s1") == get_trigger("in_range")
    assert all(p.attack.trigger == get_trigger("in_range") for p in pts if p.section == "bursts")
    assert head["single"].model_seeds == VictimPool().model_seeds  # the pool ships 3 defender seeds a victim
    late = {p.label: p for p in stress_points(StressConfig()) if p.section == "headline"}
    assert (
        late["single"].attack.trigger == paper_trigger() and late["single"].model_seeds == DefenderConfig().model_seeds
    )
    cells = point_cells(head["two-step"], seed=0)
    assert {c.agent for cs in cells for c in cs} == {"in_range_s1"}
    # an attacker who knows the defender sizes its trigger from this victim's own dual defender
    adaptive = [p for p in pts if (p.section, p.label) == ("adaptive", "aware_one_shot")]
    (aware,) = [p for p in adaptive if p.operating_point == OperatingPoint.default()]
    undefended = point_cells(aware, seed=0)[0]
    for c in undefended:
        known = cached_defender("in_range_s1", "dual", c.model_seed, None, RECIPE)
        assert c.trigger == aware.attack.against(known.threshold_at(aware.operating_point), known.box)
    assert stress_dir("in_range_s1") == Path("stress") / "in_range_s1" and stress_dir("late") == Path("stress")


def test_a_victim_without_its_defenders_is_refused_naming_the_agent(monkeypatch):
    import rts_tutorial.defence.baseline_store as store
    from rts_tutorial.errors import RTSInputError, bad_value

    def missing(agent, defender, model_seed, data_dir, recipe):
        raise bad_value("model_seed", model_seed, "a shipped seed")

    monkeypatch.setattr(store, "check_defender_shipped", missing)
    with pytest.raises(RTSInputError, match="agent='in_range_s1'"):
        check_stress_victim(StressConfig(agent="in_range_s1"))


def test_the_baselines_block_runs_only_when_asked_and_pairs_dual_rts_with_every_baseline():
    assert "baselines" not in {p.section for p in stress_points(StressConfig())}
    block = [p for p in stress_points(StressConfig(with_baselines=True)) if p.section == "baselines"]
    assert {p.label for p in block} >= {"single", "two-step", "burst5", "in_range", "replay", "relock"}
    want = ("dual/paper", *BASELINE_DEFENDERS)
    assert all(tuple(condition_name(*c) for c in p.conditions) == want for p in block)


def test_a_small_run_writes_json_report_and_figures(tmp_path: Path):
    cfg = StressConfig(
        episodes=2,
        headline_episodes=5,
        sweep_model_seeds=(0,),
        bursts=(1, 4),
        one_shot_values=(0.5,),
        one_shot_rules=("fpr=0.01",),
        stealth_values=(1.0,),
        windows=(2,),
        workers=1,
        with_baselines=True,
    )
    r = stress(tmp_path, cfg, progress=False)
    assert {p.name for p in tmp_path.iterdir()} >= {"stress.json", "stress.md", "stress_sweeps.png", "stress_roc.png"}
    text = (tmp_path / "stress.md").read_text()
    assert all(c["claim"] in text for c in r["checks"])
    assert stress_baselines_table(r) in text and all(
        f"| {b} " in stress_baselines_table(r) + " " for b in BASELINE_DEFENDERS
    )
    # the lock-out at the tight operating point, and resync undoing it, on these few episodes too
    shot = {c: row_of(r["rows"], "one_shot", "+0.5", c, "fpr=0.01")["retention"] for c in ("dual/paper", "dual/resync")}
    # live: direction, with margins from the measured spread (2 episodes; on an AMD EPYC under OpenBLAS
    # Haswell / Sandybridge / Prescott+torch default: dual/paper 0.016 / 0.016 / 0.016, dual/resync 1.00 /
    # 1.05 / 0.99; a reviewer's other CPU gave resync 0.90): the paper's rule is locked out, resync is not
    assert shot["dual/paper"] < 0.3 and shot["dual/resync"] > 0.7
    assert all(row["n"] == 2 for row in rows_of(r, "bursts"))


@pytest.fixture(scope="module")
def shipped():
    if not (DATA_DIR / "stress" / "stress.json").exists():
        pytest.fail("data/stress/stress.json is not shipped: run `python -m rts_tutorial stress --ship`")
    return load_stress()


def test_the_shipped_results_are_the_default_grid(shipped):
    cfg = shipped["config"]
    # the default grid (the one option a shipped run may add: --with-baselines, which deep dive 08 reads)
    grid = StressConfig(with_baselines=cfg["with_baselines"])
    want = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(grid).items()}
    how = ("workers", "executor")  # where the cells ran: the results do not depend on it
    assert {k: cfg[k] for k in want if k not in how} == {k: v for k, v in want.items() if k not in how}
    assert cfg["default_rule"] == DefenderConfig().default_rule
    if not cfg["with_baselines"]:
        assert cfg["wall_s"] <= 600, "stress must run in 10 minutes on 2 cores with its defaults"
    # else no time limit: the shipped run with the baselines block ran beside two victim trainings, so its wall_s
    # is no timing; the default grid's quiet times are in the README's command table (561 s the slowest machine)


def test_the_shipped_verdicts_follow_from_the_shipped_rows(shipped):
    cfg = StressConfig()
    again = stress_checks(shipped["rows"], shipped["paired_resync_minus_paper"], cfg)
    assert again == shipped["checks"]


def test_the_shipped_rows_are_paired_and_complete(shipped):
    cfg = StressConfig(with_baselines=shipped["config"]["with_baselines"])
    pts = stress_points(cfg)
    assert len(shipped["rows"]) == sum(len(p.conditions) for p in pts)
    assert all(
        r["n"] == (cfg.headline_episodes if r["section"].startswith("headline") else cfg.episodes)
        for r in shipped["rows"]
    )


def test_the_recorded_command_runs_the_same_grid():
    """A stress run's ``config.command`` parses back to its config (a run with 2 episodes once recorded only
    ``--out`` and ``--seed``); the fan-out options, which change no result, are left out."""
    import importlib
    import shlex
    from dataclasses import replace
    from pathlib import Path

    from rts_tutorial.cli import COMMANDS, build_parser
    from rts_tutorial.commands.generate import config_of
    from rts_tutorial.experiment_config import StressConfig

    run = importlib.import_module("rts_tutorial.experiments.stress.run")
    cfg = StressConfig(episodes=2, headline_episodes=4, agent="in_range_s1", with_baselines=True, seed=3, workers=1)
    words = shlex.split(run._command(cfg, Path("some dir")))[3:]  # after "python -m rts_tutorial"
    back = config_of(COMMANDS["stress"].spec, build_parser().parse_args(words))
    assert back.out == Path("some dir") and back.stress == replace(cfg, workers=StressConfig().workers)
