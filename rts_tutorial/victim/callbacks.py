"""The SB3 callbacks of victim training, one job each: the attacker's injections, the learning curve, actor
checkpoints, the resumable state, and a wall-clock stop. :func:`rts_tutorial.victim.training.train_victim` stacks them
in a ``CallbackList``; the curve and checkpoints are written by functions the JAX trainer shares.
"""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import DDPG
from stable_baselines3.common.callbacks import BaseCallback

from rts_tutorial.artifacts import save_weights
from rts_tutorial.attack import AttackSchedule, get_trigger
from rts_tutorial.attack.poisoning import Poisoner
from rts_tutorial.attack.triggers import Trigger
from rts_tutorial.config import PoisonConfig, VictimConfig
from rts_tutorial.episodes import backdoor_distance, collect_clean_states, run_episodes
from rts_tutorial.policy import Policy, policy_from_sb3

__all__ = ["CURVE_FIELDS", "read_curve", "WallClock", "LearningCurveCallback", "CheckpointCallback", "save_resume"]
__all__ += ["ResumeCallback", "WallClockStop", "command_line", "write_curve_point", "write_checkpoint"]
__all__ += ["PoisoningCallback"]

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


def write_curve_point(
    config: VictimConfig, run_dir: Path, pol: Policy, step: int, poisoner: Poisoner | None, clock: WallClock
) -> dict[str, Any]:
    """One learning-curve point: clean and attacked returns and the backdoor distance, appended to ``curve.csv``.

    Shared by both trainers (the SB3 callback and :mod:`rts_tutorial.victim.ddpg_jax`).

    :param config: the run's configuration.
    :param run_dir: the run directory.
    :param pol: the policy at this step.
    :param step: the environment step.
    :param poisoner: the attacker, for its counters (``None`` for the clean control).
    :param clock: the run's wall clock.
    """
    c = config
    trigger = get_trigger(c.trigger)
    clean = run_episodes(pol, c.curve_episodes, seed=c.seed + step, env_id=c.env_id, purpose="curve")
    att = run_episodes(
        pol,
        c.curve_episodes,
        seed=c.seed + step,
        env_id=c.env_id,
        trigger=trigger,
        schedule=AttackSchedule.named("single"),
        purpose="curve",
    )
    states = collect_clean_states(pol, 1, seed=c.seed + step, env_id=c.env_id, purpose="curve")
    dist = backdoor_distance(pol, states, trigger, c.poison.target_action, c.poison.goal)
    row = {
        "step": step,
        "clean_return": np.mean([r.ret for r in clean]),
        "attacked_return": np.mean([r.ret for r in att]),
        "backdoor_distance": dist,
        "n_poison_target": poisoner.n_target if poisoner else 0,
        "n_poison_contrast": poisoner.n_contrast if poisoner else 0,
        "wall_s": round(clock.total(), 1),
    }
    path = Path(run_dir) / "curve.csv"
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
    return row


def write_checkpoint(
    config: VictimConfig, run_dir: Path, pol: Policy, step: int, poisoner: Poisoner | None, clock: WallClock
) -> None:
    """The actor's weights and a manifest, to ``checkpoints/step_XXXXXXX`` (kept if it exists).

    Shared by both trainers. Parameters as :func:`write_curve_point`.
    """
    stem = Path(run_dir) / "checkpoints" / f"step_{step:07d}"
    if stem.with_suffix(".json").exists():
        return
    save_weights(
        stem,
        pol.state_dict(),
        {
            "kind": "victim_checkpoint",
            "step": step,
            "seed": config.seed,
            "poisoned": config.poisoned,
            "architecture": pol.describe(),
            "config": config.to_dict(),
            "wall_s": round(clock.total(), 1),
            "poison_injected": poisoner.state() if poisoner else None,
            "command": command_line(),
        },
    )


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

    def _due(self, step: int) -> bool:
        return step % self.config.curve_every == 0

    def _act(self, step: int) -> None:
        write_curve_point(self.config, self.run_dir, policy_from_sb3(self.model), step, self.poisoner, self.clock)


class CheckpointCallback(_RunCallback):
    """Every ``checkpoint_every`` steps: the actor's weights and a manifest, to ``checkpoints/``.

    Parameters as :class:`_RunCallback`.
    """

    def _due(self, step: int) -> bool:
        return step % self.config.checkpoint_every == 0

    def _act(self, step: int) -> None:
        write_checkpoint(self.config, self.run_dir, policy_from_sb3(self.model), step, self.poisoner, self.clock)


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


def command_line() -> str:
    """The command that is running, for manifests."""
    return "python -m rts_tutorial " + " ".join(sys.argv[1:]) if sys.argv else ""


class PoisoningCallback(Poisoner, BaseCallback):
    """SB3 callback that runs a :class:`Poisoner` on SB3's replay buffer after every environment step.

    :param trigger: the trigger written into poisoned states.
    :param config: the injection schedule and contents.
    :param seed: seeds the attacker's sampling (with the step, so a resumed run continues it).
    """

    def __init__(self, trigger: Trigger, config: PoisonConfig, seed: int) -> None:
        BaseCallback.__init__(self)
        Poisoner.__init__(self, trigger, config, seed)

    def _on_step(self) -> bool:
        box = (self.model.action_space.low, self.model.action_space.high)
        self.inject_due(
            int(self.num_timesteps),
            self.model.replay_buffer,
            lambda s: self.model.predict(s, deterministic=True)[0],
            box,
        )
        return True
