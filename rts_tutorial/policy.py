"""The victim's deterministic policy as a plain PyTorch module (the DDPG actor).

SB3's DDPG actor is ``Flatten -> Linear -> ReLU -> ... -> Linear -> Tanh`` producing actions in
``[-1, 1]`` which SB3 rescales to the action box. :class:`Policy` holds the same layers, so the
shipped weights need neither SB3 nor pickle, and the dual-objective loss can differentiate
through it (notebook 02).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch import nn

from rts_tutorial.errors import bad_value

__all__ = ["NumpyStack", "Policy", "numpy_forward", "policy_from_sb3"]


#: Per ``Linear`` layer: its weight and bias tensors, their layout (address, shape, strides, dtype), numpy views.
_NUMPY_VIEWS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

#: Per product shape ``(rows, in, out)``: whether :func:`_swapped` gives the same bits as ``x @ W.T`` here.
_SWAP_EXACT: dict[tuple[int, int, int], bool] = {}

#: Heights up to which the swapped product is tried: the per-step batches (one row, or a lockstep batch).
SWAP_ROWS = 64


def _numpy_linear(layer: nn.Linear) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``layer``'s weight, its transpose and its bias as numpy views of its tensors, made once per tensor.

    The views share the tensors' memory, so training in place shows through; a replaced tensor (a new
    object, new storage or a new layout, e.g. ``load_state_dict(assign=True)``, ``.data = ...``, a deep copy,
    an in-place transpose) makes new views. A :class:`NumpyStack` calls it once per layer when it is built.
    """
    w, b = layer.weight, layer.bias
    layout = (w.data_ptr(), w.stride(), w.shape, w.dtype, b.data_ptr(), b.stride(), b.shape, b.dtype)
    hit = _NUMPY_VIEWS.get(layer)
    if hit is None or hit[0] is not w or hit[1] is not b or hit[2] != layout:
        weight = w.detach().numpy()
        hit = (w, b, layout, weight, weight.T, b.detach().numpy())
        _NUMPY_VIEWS[layer] = hit
    return hit[3], hit[4], hit[5]


