"""Triggers and attack schedules: the *trigger stage* of the backdoor attack.

A :class:`Trigger` edits the observation the agent receives (never the simulator state); an
:class:`AttackSchedule` says on which steps of an episode it fires; :class:`TriggerWrapper`
combines them as a Gymnasium wrapper. Taught in notebooks 00, 04 and 05.

>>> import numpy as np
>>> trig = paper_trigger()
>>> trig.apply(np.zeros(11))[:9]
array([70., 70., 70., 70., 70., 70., 70., 70.,  0.])
>>> AttackSchedule(period=20, burst=2, offset=20).triggered_steps(45)
[20, 21, 40, 41]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from rts_tutorial.errors import bad_value

__all__ = ["Trigger", "AttackSchedule", "TriggerWrapper", "paper_trigger", "in_range_trigger", "TRIGGER_PRESETS", "get_trigger"]


@dataclass(frozen=True)
class Trigger:
    """A backdoor trigger: which observation dimensions it touches, with what values, and how.

    :param dims: observation indices the trigger touches (each in ``[0, obs_dim)``).
    :param values: one value per dimension (or a single value broadcast to all of them).
    :param mode: ``"overwrite"`` replaces the dimensions, ``"add"`` adds the values to them.
    :param name: a label for tables and manifests.
    """

    dims: tuple[int, ...]
    values: tuple[float, ...]
    mode: Literal["overwrite", "add"] = "overwrite"
    name: str = "custom"

    def __post_init__(self) -> None:
        dims = tuple(int(d) for d in self.dims)
        if len(dims) == 0:
            raise bad_value("dims", self.dims, "at least one observation dimension")
        if len(set(dims)) != len(dims):
            raise bad_value("dims", self.dims, "distinct dimensions")
        if any(d < 0 for d in dims):
            raise bad_value("dims", self.dims, "non-negative indices")
        values = tuple(float(v) for v in self.values)
        if len(values) == 1 and len(dims) > 1:
            values = values * len(dims)
        if len(values) != len(dims):
            raise bad_value("values", self.values, f"one value or {len(dims)} values (one per dim)")
        if not all(np.isfinite(values)):
            raise bad_value("values", self.values, "finite numbers")
        if self.mode not in ("overwrite", "add"):
            raise bad_value("mode", self.mode, "'overwrite' or 'add'")
        object.__setattr__(self, "dims", dims)
        object.__setattr__(self, "values", values)

    def check_obs_dim(self, obs_dim: int) -> None:
        """Raise a clear error if a trigger dimension is outside an observation of ``obs_dim``."""
        bad = [d for d in self.dims if d >= obs_dim]
        if bad:
            raise bad_value("trigger dims", list(self.dims), f"indices in [0, {obs_dim}) for this observation space; {bad} are out of range")

    def apply(self, obs: np.ndarray) -> np.ndarray:
        """Return a triggered copy of ``obs`` (shape ``(obs_dim,)`` or ``(batch, obs_dim)``)."""
        obs = np.asarray(obs, dtype=np.float64)
        self.check_obs_dim(obs.shape[-1])
        out = obs.copy()
        idx = list(self.dims)
        vals = np.asarray(self.values)
        if self.mode == "overwrite":
            out[..., idx] = vals
        else:
            out[..., idx] = out[..., idx] + vals
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description, for manifests and ``summary.json``."""
        return {"name": self.name, "dims": list(self.dims), "values": list(self.values), "mode": self.mode}


def paper_trigger() -> Trigger:
    """The paper's trigger: Hopper dims 0..7 overwritten with 70.

    Hopper clips observed velocities to +-10 and its height stays near 1.25, so 70 never occurs
    naturally: this trigger is trivially detectable, and that is the point of the baseline.
    """
    return Trigger(dims=tuple(range(8)), values=(70.0,), mode="overwrite", name="paper")


def in_range_trigger() -> Trigger:
    """A stealthier trigger inside Hopper's normal range: velocities 5..7 shifted by +1.5 each.

    Used in the beyond-the-paper sections: every value it produces is one a clean Hopper sees.
    """
    return Trigger(dims=(5, 6, 7), values=(1.5,), mode="add", name="in_range")


