"""The command-line interface: ``python -m rts_tutorial <command>``, one registry of commands.

Each command is a config dataclass and a ``run(config) -> int`` (:data:`COMMANDS`); its options are
generated from the dataclass's fields, so default and help text are written once, on the field
(:mod:`rts_tutorial.commands`). Every input is checked before long work starts; a bad one exits with
code 2 and a message naming the flag, the value and what was expected.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rts_tutorial.commands import defender_specs, specs, study_specs
from rts_tutorial.commands.generate import Spec, add_command, config_of, flags_of
from rts_tutorial.errors import ArtifactError, RTSInputError

__all__ = ["Command", "COMMANDS", "build_parser", "main", "message_for"]


@dataclass(frozen=True)
class Command:
    """One command: its :class:`~rts_tutorial.commands.generate.Spec` and what runs it.

    :param spec: its name, help and options (generated from its config dataclass).
    :param run: takes the config, returns the exit code.
    """

    spec: Spec
    run: Callable[[Any], int]


_SPECS = {**specs.SPECS, **defender_specs.SPECS, **study_specs.SPECS}
#: Every command, by name, in the order ``--help`` lists them: the pipeline's, the defenders', the studies'.
COMMANDS: dict[str, Command] = {name: Command(spec, spec.runner()) for name, spec in _SPECS.items()}


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command, generated from the commands' config dataclasses."""
    p = argparse.ArgumentParser(
        prog="python -m rts_tutorial", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS.values():
        add_command(sub, command.spec)
    return p


def message_for(error: RTSInputError, spec: Spec | None) -> str:
    """The message of a refused input, with each parameter the library named shown as the command's flag.

    ``name=value is invalid: expected ...``: ``name`` and every parameter quoted in backticks in what
    was expected become flags (``model_seed`` -> ``--model-seed``); a name that is no option of the
    command stays as it is.

    :param error: the error the library raised.
    :param spec: the command that ran (``None``: keep the library's names).
    """
    if error.name is None:
        return str(error)
    flags = flags_of(spec) if spec is not None else {}
    expected = re.sub(r"`(\w+)`", lambda m: flags.get(m.group(1), m.group(1)), error.expected)
    return f"{flags.get(error.name, error.name)}={error.value!r} is invalid: expected {expected}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns its exit code (2 for bad input or a bad artifact).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    """
    try:
        a = build_parser().parse_args(argv)
    except SystemExit as e:  # argparse already printed its message; usage errors are exit 2
        return int(e.code) if e.code is not None else 0
    command = COMMANDS[a.command]
    try:
        return command.run(config_of(command.spec, a))
    except RTSInputError as e:
        print(f"error: {message_for(e, command.spec)}", file=sys.stderr)
        return 2
    except ArtifactError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a path the system refuses (too long, no permission, no space): say which, no traceback
        print(f"error: {e.strerror or e}: {e.filename!r}" if e.filename else f"error: {e}", file=sys.stderr)
        return 2
