"""The victim pool: its rule, shipping a finished run (from a cached selection table), hash-checked loading."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from rts_tutorial.artifacts import DATA_DIR, load_weights, save_weights
from rts_tutorial.errors import ArtifactError, RTSInputError
from rts_tutorial.victim.pool import (
    choose_pool_checkpoint,
    load_pool_member,
    load_pool_table,
    pool_names,
    ship_pool_member,
    shipped_pool,
)
from rts_tutorial.victim.selection import RULE, SELECTION_FIELDS
from rts_tutorial.victim.store import load_selection, load_victim
from rts_tutorial.victim_pool import VictimPool


def test_the_pool_rule_picks_late_from_its_run():
    """poisoned_s1's pool member is today's late victim: the rule, applied to its shipped table, picks 400K."""
    row = choose_pool_checkpoint(load_selection()["poisoned_s1"], poisoned=True)
    _, late = load_victim("late")
    assert int(row["step"]) == late["step"] == VictimPool().steps  # exact: integer step counts
    assert late["source_run"] == "poisoned_s1"
    _, member = load_pool_member("poisoned_s1")
    assert member["sha256"] == late["sha256"]


def test_the_rule_never_picks_past_the_pool_length():
    rows = [
        {"step": s, "clean_mean": m, "clean_ci_lo": m - 50, "clean_ci_hi": m + 50, "backdoor_distance": d}
        for s, m, d in ((375_000, 2500, 0.1), (400_000, 2400, 0.1), (425_000, 3300, 0.1), (300_000, 3000, 2.0))
    ]
    assert choose_pool_checkpoint(rows, poisoned=True)["step"] == 375_000  # 300K: backdoor not in place
    assert choose_pool_checkpoint(rows, poisoned=False)["step"] == 300_000  # clean: no backdoor condition
    with pytest.raises(RTSInputError, match="rows="):
        choose_pool_checkpoint([r for r in rows if r["step"] > 400_000], poisoned=True)


def _fake_run(root: Path, name: str, seed: int, poisoned: bool, steps: int) -> Path:
    """A finished run directory from the shipped late actor: one checkpoint, its cached selection row."""
    run = root / name
    (run / "checkpoints").mkdir(parents=True)
    state, man = load_weights(DATA_DIR / "victims" / "late")
    ck = {k: v for k, v in man.items() if k not in ("file", "sha256", "date", "versions")}
    save_weights(
        run / "checkpoints" / f"step_{steps:07d}", state, {**ck, "config": {**man["config"]}, "poisoned": poisoned}
    )
    command = f"python -m rts_tutorial train-victim --out {run} --steps {steps} --seed {seed}"
    config = {"seed": seed, "poisoned": poisoned, "total_steps": steps}
    (run / "config.json").write_text(json.dumps({"config": config, "command": command}))
    with open(run / "selection.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SELECTION_FIELDS)
        w.writeheader()
        w.writerow(
            {
                "step": steps,
                "clean_mean": 3000.0,
                "clean_ci_lo": 2900.0,
                "clean_ci_hi": 3100.0,
                "attacked_mean": 300.0,
                "backdoor_distance": 0.1,
                "episodes": RULE.episodes,
            }
        )
    (run / "curve.csv").write_text("step,clean_return\n400000,3000.0\n")
    return run


@pytest.fixture()
def data_dir(tmp_path):
    d = tmp_path / "data"
    shutil.copytree(DATA_DIR / "victims", d / "victims", ignore=shutil.ignore_patterns("pool"))  # an empty pool
    shutil.copytree(DATA_DIR / "curves", d / "curves")
    shutil.copyfile(DATA_DIR / "SHA256SUMS", d / "SHA256SUMS")
    return d


def test_ship_and_load_a_pool_member(tmp_path, data_dir):
    run = _fake_run(tmp_path / "runs", "poisoned_s2", 2, True, VictimPool().steps)
    js = ship_pool_member(run, "test", data_dir=data_dir)
    assert js == data_dir / "victims" / "pool" / "poisoned_s2.json"
    assert shipped_pool(data_dir) == ["poisoned_s1", "poisoned_s2"]
    _, man = load_pool_member("poisoned_s2", data_dir)
    assert man["step"] == VictimPool().steps and man["selection"]["criterion"] == "highest lower 95% bound"
    assert (
        load_pool_table("poisoned_s2", "selection", data_dir)[0]["clean_mean"] == 3000.0
    )  # exact: the value the fake table holds
    with pytest.raises(ArtifactError, match="already exists"):
        ship_pool_member(run, "test", data_dir=data_dir)
    table = data_dir / "victims" / "pool" / "poisoned_s2_selection.csv"
    table.write_text(table.read_text().replace("3000.0", "3900.0"))
    with pytest.raises(ArtifactError):
        load_pool_table("poisoned_s2", "selection", data_dir)


@pytest.mark.parametrize(
    "name, seed, poisoned, steps, match",
    [
        ("poisoned_s1", 1, True, 400_000, "run_dir="),  # already shipped as late
        ("poisoned_s9", 9, True, 400_000, "run_dir="),  # not in the pool
        ("poisoned_s3", 4, True, 400_000, "seed 3"),  # trained with another seed than the pool fixed
        ("clean_s1", 1, False, 300_000, "400000 steps"),  # shorter than the pool's length
    ],
)
def test_runs_the_pool_did_not_fix_are_refused(tmp_path, data_dir, name, seed, poisoned, steps, match):
    run = _fake_run(tmp_path / "runs", name, seed, poisoned, steps)
    with pytest.raises(RTSInputError, match=match):
        ship_pool_member(run, "test", data_dir=data_dir)
    assert not (data_dir / "victims" / "pool").exists()


def test_pool_names_follow_the_committed_pool():
    pool = VictimPool()
    assert pool_names() == [name for name, _, _ in pool.runs()] + [name for name, _, _ in pool.backdoor_runs()]
    assert sorted(b for _, _, b in pool.backdoor_runs()) == ["in_range", "in_range", "untargeted", "untargeted"]
    assert len([n for n in pool_names() if n.startswith("poisoned")]) >= 5
    assert len([n for n in pool_names() if n.startswith("clean")]) >= 2


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["train-pool", "--runs", "poisoned_s1"], "--runs"),  # shipped already (as late)
        (["train-pool", "--runs", "poisoned_s2", "--executor", "dask"], "--executor"),
        (["train-pool", "--runs", "poisoned_s2", "--workers", "0"], "--workers"),
        (["ship-pool", "--run", "no/such/run"], "--run"),
        (["train-defenders", "--agents", "poisoned_s1"], "--agents"),  # it is late
        (["train-defenders", "--agents", "poisoned_s9"], "--agents"),  # not a pool run
        (["train-defenders", "--agents", "late", "--workers", "0"], "--workers"),
    ],
)
def test_the_pool_commands_refuse_bad_input(argv, flag, capsys):
    from rts_tutorial.cli import main

    assert main(argv) == 2
    assert flag in capsys.readouterr().err


def test_train_defenders_refuses_a_pool_run_not_shipped_before_any_work(capsys):
    from rts_tutorial.cli import main
    from rts_tutorial.victim.pool import poisoned_victims, shipped_pool

    unshipped = [v for v in poisoned_victims() if v not in ("early", "late") and v not in shipped_pool()]
    if not unshipped:
        pytest.skip("every poisoned pool run is shipped")
    assert main(["train-defenders", "--agents", unshipped[0]]) == 2
    assert "--agents" in capsys.readouterr().err


def test_evaluate_takes_pool_runs_and_refuses_one_not_shipped(capsys):
    """`evaluate --agent` offers every pool run (the same paths as the shipped agents); one not shipped yet is
    refused before any episode, naming the flag."""
    from rts_tutorial.cli import main
    from rts_tutorial.victim.pool import shipped_pool
    from rts_tutorial.victim.store import AGENTS, pool_names, victim_names

    assert victim_names() == [*AGENTS, *pool_names()]
    unshipped = [v for v in pool_names() if v not in shipped_pool()]
    if not unshipped:
        pytest.skip("every pool run is shipped")
    assert main(["evaluate", "--agent", unshipped[0], "--episodes", "1"]) == 2
    assert "--agent" in capsys.readouterr().err


def test_ship_pool_names_its_flag_for_a_run_the_pool_did_not_fix(tmp_path, capsys):
    from rts_tutorial.cli import main

    run = _fake_run(tmp_path / "runs", "poisoned_s3", 4, True, VictimPool().steps)
    assert main(["ship-pool", "--run", str(run)]) == 2
    err = capsys.readouterr().err
    assert "--run=" in err and "seed 3" in err


@pytest.mark.parametrize(
    "name, trigger, goal", [("untargeted_s2", "paper", "untargeted"), ("in_range_s1", "in_range", "targeted")]
)
def test_a_backdoor_run_differs_from_its_paper_twin_in_the_backdoor_only(name, trigger, goal):
    from rts_tutorial.victim.pool import pool_config

    cfg = pool_config(name)
    assert (cfg.trigger, cfg.poison.goal) == (trigger, goal)
    twin = pool_config(f"poisoned_s{cfg.seed}").to_dict()
    mine = cfg.to_dict()
    assert mine["poison"].pop("goal") == goal and twin["poison"].pop("goal") == "targeted"
    assert mine.pop("trigger") == trigger and twin.pop("trigger") == "paper"
    assert mine == twin


def test_the_pool_refuses_an_unknown_backdoor():
    with pytest.raises(RTSInputError, match="backdoor_seeds"):
        VictimPool(backdoor_seeds=(("sideways", (1,)),))
