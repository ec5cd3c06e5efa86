"""Victim training in plain JAX + optax: Stable-Baselines3's DDPG (and TD3) update, compiled by XLA.

The same algorithm as :class:`stable_baselines3.DDPG` / :class:`~stable_baselines3.TD3` at the same sizes,
step for step (``tests/test_ddpg_jax.py`` checks one update against SB3's on a fixed batch):

- **acting**: uniform random actions for ``learning_starts`` steps, then the actor; Gaussian noise is
  added to the (scaled) action and clipped to ``[-1, 1]`` at every step, the warm-up included, as SB3 does;
- **storing**: ``(s, a, r, s', terminated)``: a time-limit truncation is not a terminal (SB3's
  ``handle_timeout_termination``), and ``s'`` is the real last observation;
- **updating**: one gradient step per environment step once more than ``learning_starts`` steps are in,
  on a uniform minibatch. The critics regress to ``r + gamma (1 - done) min_i Q'_i(s', pi'(s') + eps)``
  (``eps = 0`` for DDPG, clipped Gaussian for TD3); Adam; every ``policy_delay`` updates the actor ascends
  ``Q_1(s, pi(s))`` through the critic just updated, then both targets are Polyak-averaged;
- **initialising**: PyTorch's ``nn.Linear`` default (weights and biases uniform in ``+-1/sqrt(fan_in)``),
  as SB3's networks are.

What differs is only the arithmetic's schedule: XLA fuses the whole update into one compiled call,
where PyTorch dispatches a few hundred small kernels. The random streams differ from SB3's (numpy
generators here), so two runs of one seed agree in distribution, not digit for digit; learning
curves of both trainers are compared in ``docs/victims.md``.

This module is the algorithm (networks, the compiled updates, the actor as a course :class:`Policy`);
:mod:`rts_tutorial.victim.replay` is its replay buffer, and :mod:`rts_tutorial.victim.jax_run` the
training run (acting, poisoning, curve, checkpoints, resuming).

XLA is asked for one thread through ``XLA_FLAGS`` (unless set already) before JAX is first imported, so
that each run keeps to one core and two runs train side by side on a 2-core machine.
"""

from __future__ import annotations

import os
from typing import Any, NamedTuple

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import optax  # noqa: E402
import torch  # noqa: E402

from rts_tutorial.policy import Policy  # noqa: E402

__all__ = ["ALGORITHM_SETTINGS", "AlgorithmSettings", "TrainState", "init_mlp", "mlp"]
__all__ += ["init_state", "q_value", "critic_update", "actor_update", "make_update", "policy_from_params"]

Params = list[tuple[jax.Array, jax.Array]]


class AlgorithmSettings(NamedTuple):
    """What tells DDPG and TD3 apart (SB3's ``DDPG`` is its ``TD3`` with these set)."""

    n_critics: int
    policy_delay: int
    target_noise: float
    noise_clip: float


#: SB3's settings: ``DDPG.__init__`` passes the first row to ``TD3``; the second is ``TD3``'s defaults.
ALGORITHM_SETTINGS: dict[str, AlgorithmSettings] = {
    "ddpg": AlgorithmSettings(n_critics=1, policy_delay=1, target_noise=0.0, noise_clip=0.0),
    "td3": AlgorithmSettings(n_critics=2, policy_delay=2, target_noise=0.2, noise_clip=0.5),
}


class TrainState(NamedTuple):
    """Every array a run's updates change: networks, their targets, Adam's moments, the target-noise key."""

    actor: Params
    critics: tuple[Params, ...]
    actor_target: Params
    critics_target: tuple[Params, ...]
    actor_opt: Any
    critic_opt: Any
    key: jax.Array


