"""Argument types that explain themselves, and the output-directory check every writing command makes.

The types (:func:`int_at_least`, :func:`number_in`, :func:`int_list`, :func:`subset_of`,
:func:`path_arg`, :func:`operating_point_arg`) make argparse refuse a bad value with exit 2 and a
message naming the flag, the value and what was expected.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.errors import RTSInputError, bad_value

__all__ = ["MAX_INT", "int_at_least", "number_in", "int_list", "subset_of", "path_arg", "POSITIVE", "TYPES"]
__all__ += ["operating_point_arg", "check_writable_dir"]


#: The largest integer any option accepts (seeds, sizes, steps): beyond it numpy, torch or SB3 overflow.
MAX_INT = 2**31 - 1


def _argtype(convert: Callable[[str], Any], accept: Callable[[Any], bool], expected: str) -> Callable[[str], Any]:
    """An argparse type: ``convert(text)`` if it works and ``accept`` says yes, else a message naming ``expected``."""

    def parse(text: str) -> Any:
        try:
            value = convert(text)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not accept(value):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    parse.__name__ = expected
    return parse


def int_at_least(minimum: int, maximum: int = MAX_INT) -> Callable[[str], int]:
    """An argparse type: an integer in ``[minimum, maximum]``.

    :param minimum: the smallest value accepted.
    :param maximum: the largest value accepted.
    """
    return _argtype(int, lambda v: minimum <= v <= maximum, f"an integer in [{minimum}, {maximum}]")


def path_arg(text: str) -> Path:
    """An argparse type: a non-empty path of at most 4096 characters, no part longer than 255.

    :param text: what the user typed.
    """
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a path, got {text!r}")
    if len(text) > 4096 or any(len(part) > 255 for part in text.split("/")):
        raise argparse.ArgumentTypeError(
            f"expected a path with parts of at most 255 characters, got one of {len(text)}"
        )
    return Path(text)


def number_in(low: float, high: float, open_low: bool = False, open_high: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in an interval.

    :param low: lower end.
    :param high: upper end.
    :param open_low: exclude ``low``.
    :param open_high: exclude ``high``.
    """
    lo, hi = ("(" if open_low else "["), (")" if open_high else "]")

    def accept(v: float) -> bool:
        return bool(np.isfinite(v)) and (v > low if open_low else v >= low) and (v < high if open_high else v <= high)

    return _argtype(float, accept, f"a finite number in {lo}{low:g}, {high:g}{hi}")


def int_list(minimum: int, distinct: bool = False, maximum: int = MAX_INT) -> Callable[[str], tuple[int, ...]]:
    """An argparse type: comma-separated integers in ``[minimum, maximum]``.

    :param minimum: the smallest value accepted.
    :param distinct: refuse repeated values.
    :param maximum: the largest value accepted.
    """

    def parse(text: str) -> tuple[int, ...]:
        expected = f"comma-separated integers in [{minimum}, {maximum}]" + (", all different" if distinct else "")
        try:
            values = tuple(int(x) for x in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, e.g. 0,1,2; got {text!r}") from None
        if any(not minimum <= v <= maximum for v in values) or (distinct and len(set(values)) != len(values)):
            raise argparse.ArgumentTypeError(f"expected {expected}; got {text!r}")
        return values

    parse.__name__ = "integer list"
    return parse


def subset_of(choices: Sequence[str]) -> Callable[[str], tuple[str, ...]]:
    """An argparse type: a non-empty comma-separated subset of ``choices``, without repeats.

    :param choices: the values accepted.
    """

    def parse(text: str) -> tuple[str, ...]:
        values = tuple(x for x in text.split(",") if x)
        if not values or any(v not in choices for v in values) or len(set(values)) != len(values):
            raise argparse.ArgumentTypeError(
                f"expected a non-empty comma-separated subset of {list(choices)}, got {text!r}"
            )
        return values

    parse.__name__ = "subset"
    return parse


POSITIVE = number_in(0.0, float("inf"), open_low=True, open_high=True)
#: The argument type of a field, by the type of its default (when the command table names none).
TYPES: dict[type, Callable[[str], Any]] = {
    int: int_at_least(0),
    float: number_in(-float("inf"), float("inf"), True, True),
    str: str,
}


def operating_point_arg(text: str) -> Any:
    """An argparse type: an :class:`~rts_tutorial.defence.operating_point.OperatingPoint` in its one spelling.

    ``fpr=<rate>`` must be one of the rates shipped defenders are calibrated for.

    :param text: what the user typed, e.g. ``paper`` or ``fpr=0.001``.
    """
    from rts_tutorial.config import DefenderConfig
    from rts_tutorial.defence.operating_point import SPELLING, OperatingPoint

    rules = [OperatingPoint.fpr(r).spec for r in DefenderConfig().rates]
    try:
        point = OperatingPoint.parse(text)
    except RTSInputError:
        point = None
    if point is None or (point.spec.startswith("fpr=") and point.spec not in rules):
        raise argparse.ArgumentTypeError(
            f"invalid choice: {text!r} (expected {SPELLING}, with a rate of {rules} or a value > 0)"
        )
    return point


def check_writable_dir(path: Path, name: str = "out") -> None:
    """Refuse a path that is a file, or a directory (or its nearest existing parent) we cannot write.

    :param path: the output directory asked for.
    :param name: the parameter's name, for the message.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise bad_value(name, str(path), "a directory (this is a file)")
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise bad_value(name, str(path), f"a directory path ({probe} is a file)")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise bad_value(name, str(path), f"a directory this user can write ({probe} is not writable)")
