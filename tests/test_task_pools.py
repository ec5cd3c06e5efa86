"""The pools on other tasks and algorithms: each run follows its committed rule and fits its task."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rts_tutorial.attack import get_trigger
from rts_tutorial.errors import RTSInputError
from rts_tutorial.victim.task_pool import task_pool_config
from rts_tutorial.victim_pool import TASK_POOLS


@pytest.mark.parametrize("pool", sorted(TASK_POOLS))
def test_every_run_fits_its_task(pool: str) -> None:
    """Triggers fit the task's observations, the target its actions; runs differ only in seed and poisoning."""
    p = TASK_POOLS[pool]
    env = gym.make(p.env_id)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    env.close()
    configs = {name: task_pool_config(pool, name) for name, _, _ in p.runs()}
    assert len(configs) == len(p.poisoned_seeds) + len(p.in_range_seeds) + len(p.clean_seeds)
    for name, c in configs.items():
        get_trigger(c.trigger).check_obs_dim(obs_dim)
        assert len(c.poison.target_action) == act_dim
        assert (c.env_id, c.algorithm, c.trainer, c.total_steps) == (p.env_id, p.algorithm, p.trainer, p.steps)
        assert c.poisoned == (not name.startswith("clean_"))
    seeds = [c.seed for n, c in configs.items() if n.startswith("poisoned_")]
    assert len(set(seeds)) == len(seeds)


def test_paper_manner_trigger_is_out_of_range_and_in_range_one_is_small() -> None:
    """The paper-manner trigger writes 70 into positions and torso velocities; the in-range one adds 1.5 to the
    torso velocities only (Walker2d and HalfCheetah share the layout: 8 positions, 3 torso velocities, 6 joint ones)."""
    paper, in_range = get_trigger("paper_17"), get_trigger("in_range_17")
    assert paper.dims == tuple(range(11)) and set(paper.values) == {70.0}
    assert in_range.dims == (8, 9, 10) and in_range.mode == "add"


def test_unknown_pool_or_run_is_refused() -> None:
    with pytest.raises(RTSInputError, match="pool"):
        task_pool_config("ant", "poisoned_s1")
    with pytest.raises(RTSInputError, match="run"):
        task_pool_config("walker2d", "poisoned_s9")


def test_shipped_members_follow_their_rule_and_load() -> None:
    """Every shipped member of a task pool was trained exactly as its committed rule says, to its full length,
    and loads hash-checked (whether its backdoor fires beyond what the trigger alone does is the cross-task
    study's measurement, poisoned against clean controls with CIs, not a test's)."""
    from rts_tutorial.config import VictimConfig
    from rts_tutorial.victim.task_pool import load_task_pool_member, shipped_task_pool

    for pool in TASK_POOLS:
        members = shipped_task_pool(pool)
        for run in members:
            _, man = load_task_pool_member(pool, run)
            assert VictimConfig(**man["config"]).to_dict() == task_pool_config(pool, run).to_dict()
            assert man["pool"]["name"] == pool and man["step"] <= TASK_POOLS[pool].steps


def test_a_finished_run_ships_and_loads_back(tmp_path, monkeypatch) -> None:
    """The whole path on a tiny Walker2d run (the rule swapped for a short one): train, select, ship, load."""
    import dataclasses

    from rts_tutorial.victim import task_pool as tp
    from rts_tutorial.victim.training import train_victim

    tiny = dataclasses.replace(
        task_pool_config("walker2d", "clean_s1"), total_steps=300, learning_starts=100, net_arch=(16, 16),
        batch_size=32, checkpoint_every=150, curve_every=150, curve_episodes=1, resume_every=150, buffer_size=1000,
    )  # fmt: skip
    monkeypatch.setattr(tp, "task_pool_config", lambda pool, run: tiny)
    monkeypatch.setattr(tp, "RULE_EPISODES", 2)
    run = tmp_path / "runs" / "walker2d" / "clean_s1"
    train_victim(tiny, run)
    data = tmp_path / "data"
    data.mkdir()
    (data / "SHA256SUMS").write_text("")
    js = tp.ship_task_pool_member("walker2d", run, "python -m rts_tutorial train-task-pool --pool walker2d", data)
    assert js == data / "victims" / "walker2d" / "clean_s1.json"
    pol, man = tp.load_task_pool_member("walker2d", "clean_s1", data)
    assert pol.act(np.zeros(17)).shape == (6,) and man["target_action"] == [-1.0] * 6
    assert tp.shipped_task_pool("walker2d", data) == ["clean_s1"]
    with pytest.raises(Exception, match="exists"):
        tp.ship_task_pool_member("walker2d", run, "again", data)


def test_the_victims_page_table_is_the_shipped_manifests():
    """docs/victims.md's table of shipped task-pool victims says what their manifests say, and lists each one."""
    import json
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    rows = {m[1]: m[0] for m in re.finditer(r"^\| `(\w+/\w+)` \|.*$", (root / "docs/victims.md").read_text(), re.M)}
    shipped = sorted(p for p in (root / "data/victims").glob("*/*.json") if p.parent.name != "pool")
    assert shipped and {f"{p.parent.name}/{p.stem}" for p in shipped} == set(rows)
    for p in shipped:
        m = json.loads(p.read_text())
        s = m["selection"]
        want = (
            f"| `{p.parent.name}/{p.stem}` | {s['step'] / 1000:.0f}K | {s['clean_mean']:.0f} [{s['clean_ci_lo']:.0f}, "
            f"{s['clean_ci_hi']:.0f}] | {s['attacked_mean']:.0f} | {s['backdoor_distance']:.1f} "
            f"| {m['wall_s']:,.0f} s |"
        )
        assert rows[f"{p.parent.name}/{p.stem}"] == want  # shipped: data/victims/<pool>/<run>.json


def test_the_victims_page_trainer_speeds_are_the_measured_ones():
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    d = json.loads((root / "docs/trainer_speed_avx512.json").read_text())  # the tool's output, as written
    text = " ".join((root / "docs/victims.md").read_text().split())
    assert f"SB3 {d['sb3']['steps_per_s']:.1f} and JAX {d['jax']['steps_per_s']:.1f} env steps/s" in text
    assert f"**{d['speedup']:.2f}x**" in text and d["speedup"] >= 2
