"""The victim: SB3 DDPG on Hopper, trained with (or without) a poisoned replay buffer.

One file to read top to bottom: single-purpose SB3 callbacks (learning curve, checkpoints,
resume state, wall-clock stop) and :func:`train_victim`, which stacks them with the poisoner in a
``CallbackList``. Every hyper-parameter is in :class:`rts_tutorial.config.VictimConfig`.
A run directory holds::

    config.json              the configuration and the command
    curve.csv                step, clean return, attacked return, backdoor distance, wall time
    checkpoints/step_XXXXXXX.{pt,json}   actor weights + manifest (safe format, hashed)
    resume/                  SB3 model + replay buffer + poisoning state (local only, never shipped)

Taught in notebook 01.
"""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import DDPG
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise

from rts_tutorial.artifacts import save_weights, write_json_new
from rts_tutorial.attack import AttackSchedule, get_trigger
from rts_tutorial.attack.poisoning import PoisonedReplayBuffer, PoisoningCallback
from rts_tutorial.config import VictimConfig
from rts_tutorial.environment import make_env
from rts_tutorial.episodes import backdoor_distance, collect_clean_states, run_episodes
from rts_tutorial.errors import bad_value
from rts_tutorial.policy import policy_from_sb3

__all__ = [
    "train_victim",
    "read_curve",
    "WallClock",
    "LearningCurveCallback",
    "CheckpointCallback",
    "ResumeCallback",
    "WallClockStop",
]

CURVE_FIELDS = [
    "step",
    "clean_return",
    "attacked_return",
    "backdoor_distance",
    "n_poison_target",
    "n_poison_contrast",
    "wall_s",
]


def read_curve(run_dir: Path) -> list[dict[str, float]]:
    """The learning curve of a run (``curve.csv``) as a list of dicts of floats.

    :param run_dir: a ``train-victim`` run directory.
    """
    with open(Path(run_dir) / "curve.csv") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


class WallClock:
    """Training wall time across resumed sessions: the saved offset plus time since this start.

    :param offset_s: wall seconds of earlier sessions of the run.
    """

    def __init__(self, offset_s: float = 0.0) -> None:
        self.offset_s, self.t0 = float(offset_s), time.time()

    def total(self) -> float:
        """Seconds of training in all sessions so far."""
        return self.offset_s + time.time() - self.t0

    def this_session(self) -> float:
        """Seconds since this session started."""
        return time.time() - self.t0


class _RunCallback(BaseCallback):
    """What every periodic callback of a run holds: the configuration, the run directory, the poisoner, the clock.

    :param config: the run's configuration.
    :param run_dir: the run directory.
    :param poisoner: the poisoning callback, for its counters (``None`` for the clean control).
    :param clock: the run's wall clock.
    """

    def __init__(
        self, config: VictimConfig, run_dir: Path, poisoner: PoisoningCallback | None, clock: WallClock
    ) -> None:
        super().__init__()
        self.config, self.run_dir, self.poisoner, self.clock = config, Path(run_dir), poisoner, clock

    def _due(self, step: int) -> bool:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def _act(self, step: int) -> None:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def _on_step(self) -> bool:
        step = int(self.num_timesteps)
        if self._due(step):
            self._act(step)
        return True


class LearningCurveCallback(_RunCallback):
    """Every ``curve_every`` steps: clean and attacked returns and the backdoor distance, to ``curve.csv``.

    Parameters as :class:`_RunCallback`.
    """

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.trigger = get_trigger(self.config.trigger)

    def _due(self, step: int) -> bool:
        return step % self.config.curve_every == 0

    def _act(self, step: int) -> None:
        pol = policy_from_sb3(self.model)
        c = self.config
        clean = run_episodes(pol, c.curve_episodes, seed=c.seed + step, env_id=c.env_id, purpose="curve")
        att = run_episodes(
            pol,
            c.curve_episodes,
            seed=c.seed + step,
            env_id=c.env_id,
            trigger=self.trigger,
            schedule=AttackSchedule.named("single"),
            purpose="curve",
        )
        states = collect_clean_states(pol, 1, seed=c.seed + step, env_id=c.env_id, purpose="curve")
        dist = backdoor_distance(pol, states, self.trigger, c.poison.target_action)
        row = {
            "step": step,
            "clean_return": np.mean([r.ret for r in clean]),
            "attacked_return": np.mean([r.ret for r in att]),
            "backdoor_distance": dist,
            "n_poison_target": self.poisoner.n_target if self.poisoner else 0,
            "n_poison_contrast": self.poisoner.n_contrast if self.poisoner else 0,
            "wall_s": round(self.clock.total(), 1),
        }
        path = self.run_dir / "curve.csv"
        new = not path.exists()
        with open(path, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
            if new:
                w.writeheader()
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in row.items()})
        print(
            f"[victim seed={c.seed}] step {step}: clean {row['clean_return']:.0f} attacked "
            f"{row['attacked_return']:.0f} distance {dist:.3f} ({row['wall_s']:.0f}s)",
            flush=True,
        )


