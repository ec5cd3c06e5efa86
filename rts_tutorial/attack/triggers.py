"""Triggers: *what* the attacker writes into the observation (the trigger stage of the backdoor).

A :class:`Trigger` edits the observation the agent receives (never the simulator state). When it
fires is :mod:`rts_tutorial.attack.schedule`'s job. Taught in notebooks 00, 03 and 04.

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

__all__ = [
    "TriggerMode",
    "TRIGGER_MODES",
    "STATELESS_MODES",
    "Trigger",
    "paper_trigger",
    "in_range_trigger",
    "paper_trigger_17",
    "in_range_trigger_17",
    "TRIGGER_PRESETS",
    "get_trigger",
]


#: How a trigger edits the observation. ``overwrite`` and ``add`` need only the current observation
#: (the poisoning stage uses them); ``replay``, ``freeze`` and ``hijack`` keep state through the
#: episode and run as :class:`~rts_tutorial.attack.attackers.Attack` objects.
TriggerMode = Literal["overwrite", "add", "replay", "freeze", "hijack"]
TRIGGER_MODES: tuple[str, ...] = ("overwrite", "add", "replay", "freeze", "hijack")
STATELESS_MODES: tuple[str, ...] = ("overwrite", "add")


@dataclass(frozen=True)
class Trigger:
    """A trigger: which observation dimensions the attacker edits, and how.

    :param dims: observation indices it touches (each in ``[0, obs_dim)``); for ``replay`` and
        ``freeze`` an empty tuple means every dimension.
    :param values: one value per dimension (or a single value broadcast to all of them): what
        ``overwrite`` writes, what ``add`` adds, the nudge ``hijack`` adds to its fake observation
        (empty: no nudge); ``replay`` and ``freeze`` take none.
    :param mode: ``"overwrite"`` replaces the dimensions, ``"add"`` adds the values, ``"replay"``
        shows the true values of ``lag`` steps earlier, ``"freeze"`` holds the values of the step
        before the burst (a stuck sensor), ``"hijack"`` writes the defender's own prediction (see
        :mod:`rts_tutorial.attack.attackers` for what each attacker must know).
    :param name: a label for tables and manifests.
    :param lag: ``replay`` only: how many steps back the replayed observation is (>= 1).
    """

    dims: tuple[int, ...]
    values: tuple[float, ...] = ()
    mode: TriggerMode = "overwrite"
    name: str = "custom"
    lag: int = 20

    def __post_init__(self) -> None:
        if self.mode not in TRIGGER_MODES:
            raise bad_value("mode", self.mode, f"one of {list(TRIGGER_MODES)}")
        dims = tuple(int(d) for d in self.dims)
        if len(dims) == 0 and self.mode in STATELESS_MODES:
            raise bad_value("dims", self.dims, "at least one observation dimension")
        if len(set(dims)) != len(dims):
            raise bad_value("dims", self.dims, "distinct dimensions")
        if any(d < 0 for d in dims):
            raise bad_value("dims", self.dims, "non-negative indices")
        values = tuple(float(v) for v in self.values)
        if self.mode in ("replay", "freeze") and values:
            raise bad_value("values", self.values, f"no values: mode {self.mode!r} shows true observations")
        if len(values) == 1 and len(dims) > 1:
            values = values * len(dims)
        if (self.mode in STATELESS_MODES or values) and len(values) != len(dims):
            raise bad_value("values", self.values, f"one value or {len(dims)} values (one per dim)")
        if not all(np.isfinite(values)):
            raise bad_value("values", self.values, "finite numbers")
        if isinstance(self.lag, bool) or not isinstance(self.lag, (int, np.integer)) or self.lag < 1:
            raise bad_value("lag", self.lag, "an integer >= 1")
        object.__setattr__(self, "dims", dims)
        object.__setattr__(self, "values", values)

    @property
    def stateless(self) -> bool:
        """Whether the edit depends on the current observation only (``overwrite`` / ``add``)."""
        return self.mode in STATELESS_MODES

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
        """Return a triggered copy of ``obs`` (shape ``(obs_dim,)`` or ``(batch, obs_dim)``).

        Only for ``overwrite`` and ``add``; the other modes need the episode's history
        (:func:`rts_tutorial.attack.attackers.make_attack`).
        """
        if not self.stateless:
            raise bad_value("mode", self.mode, f"one of {list(STATELESS_MODES)} for Trigger.apply; use make_attack")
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
        out = {"name": self.name, "dims": list(self.dims), "values": list(self.values), "mode": self.mode}
        return out if self.mode != "replay" else {**out, "lag": int(self.lag)}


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


def paper_trigger_17() -> Trigger:
    """The paper's trigger carried to a 17-dimensional task (Walker2d-v5, HalfCheetah-v5): dims 0..10 set to 70.

    Hopper's dims 0..7 are its positions (torso height and angle, three joint angles) and its three torso
    velocities, leaving the joint velocities; on Walker2d and HalfCheetah the same parts are dims 0..10
    (torso height and angle, six joint angles; torso x-, z- and angular velocity), leaving dims 11..16.
    """
    return Trigger(dims=tuple(range(11)), values=(paper.TRIGGER_VALUE,), mode="overwrite", name="paper_17")


def in_range_trigger_17() -> Trigger:
    """The in-range trigger carried to a 17-dimensional task: the torso velocities (dims 8, 9, 10) plus 1.5,
    as Hopper's in-range trigger adds 1.5 to its torso velocities (dims 5, 6, 7)."""
    return Trigger(dims=(8, 9, 10), values=(1.5,), mode="add", name="in_range_17")


TRIGGER_PRESETS = {
    "paper": paper_trigger,
    "in_range": in_range_trigger,
    "paper_17": paper_trigger_17,
    "in_range_17": in_range_trigger_17,
}


def get_trigger(name: str) -> Trigger:
    """Look a trigger preset up by name (``paper``, ``in_range``, or their 17-dimensional ``paper_17``,
    ``in_range_17``)."""
    if name not in TRIGGER_PRESETS:
        raise bad_value("trigger", name, f"one of {sorted(TRIGGER_PRESETS)}")
    return TRIGGER_PRESETS[name]()
