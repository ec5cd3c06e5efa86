"""The stress grid as data: a table of :class:`Block` rows, expanded into :class:`Point` s by :func:`stress_points`.

Each :class:`Block` is one section; it sweeps a :class:`~rts_tutorial.experiment_config.StressConfig` field
(``over``) or not, and each of its :class:`Row` s names an attack of :mod:`rts_tutorial.attack.registry`
with its parameters, and the (conditions, operating point) pairs it runs under. A parameter or
coordinate given as ``"x"`` is the block's sweep value, ``"cfg.<field>"`` a field of the config,
``"own"`` the trigger of the victim's own backdoor (what the paper's attacks fire), anything else a
literal. Adding a study point is adding a row here; :data:`BASELINES` is the optional block of the
baseline defenders (``StressConfig.with_baselines``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rts_tutorial.attack import NamedAttack, Trigger, get_trigger, named_attack
from rts_tutorial.config import DefenderConfig, default_of
from rts_tutorial.defence.baselines import BASELINE_DEFENDERS
from rts_tutorial.defence.operating_point import OperatingPoint
from rts_tutorial.experiment_config import StressConfig
from rts_tutorial.victim.pool import backdoor_of
from rts_tutorial.victim.store import AGENTS
from rts_tutorial.victim_pool import BACKDOORS, VictimPool

__all__ = ["RECIPE", "CONDITIONS", "SWEEP", "DUAL", "CONDITION_SETS", "condition_name", "own_trigger"]
__all__ += ["headline_seeds", "Point", "Row", "Block", "GRID", "BASELINES", "stress_points"]

#: The dynamics recipe of every stress defender (the victim is ``StressConfig.agent``).
RECIPE = "modern"

#: The conditions of every point: (defender objective, recovery rule); ``none``: undefended.
CONDITIONS: tuple[tuple[str, str], ...] = (
    ("none", "paper"),
    ("single", "paper"),
    ("single", "resync"),
    ("dual", "paper"),
    ("dual", "resync"),
)
#: The conditions of a sweep point (the single-objective defender with the paper's rule only).
SWEEP: tuple[tuple[str, str], ...] = (("none", "paper"), ("single", "paper"), ("dual", "paper"), ("dual", "resync"))
DUAL: tuple[tuple[str, str], ...] = (("dual", "paper"), ("dual", "resync"))
#: The condition sets a :class:`Row` names.
CONDITION_SETS: dict[str, tuple[tuple[str, str], ...]] = {
    "all": CONDITIONS,
    "sweep": SWEEP,
    "defended": SWEEP[1:],
    "dual": DUAL,
    "undefended": (("none", "paper"),),
    "resync": (("dual", "resync"),),
    "baselines": (("dual", "paper"), *((b, "paper") for b in BASELINE_DEFENDERS)),
}


def own_trigger(agent: str) -> Trigger:
    """The trigger ``agent``'s backdoor was planted with (the paper's for ``early`` and ``late``).

    :param agent: a poisoned victim.

    >>> own_trigger("late").name, own_trigger("in_range_s1").name
    ('paper', 'in_range')
    """
    return get_trigger(BACKDOORS[backdoor_of(agent)]["trigger"])


def headline_seeds(agent: str) -> tuple[int, ...]:
    """The defender seeds shipped for ``agent``: every seed for ``early`` and ``late``, the pool's for its runs.

    :param agent: a poisoned victim.
    """
    return tuple(DefenderConfig().model_seeds if agent in AGENTS else VictimPool().model_seeds)


def condition_name(objective: str, recovery: str) -> str:
    """``undefended``, ``<objective>/<recovery>`` (e.g. ``dual/resync``), or a baseline's name.

    :param objective: ``none``, ``single``, ``dual`` or a baseline (``box-hold`` ...).
    :param recovery: ``paper`` or ``resync``.
    """
    if objective in BASELINE_DEFENDERS:
        return objective
    return "undefended" if objective == "none" else f"{objective}/{recovery}"


@dataclass(frozen=True)
class Point:
    """One attack of the grid, run under some conditions.

    :param section: which sweep (see :mod:`rts_tutorial.experiments.stress`).
    :param label: the attack's name within the section.
    :param x: its sweep coordinate (magnitude, burst length, window), or ``None``.
    :param attack: the attack (:mod:`rts_tutorial.attack.registry`; one that knows the defender gets its
        trigger per model seed, from the defender it expects).
    :param agent: the victim it attacks.
    :param conditions: which :data:`CONDITIONS`.
    :param n: episodes per condition.
    :param operating_point: the defender's operating point.
    :param window: the ``resync`` window.
    :param model_seeds: the defender seeds its episodes are split among.
    """

    section: str
    label: str
    x: float | None
    attack: NamedAttack
    agent: str = default_of(StressConfig, "agent")
    conditions: tuple[tuple[str, str], ...] = CONDITIONS
    n: int = 20
    operating_point: OperatingPoint = OperatingPoint.default()
    window: int = default_of(DefenderConfig, "resync_window")
    model_seeds: tuple[int, ...] = (0,)


@dataclass(frozen=True)
class Row:
    """One attack of a :class:`Block`.

    :param label: its label (``{x}`` / ``{x:g}`` are the sweep value).
    :param attack: a family of :data:`rts_tutorial.attack.registry.ATTACK_FAMILIES`.
    :param args: the family's parameters, ``(name, value)`` (``"x"``, ``"cfg.<field>"`` or a literal).
    :param at: (condition set, operating point) pairs: a key of :data:`CONDITION_SETS`, and ``tight``
        (``cfg.tight_rule``), a config field of rules (``one_shot_rules``: each of them) or an operating
        point's spelling (``default``, ``paper``, ``fpr=0.001`` ...); ``()``: the block's.
    :param x: its coordinate in a block that sweeps nothing (``"cfg.<field>"``; ``None``: none).
    """

    label: str
    attack: str
    args: tuple[tuple[str, Any], ...] = ()
    at: tuple[tuple[str, str], ...] = ()
    x: str | None = None


@dataclass(frozen=True)
class Block:
    """One section of the grid: its rows, for each value of ``over`` (or once).

    :param section: the section's name.
    :param rows: its attacks, in order (a sweep runs them all per value).
    :param over: the :class:`~rts_tutorial.experiment_config.StressConfig` field it sweeps (``None``: none).
    :param at: the rows' (condition set, operating point) pairs unless a row gives its own.
    :param headline: ``headline_episodes`` over every shipped model seed (else ``episodes`` over
        ``sweep_model_seeds``).
    :param window_is_x: the sweep value is the ``resync`` window.
    """

    section: str
    rows: tuple[Row, ...]
    over: str | None = None
    at: tuple[tuple[str, str], ...] = (("sweep", "default"),)
    headline: bool = False
    window_is_x: bool = False


_SHOT = (("dims", "cfg.one_shot_dims"), ("step", "cfg.one_shot_step"))
_ONE_SHOT = Row("one-shot", "one_shot", (("value", "cfg.one_shot_value"), *_SHOT), x="cfg.one_shot_value")
_OWN = (("trigger", "own"),)
_CLEAN, _TWO_STEP = Row("clean", "clean", _OWN), Row("two-step", "paper", (("kind", "two-step"), *_OWN))
_HEADLINE = (_CLEAN, Row("single", "paper", (("kind", "single"), *_OWN)), _TWO_STEP, _ONE_SHOT)
_TIGHT = (("sweep", "tight"),)


def _stealth(group: str, dims: str) -> Block:
    args = (("dims", f"cfg.{dims}"), ("value", "x"), ("name", f"add_{group}"))
    return Block(f"stealth_{group}", (Row("+{x:g}", "additive", args),), over="stealth_values")


#: The grid (the order of the points, rows and figures of ``stress.json``).
GRID: tuple[Block, ...] = (
    Block("headline", _HEADLINE, at=(("all", "default"),), headline=True),
    Block("headline_tight", _HEADLINE, at=(("dual", "tight"),), headline=True),
    Block("bursts", (Row("burst{x}", "burst", (("k", "x"), *_OWN)),), over="bursts"),
    Block(
        "one_shot",
        (Row("+{x:g}", "one_shot", (("value", "x"), *_SHOT), (("undefended", "default"), ("dual", "one_shot_rules"))),),
        over="one_shot_values",
    ),
    _stealth("positions", "position_dims"),
    _stealth("velocities", "velocity_dims"),
    Block(
        "attackers",
        (Row("replay", "replay"), Row("freeze5", "freeze", (("k", 5),)), Row("in_range", "in_range"))
        + (Row("box_aware", "box_aware"),),
    ),
    Block(
        "adaptive",
        (Row("aware_one_shot", "aware_one_shot", _SHOT), Row("relock", "relock", _SHOT))
        + (Row("aware_one_shot", "aware_one_shot", _SHOT, _TIGHT), Row("relock", "relock", _SHOT, _TIGHT))
        # the hijacker is never flagged, so it does not depend on the operating point: the default only
        + (Row("hijack", "hijack", (("step", "cfg.one_shot_step"),)),)
        + (Row("hijack_nudge", "hijack_nudge", _SHOT, (("defended", "default"),)),),
    ),
    Block(
        "windows",
        (
            *_HEADLINE[::2],
            Row("one-shot", "one_shot", _ONE_SHOT.args),
            Row("box_aware", "box_aware", at=(("resync", "default"),)),
        ),
        over="windows",
        at=(("resync", "tight"),),
        window_is_x=True,
    ),
)


#: The baseline defenders (each at its calibrated default) under the paper's and the stronger attacks, run
#: when ``StressConfig.with_baselines``; an attacker who knows a defender tunes itself to the dual RTS
#: defender it expects.
BASELINES = Block(
    "baselines",
    (*_HEADLINE, Row("burst5", "burst", (("k", 5), *_OWN)), Row("in_range", "in_range"), Row("replay", "replay"))
    + (Row("aware_one_shot", "aware_one_shot", _SHOT), Row("relock", "relock", _SHOT)),
    at=(("baselines", "default"),),
)


def _value(spec: Any, cfg: StressConfig, x: Any) -> Any:
    """A table value: ``"x"`` the sweep value, ``"cfg.<field>"`` the config's field, ``"own"`` the victim's
    own trigger, else the literal."""
    if spec == "x":
        return x
    if spec == "own":
        return own_trigger(cfg.agent)
    if isinstance(spec, str) and spec.startswith("cfg."):
        return getattr(cfg, spec[4:])
    return spec


def _operating_points(name: str, cfg: StressConfig) -> list[OperatingPoint]:
    """``tight`` (``cfg.tight_rule``), a config field of rules (each, e.g. ``one_shot_rules``), or a
    spelling of :meth:`OperatingPoint.parse` (``default``, ``paper``, ``fpr=0.001`` ...)."""
    if name == "tight":
        return [OperatingPoint.parse(cfg.tight_rule)]
    if hasattr(cfg, name):
        return [OperatingPoint.parse(r) for r in getattr(cfg, name)]
    return [OperatingPoint.parse(name)]


def _points(block: Block, row: Row, cfg: StressConfig, x: Any) -> list[Point]:
    """The points of one row at one sweep value."""
    attack = named_attack(row.attack, **{k: _value(v, cfg, x) for k, v in row.args})
    common = {
        "section": block.section,
        "label": row.label.format(x=x),
        "x": x if block.over else _value(row.x, cfg, x),
        "attack": attack,
        "n": cfg.headline_episodes if block.headline else cfg.episodes,
        "window": x if block.window_is_x else default_of(DefenderConfig, "resync_window"),
        "model_seeds": headline_seeds(cfg.agent) if block.headline else tuple(cfg.sweep_model_seeds),
        "agent": cfg.agent,
    }
    return [
        Point(conditions=CONDITION_SETS[conditions], operating_point=op, **common)
        for conditions, ops in row.at or block.at
        for op in _operating_points(ops, cfg)
    ]


def stress_points(cfg: StressConfig) -> list[Point]:
    """Every point of the grid, in order: :data:`GRID` (and :data:`BASELINES` when ``cfg.with_baselines``)
    expanded over ``cfg``.

    :param cfg: the grid's configuration.
    """
    out = []
    for block in (*GRID, BASELINES) if cfg.with_baselines else GRID:
        for x in getattr(cfg, block.over) if block.over else (None,):
            for row in block.rows:
                out += _points(block, row, cfg, x)
    return out
