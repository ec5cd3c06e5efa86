"""The actor's numpy fast path agrees with its torch forward pass."""

import numpy as np
import torch


def test_act_matches_forward_for_one_observation_and_a_batch(tiny_policy):
    x = np.random.default_rng(0).normal(scale=3.0, size=(64, 11))
    with torch.no_grad():
        expected = tiny_policy(torch.as_tensor(x, dtype=torch.float32)).numpy()
    batch = tiny_policy.act(x)
    assert batch.shape == (64, 3) and batch.dtype == np.float64
    np.testing.assert_allclose(batch, expected, atol=1e-6)
    np.testing.assert_allclose(tiny_policy.act(x[0]), expected[0], atol=1e-6)
    assert np.all(batch >= tiny_policy.low.numpy() - 1e-6) and np.all(batch <= tiny_policy.high.numpy() + 1e-6)


def test_dynamics_predict_matches_forward():
    from rts_tutorial.defence import DynamicsModel

    torch.manual_seed(0)
    for delta in (True, False):
        m = DynamicsModel(11, 3, (16, 16), normalize=True, predict_delta=delta)
        m.in_mean.normal_()
        m.in_std.uniform_(0.5, 2.0)
        m.out_mean.normal_()
        m.out_std.uniform_(0.5, 2.0)
        rng = np.random.default_rng(1)
        s, a = rng.normal(size=(32, 11)), rng.uniform(-1, 1, size=(32, 3))
        with torch.no_grad():
            expected = m(torch.as_tensor(s, dtype=torch.float32), torch.as_tensor(a, dtype=torch.float32)).numpy()
        np.testing.assert_allclose(m.predict(s, a), expected, atol=1e-5)
        np.testing.assert_allclose(m.predict(s[0], a[0]), expected[0], atol=1e-5)


def test_act_names_a_misshapen_observation(tiny_policy):
    import pytest

    from rts_tutorial.errors import RTSInputError

    for bad in (np.zeros(12), np.zeros((2, 3, 11)), np.zeros(0)):
        with pytest.raises(RTSInputError, match="obs"):
            tiny_policy.act(bad)


def test_numpy_forward_follows_the_weights_however_they_change():
    """The cached numpy views of a layer see in-place training, a load, a replaced tensor and a deep copy."""
    import copy

    import numpy as np
    import torch

    from rts_tutorial.policy import Policy

    pol = Policy(11, 3, (8,), -np.ones(3), np.ones(3))
    x = np.random.default_rng(0).standard_normal((16, 11)).astype(np.float32)

    def agrees(p: Policy = pol) -> bool:
        with torch.no_grad():
            return np.allclose(p.act(x), p(torch.as_tensor(x)).numpy(), atol=1e-6)

    assert agrees()
    first = pol.act(x)
    with torch.no_grad():
        pol.mu[0].weight.mul_(2.0)  # in place, as an optimiser step
    assert agrees() and not np.array_equal(pol.act(x), first)
    pol.mu[0].weight = torch.nn.Parameter(torch.zeros_like(pol.mu[0].weight))  # a new tensor
    assert agrees()
    pol.mu[0].weight.data = torch.ones_like(pol.mu[0].weight)  # new storage, same Parameter
    assert agrees()
    square = Policy(3, 3, (3,), -np.ones(3), np.ones(3))  # a square layer, so that a transpose still runs
    with torch.no_grad():
        square.mu[0].weight.copy_(torch.arange(9.0).reshape(3, 3))
    y = np.ones((16, 3), dtype=np.float32)
    square.act(y)
    square.mu[0].weight.data = square.mu[0].weight.data.t()  # same storage, another layout
    with torch.no_grad():
        assert np.allclose(square.act(y), square(torch.as_tensor(y)).numpy(), atol=1e-6)
    twin = copy.deepcopy(pol)
    with torch.no_grad():
        twin.mu[0].weight.zero_()
    assert agrees() and agrees(twin) and not np.array_equal(twin.act(x), pol.act(x))
