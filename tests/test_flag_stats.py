"""Per-step detection rates, runs of flags and burst errors (rts_tutorial.course.flag_stats)."""

from __future__ import annotations

import numpy as np
import pytest

from rts_tutorial.course.flag_stats import (
    after_burst_distances,
    burst_errors,
    detection_rates,
    flag_runs,
    longest_run,
    run_lengths,
)
from rts_tutorial.defence.dynamics import DynamicsModel
from rts_tutorial.episodes import EpisodeResult


def _episode(triggered, flagged, obs=None, clean=None, action=None):
    trig, flag = list(map(bool, triggered)), list(map(bool, flagged))
    n = len(trig)
    obs = np.zeros((n, 11)) if obs is None else obs
    clean = np.zeros((n, 11)) if clean is None else clean
    trace = {
        "triggered": trig,
        "flagged": flag,
        "obs": list(obs),
        "clean_obs": list(clean),
        "action": list(np.zeros((n, 3)) if action is None else action),
        "reward": [0.0] * n,
    }
    return EpisodeResult(
        ret=0.0,
        length=n,
        triggered=sum(trig),
        flagged=sum(flag),
        flagged_triggered=sum(t and f for t, f in zip(trig, flag)),
        flagged_clean=sum(f and not t for t, f in zip(trig, flag)),
        trace=trace,
    )


def test_rates_count_steps_with_their_denominators():
    e1 = _episode([0, 1, 0, 1, 0], [0, 1, 1, 0, 0])
    e2 = _episode([0, 0, 0], [1, 0, 0])
    r = detection_rates([e1, e2])
    assert (r.triggered, r.flagged_triggered, r.untriggered, r.flagged_untriggered) == (2, 1, 6, 2)
    assert r.tpr == 0.5 and r.fpr == pytest.approx(2 / 6)  # exact: counts on toy episodes
    assert "1/2" in r.describe() and "2/6" in r.describe()
    assert detection_rates([_episode([0, 0], [0, 0])]).tpr is None


def test_runs_and_the_longest_one():
    flags = [1, 1, 0, 0, 1, 1, 1, 0, 1]
    assert flag_runs(flags) == [(0, 2), (4, 3), (8, 1)]
    assert longest_run(flags) == (4, 3)
    assert longest_run([1, 1, 0, 1, 1]) == (0, 2)  # ties: the earliest
    assert longest_run([0, 0]) == (-1, 0) and flag_runs([]) == []
    assert run_lengths([_episode([0] * 9, flags), _episode([0, 0], [0, 1])]) == [2, 3, 1, 1]


def test_burst_errors_by_position(tiny_policy):
    n = 8
    clean = np.zeros((n, 11))
    obs = clean.copy()
    trig = [0, 1, 1, 0, 0, 1, 1, 1]
    obs[1, 0], obs[2, 0] = 1.0, 3.0  # burst 1: errors 1, 3
    obs[5, 0], obs[6, 0], obs[7, 0] = 2.0, 5.0, 4.0  # burst 2: errors 2, 5, 4
    e = _episode(trig, trig, obs=obs, clean=clean, action=tiny_policy.act(obs))
    out = burst_errors([e], tiny_policy, 3)
    assert np.allclose(out["state"], [1.5, 4.0, 4.0]) and list(out["n"]) == [2, 2, 1]
    a_err = np.linalg.norm(tiny_policy.act(obs) - tiny_policy.act(clean), axis=1)
    assert np.allclose(out["action"], [(a_err[1] + a_err[5]) / 2, (a_err[2] + a_err[6]) / 2, a_err[7]])
    assert np.isnan(burst_errors([e], tiny_policy, 4)["state"][3])
    with pytest.raises(ValueError, match="positions"):
        burst_errors([e], tiny_policy, 0)
    with pytest.raises(ValueError, match="record=True"):
        burst_errors([EpisodeResult(ret=0.0, length=1)], tiny_policy, 1)


def test_after_burst_distances_compare_the_true_state_with_the_prediction_from_x():
    model = DynamicsModel(11, 3)
    n = 6
    clean = np.arange(n * 11, dtype=np.float64).reshape(n, 11) / 10
    obs = clean.copy()
    obs[2] += 1.0  # step 2 (triggered) acted on something else
    trig = [0, 0, 1, 0, 0, 0]
    act = np.full((n, 3), 0.5)
    e = _episode(trig, trig, obs=obs, clean=clean, action=act)
    out = after_burst_distances([e], model)
    want_after = ((clean[3] - model.predict(obs[2], act[2])) ** 2).sum()
    want_else = [((clean[t + 1] - model.predict(clean[t], act[t])) ** 2).sum() for t in (0, 3, 4)]
    assert np.allclose(out["after_burst"], [want_after]) and np.allclose(out["elsewhere"], want_else)
