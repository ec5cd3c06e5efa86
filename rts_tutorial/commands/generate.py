"""The argument parser, generated from the commands' config dataclasses; and the way back.

A command is a :class:`Spec`: its name, its help, and :class:`Group` s of dataclass fields exposed
as options. Every option's default and help text come from its field (declared with
:func:`rts_tutorial.fields.option`); the spec adds only what the command line needs besides (a flag
that differs from ``--<field-name>``, an argument type, choices, ``nargs``). From a spec,
:func:`add_command` adds the sub-parser, :func:`config_of` builds the command's config back from the
parsed arguments, :func:`flags_of` maps each parameter to its flag (for error messages) and
:func:`command_line` writes the command line that gives a config (for manifests).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import re
import shlex
from collections.abc import Callable, Mapping, Sequence
from dataclasses import MISSING, dataclass, field
from typing import Any

from rts_tutorial.commands.arguments import SHARED_ARGS, Arg
from rts_tutorial.commands.options import TYPES, int_list

__all__ = ["Group", "Spec", "around", "described", "add_command", "config_of", "flags_of", "command_line"]


@dataclass(frozen=True)
class Group:
    """Fields of one dataclass exposed as options.

    :param cls: the dataclass.
    :param names: the fields exposed, in order (default: every field).
    :param into: the field of the command's config this group's dataclass fills (``None``: the
        command's config itself).
    :param prefix: prefix of the flags and destinations (keeps two dataclasses' fields apart).
    :param args: per field, what :class:`~rts_tutorial.commands.arguments.Arg` adds (beyond the shared ones).
    """

    cls: type
    names: tuple[str, ...] | None = None
    into: str | None = None
    prefix: str = ""
    args: Mapping[str, Arg] = field(default_factory=dict)

    def fields(self) -> list[dataclasses.Field[Any]]:
        """The exposed fields, in order."""
        by_name = {f.name: f for f in dataclasses.fields(self.cls)}
        return [by_name[n] for n in self.names] if self.names is not None else list(by_name.values())

    def arg(self, name: str) -> Arg:
        """What the command line adds to field ``name``: this group's :class:`Arg` for it, else the shared one
        (:data:`~rts_tutorial.commands.arguments.SHARED_ARGS`), else nothing.

        :param name: a field of :attr:`cls`.
        """
        return self.args.get(name) or SHARED_ARGS.get(name) or Arg()

    def flag(self, name: str) -> str:
        """The flag of field ``name``.

        :param name: a field of :attr:`cls`.
        """
        return self.arg(name).flag or "--" + (self.prefix + name).replace("_", "-")


@dataclass(frozen=True)
class Spec:
    """A command: its name, its help, its config dataclass and the groups of its options.

    :param name: the sub-command, e.g. ``evaluate``.
    :param help: one line for ``--help``.
    :param config: the command's config dataclass (what its ``run`` takes).
    :param groups: its options, in the order ``--help`` lists them.
    :param aliases: parameter names library code uses that stand for one of the fields (e.g. ``run_dir``
        for ``out``), for :func:`flags_of`.
    :param run: what runs it, ``module.function`` in :mod:`rts_tutorial.commands` (imported when the CLI
        is built; the function takes the config and returns the exit code).
    """

    name: str
    help: str
    config: type
    groups: tuple[Group, ...]
    aliases: Mapping[str, str] = field(default_factory=dict)
    run: str = ""

    def runner(self) -> Callable[[Any], int]:
        """The function that runs the command (:attr:`run`: ``module.function`` in :mod:`rts_tutorial.commands`)."""
        module, _, name = self.run.rpartition(".")
        return getattr(importlib.import_module(f"rts_tutorial.commands.{module}"), name)

    @classmethod
    def around(cls, name: str, command: type, config: Group, *, run: str, head: tuple[str, ...] = ("out",)) -> Spec:
        """A command whose options stand around one config's (:func:`around`), described by its docstring
        (:func:`described`).

        :param name: the sub-command.
        :param command: the command's config dataclass.
        :param config: the stage config's group.
        :param run: what runs it (:attr:`run`).
        :param head: the command's fields listed first.
        """
        return cls(name, described(command, name), command, around(command, config, head), run=run)


def around(command: type, config: Group, head: tuple[str, ...] = ("out",)) -> tuple[Group, ...]:
    """The groups of a command whose own options stand around one config's: ``head``, ``config``, then the
    command's other fields in the order it declares them (its flags).

    :param command: the command's config dataclass.
    :param config: the stage config's group (its :attr:`Group.into` names the command's field it fills).
    :param head: the command's fields listed first (where the output goes).
    """
    tail = tuple(f.name for f in dataclasses.fields(command) if f.name not in (*head, config.into))
    return (Group(command, head), config, Group(command, tail))


def described(command: type, name: str) -> str:
    """A command's one-line help: the first paragraph of its config's docstring, less the leading name.

    :param command: a config dataclass whose docstring starts with the command's name in double back-quotes and
        a colon.
    :param name: the command's name (the docstring must start with it).

    >>> class C:
    ...     '''``c``: does a thing,
    ...     in two lines.
    ...
    ...     More.'''
    >>> described(C, "c")
    'does a thing, in two lines'
    """
    first = " ".join(re.split(r"\n\s*\n", inspect.getdoc(command) or "")[0].split())
    lead = f"``{name}``: "
    if not first.startswith(lead):
        raise ValueError(f"the docstring of {command.__name__} should start with {lead!r}, not {first[:40]!r}")
    return first[len(lead) :].rstrip(".")


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not MISSING:
        return f.default
    return f.default_factory() if f.default_factory is not MISSING else MISSING


def _shown(value: Any) -> str:
    return ",".join(map(str, value)) if isinstance(value, (tuple, list)) else str(value)


def _add_field(p: argparse.ArgumentParser, group: Group, f: dataclasses.Field[Any]) -> None:
    arg, default, flag = group.arg(f.name), _default(f), group.flag(f.name)
    names, dest, text = [flag, *arg.aliases], group.prefix + f.name, f.metadata.get("help", "")
    if isinstance(default, bool):
        what = "turns it off" if default else "turns it on"
        action = "store_false" if default else "store_true"
        p.add_argument(*names, dest=dest, action=action, help=f"{text} (the flag {what})".replace("%", "%%"))
        return
    kw: dict[str, Any] = {"dest": dest, "nargs": arg.nargs}
    if default is MISSING:
        kw["required"] = True
    else:
        kw["default"] = default
        text += f" (default: {_shown(default)})" if default not in (None, []) else ""
    if arg.choices is not None:
        kw["choices"] = list(arg.choices())
    else:
        kw["metavar"] = flag.lstrip("-").upper().replace("-", "_")
    kind = arg.type or (int_list(1) if isinstance(default, tuple) else TYPES.get(type(default)))
    if kind is not None:
        kw["type"] = kind
    p.add_argument(*names, help=text.replace("%", "%%"), **kw)


def add_command(sub: Any, spec: Spec) -> argparse.ArgumentParser:
    """Add the sub-parser of ``spec``: one option per exposed field.

    :param sub: what ``ArgumentParser.add_subparsers`` returned.
    :param spec: the command.
    """
    p = sub.add_parser(spec.name, help=spec.help, description=spec.help)
    for group in spec.groups:
        for f in group.fields():
            _add_field(p, group, f)
    return p


def config_of(spec: Spec, a: argparse.Namespace) -> Any:
    """The command's config, built from the parsed arguments (each dataclass checks its own fields).

    :param spec: the command.
    :param a: what its sub-parser returned.
    """
    values: dict[str | None, dict[str, Any]] = {}
    classes: dict[str | None, type] = {}
    for group in spec.groups:  # a dataclass may be spread over several groups: collect, then build once
        values.setdefault(group.into, {}).update({f.name: getattr(a, group.prefix + f.name) for f in group.fields()})
        classes[group.into] = group.cls
    own = values.pop(None, {})
    own.update({into: classes[into](**kw) for into, kw in values.items()})
    return spec.config(**own)


def flags_of(spec: Spec) -> dict[str, str]:
    """Each parameter name a message may use -> the command's flag for it.

    A field is known by its name and by its prefixed name (``poison_every``); the first group to
    expose a name wins; :attr:`Spec.aliases` add the library's names for fields.

    :param spec: the command.
    """
    out: dict[str, str] = {}
    for group in spec.groups:
        for f in group.fields():
            out.setdefault(f.name, group.flag(f.name))
            out.setdefault(group.prefix + f.name, group.flag(f.name))
    out.update({alias: out[name] for alias, name in spec.aliases.items() if name in out})
    return out


def command_line(spec: Spec, config: Any, skip: Sequence[str] = ()) -> str:
    """The command line that runs ``spec`` with ``config`` (every exposed option, written out).

    :param spec: the command.
    :param config: its config, e.g. from :func:`config_of`.
    :param skip: fields left out (e.g. where the output goes).
    """
    words = ["python -m rts_tutorial", spec.name]
    for group in spec.groups:
        source = config if group.into is None else getattr(config, group.into)
        for f in group.fields():
            if f.name in skip:
                continue
            value = getattr(source, f.name)
            if isinstance(value, bool):
                words += [group.flag(f.name)] if value != _default(f) else []
            elif group.arg(f.name).nargs in ("+", "*"):
                words += [group.flag(f.name), *(shlex.quote(str(v)) for v in value)]
            elif value is not None:
                words += [group.flag(f.name), shlex.quote(_shown(value))]  # a path with a space stays one word
    return " ".join(words)
