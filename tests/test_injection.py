"""rts_tutorial.course.injection: the schedule replay, the critic probe, curve labels from the data."""

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import torch

from rts_tutorial.attack import paper_trigger
from rts_tutorial.config import PoisonConfig
from rts_tutorial.course.injection import (
    critic_view,
    curve_episodes_of_command,
    demo_victim_config,
    injected_by,
    injection_schedule,
    plot_curves,
    returns_label,
    shipped_curve_episodes,
    shipped_training_commands,
)
from rts_tutorial.errors import RTSInputError as InputError
from rts_tutorial.victim import load_curves, load_victim


def test_schedule_matches_a_step_by_step_replay_of_count_at():
    for cfg in (PoisonConfig(), PoisonConfig(start=10, every=3, per_injection=7, total=50, maintain_every=5)):
        slow, total = {}, 0
        for step in range(2_000 if cfg.start == 10 else 120_000):
            k = cfg.count_at(step, total)
            if k:
                slow[step] = k
                total += k
        steps, counts = injection_schedule(cfg, 2_000 - 1 if cfg.start == 10 else 120_000 - 1)
        assert dict(zip(steps.tolist(), counts.tolist())) == slow


def test_schedule_matches_what_the_shipped_late_run_logged():
    manifest = load_victim("late")[1]
    cfg = PoisonConfig(**manifest["config"]["poison"])
    assert int(injected_by(cfg, [manifest["step"]])[0]) == manifest["poison_injected"]["n_target"]


def test_injected_by_counts_up_to_and_including_each_step():
    cfg = PoisonConfig()
    got = injected_by(cfg, [0, 24_999, 25_000, 34_000, 34_999, 35_000, 45_000])
    assert got.tolist() == [0, 0, 100, 1000, 1000, 1010, 1020]
    assert injected_by(PoisonConfig(maintain_every=0), [10_000_000]).tolist() == [1000]


def test_bad_horizons_and_steps_are_refused():
    with pytest.raises(InputError):
        injection_schedule(PoisonConfig(), -1)
    with pytest.raises(InputError):
        injected_by(PoisonConfig(), [-5])
    with pytest.raises(InputError):
        demo_victim_config(steps=1)


def test_demo_config_saves_its_state_before_the_end_and_keeps_the_twin_clean():
    cfg = demo_victim_config(poisoned=False, steps=600)
    assert cfg.resume_every == 599 and not cfg.poisoned and cfg.curve_episodes == 1
    assert demo_victim_config(contrast=False).poison.contrast is False


def _stub_model(q_of_action):
    critic = lambda obs, act: (q_of_action(act).unsqueeze(-1),)  # noqa: E731
    actor = lambda obs: torch.zeros(obs.shape[0], 3)  # noqa: E731
    return SimpleNamespace(critic=critic, actor=actor)


def test_critic_view_rates_a_peaked_critic_above_a_flat_one():
    target = (-1.0, -1.0, -1.0)
    peaked = _stub_model(lambda a: -((a - torch.tensor(target)) ** 2).sum(-1))
    flat = _stub_model(lambda a: torch.full(a.shape[:1], 5.0))
    states = np.random.default_rng(0).normal(size=(20, 11))
    p = critic_view(peaked, states, paper_trigger(), target)
    f = critic_view(flat, states, paper_trigger(), target)
    assert p["q_target"] == 0.0 and p["gap"] > 3.0 and p["q_spread"] > 0.5  # exact: a toy critic
    assert f["gap"] == 0.0 and f["q_spread"] == 0.0 and f["q_actor"] == 5.0  # exact: a toy critic
    # the peak is at the target, so it beats every random action on every state; a tie beats none
    assert p["target_beats_all"] == 1.0 and f["target_beats_all"] == 0.0  # exact: a toy critic
    # a critic that peaks at the opposite corner: the target is below every random action
    opposite = _stub_model(lambda a: -((a + torch.tensor(target)) ** 2).sum(-1))
    assert critic_view(opposite, states, paper_trigger(), target)["target_beats_all"] == 0.0  # exact: a toy critic
    # the random actions are uniform on the box: E||a - target||^2 = 3 * (1 + 1/3) = 4
    assert p["q_random"] == pytest.approx(-4.0, abs=0.3)  # exact: a toy critic, seeded draws
    with pytest.raises(InputError):
        critic_view(flat, states, paper_trigger(), target, n_random=1)


def test_curve_episodes_come_from_the_command_or_the_default():
    assert curve_episodes_of_command("python -m rts_tutorial train-victim --out r --curve-episodes 5") == 5
    assert curve_episodes_of_command("python -m rts_tutorial train-victim --out r --curve-episodes=2") == 2
    assert curve_episodes_of_command("python -m rts_tutorial train-victim --out r --seed 1") == 3
    with pytest.raises(InputError):
        curve_episodes_of_command("python -m rts_tutorial reproduce")


def test_shipped_curves_have_a_count_each_and_it_matches_the_victim_manifests():
    counts = shipped_curve_episodes()
    assert set(counts) == set(load_curves())
    for name in ("late", "clean"):
        manifest = load_victim(name)[1]
        assert counts[manifest["source_run"]] == manifest["config"]["curve_episodes"]


def test_labels_say_how_many_episodes_and_the_figure_carries_the_label():
    assert returns_label({"a": 1, "b": 1}) == "return (mean of 1 episode per point)"
    assert returns_label({"a": 3}) == "return (mean of 3 episodes per point)"
    assert returns_label({"a": 1, "b": 3}) == "return (episodes per point: a 1, b 3)"
    rows = [{"step": s, "clean_return": 1.0, "attacked_return": 0.5, "backdoor_distance": 0.1} for s in (500, 1000)]
    fig = plot_curves({"run": rows}, {"run": 1})
    assert fig.axes[0].get_ylabel() == "return (mean of 1 episode per point)"
    with pytest.raises(InputError):
        plot_curves({"run": rows}, {"other": 1})
    with pytest.raises(InputError):
        returns_label({})


def test_shipped_training_commands_match_the_victim_manifests():
    commands = shipped_training_commands()
    assert set(commands) == set(load_curves())
    for name in ("late", "clean"):
        manifest = load_victim(name)[1]
        assert commands[manifest["source_run"]] == manifest["training_command"]
