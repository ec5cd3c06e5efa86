"""Notebook 03's checker accepts a correct predict-compare-replace wrapper and rejects wrong ones."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rts_tutorial.course.rts_exercise import EDITS, ScriptedEnv, check_rts_wrapper, fixed_inputs, try_check


@pytest.fixture(scope="module")
def inputs():
    return fixed_inputs()


class Reference(gym.Wrapper):
    """The paper's Algorithm 1 with the package's squared-L2 compare (what the solution writes)."""

    def __init__(self, env, model, threshold):
        super().__init__(env)
        self.model, self.threshold, self.x = model, threshold, None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.x = np.array(obs, dtype=np.float64)
        info["flagged"] = False
        return self.x.copy(), info

    def decide(self, obs, p):
        return bool(np.sum((obs - p) ** 2) > self.threshold)

    def step(self, action):
        p = self.model.predict(self.x, action)
        obs, r, term, trunc, info = self.env.step(action)
        flagged = self.decide(obs, p)
        self.x = p if flagged else np.array(obs, dtype=np.float64)
        info["flagged"] = flagged
        return self.x.copy(), r, term, trunc, info


class NeverReplaces(Reference):
    """Flags correctly but always hands the agent the arriving observation."""

    def step(self, action):
        p = self.model.predict(self.x, action)
        obs, r, term, trunc, info = self.env.step(action)
        info["flagged"] = self.decide(obs, p)
        self.x = np.array(obs, dtype=np.float64)
        return self.x.copy(), r, term, trunc, info


class PredictsFromRaw(Reference):
    """Predicts from the raw last observation instead of what the agent acted on."""

    def step(self, action):
        raw = getattr(self, "raw", self.x)
        p = self.model.predict(raw, action)
        obs, r, term, trunc, info = self.env.step(action)
        self.raw = np.array(obs, dtype=np.float64)
        flagged = self.decide(obs, p)
        self.x = p if flagged else self.raw
        info["flagged"] = flagged
        return self.x.copy(), r, term, trunc, info


class PlainL2(Reference):
    """Compares the plain L2 distance, not its square, with the threshold."""

    def decide(self, obs, p):
        return bool(np.linalg.norm(obs - p) > self.threshold)


class Unfilled(Reference):
    def step(self, action):
        raise NotImplementedError


def test_the_inputs_hold_the_edits_they_promise(inputs):
    h = inputs.threshold
    sq = ((inputs.observations - inputs.clean) ** 2).sum(axis=1)
    assert set(np.flatnonzero(sq)) == set(EDITS)
    assert min(sq[t] for t in (10, 25, 26)) > 100 * h
    assert h < sq[40] < h**2  # flagged by the squared distance, not by the plain L2 one


def test_a_correct_wrapper_passes(inputs):
    result = check_rts_wrapper(Reference, inputs)
    assert result.passed and result.first_mismatch is None
    assert result.yours_flagged == result.package_flagged and set(EDITS) <= set(result.package_flagged)


@pytest.mark.parametrize(
    "wrong, step, words",
    [
        (NeverReplaces, 10, "hand over p_t"),
        (PredictsFromRaw, 11, "not from the raw"),
        (PlainL2, 40, "squared L2"),
    ],
)
def test_wrong_steps_are_rejected_where_they_go_wrong(inputs, wrong, step, words):
    result = check_rts_wrapper(wrong, inputs)
    assert not result.passed and not bool(result)
    assert result.first_mismatch == step and words in result.message


def test_a_wrapper_without_flags_is_told_to_add_them(inputs):
    class NoFlag(Reference):
        def step(self, action):
            out = super().step(action)
            del out[4]["flagged"]
            return out

    result = check_rts_wrapper(NoFlag, inputs)
    assert not result.passed and "info['flagged']" in result.message


def test_an_unfilled_skeleton_prints_what_to_do(capsys):
    assert try_check(Unfilled) is False
    assert "not implemented yet" in capsys.readouterr().out


def test_the_scripted_env_replays_its_observations_whatever_the_action():
    obs = np.arange(12.0).reshape(3, 4)
    env = ScriptedEnv(obs)
    first, _ = env.reset()
    second, _, term1, _, _ = env.step(np.ones(3))
    third, _, term2, _, _ = env.step(-np.ones(3))
    assert np.array_equal(first, obs[0]) and np.array_equal(second, obs[1]) and np.array_equal(third, obs[2])
    assert (term1, term2) == (False, True)
