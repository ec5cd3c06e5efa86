"""A victim's training run with the JAX trainer: acting, poisoning, the curve, checkpoints, resuming.

:func:`train_jax` is what :func:`rts_tutorial.victim.training.train_victim` calls for ``trainer="jax"``,
once it has checked the run directory and written ``config.json``. Each environment step follows SB3's
``collect_rollouts`` + ``train`` order: act, step, let the attacker inject, write the curve point,
checkpoint or resumable state that is due, store the transition, then one update
(:mod:`rts_tutorial.victim.ddpg_jax`). The learning curve and checkpoints are written by the same
functions as the SB3 trainer's (:mod:`rts_tutorial.victim.callbacks`).

``resume/`` holds ``state.json`` (steps, updates, wall time, the attacker's counters, the random
streams' states), ``networks.npz`` (networks, targets, Adam's moments) and ``buffer.npz``; each file is
written whole under a temporary name first, and ``state.json`` last.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.attack.poisoning import Poisoner
from rts_tutorial.config import VictimConfig
from rts_tutorial.policy import Policy
from rts_tutorial.victim import ddpg_jax
from rts_tutorial.victim.callbacks import WallClock, write_checkpoint, write_curve_point
from rts_tutorial.victim.replay import ArrayReplay

jax, jnp = ddpg_jax.jax, ddpg_jax.jnp  # imported there, after XLA_FLAGS is set

__all__ = ["train_jax", "JaxRun"]

_STREAMS = ("init", "act", "sample")


def _is_key(x: Any) -> bool:
    return isinstance(x, jax.Array) and jnp.issubdtype(x.dtype, jax.dtypes.prng_key)


class JaxRun:
    """One run's state between steps: networks, buffer, random streams, attacker, clock.

    :param config: the run's configuration (``trainer="jax"``).
    :param run_dir: the run directory.
    :param env: the training environment (built by the caller).
    :param poisoner: the attacker (``None`` for the clean control).
    """

    def __init__(self, config: VictimConfig, run_dir: Path, env: Any, poisoner: Poisoner | None) -> None:
        self.config, self.run_dir, self.env, self.poisoner = config, Path(run_dir), env, poisoner
        self.algo = ddpg_jax.ALGORITHM_SETTINGS[config.algorithm]
        self.obs_dim, self.act_dim = int(env.observation_space.shape[0]), int(env.action_space.shape[0])
        self.low = env.action_space.low.astype(np.float64)
        self.high = env.action_space.high.astype(np.float64)
        children = np.random.SeedSequence([config.seed, 0xD0D6]).spawn(len(_STREAMS))
        self.streams = {name: np.random.default_rng(c) for name, c in zip(_STREAMS, children)}
        hidden, lr = config.net_arch, config.learning_rate
        self.state, opt = ddpg_jax.init_state(self.streams["init"], self.obs_dim, self.act_dim, hidden, lr, self.algo)
        self.state = self.state._replace(key=jax.random.key(config.seed))
        self.critic_only, self.full = ddpg_jax.make_update(opt, config.gamma, config.tau, self.algo)
        self.act_fn = jax.jit(lambda actor, obs: ddpg_jax.mlp(actor, obs, squash=True))
        self.buffer = ArrayReplay(config.buffer_size, self.obs_dim, self.act_dim)
        self.step, self.n_updates, self.clock = 0, 0, WallClock(0.0)

    # --- the policy, as the attacker, the curve and checkpoints see it -------------------------------------
    def unscale(self, scaled: np.ndarray) -> np.ndarray:
        """SB3's ``unscale_action``: from ``[-1, 1]`` to the action box."""
        return self.low + 0.5 * (scaled + 1.0) * (self.high - self.low)

    def policy(self) -> Policy:
        """The actor now, as a frozen course :class:`~rts_tutorial.policy.Policy`."""
        return ddpg_jax.policy_from_params(self.state.actor, self.low, self.high)

    def act_clean(self, states: np.ndarray) -> np.ndarray:
        """The deterministic actor on a batch of states, in the action box (what an untargeted attacker reads)."""
        return self.unscale(np.asarray(self.act_fn(self.state.actor, jnp.asarray(states, jnp.float32)), np.float64))

    # --- resuming -----------------------------------------------------------------------------------------
    def save(self) -> None:
        """Everything a resumed run needs, to ``resume/`` (each file replaced whole, ``state.json`` last)."""
        d = self.run_dir / "resume"
        d.mkdir(parents=True, exist_ok=True)
        leaves = jax.tree.leaves(jax.tree.map(lambda x: jax.random.key_data(x) if _is_key(x) else x, self.state))
        np.savez(d / "networks.tmp.npz", *[np.asarray(x) for x in leaves])
        self.buffer.save(d / "buffer.tmp.npz")
        record = {"num_timesteps": self.step, "n_updates": self.n_updates, "wall_s": self.clock.total()}
        record["poison"] = self.poisoner.state() if self.poisoner else None
        record["streams"] = {name: g.bit_generator.state for name, g in self.streams.items()}
        (d / "state.tmp.json").write_text(json.dumps(record))
        for name in ("networks.npz", "buffer.npz", "state.json"):
            (d / name.replace(".", ".tmp.", 1)).replace(d / name)

    def load(self) -> None:
        """Read what :meth:`save` wrote, and continue from there."""
        d = self.run_dir / "resume"
        template = jax.tree.leaves(self.state)
        with np.load(d / "networks.npz") as f:
            saved = [f[f"arr_{i}"] for i in range(len(f.files))]
        leaves = [
            jax.random.wrap_key_data(jnp.asarray(x)) if _is_key(t) else jnp.asarray(x) for x, t in zip(saved, template)
        ]
        self.state = jax.tree.unflatten(jax.tree.structure(self.state), leaves)
        self.buffer.load(d / "buffer.npz")
        record = json.loads((d / "state.json").read_text())
        self.step, self.n_updates = int(record["num_timesteps"]), int(record["n_updates"])
        self.clock = WallClock(float(record["wall_s"]))
        for name, generator in self.streams.items():
            generator.bit_generator.state = record["streams"][name]
        if self.poisoner is not None and record["poison"] is not None:
            self.poisoner.load_state(record["poison"])
        self.forget_after(self.step)

    def forget_after(self, step: int) -> None:
        """Drop the curve points and checkpoints written after ``step`` (by a session that stopped before its
        next resumable save): the resumed run writes its own."""
        for ckpt in (self.run_dir / "checkpoints").glob("step_*"):
            if int(ckpt.stem.split("_")[1]) > step:
                ckpt.unlink()
        curve = self.run_dir / "curve.csv"
        if curve.exists():
            lines = curve.read_text().splitlines(keepends=True)
            kept = [lines[0]] + [ln for ln in lines[1:] if int(float(ln.split(",")[0])) <= step]
            curve.write_text("".join(kept))

    # --- one environment step -----------------------------------------------------------------------------
    def hooks(self) -> None:
        """The attacker's injection, then the curve point, checkpoint and resumable state due at this step."""
        c, step = self.config, self.step
        if self.poisoner is not None:
            self.poisoner.inject_due(step, self.buffer, self.act_clean, (self.low, self.high))
        if step % c.curve_every == 0:
            write_curve_point(c, self.run_dir, self.policy(), step, self.poisoner, self.clock)
        if step % c.checkpoint_every == 0:
            write_checkpoint(c, self.run_dir, self.policy(), step, self.poisoner, self.clock)
        if step % c.resume_every == 0 and step < c.total_steps:
            self.save()

    def train(self, wall_limit_s: float | None, progress: Any) -> None:
        """Step until ``total_steps`` (or the session's wall-clock limit, saving resumably).

        :param wall_limit_s: this session's budget in seconds (``None``: none).
        :param progress: a tqdm bar, advanced every 1,000 steps.
        """
        c = self.config
        reset_seed = c.seed if self.step == 0 else int(np.random.SeedSequence([c.seed, self.step]).generate_state(1)[0])
        obs, _ = self.env.reset(seed=reset_seed)
        action = None  # the actor's action on ``obs``, computed by the last update
        while self.step < c.total_steps:
            if wall_limit_s is not None and self.clock.this_session() > wall_limit_s:
                self.save()
                print(f"[victim seed={c.seed}] wall-clock limit reached at step {self.step}; resumable state saved")
                return
            if self.step < c.learning_starts:
                scaled = self.streams["act"].uniform(-1.0, 1.0, self.act_dim)
            elif action is None:  # no update yet (the first step after the warm-up, or after resuming)
                scaled = np.asarray(self.act_fn(self.state.actor, jnp.asarray(obs, jnp.float32)), np.float64)
            else:
                scaled = np.asarray(action, np.float64)
            scaled = np.clip(scaled + self.streams["act"].normal(0.0, c.action_noise, self.act_dim), -1.0, 1.0)
            next_obs, reward, terminated, truncated, _ = self.env.step(self.unscale(scaled))
            self.step += 1
            self.hooks()
            self.buffer.add(obs, next_obs, scaled, float(reward), bool(terminated))
            obs = self.env.reset()[0] if terminated or truncated else next_obs
            action = self.update(obs) if self.step > c.learning_starts else None
            if self.step % 1000 == 0:
                progress.update(1000)

    def update(self, next_state: np.ndarray) -> Any:
        """One gradient step on a fresh minibatch; returns the updated actor's action on ``next_state``."""
        self.n_updates += 1
        rows = self.buffer.sample(self.streams["sample"], self.config.batch_size)  # numpy: jit transfers it fastest
        step = self.full if self.n_updates % self.algo.policy_delay == 0 else self.critic_only
        self.state, action = step(self.state, rows, next_state.astype(np.float32))
        return action


def train_jax(
    config: VictimConfig,
    run_dir: Path,
    env: Any,
    poisoner: Poisoner | None,
    resuming: bool,
    wall_limit_s: float | None = None,
) -> tuple[int, WallClock]:
    """Train (or resume) ``config``'s victim in ``run_dir`` on ``env``; return the steps reached and the clock.

    :param config: the run's configuration (``trainer="jax"``).
    :param run_dir: the run directory.
    :param env: the training environment (built and seeded by the caller).
    :param poisoner: the attacker (``None`` for the clean control).
    :param resuming: whether ``run_dir`` holds this run already.
    :param wall_limit_s: stop, resumably, after this many seconds of this session.
    """
    from tqdm.auto import tqdm

    run = JaxRun(config, run_dir, env, poisoner)
    if resuming and (Path(run_dir) / "resume" / "state.json").exists():
        run.load()
        print(f"[victim seed={config.seed}] resuming at step {run.step}", flush=True)
    desc = f"victim seed={config.seed}"
    with tqdm(total=config.total_steps, initial=run.step, desc=desc, unit="step", mininterval=5) as bar:
        run.train(wall_limit_s, bar)
    return run.step, run.clock