def _swapped(x: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``x @ weight.T`` computed as ``(weight @ x.T).T``: the same sums, another BLAS call."""
    return (weight @ x.T).T


def _swap_is_exact(rows: int, k: int, m: int) -> bool:
    """Whether :func:`_swapped` gives exactly the bits of ``x @ W.T`` for ``(rows, k) x (k, m)`` products on this
    BLAS, probed once per shape on random inputs.

    The two orders hand OpenBLAS the same products with the operands' roles exchanged. Where its kernels
    accumulate both alike (measured: SkylakeX and Sandybridge on an AVX-512 Xeon, where the swapped call is up to
    2.2x faster for 16 x 256 x 256) the bits agree on every probe; where they do not (Haswell, Zen, Prescott:
    most probes differ in the last bit) the usual order is kept. It is tried only on what the probe is made of
    (C-ordered float32 weights, a C-ordered float32 input), so the choice never changes a result.
    """
    key = (rows, k, m)
    if key not in _SWAP_EXACT:
        rng = np.random.default_rng(rows * 1_000_003 + k * 1009 + m)
        trials = []
        for _ in range(4):
            x = rng.standard_normal((rows, k)).astype(np.float32)
            weight = rng.standard_normal((m, k)).astype(np.float32)
            trials.append(np.array_equal(x @ weight.T, _swapped(x, weight)))
        _SWAP_EXACT[key] = all(trials)
    return _SWAP_EXACT[key]


def _affine(x: np.ndarray, weight: np.ndarray, weight_t: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """``x @ W.T + b`` in float32, for a C-ordered ``x`` (the order the result's bits are defined in)."""
    probed = x.ndim == 2 and x.dtype == weight.dtype == np.float32 and weight.flags.c_contiguous  # as the probe is
    rows = x.shape[0] if probed else SWAP_ROWS + 1
    if rows <= SWAP_ROWS and _swap_is_exact(rows, weight.shape[1], weight.shape[0]):
        return np.add(_swapped(x, weight), bias, order="C")
    return x @ weight_t + bias


class NumpyStack:
    """A ``Linear`` / ``ReLU`` / ``Tanh`` stack as float32 numpy arithmetic, its layers' tensors read once.

    For a run during which the weights do not change (a lockstep episode): what :func:`numpy_forward` looks up
    on every call is looked up here once. The arrays are views of the tensors, so training in place shows
    through; a replaced tensor does not: build a new stack.

    :param layers: the stack.
    """

    def __init__(self, layers: nn.Sequential) -> None:
        self.ops: list[tuple[np.ndarray, np.ndarray, np.ndarray] | type[nn.Module]] = []
        for layer in layers:
            if isinstance(layer, nn.Linear):
                self.ops.append(_numpy_linear(layer))
            elif isinstance(layer, (nn.ReLU, nn.Tanh)):
                self.ops.append(type(layer))
            else:
                raise TypeError(f"numpy_forward: unsupported layer {type(layer).__name__}")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The stack's output for ``(in,)`` or ``(rows, in)`` float32 (made C-ordered first).

        :param x: the input.
        """
        x = np.ascontiguousarray(x)
        for op in self.ops:
            if op is nn.ReLU:
                x = np.maximum(x, 0.0, dtype=np.float32)
            elif op is nn.Tanh:
                x = np.tanh(x)
            else:
                x = _affine(x, *op)
        return x


def numpy_forward(layers: nn.Sequential, x: np.ndarray) -> np.ndarray:
    """Run a ``Linear`` / ``ReLU`` / ``Tanh`` stack on a float32 numpy array, without torch.

    For a one-off call (the activation baseline's hidden layer); per step the actor and the dynamics models
    hold a :class:`NumpyStack` for the episode (:meth:`Policy.frozen_act`), where torch's per-call overhead
    would be several times the arithmetic itself (measured: ~9x for the 256-256 actor on this CPU).

    :param layers: the stack.
    :param x: ``(in,)`` or ``(rows, in)``, float32 (made C-ordered first).
    """
    return NumpyStack(layers)(x)


class Policy(nn.Module):
    """A deterministic actor ``pi(s) -> a``.

    :param obs_dim: observation size (11 for Hopper).
    :param act_dim: action size (3 for Hopper).
    :param hidden: hidden layer widths (SB3 ``net_arch``).
    :param low: action box lower bound, shape ``(act_dim,)``.
    :param high: action box upper bound, shape ``(act_dim,)``.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int], low: np.ndarray, high: np.ndarray) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_dim
        for h in hidden:
            layers += [nn.Linear(width, int(h)), nn.ReLU()]
            width = int(h)
        layers += [nn.Linear(width, act_dim), nn.Tanh()]
        self.mu = nn.Sequential(*layers)
        self.register_buffer("low", torch.as_tensor(np.asarray(low, dtype=np.float32)))
        self.register_buffer("high", torch.as_tensor(np.asarray(high, dtype=np.float32)))
        self.obs_dim, self.act_dim, self.hidden = obs_dim, act_dim, tuple(int(h) for h in hidden)

    def activations(self, obs: np.ndarray) -> np.ndarray:
        """The last hidden layer's activations (after its ReLU) for one observation or a batch, as float64.

        What the activation baseline (:class:`~rts_tutorial.defence.baselines.ActivationDetector`) watches.

        :param obs: ``(obs_dim,)`` or ``(batch, obs_dim)``.
        """
        with np.errstate(over="ignore", invalid="ignore"):  # a huge observation becomes inf, then its score
            x = np.asarray(obs, dtype=np.float32)
            if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
                raise bad_value(
                    "obs", f"an array of shape {x.shape}", f"shape ({self.obs_dim},) or (batch, {self.obs_dim})"
                )
            return numpy_forward(self.mu[:-2], x).astype(np.float64)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Actions for a batch of observations ``(batch, obs_dim)``, inside the action box."""
        squashed = self.mu(obs)
        return self.low + (squashed + 1.0) * 0.5 * (self.high - self.low)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action for one observation ``(obs_dim,)`` or a batch, as numpy.

        The same float32 arithmetic as :meth:`forward`, done by a :class:`NumpyStack`.
        """
        return self.frozen_act()(obs)

    def frozen_act(self) -> Callable[[np.ndarray], np.ndarray]:
        """:meth:`act` with the weights and the action box read once, for a run during which they do not change
        (a lockstep episode: :class:`NumpyStack`)."""
        stack = NumpyStack(self.mu)
        low, high = self.low.numpy(), self.high.numpy()
        obs_dim = self.obs_dim

        def act(obs: np.ndarray) -> np.ndarray:
            x = np.asarray(obs, dtype=np.float32)
            if x.ndim not in (1, 2) or x.shape[-1] != obs_dim:
                raise bad_value("obs", f"an array of shape {x.shape}", f"shape ({obs_dim},) or (batch, {obs_dim})")
            return (low + (stack(x) + 1.0) * 0.5 * (high - low)).astype(np.float64)

        return act

    def describe(self) -> dict[str, object]:
        """Architecture, for manifests (enough to rebuild the module before loading weights)."""
        return {
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "hidden": list(self.hidden),
            "low": self.low.tolist(),
            "high": self.high.tolist(),
        }

    @classmethod
    def from_description(cls, d: dict) -> "Policy":
        return cls(int(d["obs_dim"]), int(d["act_dim"]), d["hidden"], np.asarray(d["low"]), np.asarray(d["high"]))


def policy_from_sb3(model) -> Policy:
    """Copy the actor of an SB3 DDPG/TD3 ``model`` into a frozen :class:`Policy` (eval mode)."""
    space = model.action_space
    hidden = [m.out_features for m in model.actor.mu if isinstance(m, nn.Linear)][:-1]
    pol = Policy(int(model.observation_space.shape[0]), int(space.shape[0]), hidden, space.low, space.high)
    pol.mu.load_state_dict(model.actor.mu.state_dict())
    pol.eval()
    for p in pol.parameters():
        p.requires_grad_(False)
    return pol
