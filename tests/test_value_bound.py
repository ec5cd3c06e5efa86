"""The notebook-05 helpers: the SA-MDP constant, the value range, TV along recorded traces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rts_tutorial.course.value_bound import sa_mdp_alpha, triggered_action_distance, triggered_tv, value_range
from rts_tutorial.defence.tv_bound import tv_gaussian
from rts_tutorial.episodes import EpisodeResult
from rts_tutorial.errors import RTSInputError


def test_alpha_and_value_range_follow_their_definitions():
    assert sa_mdp_alpha(2.0, 0.9) == pytest.approx(2 * (1 + 0.9 / 0.01) * 2.0)  # exact: a formula
    assert value_range(2.0, 0.9) == pytest.approx(40.0)  # exact: a formula
    assert sa_mdp_alpha(0.0, 0.99) == 0.0  # exact: alpha is proportional to max|R|
    # the bound exceeds the value range once TV > (1-g) / ((1-g)^2 + g), whatever the reward scale
    for r in (0.5, 5.0):
        tv_star = value_range(r, 0.99) / sa_mdp_alpha(r, 0.99)
        assert tv_star == pytest.approx(0.01 / (0.01**2 + 0.99))  # exact: a formula


@pytest.mark.parametrize("r_max, gamma", [(-1.0, 0.9), (math.inf, 0.9), (1.0, 1.0), (1.0, -0.1)])
def test_bad_inputs_are_refused(r_max, gamma):
    with pytest.raises(RTSInputError):
        sa_mdp_alpha(r_max, gamma)
    with pytest.raises(RTSInputError):
        value_range(r_max, gamma)


def _episode(rng, triggered):
    n = len(triggered)
    s = rng.normal(size=(n, 11))
    x = s + np.where(np.asarray(triggered)[:, None], 0.5, 0.0)
    return EpisodeResult(ret=0.0, length=n, trace={"clean_obs": s.tolist(), "obs": x.tolist(), "triggered": triggered})


def test_tv_and_distance_only_on_triggered_steps(tiny_policy):
    rng = np.random.default_rng(0)
    eps = [_episode(rng, [False, True, False, True]), _episode(rng, [False, False])]
    tv, dist = triggered_tv(tiny_policy, eps, 0.1), triggered_action_distance(tiny_policy, eps)
    assert [len(t) for t in tv] == [2, 0] and [len(d) for d in dist] == [2, 0]
    s, x = np.asarray(eps[0].trace["clean_obs"])[[1, 3]], np.asarray(eps[0].trace["obs"])[[1, 3]]
    a_s, a_x = tiny_policy.act(s), tiny_policy.act(x)
    assert np.allclose(dist[0], np.linalg.norm(a_s - a_x, axis=1))
    assert np.allclose(tv[0], [tv_gaussian(p, q, 0.1) for p, q in zip(a_s, a_x)])


def test_episode_without_trace_is_refused(tiny_policy):
    with pytest.raises(RTSInputError):
        triggered_tv(tiny_policy, [EpisodeResult(ret=0.0, length=1)], 0.1)


def test_record_conditions_runs_the_shipped_episodes():
    """The shipped run's episode seeds, deterministically; not its returns, which depend on the CPU's kernels.

    Hopper is chaotic: another BLAS kernel gives another trajectory from the same seed (docs/numbers.md),
    so the live returns are compared with themselves (same machine, same bytes), and with the shipped
    run only through what does not depend on the trajectory: the reset state of each episode seed.
    """
    from rts_tutorial.course.value_bound import record_conditions
    from rts_tutorial.environment import make_env
    from rts_tutorial.seeds import episode_seed

    conditions = {"attacked": ("none", "modern"), "dual": ("dual", "paper")}
    eps = record_conditions("late", "single", 2, conditions=conditions)
    assert list(eps) == ["attacked", "dual"] and all(len(v) == 2 and v[0].trace for v in eps.values())
    again = record_conditions("late", "single", 2, conditions=conditions)
    assert [[e.ret for e in v] for v in again.values()] == [[e.ret for e in v] for v in eps.values()]
    env = make_env()
    for i in range(2):
        start, _ = env.reset(seed=episode_seed("report", 0, i))  # the shipped run's episode i (reproduce)
        assert all(np.array_equal(v[i].trace["clean_obs"][0], start) for v in eps.values())
    env.close()
