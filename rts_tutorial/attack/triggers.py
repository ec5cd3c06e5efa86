"""Triggers: *what* the attacker writes into the observation (the trigger stage of the backdoor).

A :class:`Trigger` edits the observation the agent receives (never the simulator state). When it
fires is :mod:`rts_tutorial.attack.schedule`'s job. Taught in notebooks 00, 04 and 05.

>>> import numpy as np
>>> paper_trigger().apply(np.zeros(11))[:9]
array([70., 70., 70., 70., 70., 70., 70., 70.,  0.])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from rts_tutorial import paper
from rts_tutorial.errors import bad_value

__all__ = ["Trigger", "paper_trigger", "in_range_trigger", "TRIGGER_PRESETS", "get_trigger"]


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
            raise bad_value(
                "trigger dims",
                list(self.dims),
                f"indices in [0, {obs_dim}) for this observation space; {bad} are out of range",
            )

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
    return Trigger(dims=paper.TRIGGER_DIMS, values=(paper.TRIGGER_VALUE,), mode="overwrite", name="paper")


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
