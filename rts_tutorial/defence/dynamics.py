"""Dynamics models ``T(s, a) -> s'`` for RTS, and their two training objectives.

:func:`train_dynamics` trains either objective with the same optimiser, schedule and data:

* single: ``MSE(T(s, a), s')``
* dual:   ``MSE(T(s, a), s') + lambda * MSE(pi(T(s, a)), pi(s'))``, the victim ``pi`` frozen
  but differentiated through (its weights never change).

Every hyper-parameter is in :class:`rts_tutorial.config.DynamicsConfig`. Taught in notebook 02.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torch import nn

from rts_tutorial.config import DynamicsConfig
from rts_tutorial.defence.data import Transitions
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import NumpyStack, Policy

__all__ = ["DynamicsModel", "train_dynamics", "model_errors", "dual_loss"]


class DynamicsModel(nn.Module):
    """MLP ``T(s, a) -> s'`` (paper: 256-256 hidden, absolute next state, no normalisation).

    :param obs_dim: observation size.
    :param act_dim: action size.
    :param hidden: hidden layer widths.
    :param normalize: standardise inputs with training-set statistics.
    :param predict_delta: predict ``s' - s`` (scaled by its std) and add ``s`` back.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden: tuple[int, ...] = (256, 256),
        normalize: bool = True,
        predict_delta: bool = True,
    ) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_dim + act_dim
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, obs_dim))
        self.net = nn.Sequential(*layers)
        self.obs_dim, self.act_dim, self.hidden = obs_dim, act_dim, tuple(hidden)
        self.normalize, self.predict_delta = bool(normalize), bool(predict_delta)
        self.register_buffer("in_mean", torch.zeros(obs_dim + act_dim))
        self.register_buffer("in_std", torch.ones(obs_dim + act_dim))
        self.register_buffer("out_mean", torch.zeros(obs_dim))
        self.register_buffer("out_std", torch.ones(obs_dim))

    def fit_normalizer(self, data: Transitions) -> None:
        """Set input/output statistics from training data (identity when ``normalize`` is off).

        :param data: the training transitions.
        """
        if not self.normalize:
            return
        x = np.concatenate([data.s, data.a], axis=1)
        y = data.s2 - data.s if self.predict_delta else data.s2
        self.in_mean.copy_(torch.as_tensor(x.mean(0), dtype=torch.float32))
        self.in_std.copy_(torch.as_tensor(x.std(0) + 1e-6, dtype=torch.float32))
        self.out_mean.copy_(torch.as_tensor(y.mean(0), dtype=torch.float32))
        self.out_std.copy_(torch.as_tensor(y.std(0) + 1e-6, dtype=torch.float32))

    def forward(self, s: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """Predicted next state ``(batch, obs_dim)``.

        :param s: states ``(batch, obs_dim)``.
        :param a: actions ``(batch, act_dim)``.
        """
        x = (torch.cat([s, a], dim=-1) - self.in_mean) / self.in_std
        y = self.net(x) * self.out_std + self.out_mean
        return s + y if self.predict_delta else y

    def predict(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Numpy prediction for one ``(obs_dim,), (act_dim,)`` pair or a batch.

        The arithmetic of :meth:`forward` in float32 numpy (a :class:`~rts_tutorial.policy.NumpyStack`,
        several times faster per step); a subclass that overrides ``forward`` is run through it.

        :param s: a state ``(obs_dim,)`` or states ``(batch, obs_dim)``.
        :param a: the matching action(s).
        """
        return self.frozen_predict()(s, a)

    def frozen_predict(self) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """:meth:`predict` with the weights and the normaliser read once, for a run during which they do not
        change (a lockstep episode: :class:`~rts_tutorial.policy.NumpyStack`)."""
        if type(self).predict is not DynamicsModel.predict:  # a subclass's own predict is asked as it is
            return self.predict
        if type(self).forward is not DynamicsModel.forward:
            return self._predict_by_forward
        stack, delta = NumpyStack(self.net), self.predict_delta
        in_mean, in_std = self.in_mean.numpy(), self.in_std.numpy()
        out_mean, out_std = self.out_mean.numpy(), self.out_std.numpy()

        def predict(s: np.ndarray, a: np.ndarray) -> np.ndarray:
            with np.errstate(over="ignore", invalid="ignore"):  # huge inputs give inf / nan, handled by the caller
                st, at = np.asarray(s, dtype=np.float32), np.asarray(a, dtype=np.float32)
                y = stack((np.concatenate([st, at], axis=-1) - in_mean) / in_std) * out_std + out_mean
                return (st + y if delta else y).astype(np.float64)

        return predict

    def _predict_by_forward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """:meth:`predict` through a subclass's own ``forward`` (torch, no gradient)."""
        with np.errstate(over="ignore"):
            st, at = np.asarray(s, dtype=np.float32), np.asarray(a, dtype=np.float32)
        with torch.no_grad():
            single = st.ndim == 1
            out = self.forward(torch.as_tensor(st[None] if single else st), torch.as_tensor(at[None] if single else at))
        out = out.numpy().astype(np.float64)
        return out[0] if single else out

    def describe(self) -> dict[str, Any]:
        """Architecture, for manifests (enough to rebuild the module before loading weights)."""
        return {
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "hidden": list(self.hidden),
            "normalize": self.normalize,
            "predict_delta": self.predict_delta,
        }

    @classmethod
    def from_description(cls, d: dict[str, Any]) -> "DynamicsModel":
        """Rebuild an untrained model from :meth:`describe`'s output.

        :param d: the ``architecture`` entry of a manifest.
        """
        return cls(
            int(d["obs_dim"]), int(d["act_dim"]), tuple(d["hidden"]), bool(d["normalize"]), bool(d["predict_delta"])
        )


def dual_loss(
    model: DynamicsModel, policy: Policy, s: torch.Tensor, a: torch.Tensor, s2: torch.Tensor, lam: float
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``(total, state_mse, action_mse)`` of the dual objective on one batch.

    :param model: the dynamics model being trained.
    :param policy: the frozen victim.
    :param s: states ``(batch, obs_dim)``.
    :param a: actions ``(batch, act_dim)``.
    :param s2: true next states ``(batch, obs_dim)``.
    :param lam: weight of the action term.

    Gradients flow through the frozen ``policy`` into ``model``; ``policy``'s own parameters have
    ``requires_grad=False`` and receive no update.
    """
    pred = model(s, a)
    state_mse = ((pred - s2) ** 2).mean()
    with torch.no_grad():
        a_real = policy(s2)
    action_mse = ((policy(pred) - a_real) ** 2).mean()
    return state_mse + lam * action_mse, state_mse, action_mse


def train_dynamics(
    train: Transitions, config: DynamicsConfig, policy: Policy | None = None, progress: bool = False
) -> tuple[DynamicsModel, list[dict[str, float]]]:
    """Train a :class:`DynamicsModel` on ``train`` with ``config``; return it and per-epoch losses.

    One Adam optimiser for the whole run, for both objectives (the paper's code re-created the dual
    model's optimiser every epoch).

    :param train: training transitions.
    :param config: the objective and every hyper-parameter.
    :param policy: the frozen victim; required for the dual objective.
    :param progress: show a tqdm bar over epochs.
    """
    if config.objective == "dual" and policy is None:
        raise bad_value("policy", None, "the frozen victim policy for the dual objective")
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    model = DynamicsModel(train.s.shape[1], train.a.shape[1], config.hidden, config.normalize, config.predict_delta)
    model.fit_normalizer(train)
    if policy is not None:
        for p in policy.parameters():
            p.requires_grad_(False)
    opt = torch.optim.Adam(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    S = torch.as_tensor(train.s, dtype=torch.float32)
    A = torch.as_tensor(train.a, dtype=torch.float32)
    S2 = torch.as_tensor(train.s2, dtype=torch.float32)
    n = len(train)
    history = []
    epochs: Any = range(config.epochs)
    if progress:
        from tqdm.auto import tqdm

        epochs = tqdm(epochs, desc=f"{config.objective} model", leave=False)
    for epoch in epochs:
        perm = rng.permutation(n)
        tot = st = ac = 0.0
        for i in range(0, n, config.batch_size):
            idx = torch.as_tensor(perm[i : i + config.batch_size])
            if config.objective == "dual":
                loss, s_mse, a_mse = dual_loss(model, policy, S[idx], A[idx], S2[idx], config.lam)
            else:
                s_mse = ((model(S[idx], A[idx]) - S2[idx]) ** 2).mean()
                loss, a_mse = s_mse, torch.zeros(())
            opt.zero_grad()
            loss.backward()
            opt.step()
            w = len(idx) / n
            tot += loss.item() * w
            st += s_mse.item() * w
            ac += a_mse.item() * w
        history.append({"epoch": epoch, "loss": tot, "state_mse": st, "action_mse": ac})
    model.eval()
    return model, history


@torch.no_grad()
def model_errors(model: DynamicsModel, policy: Policy, data: Transitions) -> dict[str, float]:
    """One-step errors on ``data`` (held-out clean transitions).

    :param model: the dynamics model.
    :param policy: the victim, for the action errors.
    :param data: held-out clean transitions.

    - ``state_l2``: mean over transitions of ``||T(s,a) - s'||_2``;
      ``state_mse``: mean over transitions and the obs dims of the squared error.
    - ``action_l2``: mean of ``||pi(T(s,a)) - pi(s')||_2``; ``action_mse`` likewise per action dim.
    - ``state_sq_l2_q99``: 99th percentile of the squared L2 error (what a 1% threshold would be).
    """
    S = torch.as_tensor(data.s, dtype=torch.float32)
    A = torch.as_tensor(data.a, dtype=torch.float32)
    S2 = torch.as_tensor(data.s2, dtype=torch.float32)
    pred = model(S, A)
    ds = pred - S2
    da = policy(pred) - policy(S2)
    sq = (ds**2).sum(1)
    return {
        "state_l2": float(sq.sqrt().mean()),
        "state_mse": float((ds**2).mean()),
        "action_l2": float((da**2).sum(1).sqrt().mean()),
        "action_mse": float((da**2).mean()),
        "state_sq_l2_q99": float(torch.quantile(sq, 0.99)),
        "n": int(S.shape[0]),
    }
