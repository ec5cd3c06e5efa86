"""The victim's deterministic policy as a plain PyTorch module (the DDPG actor).

SB3's DDPG actor is ``Flatten -> Linear -> ReLU -> ... -> Linear -> Tanh`` producing actions in
``[-1, 1]`` which SB3 rescales to the action box. :class:`Policy` holds the same layers, so the
shipped weights need neither SB3 nor pickle, and the dual-objective loss can differentiate
through it (notebook 02).
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from rts_tutorial.errors import bad_value

__all__ = ["Policy", "numpy_forward", "policy_from_sb3"]


#: Per ``Linear`` layer: its weight and bias tensors, their layout (address, shape, strides, dtype), numpy views.
_NUMPY_VIEWS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _numpy_linear(layer: nn.Linear) -> tuple[np.ndarray, np.ndarray]:
    """``layer``'s weight (transposed) and bias as numpy views of its tensors, made once per tensor.

    The views share the tensors' memory, so training in place shows through; a replaced tensor (a new
    object, new storage or a new layout, e.g. ``load_state_dict(assign=True)``, ``.data = ...``, a deep copy,
    an in-place transpose) makes new views.
    """
    w, b = layer.weight, layer.bias
    layout = (w.data_ptr(), w.shape, w.stride(), w.dtype, b.data_ptr(), b.shape, b.stride(), b.dtype)
    hit = _NUMPY_VIEWS.get(layer)
    if hit is None or hit[0] is not w or hit[1] is not b or hit[2] != layout:
        hit = (w, b, layout, w.detach().numpy().T, b.detach().numpy())
        _NUMPY_VIEWS[layer] = hit
    return hit[3], hit[4]


def numpy_forward(layers: nn.Sequential, x: np.ndarray) -> np.ndarray:
    """Run a ``Linear`` / ``ReLU`` / ``Tanh`` stack on a float32 numpy array, without torch.

    Used on every environment step (one observation at a time), where torch's per-call overhead
    is several times the arithmetic itself (measured: ~9x for the 256-256 actor on this CPU).
    """
    for layer in layers:
        if isinstance(layer, nn.Linear):
            weight_t, bias = _numpy_linear(layer)
            x = x @ weight_t + bias
        elif isinstance(layer, nn.ReLU):
            x = np.maximum(x, 0.0, dtype=np.float32)
        elif isinstance(layer, nn.Tanh):
            x = np.tanh(x)
        else:
            raise TypeError(f"numpy_forward: unsupported layer {type(layer).__name__}")
    return x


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

        The same float32 arithmetic as :meth:`forward`, done by :func:`numpy_forward`.
        """
        x = np.asarray(obs, dtype=np.float32)
        if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
            raise bad_value(
                "obs", f"an array of shape {x.shape}", f"shape ({self.obs_dim},) or (batch, {self.obs_dim})"
            )
        squashed = numpy_forward(self.mu, x)
        low, high = self.low.numpy(), self.high.numpy()
        return (low + (squashed + 1.0) * 0.5 * (high - low)).astype(np.float64)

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
