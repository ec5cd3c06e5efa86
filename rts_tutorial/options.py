"""Command-line options built from the config dataclasses, and argument types that explain themselves.

:func:`add_config_args` adds one option per field of a :mod:`rts_tutorial.config` dataclass, with
that field's default and help text; :func:`config_from_args` builds the dataclass back. The types
(:func:`int_at_least`, :func:`number_in`, :func:`int_list`, :func:`subset_of`) make argparse refuse
a bad value with exit 2 and a message naming the argument, the value and what was expected.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from rts_tutorial.config import default_of, help_of
from rts_tutorial.errors import bad_value

__all__ = [
    "int_at_least",
    "number_in",
    "int_list",
    "subset_of",
    "POSITIVE",
    "add_config_args",
    "config_from_args",
    "check_writable_dir",
]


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
_TYPES: dict[type, Callable[[str], Any]] = {
    int: int_at_least(0),
    float: number_in(-float("inf"), float("inf"), True, True),
    str: str,
}


def add_config_args(
    p: argparse.ArgumentParser,
    cls: type,
    names: Sequence[str],
    flags: dict[str, str] | None = None,
    prefix: str = "",
    types: dict[str, Callable[[str], Any]] | None = None,
) -> None:
    """Add one option per config field, with the field's default and help text.

    :param p: the sub-command's parser.
    :param cls: a config dataclass of :mod:`rts_tutorial.config`.
    :param names: the fields to expose.
    :param flags: option names that differ from ``--<field-name>``.
    :param prefix: prefix of the option's destination (to keep two configs apart).
    :param types: argument types that differ from the default's type.
    """
    flags, types = flags or {}, types or {}
    for name in names:
        default = default_of(cls, name)
        flag = flags.get(name, "--" + (prefix + name).replace("_", "-"))
        dest = prefix + name
        if isinstance(default, bool):
            what = "turns it off" if default else "turns it on"
            text = f"{help_of(cls, name).rsplit(' (default:', 1)[0]} (the flag {what})"
            p.add_argument(flag, dest=dest, action="store_false" if default else "store_true", help=text)
            continue
        kind = types.get(name) or (int_list(1) if isinstance(default, tuple) else _TYPES[type(default)])
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
        p.add_argument(
            flag,
            dest=dest,
            type=kind,
            default=default,
            metavar=flag.lstrip("-").upper().replace("-", "_"),
            help=help_of(cls, name).replace(f"(default: {default})", f"(default: {shown})"),
        )


def config_from_args(cls: type, a: argparse.Namespace, prefix: str = "", **extra: Any) -> Any:
    """Build config ``cls`` from the options :func:`add_config_args` added (plus ``extra`` fields).

    :param cls: the config dataclass.
    :param a: the parsed arguments.
    :param prefix: the prefix used when adding them.
    :param extra: more fields, by name.
    """
    kw = {f.name: getattr(a, prefix + f.name) for f in fields(cls) if hasattr(a, prefix + f.name)}
    kw.update(extra)
    return cls(**kw)


def check_writable_dir(path: Path, name: str) -> None:
    """Refuse a path that is a file, or a directory (or its nearest existing parent) we cannot write.

    :param path: the output directory asked for.
    :param name: the argument's name, for the message.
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
