"""How a config field appears on the command line (:class:`Arg`), and the options commands share.

A field's default and help are on the field (:func:`rts_tutorial.fields.option`); an :class:`Arg` adds
what the command line needs besides. :data:`SHARED_ARGS` holds, by field name, the :class:`Arg` of the
options several commands have (where output goes, the fan-out, the victims, the recipes): a spec
states an :class:`Arg` only where its option differs (:meth:`rts_tutorial.commands.generate.Group.arg`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from rts_tutorial.commands.options import int_at_least, path_arg, subset_of
from rts_tutorial.config import RECIPES

__all__ = ["Arg", "lazy", "agents_arg", "PATH", "EPISODES_2", "SHARED_ARGS"]


@dataclass(frozen=True)
class Arg:
    """How one field appears on the command line, beyond its name, default and help.

    :param flag: the flag, when not ``--<prefix><field-name>``.
    :param aliases: further spellings of the flag.
    :param type: the argument type (default: by the default's type, :data:`~rts_tutorial.commands.options.TYPES`).
    :param choices: the values accepted, as a function (the package's constants import heavier modules).
    :param nargs: argparse's ``nargs``.
    """

    flag: str | None = None
    aliases: tuple[str, ...] = ()
    type: Callable[[str], Any] | None = None
    choices: Callable[[], Sequence[str]] | None = None
    nargs: str | None = None


def lazy(module: str, name: str) -> Callable[[], list[str]]:
    """Choices read from a package constant when the parser is built (its module imports heavier ones).

    :param module: e.g. ``rts_tutorial.victim.store``.
    :param name: e.g. ``AGENTS`` (a dict gives its sorted keys; a function, what it returns).
    """

    def choices() -> list[str]:
        value = getattr(importlib.import_module(module), name)
        value = value() if callable(value) else value
        return sorted(value) if isinstance(value, dict) else list(value)

    return choices


def agents_arg(text: str) -> tuple[str, ...]:
    """An argparse type: a comma-separated subset of the poisoned victims (``early``, ``late``, pool runs).

    :param text: what the user typed.
    """
    from rts_tutorial.victim.pool import poisoned_victims

    return subset_of(poisoned_victims())(text)


#: How a path option is typed.
PATH = Arg(type=path_arg)
#: At least two episodes (a 95% interval needs several).
EPISODES_2 = Arg(type=int_at_least(2))
_PATHS = ("out", "run", "runs_dir", "data_dir", "clean_run")

#: The options of the same meaning in several commands, by field name (a spec's own ``args`` win).
SHARED_ARGS: Mapping[str, Arg] = {
    **dict.fromkeys(_PATHS, PATH),
    "workers": Arg(type=int_at_least(1, maximum=64)),
    "executor": Arg(choices=lazy("rts_tutorial.executors", "EXECUTORS")),
    "agents": Arg(type=agents_arg),
    "recipes": Arg(type=subset_of(tuple(RECIPES))),
    "trigger": Arg(choices=lazy("rts_tutorial.attack", "TRIGGER_PRESETS")),
}