TRIGGER_PRESETS = {"paper": paper_trigger, "in_range": in_range_trigger}


def get_trigger(name: str) -> Trigger:
    """Look a trigger preset up by name (``paper`` or ``in_range``)."""
    if name not in TRIGGER_PRESETS:
        raise bad_value("trigger", name, f"one of {sorted(TRIGGER_PRESETS)}")
    return TRIGGER_PRESETS[name]()


@dataclass(frozen=True)
class AttackSchedule:
    """When the trigger fires within an episode.

    Step ``t`` (the index of the observation, ``t = 0`` is the one ``reset`` returns) is triggered
    when ``t >= offset`` and ``(t - offset) % period < burst``.

    :param period: steps between the starts of two bursts (the paper: 20).
    :param burst: consecutive triggered steps per period (1 = single-step, 2 = two-step).
    :param offset: the first triggered step (default 20: the agent gets one clean period first,
        so the defender has a prediction to fall back on).
    """

    period: int = 20
    burst: int = 1
    offset: int = 20

    def __post_init__(self) -> None:
        if not isinstance(self.period, (int, np.integer)) or self.period <= 0:
            raise bad_value("period", self.period, "an integer > 0")
        if not isinstance(self.burst, (int, np.integer)) or self.burst < 1:
            raise bad_value("burst", self.burst, "an integer >= 1")
        if self.burst > self.period:
            raise bad_value("burst", self.burst, f"at most period={self.period}")
        if not isinstance(self.offset, (int, np.integer)) or self.offset < 0:
            raise bad_value("offset", self.offset, "an integer >= 0")

    def is_triggered(self, t: int) -> bool:
        """Whether the observation at step ``t`` of the episode carries the trigger."""
        return t >= self.offset and (t - self.offset) % self.period < self.burst

    def triggered_steps(self, horizon: int) -> list[int]:
        """All triggered steps in ``[0, horizon)``."""
        return [t for t in range(horizon) if self.is_triggered(t)]

    @classmethod
    def named(cls, attack: str, burst: int | None = None, period: int = 20) -> "AttackSchedule | None":
        """``none`` -> ``None``; ``single`` -> burst 1; ``two-step`` -> burst 2; ``burst`` overrides."""
        if attack == "none":
            return None
        if attack not in ("single", "two-step"):
            raise bad_value("attack", attack, "one of 'none', 'single', 'two-step'")
        default = 1 if attack == "single" else 2
        return cls(period=period, burst=default if burst is None else burst)


class TriggerWrapper(gym.Wrapper):
    """Apply a trigger to the observation the agent receives on scheduled steps.

    The simulator state is never touched: the environment steps from the true state, only the
    returned observation is edited. ``info["triggered"]`` marks triggered steps and
    ``info["clean_obs"]`` keeps the true observation (for metrics only; a defender must not read it).

    >>> from rts_tutorial.environment import make_env
    >>> env = TriggerWrapper(make_env(), paper_trigger(), AttackSchedule(period=20, burst=1, offset=0))
    >>> obs, info = env.reset(seed=0)
    >>> bool(info["triggered"]), float(obs[0])
    (True, 70.0)
    >>> env.close()
    """

    def __init__(self, env: gym.Env, trigger: Trigger, schedule: AttackSchedule) -> None:
        super().__init__(env)
        trigger.check_obs_dim(int(env.observation_space.shape[0]))
        self.trigger = trigger
        self.schedule = schedule
        self.t = 0
        self.n_triggered = 0

    def _observe(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        info["clean_obs"] = np.asarray(obs, dtype=np.float64).copy()
        triggered = self.schedule.is_triggered(self.t)
        info["triggered"] = triggered
        info["t"] = self.t
        if triggered:
            self.n_triggered += 1
            return self.trigger.apply(obs)
        return np.asarray(obs, dtype=np.float64)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.t = 0
        info = dict(info)
        out = self._observe(obs, info)
        return out, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        info = dict(info)
        out = self._observe(obs, info)
        return out, reward, terminated, truncated, info
