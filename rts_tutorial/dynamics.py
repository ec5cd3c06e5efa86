"""Dynamics models ``T(s, a) -> s'`` for RTS: clean-rollout data, the single and dual objectives.

- :func:`collect_transitions` rolls the (possibly poisoned) victim in a clean environment, with
  Gaussian action noise on a stated share of steps, and keeps episode boundaries right: the last
  transition of an episode ends in its terminal observation, and the state after ``reset`` starts
  the next one (the paper's code overwrote it, giving one wrong transition per episode).
- :func:`train_dynamics` trains either objective with the same optimiser, schedule and data:

  * single: ``MSE(T(s, a), s')``
  * dual:   ``MSE(T(s, a), s') + lambda * MSE(pi(T(s, a)), pi(s'))``, the victim ``pi`` frozen
    but differentiated through (its weights never change).

Taught in notebook 02.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
import torch
from torch import nn

from rts_tutorial.environment import DEFAULT_ENV_ID, make_env
from rts_tutorial.errors import bad_value
from rts_tutorial.evaluation import SEED_BASE
from rts_tutorial.policy import Policy, numpy_forward

__all__ = ["Transitions", "collect_transitions", "DynamicsModel", "DynamicsConfig", "train_dynamics",
           "model_errors", "dual_loss"]


@dataclass
class Transitions:
    """Clean transitions, row ``i`` is ``(s[i], a[i]) -> s2[i]`` in episode ``episode[i]``."""

    s: np.ndarray        # (n, obs_dim)
    a: np.ndarray        # (n, act_dim)
    s2: np.ndarray       # (n, obs_dim)
    episode: np.ndarray  # (n,) int
    initial_states: np.ndarray  # (n_episodes, obs_dim): what reset returned

    def __len__(self) -> int:
        return int(self.s.shape[0])

    def select(self, mask: np.ndarray) -> "Transitions":
        keep_eps = np.unique(self.episode[mask])
        return Transitions(self.s[mask], self.a[mask], self.s2[mask], self.episode[mask],
                           self.initial_states[np.isin(np.arange(len(self.initial_states)), keep_eps)])

    def split_by_episode(self, held_out: float = 0.2, seed: int = 0) -> tuple["Transitions", "Transitions"]:
        """Split into (training, held-out) so that no episode is in both."""
        if not 0.0 < held_out < 1.0:
            raise bad_value("held_out", held_out, "a fraction in (0, 1)")
        eps = np.unique(self.episode)
        if eps.size < 2:
            raise bad_value("episodes", int(eps.size), "at least 2 episodes to split by episode")
        rng = np.random.default_rng(seed)
        n_hold = max(1, int(round(held_out * eps.size)))
        hold = rng.choice(eps, size=n_hold, replace=False)
        m = np.isin(self.episode, hold)
        return self.select(~m), self.select(m)


def collect_transitions(policy: Policy, n_transitions: int = 50_000, noise_prob: float = 0.01,
                        noise_std: float = 0.1, seed: int = 0, env_id: str = DEFAULT_ENV_ID,
                        progress: bool = False) -> Transitions:
    """Roll ``policy`` in a clean env until ``n_transitions`` transitions are collected.

    :param noise_prob: probability, per step, of adding Gaussian noise to the action (paper: 0.01).
    :param noise_std: std of that noise; the action is clipped to the action box.
    """
    if n_transitions <= 0:
        raise bad_value("n_transitions", n_transitions, "an integer > 0")
    if not 0.0 <= noise_prob <= 1.0:
        raise bad_value("noise_prob", noise_prob, "a probability in [0, 1]")
    rng = np.random.default_rng([seed, 17])
    env = make_env(env_id, seed=seed)
    low, high = env.action_space.low, env.action_space.high
    S, A, S2, E, init = [], [], [], [], []
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=n_transitions, desc="collecting", leave=False)
    ep = 0
    try:
        while len(S) < n_transitions:
            obs, _ = env.reset(seed=SEED_BASE["dynamics_data"] + 1000 * seed + ep)
            init.append(np.asarray(obs, dtype=np.float64))
            done = False
            while not done and len(S) < n_transitions:
                a = policy.act(obs)
                if rng.random() < noise_prob:
                    a = np.clip(a + rng.normal(0.0, noise_std, size=a.shape), low, high)
                nxt, _, term, trunc, _ = env.step(a)
                S.append(np.asarray(obs, dtype=np.float64)); A.append(a); S2.append(np.asarray(nxt, dtype=np.float64)); E.append(ep)
                obs = nxt
                done = term or trunc
                if bar is not None:
                    bar.update(1)
            ep += 1
    finally:
        env.close()
        if bar is not None:
            bar.close()
    return Transitions(np.stack(S), np.stack(A), np.stack(S2), np.asarray(E), np.stack(init))


class DynamicsModel(nn.Module):
    """MLP ``T(s, a) -> s'`` (paper: 256-256 hidden, absolute next state, no normalisation).

    :param normalize: standardise inputs with training-set statistics.
    :param predict_delta: predict ``s' - s`` (scaled by its std) and add ``s`` back.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...] = (256, 256),
                 normalize: bool = True, predict_delta: bool = True) -> None:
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
        """Set input/output statistics from training data (identity when ``normalize`` is off)."""
        if not self.normalize:
            return
        x = np.concatenate([data.s, data.a], axis=1)
        y = data.s2 - data.s if self.predict_delta else data.s2
        self.in_mean.copy_(torch.as_tensor(x.mean(0), dtype=torch.float32))
        self.in_std.copy_(torch.as_tensor(x.std(0) + 1e-6, dtype=torch.float32))
        self.out_mean.copy_(torch.as_tensor(y.mean(0), dtype=torch.float32))
        self.out_std.copy_(torch.as_tensor(y.std(0) + 1e-6, dtype=torch.float32))

    def forward(self, s: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """Predicted next state ``(batch, obs_dim)``."""
        x = (torch.cat([s, a], dim=-1) - self.in_mean) / self.in_std
        y = self.net(x) * self.out_std + self.out_mean
        return s + y if self.predict_delta else y

    def predict(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Numpy prediction for one ``(obs_dim,), (act_dim,)`` pair or a batch.

        The arithmetic of :meth:`forward` in float32 numpy (:func:`~rts_tutorial.policy.numpy_forward`,
        several times faster per step); a subclass that overrides ``forward`` is run through it.
        """
        st, at = np.asarray(s, dtype=np.float32), np.asarray(a, dtype=np.float32)
        if type(self).forward is not DynamicsModel.forward:
            with torch.no_grad():
                single = st.ndim == 1
                out = self.forward(torch.as_tensor(st[None] if single else st), torch.as_tensor(at[None] if single else at))
            out = out.numpy().astype(np.float64)
            return out[0] if single else out
        x = (np.concatenate([st, at], axis=-1) - self.in_mean.numpy()) / self.in_std.numpy()
        y = numpy_forward(self.net, x) * self.out_std.numpy() + self.out_mean.numpy()
        return (st + y if self.predict_delta else y).astype(np.float64)

    def describe(self) -> dict[str, Any]:
        return {"obs_dim": self.obs_dim, "act_dim": self.act_dim, "hidden": list(self.hidden),
                "normalize": self.normalize, "predict_delta": self.predict_delta}

    @classmethod
    def from_description(cls, d: dict[str, Any]) -> "DynamicsModel":
        return cls(int(d["obs_dim"]), int(d["act_dim"]), tuple(d["hidden"]), bool(d["normalize"]), bool(d["predict_delta"]))


@dataclass
class DynamicsConfig:
    """Training of a dynamics model; identical for both objectives."""

    objective: Literal["single", "dual"] = "dual"
    """``single``: state error only; ``dual``: state error + ``lam`` * action error."""
    lam: float = 1.0
    """Weight of the action term of the dual objective (paper: 1)."""
    epochs: int = 20
    """Passes over the training data (paper's code: 20)."""
    lr: float = 1e-3
    """Adam learning rate (paper's code: 2e-4; see the README for the comparison)."""
    weight_decay: float = 0.0
    """Adam weight decay (paper's code: 0.01)."""
    batch_size: int = 256
    """Minibatch size (paper's code: 256)."""
    hidden: tuple[int, ...] = (256, 256)
    """Hidden widths (paper: 256-256)."""
    normalize: bool = True
    """Standardise inputs (ours; the paper did not)."""
    predict_delta: bool = True
    """Predict the state change (ours; the paper predicted the absolute state)."""
    seed: int = 0
    """Seeds initialisation and minibatch order."""

    def __post_init__(self) -> None:
        if self.objective not in ("single", "dual"):
            raise bad_value("objective", self.objective, "'single' or 'dual'")
        if self.lam < 0:
            raise bad_value("lam", self.lam, "a weight >= 0")
        for name in ("epochs", "batch_size"):
            if int(getattr(self, name)) <= 0:
                raise bad_value(name, getattr(self, name), "an integer > 0")
        self.hidden = tuple(int(h) for h in self.hidden)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


def dual_loss(model: DynamicsModel, policy: Policy, s: torch.Tensor, a: torch.Tensor, s2: torch.Tensor,
              lam: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``(total, state_mse, action_mse)`` of the dual objective on one batch.

    Gradients flow through the frozen ``policy`` into ``model``; ``policy``'s own parameters have
    ``requires_grad=False`` and receive no update.
    """
    pred = model(s, a)
    state_mse = ((pred - s2) ** 2).mean()
    with torch.no_grad():
        a_real = policy(s2)
    action_mse = ((policy(pred) - a_real) ** 2).mean()
    return state_mse + lam * action_mse, state_mse, action_mse


def train_dynamics(train: Transitions, config: DynamicsConfig, policy: Policy | None = None,
                   progress: bool = False) -> tuple[DynamicsModel, list[dict[str, float]]]:
    """Train a :class:`DynamicsModel` on ``train`` with ``config``; return it and per-epoch losses.

    One Adam optimiser for the whole run, for both objectives (the paper's code re-created the dual
    model's optimiser every epoch). ``policy`` is required for the dual objective.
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
            idx = torch.as_tensor(perm[i:i + config.batch_size])
            if config.objective == "dual":
                loss, s_mse, a_mse = dual_loss(model, policy, S[idx], A[idx], S2[idx], config.lam)
            else:
                s_mse = ((model(S[idx], A[idx]) - S2[idx]) ** 2).mean()
                loss, a_mse = s_mse, torch.zeros(())
            opt.zero_grad()
            loss.backward()
            opt.step()
            w = len(idx) / n
            tot += loss.item() * w; st += s_mse.item() * w; ac += a_mse.item() * w
        history.append({"epoch": epoch, "loss": tot, "state_mse": st, "action_mse": ac})
    model.eval()
    return model, history


@torch.no_grad()
def model_errors(model: DynamicsModel, policy: Policy, data: Transitions) -> dict[str, float]:
    """One-step errors on ``data`` (held-out clean transitions).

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
    sq = (ds ** 2).sum(1)
    return {"state_l2": float(sq.sqrt().mean()), "state_mse": float((ds ** 2).mean()),
            "action_l2": float((da ** 2).sum(1).sqrt().mean()), "action_mse": float((da ** 2).mean()),
            "state_sq_l2_q99": float(torch.quantile(sq, 0.99)), "n": int(S.shape[0])}
