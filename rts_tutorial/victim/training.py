"""The victim: DDPG (or TD3) on Hopper, trained with (or without) a poisoned replay buffer.

One function to read top to bottom, :func:`train_victim`. With ``trainer="sb3"`` it stacks the
poisoner and the single-purpose callbacks of :mod:`rts_tutorial.victim.callbacks` in a
``CallbackList`` around SB3's ``learn``; with ``trainer="jax"`` the same update runs in plain JAX
(:mod:`rts_tutorial.victim.ddpg_jax`), writing the same curve and checkpoints.
Every hyper-parameter is in :class:`rts_tutorial.config.VictimConfig`.
A run directory holds::

    config.json              the configuration and the command
    curve.csv                step, clean return, attacked return, backdoor distance, wall time
    checkpoints/step_XXXXXXX.{pt,json}   actor weights + manifest (safe format, hashed)
    resume/                  SB3 model + replay buffer + poisoning state (local only, never shipped)

Taught in notebook 01.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import DDPG, TD3
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise

from rts_tutorial.artifacts import write_json_new
from rts_tutorial.attack import get_trigger
from rts_tutorial.attack.poisoning import PoisonedReplayBuffer, Poisoner
from rts_tutorial.config import VictimConfig
from rts_tutorial.environment import make_env
from rts_tutorial.errors import bad_value
from rts_tutorial.victim.callbacks import (
    CheckpointCallback,
    LearningCurveCallback,
    PoisoningCallback,
    ResumeCallback,
    WallClock,
    WallClockStop,
    command_line,
    read_curve,
)

__all__ = ["train_victim", "read_curve"]


def _check_run_dir(config: VictimConfig, run_dir: Path) -> bool:
    """Whether ``run_dir`` already holds this run (resume); refuse one holding another config.

    :param config: the configuration asked for.
    :param run_dir: the run directory.
    """
    if run_dir.exists() and not run_dir.is_dir():
        raise bad_value("run_dir", str(run_dir), "a directory (this is a file)")
    cfg_path = run_dir / "config.json"
    if not cfg_path.exists():
        return False
    saved = json.loads(cfg_path.read_text())["config"]
    # read back through the dataclass, so that a run saved before a field existed compares with its default
    if VictimConfig(**saved).to_dict() != config.to_dict():
        raise bad_value(
            "run_dir",
            str(run_dir),
            "an empty directory or one holding a run of the same config "
            "(its config.json differs; choose another `run_dir`)",
        )
    return True


def _build_model(
    config: VictimConfig, env: Any, run_dir: Path, poisoner: PoisoningCallback | None
) -> tuple[DDPG, float]:
    """A fresh DDPG model, or the one saved in ``run_dir/resume``; returns it and the earlier wall time.

    :param config: the run's configuration.
    :param env: the training environment.
    :param run_dir: the run directory.
    :param poisoner: the poisoning callback, whose counters are restored on resume.
    """
    act_dim = int(env.action_space.shape[0])
    noise = NormalActionNoise(np.zeros(act_dim), config.action_noise * np.ones(act_dim))
    resume = run_dir / "resume" / "state.json"
    algorithm = TD3 if config.algorithm == "td3" else DDPG  # TD3 with SB3's defaults (2 critics, delay 2)
    if not resume.exists():
        model = algorithm(
            "MlpPolicy",
            env,
            learning_rate=config.learning_rate,
            buffer_size=config.buffer_size,
            learning_starts=config.learning_starts,
            batch_size=config.batch_size,
            tau=config.tau,
            gamma=config.gamma,
            train_freq=1,
            gradient_steps=1,
            action_noise=noise,
            replay_buffer_class=PoisonedReplayBuffer,
            policy_kwargs={"net_arch": list(config.net_arch)},
            seed=config.seed,
            device="cpu",
            verbose=0,
        )
        return model, 0.0
    state = json.loads(resume.read_text())
    model = algorithm.load(run_dir / "resume" / "model.zip", env=env, device="cpu")
    model.load_replay_buffer(run_dir / "resume" / "replay_buffer.pkl")
    model.action_noise = noise
    if poisoner is not None and state["poison"] is not None:
        poisoner.load_state(state["poison"])
    print(f"[victim seed={config.seed}] resuming at step {model.num_timesteps}", flush=True)
    return model, float(state["wall_s"])


def train_victim(config: VictimConfig, run_dir: Path, wall_limit_s: float | None = None) -> dict[str, Any]:
    """Train (or resume) a victim in ``run_dir``; return a summary of what happened.

    Resuming: if ``run_dir/resume/state.json`` exists, the model, replay buffer (with its poison
    flags) and poisoning counters are restored and training continues to ``config.total_steps``.
    The configuration of the existing run must match ``config`` exactly. ``config.json`` is written
    only after every check has passed, so a refused run leaves nothing behind.

    :param config: every hyper-parameter of the run.
    :param run_dir: the run directory (created; resumed if it holds this run).
    :param wall_limit_s: stop, resumably, after this many seconds of this session (``None``: no limit).
    """
    run_dir = Path(run_dir)
    if wall_limit_s is not None and not wall_limit_s > 0:
        raise bad_value("wall_limit_s", wall_limit_s, "a number of seconds > 0")
    resuming = _check_run_dir(config, run_dir)
    torch.set_num_threads(1)
    env = make_env(config.env_id, seed=config.seed)
    trigger = get_trigger(config.trigger)
    trigger.check_obs_dim(int(env.observation_space.shape[0]))
    act_dim = int(env.action_space.shape[0])
    if config.poisoned and len(config.poison.target_action) != act_dim:
        env.close()
        raise bad_value(
            "env_id",
            config.env_id,
            f"a task with {len(config.poison.target_action)} action dims "
            f"(the backdoor's target action {list(config.poison.target_action)}); it has {act_dim}",
        )
    if not resuming:
        write_json_new(run_dir / "config.json", {"config": config.to_dict(), "command": command_line()})
    if config.trainer == "jax":
        from rts_tutorial.victim.jax_run import train_jax

        attacker = Poisoner(trigger, config.poison, config.seed) if config.poisoned else None
        steps, clock = train_jax(config, run_dir, env, attacker, resuming, wall_limit_s)
        env.close()
        return _finish(config, run_dir, steps, clock, attacker)
    poisoner = PoisoningCallback(trigger, config.poison, config.seed) if config.poisoned else None
    model, wall_offset = _build_model(config, env, run_dir, poisoner)
    clock = WallClock(wall_offset)
    callbacks: list[BaseCallback] = [] if poisoner is None else [poisoner]
    callbacks += [
        LearningCurveCallback(config, run_dir, poisoner, clock),
        CheckpointCallback(config, run_dir, poisoner, clock),
        ResumeCallback(config, run_dir, poisoner, clock),
    ]
    if wall_limit_s is not None:
        callbacks.append(WallClockStop(wall_limit_s, run_dir, poisoner, clock, config.seed))
    remaining = config.total_steps - int(model.num_timesteps)
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList(callbacks), reset_num_timesteps=False)
    env.close()
    return _finish(config, run_dir, int(model.num_timesteps), clock, poisoner)


def _finish(config: VictimConfig, run_dir: Path, steps: int, clock: WallClock, poisoner: Poisoner | None) -> dict:
    """The run's summary, also written to ``status.json``.

    :param config: the run's configuration.
    :param run_dir: the run directory.
    :param steps: environment steps reached.
    :param clock: the run's wall clock.
    :param poisoner: the attacker (``None`` for the clean control).
    """
    summary = {
        "steps": steps,
        "finished": steps >= config.total_steps,
        "wall_s": round(clock.total(), 1),
        "poison": poisoner.state() if poisoner else None,
    }
    (run_dir / "status.json").write_text(json.dumps(summary, indent=2))
    return summary