def init_mlp(rng: np.random.Generator, sizes: list[int]) -> Params:
    """Layers ``(W, b)`` with ``W`` of shape ``(in, out)``, drawn as PyTorch's ``nn.Linear`` default draws them.

    :param rng: the generator to draw from.
    :param sizes: input width, hidden widths, output width.
    """
    layers = []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
        bound = 1.0 / np.sqrt(fan_in)
        w = rng.uniform(-bound, bound, size=(fan_in, fan_out)).astype(np.float32)
        b = rng.uniform(-bound, bound, size=(fan_out,)).astype(np.float32)
        layers.append((jnp.asarray(w), jnp.asarray(b)))
    return layers


def mlp(params: Params, x: jax.Array, squash: bool = False) -> jax.Array:
    """``Linear -> ReLU -> ... -> Linear`` (``-> Tanh`` when ``squash``), as SB3's ``create_mlp`` builds it.

    :param params: the layers.
    :param x: a batch of inputs.
    :param squash: end with ``tanh`` (the actor).
    """
    for w, b in params[:-1]:
        x = jax.nn.relu(x @ w + b)
    w, b = params[-1]
    x = x @ w + b
    return jnp.tanh(x) if squash else x


def init_state(
    rng: np.random.Generator, obs_dim: int, act_dim: int, hidden: tuple[int, ...], lr: float, algo: AlgorithmSettings
) -> tuple[TrainState, optax.GradientTransformation]:
    """Fresh networks (targets equal to them), Adam's state, and the optimiser.

    :param rng: the initialisation generator.
    :param obs_dim: observation size.
    :param act_dim: action size.
    :param hidden: hidden widths of actor and critics.
    :param lr: Adam's learning rate (actor and critics, as SB3's ``learning_rate``).
    :param algo: DDPG's or TD3's settings.
    """
    actor = init_mlp(rng, [obs_dim, *hidden, act_dim])
    critics = tuple(init_mlp(rng, [obs_dim + act_dim, *hidden, 1]) for _ in range(algo.n_critics))
    opt = optax.adam(lr)  # torch.optim.Adam's defaults: betas (0.9, 0.999), eps 1e-8, no weight decay
    copy = lambda tree: jax.tree.map(jnp.array, tree)  # noqa: E731 - distinct buffers (updates donate them)
    state = TrainState(
        actor, critics, copy(actor), copy(critics), opt.init(actor), opt.init(critics), jax.random.key(0)
    )
    return state, opt


def q_value(critic: Params, obs: jax.Array, act: jax.Array) -> jax.Array:
    """A critic's ``Q(s, a)`` on a batch: the MLP on ``[s, a]`` (SB3's ``ContinuousCritic``)."""
    return mlp(critic, jnp.concatenate([obs, act], axis=1))


def critic_update(
    state: TrainState, rows: jax.Array, opt: optax.GradientTransformation, gamma: float, algo: AlgorithmSettings
) -> TrainState:
    """SB3's critic step: every critic regresses to ``r + gamma (1 - done) min_i Q'_i(s', pi'(s') + eps)``.

    :param state: the networks before the step.
    :param rows: a packed minibatch (``obs, act, rew, next_obs, done``; :func:`~rts_tutorial.victim.replay.pack`).
    :param opt: the optimiser.
    :param gamma: the discount factor.
    :param algo: DDPG's or TD3's settings (TD3's target smoothing noise).
    """
    obs_dim = state.actor[0][0].shape[0]
    act_dim = state.actor[-1][0].shape[1]
    obs, act, rew, next_obs, done = jnp.split(rows, np.cumsum([obs_dim, act_dim, 1, obs_dim]), axis=1)
    key, sub = jax.random.split(state.key)
    next_act = mlp(state.actor_target, next_obs, squash=True)
    if algo.target_noise > 0:
        noise = jnp.clip(algo.target_noise * jax.random.normal(sub, next_act.shape), -algo.noise_clip, algo.noise_clip)
        next_act = jnp.clip(next_act + noise, -1.0, 1.0)
    next_q = jnp.min(
        jnp.concatenate([q_value(c, next_obs, next_act) for c in state.critics_target], 1), 1, keepdims=True
    )
    target = jax.lax.stop_gradient(rew + (1.0 - done) * gamma * next_q)

    def loss(critics: tuple[Params, ...]) -> jax.Array:
        return sum(jnp.mean((q_value(c, obs, act) - target) ** 2) for c in critics)

    updates, critic_opt = opt.update(jax.grad(loss)(state.critics), state.critic_opt, state.critics)
    return state._replace(critics=optax.apply_updates(state.critics, updates), critic_opt=critic_opt, key=key)


