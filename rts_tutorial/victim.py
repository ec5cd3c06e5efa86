"""The victim: SB3 DDPG on Hopper, trained with (or without) a poisoned replay buffer.

One file to read top to bottom: :class:`VictimConfig` (every hyper-parameter, with why),
:class:`CurveCallback` (learning curve, checkpoints, resume state), :func:`train_victim`.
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
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import DDPG
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise

from rts_tutorial.artifacts import save_weights, write_json_new
from rts_tutorial.environment import DEFAULT_ENV_ID, make_env
from rts_tutorial.errors import bad_value
from rts_tutorial.evaluation import backdoor_distance, collect_clean_states, run_episodes
from rts_tutorial.poisoning import PoisonConfig, PoisoningCallback
from rts_tutorial.policy import Policy, policy_from_sb3
from rts_tutorial.triggers import AttackSchedule, get_trigger

__all__ = ["VictimConfig", "train_victim", "CurveCallback", "read_curve"]

CURVE_FIELDS = ["step", "clean_return", "attacked_return", "backdoor_distance", "n_poison_target", "n_poison_contrast", "wall_s"]


@dataclass
class VictimConfig:
    """Hyper-parameters of victim training.

    Deviations from the paper's code (actor 400-300, actor lr 1e-4, critic lr 1e-3 with weight
    decay, tau 0.001) are for training time on 2 CPU cores and follow the measured probe in
    PROTOCOL.md, which reached 3,000 clean return at 400K steps with these settings.
    """

    env_id: str = DEFAULT_ENV_ID
    """Gymnasium id of the task."""
    total_steps: int = 800_000
    """Environment steps to train for (the paper evaluated 500K and 800K)."""
    seed: int = 0
    """Seeds SB3, the environment, the action noise and the poison sampler."""
    net_arch: tuple[int, ...] = (256, 256)
    """Hidden widths of actor and critic (paper: 400-300; 256-256 trains ~1.6x faster here)."""
    learning_rate: float = 1e-3
    """Adam learning rate of actor and critic (SB3 default; paper: 1e-4 actor / 1e-3 critic)."""
    batch_size: int = 256
    """Minibatch size (paper: 256)."""
    tau: float = 0.005
    """Polyak coefficient of the target networks (SB3 default; paper: 0.001)."""
    gamma: float = 0.99
    """Discount factor (paper: 0.99)."""
    action_noise: float = 0.1
    """Std of Gaussian exploration noise (paper: 0.1)."""
    learning_starts: int = 10_000
    """Random-action steps before updates start."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity (paper: 1M)."""
    poisoned: bool = True
    """False trains the clean control with the same recipe."""
    trigger: str = "paper"
    """Trigger preset used for poisoning and for the curve's attacked episodes."""
    poison: PoisonConfig = field(default_factory=PoisonConfig)
    """Injection schedule (ignored when ``poisoned`` is False)."""
    checkpoint_every: int = 25_000
    """Steps between saved actor checkpoints."""
    curve_every: int = 5_000
    """Steps between learning-curve points."""
    curve_episodes: int = 3
    """Clean and attacked episodes per learning-curve point (noisy by design: cheap)."""
    resume_every: int = 50_000
    """Steps between saves of the full resumable state."""

    def __post_init__(self) -> None:
        if isinstance(self.poison, dict):
            self.poison = PoisonConfig(**self.poison)
        self.net_arch = tuple(int(h) for h in self.net_arch)
        for name in ("total_steps", "checkpoint_every", "curve_every", "resume_every", "batch_size"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v <= 0:
                raise bad_value(name, v, "an integer > 0")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["net_arch"] = list(self.net_arch)
        return d


def read_curve(run_dir: Path) -> list[dict[str, float]]:
    """The learning curve of a run (``curve.csv``) as a list of dicts of floats."""
    with open(Path(run_dir) / "curve.csv") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


class CurveCallback(BaseCallback):
    """Learning curve, actor checkpoints, resumable state and a wall-clock stop, as training goes."""

    def __init__(self, config: VictimConfig, run_dir: Path, poisoner: PoisoningCallback | None,
                 wall_limit_s: float | None, t0_wall: float) -> None:
        super().__init__()
        self.config, self.run_dir, self.poisoner = config, Path(run_dir), poisoner
        self.wall_limit_s, self.t0 = wall_limit_s, time.time()
        self.wall_offset = t0_wall
        self.trigger = get_trigger(config.trigger)
        self.stopped_by_wall = False

    def wall(self) -> float:
        return self.wall_offset + time.time() - self.t0

    def _curve_point(self, step: int) -> None:
        pol = policy_from_sb3(self.model)
        c = self.config
        sched = AttackSchedule(period=20, burst=1)
        clean = run_episodes(pol, c.curve_episodes, seed=c.seed + step, env_id=c.env_id, purpose="curve")
        att = run_episodes(pol, c.curve_episodes, seed=c.seed + step, env_id=c.env_id, trigger=self.trigger,
                           schedule=sched, purpose="curve")
        states = collect_clean_states(pol, 1, seed=c.seed + step, env_id=c.env_id, purpose="curve")
        dist = backdoor_distance(pol, states, self.trigger, c.poison.target_action)
        row = {"step": step, "clean_return": np.mean([r.ret for r in clean]),
               "attacked_return": np.mean([r.ret for r in att]), "backdoor_distance": dist,
               "n_poison_target": self.poisoner.n_target if self.poisoner else 0,
               "n_poison_contrast": self.poisoner.n_contrast if self.poisoner else 0,
               "wall_s": round(self.wall(), 1)}
        path = self.run_dir / "curve.csv"
        new = not path.exists()
        with open(path, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
            if new:
                w.writeheader()
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in row.items()})
        print(f"[victim seed={c.seed}] step {step}: clean {row['clean_return']:.0f} attacked "
              f"{row['attacked_return']:.0f} distance {dist:.3f} ({row['wall_s']:.0f}s)", flush=True)

    def _checkpoint(self, step: int) -> None:
        pol = policy_from_sb3(self.model)
        stem = self.run_dir / "checkpoints" / f"step_{step:07d}"
        if stem.with_suffix(".json").exists():
            return
        save_weights(stem, pol.state_dict(), {
            "kind": "victim_checkpoint", "step": step, "seed": self.config.seed,
            "poisoned": self.config.poisoned, "architecture": pol.describe(),
            "config": self.config.to_dict(), "wall_s": round(self.wall(), 1),
            "poison_injected": self.poisoner.state() if self.poisoner else None,
            "command": _command(),
        })

    def save_resume(self) -> None:
        """Save the SB3 model, its replay buffer and the poisoning counters (overwrites the previous one)."""
        d = self.run_dir / "resume"
        d.mkdir(parents=True, exist_ok=True)
        self.model.save(d / "model.zip")
        self.model.save_replay_buffer(d / "replay_buffer.pkl")
        state = {"num_timesteps": int(self.model.num_timesteps), "wall_s": self.wall(),
                 "poison": self.poisoner.state() if self.poisoner else None}
        (d / "state.json").write_text(json.dumps(state))

    def _on_step(self) -> bool:
        step = int(self.num_timesteps)
        c = self.config
        if step % c.curve_every == 0:
            self._curve_point(step)
        if step % c.checkpoint_every == 0:
            self._checkpoint(step)
        if step % c.resume_every == 0 and step < c.total_steps:
            self.save_resume()
        if self.wall_limit_s is not None and self.wall() - self.wall_offset > self.wall_limit_s:
            self.save_resume()
            self.stopped_by_wall = True
            print(f"[victim seed={c.seed}] wall-clock limit reached at step {step}; resumable state saved", flush=True)
            return False
        return True


