"""The operating point of a defender: which threshold ``h`` its distance test uses. One value type.

Every part of the project (cells, grids, ``evaluate``, ``reproduce``, ``stress``, the reports, the
course) names an operating point with an :class:`OperatingPoint`, and the command line with its one
spelling (``--operating-point default | paper | fpr=<rate> | h=<value>``):

- ``default``: the default rule of the shipped defender (:attr:`DefenderConfig.default_rule
  <rts_tutorial.config.DefenderConfig.default_rule>`, chosen before evaluation);
- ``paper``: the paper's fixed threshold (squared L2 > 110);
- ``fpr=<rate>``: the threshold calibrated for that per-step false-positive rate on clean
  calibration transitions (one of :attr:`DefenderConfig.rates <rts_tutorial.config.DefenderConfig.rates>`);
- ``h=<value>``: a threshold given as a number (the ablation's sweep).

>>> OperatingPoint.parse("fpr=0.01").rule, OperatingPoint.default().key, OperatingPoint.paper().key
('fpr=0.01', 'default', 'paper_threshold')
>>> OperatingPoint.of(None) == OperatingPoint.default(), OperatingPoint.of(110.0).spec
(True, 'h=110')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rts_tutorial.config import DefenderConfig, rate_rule
from rts_tutorial.errors import bad_value
from rts_tutorial.paper import PAPER_THRESHOLD

__all__ = ["OperatingPoint", "OperatingPointLike", "SPELLING"]

#: What :meth:`OperatingPoint.parse` accepts (for error messages and the CLI's help).
SPELLING = "'default', 'paper', 'fpr=<rate>' (a calibrated rate) or 'h=<value>' (a squared-L2 threshold)"
#: Summary keys of the two operating points ``reproduce`` reports (``summary.json``'s schema).
_KEYS = {"default": "default", "paper": "paper_threshold"}
_LABELS = {"default": "default operating point", "paper": "the paper's threshold (110)"}
_SYMBOLS = {"default": "default h", "paper": "h = 110"}


def _shortest(value: float) -> str:
    """The shortest text that reads back as ``value`` (``110.0`` -> ``110``), so no threshold is rounded."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


@dataclass(frozen=True)
class OperatingPoint:
    """An operating point, in its one canonical spelling (``spec``); build it with the constructors.

    :param spec: ``default``, ``paper``, ``fpr=<rate>`` or ``h=<value>`` (see the module docstring).
    """

    spec: str

    def __post_init__(self) -> None:
        if self.spec in _KEYS:
            return
        kind, _, number = self.spec.partition("=")
        try:
            value = float(number)
        except ValueError:
            raise bad_value("operating_point", self.spec, SPELLING) from None
        ok = (kind == "fpr" and 0.0 < value < 1.0) or (kind == "h" and math.isfinite(value) and value > 0.0)
        if not ok:
            raise bad_value("operating_point", self.spec, SPELLING + " with a rate in (0, 1) or a value > 0")
        canonical = rate_rule(value) if kind == "fpr" else f"h={_shortest(value)}"
        object.__setattr__(self, "spec", canonical)

    @classmethod
    def default(cls) -> OperatingPoint:
        """The shipped defenders' default rule (``DefenderConfig().default_rule``)."""
        return cls("default")

    @classmethod
    def paper(cls) -> OperatingPoint:
        """The paper's fixed threshold, 110."""
        return cls("paper")

    @classmethod
    def fpr(cls, rate: float) -> OperatingPoint:
        """The threshold calibrated for a per-step false-positive ``rate`` on clean data.

        :param rate: the rate, in (0, 1); a shipped defender has one of ``DefenderConfig().rates``.
        """
        return cls(rate_rule(rate))

    @classmethod
    def value(cls, h: float) -> OperatingPoint:
        """A threshold given as a number.

        :param h: the squared-L2 threshold, > 0.
        """
        return cls(f"h={_shortest(float(h))}")

    @classmethod
    def parse(cls, text: str) -> OperatingPoint:
        """The operating point a user typed (:data:`SPELLING`); a bad one raises naming ``operating_point``.

        :param text: e.g. ``fpr=0.001``.
        """
        return cls(str(text).strip())

    @classmethod
    def of(cls, point: OperatingPointLike) -> OperatingPoint:
        """Coerce what a caller passed: an :class:`OperatingPoint`, ``None`` (the default), a spelling, a number.

        :param point: the operating point, in any of those forms.
        """
        if isinstance(point, OperatingPoint):
            return point
        if point is None:
            return cls.default()
        if isinstance(point, bool):
            raise bad_value("operating_point", point, SPELLING)
        if isinstance(point, (int, float)):
            return cls.value(point)
        return cls.parse(point)

    @classmethod
    def from_key(cls, key: str) -> OperatingPoint:
        """The operating point of a summary key (the inverse of :attr:`key`).

        :param key: ``default``, ``paper_threshold`` or a rule such as ``fpr=0.01``.
        """
        inverse = {v: k for k, v in _KEYS.items()}
        return cls(inverse.get(key, key))

    @property
    def key(self) -> str:
        """Its key in ``summary.json`` (``default``, ``paper_threshold``; otherwise :attr:`spec`)."""
        return _KEYS.get(self.spec, self.spec)

    @property
    def rule(self) -> str:
        """The rule it stands for in result rows: the default resolved (e.g. ``fpr=0.0001``), else :attr:`spec`."""
        return DefenderConfig().default_rule if self.spec == "default" else self.spec

    @property
    def label(self) -> str:
        """A label for reports (e.g. ``the paper's threshold (110)``)."""
        return _LABELS.get(self.spec, f"operating point {self.spec}")

    @property
    def symbol(self) -> str:
        """A short label for tables and figures (e.g. ``h = 110``)."""
        return _SYMBOLS.get(self.spec, self.spec)

    @property
    def number(self) -> float | None:
        """The threshold of an ``h=<value>`` point (``None`` for the others, which depend on the defender)."""
        return float(self.spec[2:]) if self.spec.startswith("h=") else None

    @property
    def rate(self) -> float | None:
        """The per-step false-positive rate of an ``fpr=<rate>`` point, the default's included (``None`` for the
        paper's and ``h=<value>`` points).

        >>> OperatingPoint.fpr(0.01).rate, OperatingPoint.default().rate, OperatingPoint.paper().rate
        (0.01, 0.0001, None)
        """
        return float(self.rule[4:]) if self.rule.startswith("fpr=") else None

    def resolve(self, defender: Any) -> float:
        """The squared-L2 threshold of this point for a defender.

        :param defender: a :class:`~rts_tutorial.defence.store.DefenderBundle`, or its manifest
            (``threshold``: the default rule's; ``thresholds``: one per calibrated rule).
        """
        manifest = defender if isinstance(defender, dict) else defender.manifest
        if self.spec == "default":
            return float(manifest["threshold"])
        if self.spec == "paper":
            return float(PAPER_THRESHOLD)
        if self.spec.startswith("h="):
            return float(self.spec[2:])
        rules = manifest.get("thresholds", {})
        if self.spec not in rules:
            raise bad_value("operating_point", self.spec, f"'default', 'paper', 'h=<value>' or one of {sorted(rules)}")
        return float(rules[self.spec])

    def __str__(self) -> str:
        return self.spec


#: What the library's functions accept where an operating point is asked for (coerced by :meth:`OperatingPoint.of`).
OperatingPointLike = OperatingPoint | str | float | None