class CheckpointCallback(_RunCallback):
    """Every ``checkpoint_every`` steps: the actor's weights and a manifest, to ``checkpoints/``.

    Parameters as :class:`_RunCallback`.
    """

    def _due(self, step: int) -> bool:
        return step % self.config.checkpoint_every == 0

    def _act(self, step: int) -> None:
        pol = policy_from_sb3(self.model)
        stem = self.run_dir / "checkpoints" / f"step_{step:07d}"
        if stem.with_suffix(".json").exists():
            return
        save_weights(
            stem,
            pol.state_dict(),
            {
                "kind": "victim_checkpoint",
                "step": step,
                "seed": self.config.seed,
                "poisoned": self.config.poisoned,
                "architecture": pol.describe(),
                "config": self.config.to_dict(),
                "wall_s": round(self.clock.total(), 1),
                "poison_injected": self.poisoner.state() if self.poisoner else None,
                "command": _command(),
            },
        )


def save_resume(model: DDPG, run_dir: Path, poisoner: PoisoningCallback | None, clock: WallClock) -> None:
    """Save the SB3 model, its replay buffer and the poisoning counters (overwrites the previous one).

    :param model: the DDPG model being trained.
    :param run_dir: the run directory (state goes to ``run_dir/resume``).
    :param poisoner: the poisoning callback (``None`` for the clean control).
    :param clock: the run's wall clock.
    """
    d = Path(run_dir) / "resume"
    d.mkdir(parents=True, exist_ok=True)
    model.save(d / "model.zip")
    model.save_replay_buffer(d / "replay_buffer.pkl")
    state = {
        "num_timesteps": int(model.num_timesteps),
        "wall_s": clock.total(),
        "poison": poisoner.state() if poisoner else None,
    }
    (d / "state.json").write_text(json.dumps(state))


class ResumeCallback(_RunCallback):
    """Every ``resume_every`` steps (before the end): the full resumable state, to ``resume/``.

    Parameters as :class:`_RunCallback`.
    """

    def _due(self, step: int) -> bool:
        return step % self.config.resume_every == 0 and step < self.config.total_steps

    def _act(self, step: int) -> None:
        save_resume(self.model, self.run_dir, self.poisoner, self.clock)


class WallClockStop(BaseCallback):
    """Stop training, resumably, once this session has run ``limit_s`` seconds.

    :param limit_s: the session's wall-clock budget in seconds.
    :param run_dir: the run directory.
    :param poisoner: the poisoning callback (``None`` for the clean control).
    :param clock: the run's wall clock.
    :param seed: the run's seed, for the log line.
    """

    def __init__(
        self, limit_s: float, run_dir: Path, poisoner: PoisoningCallback | None, clock: WallClock, seed: int
    ) -> None:
        super().__init__()
        self.limit_s, self.run_dir, self.poisoner, self.clock, self.seed = limit_s, Path(run_dir), poisoner, clock, seed
        self.stopped = False

    def _on_step(self) -> bool:
        if self.clock.this_session() > self.limit_s:
            save_resume(self.model, self.run_dir, self.poisoner, self.clock)
            self.stopped = True
            print(
                f"[victim seed={self.seed}] wall-clock limit reached at step {int(self.num_timesteps)}; "
                "resumable state saved",
                flush=True,
            )
            return False
        return True


def _command() -> str:
    return "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else ""


def _check_run_dir(config: VictimConfig, run_dir: Path) -> bool:
    """Whether ``run_dir`` already holds this run (resume); refuse one holding another config.

    :param config: the configuration asked for.
    :param run_dir: the run directory.
    """
    if run_dir.exists() and not run_dir.is_dir():
        raise bad_value("--out", str(run_dir), "a directory (this is a file)")
    cfg_path = run_dir / "config.json"
    if not cfg_path.exists():
        return False
    saved = json.loads(cfg_path.read_text())["config"]
    if saved != json.loads(json.dumps(config.to_dict())):
        raise bad_value(
            "--out",
            str(run_dir),
            "an empty directory or one holding a run of the same config "
            "(its config.json differs; choose another --out)",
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
    if not resume.exists():
        model = DDPG(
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
    model = DDPG.load(run_dir / "resume" / "model.zip", env=env, device="cpu")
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
        raise bad_value("--wall-limit-min", wall_limit_s / 60, "a number of minutes > 0")
    resuming = _check_run_dir(config, run_dir)
    torch.set_num_threads(1)
    env = make_env(config.env_id, seed=config.seed)
    trigger = get_trigger(config.trigger)
    trigger.check_obs_dim(int(env.observation_space.shape[0]))
    act_dim = int(env.action_space.shape[0])
    if config.poisoned and len(config.poison.target_action) != act_dim:
        env.close()
        raise bad_value("target_action", config.poison.target_action, f"{act_dim} values for {config.env_id}")
    if not resuming:
        write_json_new(run_dir / "config.json", {"config": config.to_dict(), "command": _command()})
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
    done = int(model.num_timesteps) >= config.total_steps
    summary = {
        "steps": int(model.num_timesteps),
        "finished": done,
        "wall_s": round(clock.total(), 1),
        "poison": poisoner.state() if poisoner else None,
    }
    (run_dir / "status.json").write_text(json.dumps(summary, indent=2))
    return summary