def actor_update(state: TrainState, obs: jax.Array, opt: optax.GradientTransformation, tau: float) -> TrainState:
    """SB3's actor step through the (just updated) first critic, then Polyak averaging of every target.

    :param state: the networks after the critic step.
    :param obs: the minibatch's states.
    :param opt: the optimiser.
    :param tau: the Polyak coefficient.
    """

    def loss(actor: Params) -> jax.Array:
        return -jnp.mean(q_value(state.critics[0], obs, mlp(actor, obs, squash=True)))

    updates, actor_opt = opt.update(jax.grad(loss)(state.actor), state.actor_opt, state.actor)
    actor = optax.apply_updates(state.actor, updates)
    polyak = lambda target, online: jax.tree.map(lambda t, o: (1.0 - tau) * t + tau * o, target, online)  # noqa: E731
    return state._replace(
        actor=actor,
        actor_opt=actor_opt,
        actor_target=polyak(state.actor_target, actor),
        critics_target=polyak(state.critics_target, state.critics),
    )


def make_update(
    opt: optax.GradientTransformation, gamma: float, tau: float, algo: AlgorithmSettings
) -> tuple[Any, Any]:
    """The two compiled updates of SB3's ``TD3.train``: ``(critic_only, full)``, each also acting on the next state.

    ``full(state, rows, obs)`` is :func:`critic_update` then :func:`actor_update`; ``critic_only`` is the first
    alone (TD3's updates between two actor steps). ``rows`` is a minibatch as
    :meth:`~rts_tutorial.victim.replay.ArrayReplay.sample` packs it; ``obs`` is the state the agent acts on
    next. Each returns ``(state, action)``: the updated state and the updated actor's action on ``obs`` (SB3
    acts after its update), in one compiled call per step; the state passed in is donated (reused in place).

    :param opt: the optimiser (:func:`init_state`).
    :param gamma: the discount factor.
    :param tau: the Polyak coefficient.
    :param algo: DDPG's or TD3's settings.
    """

    def full(state: TrainState, rows: jax.Array, next_state: jax.Array) -> tuple[TrainState, jax.Array]:
        state = actor_update(critic_update(state, rows, opt, gamma, algo), rows[:, : next_state.shape[-1]], opt, tau)
        return state, mlp(state.actor, next_state, squash=True)

    def critic_only(state: TrainState, rows: jax.Array, next_state: jax.Array) -> tuple[TrainState, jax.Array]:
        state = critic_update(state, rows, opt, gamma, algo)
        return state, mlp(state.actor, next_state, squash=True)

    return jax.jit(critic_only, donate_argnums=0), jax.jit(full, donate_argnums=0)


def policy_from_params(actor: Params, low: np.ndarray, high: np.ndarray) -> Policy:
    """The actor as the course's frozen :class:`~rts_tutorial.policy.Policy` (what checkpoints and victims hold).

    :param actor: the actor's layers.
    :param low: the action box's lower bound.
    :param high: the action box's upper bound.
    """
    ws = [np.asarray(w) for w, _ in actor]
    pol = Policy(ws[0].shape[0], ws[-1].shape[1], [w.shape[1] for w in ws[:-1]], low, high)
    linears = [m for m in pol.mu if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for layer, (w, b) in zip(linears, actor):
            layer.weight.copy_(torch.from_numpy(np.array(w).T))
            layer.bias.copy_(torch.from_numpy(np.array(b)))
    pol.eval()
    for p in pol.parameters():
        p.requires_grad_(False)
    return pol
