"""Dataclass fields that carry their CLI help, and the small checks the config classes share.

:func:`option` declares a field with its help text; :func:`default_of` and :func:`help_of` read them
back (the CLI builds its options from them, :mod:`rts_tutorial.commands.generate`).
"""

from __future__ import annotations

from dataclasses import MISSING, asdict, field, fields
from typing import Any

import numpy as np

from rts_tutorial.errors import bad_value

__all__ = ["option", "default_of", "help_of", "json_ready", "check_ints", "check_choices"]


def option(default: Any, help: str) -> Any:  # noqa: A002 - mirrors argparse's keyword
    """A dataclass field with its CLI help text attached (``metadata["help"]``)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata={"help": help})
    return field(default=default, metadata={"help": help})


def default_of(cls: type, name: str) -> Any:
    """The default of field ``name`` of config dataclass ``cls``.

    :param cls: a config dataclass of this module.
    :param name: one of its field names.
    """
    f = next((f for f in fields(cls) if f.name == name), None)
    if f is None:
        raise KeyError(f"{cls.__name__} has no field {name!r}")
    return f.default_factory() if f.default is MISSING else f.default


def help_of(cls: type, name: str) -> str:
    """The help text of field ``name`` of config dataclass ``cls``, with its default appended.

    :param cls: a config dataclass of this module.
    :param name: one of its field names.
    """
    f = next(f for f in fields(cls) if f.name == name)
    return f"{f.metadata.get('help', '')} (default: {default_of(cls, name)})".replace("%", "%%")


def json_ready(config: Any) -> dict[str, Any]:
    """``asdict`` with top-level tuples as lists (what JSON gives back), so saved and live configs compare equal."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(config).items()}


def check_ints(obj: Any, names: tuple[str, ...], minimum: int) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
            raise bad_value(name, value, f"an integer >= {minimum}")


def check_choices(obj: Any, choices: dict[str, tuple[str, ...]]) -> None:
    """Refuse a field whose value is not one of its choices (``{field: allowed values}``), naming it."""
    for name, allowed in choices.items():
        if getattr(obj, name) not in allowed:
            raise bad_value(name, getattr(obj, name), f"one of {list(allowed)}")