def _command() -> str:
    return "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else ""


def train_victim(config: VictimConfig, run_dir: Path, wall_limit_s: float | None = None) -> dict[str, Any]:
    """Train (or resume) a victim in ``run_dir``; return a summary of what happened.

    Resuming: if ``run_dir/resume/state.json`` exists, the model, replay buffer (with its poison
    mask) and poisoning counters are restored and training continues to ``config.total_steps``.
    The configuration of the existing run must match ``config`` exactly.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    cfg_path = run_dir / "config.json"
    if cfg_path.exists():
        saved = json.loads(cfg_path.read_text())["config"]
        if saved != json.loads(json.dumps(config.to_dict())):
            raise bad_value("run_dir", str(run_dir), "an empty directory or one holding a run of the same config "
                            "(its config.json differs; choose another --out)")
    else:
        write_json_new(cfg_path, {"config": config.to_dict(), "command": _command()})

    env = make_env(config.env_id, seed=config.seed)
    trigger = get_trigger(config.trigger)
    trigger.check_obs_dim(int(env.observation_space.shape[0]))
    act_dim = int(env.action_space.shape[0])
    if config.poisoned and len(config.poison.target_action) != act_dim:
        raise bad_value("target_action", config.poison.target_action, f"{act_dim} values for {config.env_id}")
    noise = NormalActionNoise(np.zeros(act_dim), config.action_noise * np.ones(act_dim))
    resume = run_dir / "resume" / "state.json"
    wall_offset = 0.0
    poisoner = PoisoningCallback(trigger, config.poison, config.seed) if config.poisoned else None
    if resume.exists():
        state = json.loads(resume.read_text())
        model = DDPG.load(run_dir / "resume" / "model.zip", env=env, device="cpu")
        model.load_replay_buffer(run_dir / "resume" / "replay_buffer.pkl")
        model.action_noise = noise
        wall_offset = float(state["wall_s"])
        if poisoner is not None and state["poison"] is not None:
            poisoner.load_state(state["poison"])
        print(f"[victim seed={config.seed}] resuming at step {model.num_timesteps}", flush=True)
    else:
        model = DDPG(
            "MlpPolicy", env, learning_rate=config.learning_rate, buffer_size=config.buffer_size,
            learning_starts=config.learning_starts, batch_size=config.batch_size, tau=config.tau,
            gamma=config.gamma, train_freq=1, gradient_steps=1, action_noise=noise,
            policy_kwargs={"net_arch": list(config.net_arch)}, seed=config.seed, device="cpu", verbose=0,
        )
    curve = CurveCallback(config, run_dir, poisoner, wall_limit_s, wall_offset)
    callbacks = [poisoner, curve] if poisoner is not None else [curve]
    remaining = config.total_steps - int(model.num_timesteps)
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList(callbacks), reset_num_timesteps=False)
    env.close()
    done = int(model.num_timesteps) >= config.total_steps
    summary = {"steps": int(model.num_timesteps), "finished": done, "wall_s": round(curve.wall(), 1),
               "poison": poisoner.state() if poisoner else None}
    (run_dir / "status.json").write_text(json.dumps(summary, indent=2))
    return summary
