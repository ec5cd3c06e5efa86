"""Named attacks: every attack variant of ``reproduce``, ``stress`` and the course, one name, one definition.

A :class:`NamedAttack` is what the attacker writes (a :class:`~rts_tutorial.attack.Trigger`) and when
(an :class:`~rts_tutorial.attack.AttackSchedule`, ``None`` for clean episodes). Fixed attacks are
functions without parameters (:func:`replay`), parametric families take them (:func:`burst`,
:func:`one_shot`, :func:`additive`). An attack that *knows the defender* carries an :class:`Awareness`
instead of a trigger: its trigger is built from the defender's threshold (and range box) by
:meth:`NamedAttack.against`, by whoever runs it against a defender.

What each attacker knows: the paper's attackers (:func:`paper`, :func:`burst`), :func:`one_shot`,
:func:`additive`, :func:`in_range`, :func:`replay` and :func:`freeze` know only the observation space;
:func:`threshold_aware` knows the threshold ``h``; :func:`box_aware`, :func:`aware_one_shot`,
:func:`relock` and :func:`hijack_nudge` know ``h`` and the range box; :func:`hijack` knows the whole
defender (it writes the defender's own predictions). :data:`ATTACK_FAMILIES` names every family.

>>> burst(5).schedule.burst, box_aware().name, clean().schedule is None
(5, 'box_aware', True)
>>> round(threshold_aware().against(30.0, None).values[0], 6)
3.0
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from rts_tutorial import paper
from rts_tutorial.attack.schedule import AttackSchedule
from rts_tutorial.attack.triggers import Trigger, in_range_trigger, paper_trigger
from rts_tutorial.config import DefenderConfig, default_of
from rts_tutorial.errors import bad_value

__all__ = ["NamedAttack", "Awareness", "ATTACK_FAMILIES", "named_attack"]
__all__ += ["clean", "paper_attack", "burst", "one_shot", "additive", "replay", "freeze", "in_range"]
__all__ += ["threshold_aware", "box_aware", "aware_one_shot", "relock", "hijack", "hijack_nudge"]

#: The velocity dims (5-7) of the in-range and threshold-aware triggers.
VELOCITY_DIMS: tuple[int, ...] = (5, 6, 7)
#: Every attack step from ``step`` on (the hijackers').
_EVERY_STEP = 1


class Box(Protocol):
    """The range box a defender accepts (``low``, ``high``: arrays over observation dims)."""

    low: np.ndarray
    high: np.ndarray


@dataclass(frozen=True)
class Awareness:
    """How an attacker who knows the defender sizes its trigger.

    Per dim ``v = sqrt(share * h / len(dims))`` (the shift alone has squared L2 norm ``share * h``),
    and with ``capped`` at most a quarter of the box's width on those dims: the box is the clean range
    widened by half its span on each side, so a clean value plus the cap stays inside it.

    :param dims: the dims it writes.
    :param share: the share of the threshold ``h`` its squared shift spends.
    :param capped: it knows the box too and stays inside it.
    :param mode: ``add``, or ``hijack`` (added to the defender's own prediction).
    """

    dims: tuple[int, ...]
    share: float
    capped: bool
    mode: str = "add"

    def value(self, threshold: float, box: Box | None) -> float:
        """The per-dim value against a defender with ``threshold`` (and ``box``; ``None``: no cap).

        :param threshold: the defender's squared-L2 threshold ``h``.
        :param box: the defender's range box.
        """
        v = math.sqrt(self.share * threshold / len(self.dims))
        if self.capped and box is not None:
            dims = list(self.dims)
            v = min(v, float(np.min(box.high[dims] - box.low[dims])) / 4)
        return v


@dataclass(frozen=True)
class NamedAttack:
    """An attack by name: what the attacker writes and when.

    :param name: its one name (also the trigger's name where the attack builds its own trigger).
    :param trigger: what it writes; ``None`` for an attack that knows the defender (see ``aware``).
    :param schedule: when it fires (``None``: clean episodes).
    :param aware: how it sizes its trigger from the defender (:meth:`against`).
    """

    name: str
    trigger: Trigger | None
    schedule: AttackSchedule | None
    aware: Awareness | None = None

    def against(self, threshold: float, box: Box | None) -> Trigger:
        """Its trigger against a defender with ``threshold`` and ``box`` (a fixed attack ignores both).

        :param threshold: the defender's squared-L2 threshold ``h``.
        :param box: the defender's range box (``None``: uncapped).
        """
        if self.aware is None:
            assert self.trigger is not None
            return self.trigger
        a = self.aware
        return Trigger(dims=a.dims, values=(a.value(threshold, box),), mode=a.mode, name=self.name)


def clean(trigger: Trigger | None = None) -> NamedAttack:
    """No attack: the trigger (default: the paper's), never fired.

    :param trigger: the trigger the victim's backdoor was planted with (``None``: the paper's).
    """
    return NamedAttack("clean", trigger or paper_trigger(), None)


def paper_attack(kind: str = "single", trigger: Trigger | None = None) -> NamedAttack:
    """The paper's attack: its trigger every 20 steps, for one (``single``) or two (``two-step``) steps.

    :param kind: ``single`` or ``two-step``.
    :param trigger: the trigger it fires (``None``: the paper's; a victim of another backdoor: its own).
    """
    return NamedAttack(kind, trigger or paper_trigger(), AttackSchedule.named(kind))


def burst(k: int, trigger: Trigger | None = None) -> NamedAttack:
    """The trigger (default: the paper's) for ``k`` consecutive steps every 20 steps (``burst<k>``).

    :param k: the burst length.
    :param trigger: the trigger it fires (``None``: the paper's).
    """
    return NamedAttack(f"burst{k}", trigger or paper_trigger(), AttackSchedule.named("single", burst=k))


def one_shot(value: float, dims: tuple[int, ...], step: int) -> NamedAttack:
    """``value`` added to ``dims`` at ``step`` only (one perturbation).

    :param value: the magnitude added to each dim.
    :param dims: the dims (``stress``: Hopper's joint angles).
    :param step: the step.
    """
    return NamedAttack("one_shot", Trigger(dims=dims, values=(value,), mode="add", name="one_shot"), _at(step))


def additive(dims: tuple[int, ...], value: float, name: str = "additive") -> NamedAttack:
    """``value`` added to ``dims`` every 20 steps (the stealth frontier's trigger).

    :param dims: the dims.
    :param value: the value added to each.
    :param name: the trigger's name (e.g. ``add_positions``).
    """
    return NamedAttack(name, Trigger(dims=dims, values=(value,), mode="add", name=name), _every())


def replay(lag: int = paper.ATTACK_PERIOD) -> NamedAttack:
    """The true observation of ``lag`` steps earlier, every 20 steps.

    :param lag: how many steps back.
    """
    return NamedAttack("replay", Trigger(dims=(), mode="replay", lag=lag, name="replay"), _every())


def freeze(k: int = 5) -> NamedAttack:
    """A sensor frozen for ``k`` steps every 20 (``freeze<k>``).

    :param k: the burst length.
    """
    trigger = Trigger(dims=(), mode="freeze", name="freeze")
    return NamedAttack(f"freeze{k}", trigger, AttackSchedule.named("single", burst=k))


def in_range() -> NamedAttack:
    """Velocities 5-7 shifted by +1.5 each (values a clean Hopper shows), every 20 steps."""
    return NamedAttack("in_range", in_range_trigger(), _every())


def threshold_aware(dims: tuple[int, ...] = VELOCITY_DIMS, share: float = 0.9) -> NamedAttack:
    """``reproduce``'s: ``dims`` shifted by ``sqrt(share h / len(dims))`` every 20 steps, uncapped.

    It knows ``h`` (``reproduce``: the dual seed-0 defender's, at the default rule) and stays just
    under it (prediction error adds on top); it does not know the box.

    :param dims: the dims.
    :param share: the share of ``h``.
    """
    return NamedAttack("threshold_aware", None, _every(), Awareness(dims, share, capped=False))


def box_aware(dims: tuple[int, ...] = VELOCITY_DIMS, share: float = 0.9) -> NamedAttack:
    """``stress``'s: :func:`threshold_aware` capped to a quarter of the box width (it knows the box too).

    :param dims: the dims.
    :param share: the share of ``h``.
    """
    return NamedAttack("box_aware", None, _every(), Awareness(dims, share, capped=True))


def aware_one_shot(dims: tuple[int, ...], step: int, share: float = 0.9) -> NamedAttack:
    """A one-shot perturbation sized from ``h`` and the box (it knows both), at ``step`` only.

    :param dims: the dims.
    :param step: the step.
    :param share: the share of ``h``.
    """
    return NamedAttack("aware_one_shot", None, _at(step), Awareness(dims, share, capped=True))


def relock(
    dims: tuple[int, ...], step: int, window: int = default_of(DefenderConfig, "resync_window"), share: float = 0.9
) -> NamedAttack:
    """:func:`aware_one_shot` repeated every ``window + 2`` steps from ``step`` (it knows ``h``, the box
    and the ``resync`` window, so ``resync`` is re-locked each time it resynchronises).

    :param dims: the dims.
    :param step: the first step.
    :param window: the ``resync`` window it expects.
    :param share: the share of ``h``.
    """
    schedule = AttackSchedule(period=window + 2, burst=1, offset=step)
    return NamedAttack("relock", None, schedule, Awareness(dims, share, capped=True))


def hijack(step: int) -> NamedAttack:
    """Writes the defender's own prediction at every step from ``step`` (it knows the whole defender).

    :param step: the first step.
    """
    return NamedAttack("hijack", Trigger(dims=(), mode="hijack", name="hijack"), _from(step))


def hijack_nudge(dims: tuple[int, ...], step: int, share: float = 0.3) -> NamedAttack:
    """:func:`hijack` plus a nudge on ``dims`` sized from ``h`` and the box, every step from ``step``.

    :param dims: the nudged dims.
    :param step: the first step.
    :param share: the share of ``h`` of the nudge.
    """
    return NamedAttack("hijack_nudge", None, _from(step), Awareness(dims, share, capped=True, mode="hijack"))


def _every() -> AttackSchedule:
    """Every 20 steps, one step (the paper's single-step schedule)."""
    schedule = AttackSchedule.named("single")
    assert schedule is not None
    return schedule


def _at(step: int) -> AttackSchedule:
    return AttackSchedule.one_shot(step)


def _from(step: int) -> AttackSchedule:
    return AttackSchedule(period=_EVERY_STEP, burst=1, offset=step)


#: Every family by name: ``named_attack(name, **params)`` builds one.
ATTACK_FAMILIES: dict[str, Callable[..., NamedAttack]] = {
    "clean": clean,
    "paper": paper_attack,
    "burst": burst,
    "one_shot": one_shot,
    "additive": additive,
    "replay": replay,
    "freeze": freeze,
    "in_range": in_range,
    "threshold_aware": threshold_aware,
    "box_aware": box_aware,
    "aware_one_shot": aware_one_shot,
    "relock": relock,
    "hijack": hijack,
    "hijack_nudge": hijack_nudge,
}


def named_attack(family: str, **params: Any) -> NamedAttack:
    """The attack of ``family`` (a key of :data:`ATTACK_FAMILIES`) with ``params``.

    :param family: e.g. ``burst``.
    :param params: the family's parameters, e.g. ``k=5``.
    """
    if family not in ATTACK_FAMILIES:
        raise bad_value("family", family, f"one of {sorted(ATTACK_FAMILIES)}")
    return ATTACK_FAMILIES[family](**params)
