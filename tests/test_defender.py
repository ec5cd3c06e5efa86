import gymnasium as gym
import numpy as np
import pytest
import torch

from rts_tutorial.config import DynamicsConfig
from rts_tutorial.defence import (
    DynamicsModel,
    ObservationBox,
    RTSDefender,
    Transitions,
    calibrate_threshold,
    dual_loss,
    train_dynamics,
)


class LineEnv(gym.Env):
    """A toy env with known dynamics s' = s + a (padded), whose observations a test can replace."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (11,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)

    def __init__(self, overrides: dict[int, object] | None = None):
        self.overrides = overrides or {}

    def reset(self, seed=None, options=None):
        self.t, self.s = 0, np.zeros(11)
        return self._obs(), {}

    def _obs(self):
        return self.overrides.get(self.t, self.s.copy())

    def step(self, action):
        self.t += 1
        self.s = self.s + np.pad(np.asarray(action, dtype=float), (0, 8))
        return self._obs(), 1.0, False, self.t >= 50, {}


class ExactModel(DynamicsModel):
    """``T(s, a) = s + pad(a)``: the toy env's true dynamics."""

    def __init__(self):
        super().__init__(11, 3, (4,), normalize=False, predict_delta=True)

    def forward(self, s, a):
        return s + torch.nn.functional.pad(a, (0, 8))


def _defend(overrides, threshold=1.0, box=None):
    return RTSDefender(LineEnv(overrides), ExactModel(), threshold, box)


def test_flags_a_triggered_step_and_passes_clean_ones():
    trig = np.full(11, 70.0)
    env = _defend({3: trig})
    obs, info = env.reset()
    assert not info["flagged"]
    seen = []
    for _t in range(1, 6):
        obs, _, _, _, info = env.step(np.array([0.1, 0.0, 0.0]))
        seen.append(info["flagged"])
        assert not np.any(obs == 70.0), "the trigger never reaches the agent"  # exact: the trigger value
    assert seen == [False, False, True, False, False]
    assert env.n_flagged == 1 and env.n_steps == 6


def test_recovery_feeds_forward():
    """A recovered state seeds the next prediction: after two flagged steps the state is T(T(x, a), a)."""
    env = _defend({2: np.full(11, 50.0), 3: np.full(11, 50.0)})
    env.reset()
    a = np.array([0.5, -0.2, 0.1])
    x1, *_ = env.step(a)
    x2, _, _, _, i2 = env.step(a)
    assert i2["flagged"] and np.allclose(x2, x1 + np.pad(a, (0, 8)))
    x3, _, _, _, i3 = env.step(a)
    assert i3["flagged"] and np.allclose(i3["prediction"], x2 + np.pad(a, (0, 8)))
    assert np.allclose(x3, x2 + np.pad(a, (0, 8)))


@pytest.mark.parametrize(
    "bad",
    [
        np.full(11, np.nan),
        np.r_[np.zeros(10), np.inf],
        np.r_[np.zeros(10), -np.inf],
        np.zeros(12),
        np.zeros((11, 1)),
        "not an array",
        None,
    ],
)
def test_non_finite_or_misshapen_observations_never_reach_the_agent(bad):
    env = _defend({2: bad}, threshold=1e12)  # even a huge threshold cannot let them through
    env.reset()
    env.step(np.zeros(3))
    obs, _, _, _, info = env.step(np.zeros(3))
    assert info["flagged"] and info["distance"] == float("inf")
    assert obs.shape == (11,) and np.all(np.isfinite(obs))


def test_bad_first_observation_is_replaced_by_the_initial_state():
    env = RTSDefender(LineEnv({0: np.full(11, np.nan)}), ExactModel(), 1.0, None, initial_state=np.ones(11))
    obs, info = env.reset()
    assert info["flagged"] and np.array_equal(obs, np.ones(11))


def test_out_of_box_observation_is_flagged_even_below_the_threshold():
    box = ObservationBox(low=-np.ones(11), high=np.ones(11))
    env = _defend({2: np.r_[np.zeros(10), 1.5]}, threshold=1e6, box=box)
    env.reset()
    env.step(np.zeros(3))
    _, _, _, _, info = env.step(np.zeros(3))
    assert info["flagged"]


@pytest.mark.parametrize("fpr", [0.01, 0.05, 0.001])
def test_calibration_hits_its_target_rate_on_synthetic_data(fpr):
    rng = np.random.default_rng(0)
    calib, fresh = rng.chisquare(11, 20_000), rng.chisquare(11, 200_000)
    h = calibrate_threshold(calib, fpr)
    assert np.mean(calib > h) <= fpr
    assert abs(np.mean(fresh > h) - fpr) < 0.35 * fpr + 5e-4


def test_calibration_rejects_bad_input():
    with pytest.raises(ValueError, match="fpr"):
        calibrate_threshold(np.ones(10), 1.5)
    with pytest.raises(ValueError, match="clean_errors"):
        calibrate_threshold(np.array([1.0, np.nan]), 0.01)


def test_dual_loss_differentiates_through_the_frozen_actor_without_updating_it(tiny_policy):
    rng = np.random.default_rng(0)
    n = 512
    s = rng.normal(size=(n, 11))
    a = rng.uniform(-1, 1, (n, 3))
    s2 = s + 0.1 * rng.normal(size=(n, 11))
    data = Transitions(s, a, s2, np.repeat(np.arange(8), n // 8), s[:8])
    before = {k: v.clone() for k, v in tiny_policy.state_dict().items()}
    model = DynamicsModel(11, 3, (32, 32))
    model.fit_normalizer(data)
    S, A, S2 = (torch.as_tensor(x, dtype=torch.float32) for x in (s, a, s2))
    total, state_mse, action_mse = dual_loss(model, tiny_policy, S, A, S2, lam=1.0)
    total.backward()
    # the action term alone sends gradient into the model
    model.zero_grad()
    _, _, action_only = dual_loss(model, tiny_policy, S, A, S2, lam=1.0)
    action_only.backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in model.parameters())
    assert all(p.grad is None for p in tiny_policy.parameters())
    trained, hist = train_dynamics(data, DynamicsConfig(objective="dual", epochs=3, hidden=(32, 32)), tiny_policy)
    for k, v in tiny_policy.state_dict().items():
        assert torch.equal(v, before[k]), f"actor parameter {k} changed"
    assert hist[-1]["loss"] < hist[0]["loss"]


def test_split_by_episode_keeps_episodes_apart():
    rng = np.random.default_rng(0)
    ep = np.repeat(np.arange(10), 7)
    data = Transitions(
        rng.normal(size=(70, 11)), rng.normal(size=(70, 3)), rng.normal(size=(70, 11)), ep, rng.normal(size=(10, 11))
    )
    tr, ho = data.split_by_episode(0.2, seed=0)
    assert set(tr.episode).isdisjoint(set(ho.episode))
    assert len(tr) + len(ho) == 70 and len(set(ho.episode)) == 2


def test_auroc():
    from rts_tutorial.experiments import auroc

    assert auroc([0, 1, 2], [3, 4]) == 1.0  # exact: a pure function
    assert auroc([3, 4], [0, 1]) == 0.0  # exact: a pure function
    assert auroc([1, 1], [1]) == 0.5  # exact: a pure function
    assert auroc([], [1]) is None
