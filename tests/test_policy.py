"""The actor's numpy fast path agrees with its torch forward pass."""

import numpy as np
import torch

from rts_tutorial.policy import numpy_forward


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


def _plain_forward(layers: torch.nn.Sequential, x: np.ndarray) -> np.ndarray:
    """The stack's float32 arithmetic in its textbook order: ``x @ W.T + b``, ReLU, tanh."""
    for layer in layers:
        if isinstance(layer, torch.nn.Linear):
            x = x @ layer.weight.detach().numpy().T + layer.bias.detach().numpy()
        elif isinstance(layer, torch.nn.ReLU):
            x = np.maximum(x, 0.0, dtype=np.float32)
        else:
            x = np.tanh(x)
    return x


def test_numpy_forward_gives_the_bits_of_the_plain_product_whatever_order_it_takes():
    """On any BLAS: the swapped product is taken only where it gives exactly the bits of ``x @ W.T``."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    for k, h, m in ((11, 256, 3), (17, 64, 6), (14, 200, 11)):
        layers = torch.nn.Sequential(torch.nn.Linear(k, h), torch.nn.ReLU(), torch.nn.Linear(h, h), torch.nn.ReLU())
        layers.append(torch.nn.Linear(h, m)).append(torch.nn.Tanh())
        for rows in (1, 2, 5, 16, 64, 65, 300):
            x = rng.standard_normal((rows, k)).astype(np.float32) * 3
            assert np.array_equal(numpy_forward(layers, x), _plain_forward(layers, x)), (k, h, m, rows)
        assert np.array_equal(numpy_forward(layers, x[0]), _plain_forward(layers, x[0]))
        assert np.array_equal(numpy_forward(layers, np.asfortranarray(x[:16])), _plain_forward(layers, x[:16]))


def test_numpy_forward_keeps_the_plain_bits_for_weights_the_probe_is_not_made_of():
    """Column-major and float64 weights take the usual product (the probe is C-ordered float32)."""
    import copy

    torch.manual_seed(1)
    rng = np.random.default_rng(1)
    layers = torch.nn.Sequential(torch.nn.Linear(11, 256), torch.nn.ReLU(), torch.nn.Linear(256, 256), torch.nn.ReLU())
    layers.append(torch.nn.Linear(256, 3)).append(torch.nn.Tanh())
    for layer in layers[::2]:  # the same values, stored column by column
        layer.weight.data = layer.weight.data.t().contiguous().t()
    wide = copy.deepcopy(layers).double()  # float64 weights, float32 activations in between (np.maximum's dtype)
    assert not layers[2].weight.is_contiguous() and wide[2].weight.dtype == torch.float64
    for stack in (layers, wide):
        for rows in (2, 5, 16, 64):
            x = rng.standard_normal((rows, 11)).astype(np.float32)
            assert np.array_equal(numpy_forward(stack, x), _plain_forward(stack, x)), rows


def test_frozen_predict_asks_a_subclass_that_predicts_its_own_way():
    from rts_tutorial.defence import DynamicsModel

    class Still(DynamicsModel):
        def predict(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
            return np.asarray(s, dtype=np.float64)

    model, s = Still(11, 3, (8,)), np.ones((2, 11))
    assert np.array_equal(model.frozen_predict()(s, np.zeros((2, 3))), s)
