"""Errors that teach: every bad input names the parameter, the value and what was expected.

Library code names the *parameter* (``model_seed``, ``out``, ``env_id``); the command line
(:mod:`rts_tutorial.cli`) translates that name, and any other parameter the message quotes in
backticks (``"expected `recovery` resync"``), into the command's flags before it prints the error.
"""

from __future__ import annotations

from typing import Any

__all__ = ["RTSInputError", "ArtifactError", "bad_value"]


class RTSInputError(ValueError):
    """A user-supplied argument is invalid. The CLI turns this into exit code 2.

    :param message: the whole message.
    :param name: the parameter it is about (``None``: a message without one).
    :param value: the value refused.
    :param expected: what was expected instead.
    """

    def __init__(self, message: str, name: str | None = None, value: Any = None, expected: str = "") -> None:
        super().__init__(message)
        self.name, self.value, self.expected = name, value, expected


class ArtifactError(RuntimeError):
    """A shipped or saved artifact is missing, tampered with or unreadable. CLI exit code 2."""


def bad_value(name: str, value: Any, expected: str) -> RTSInputError:
    """Build an :class:`RTSInputError` of the form ``name=value is invalid: expected ...``.

    :param name: the parameter's name (the CLI shows its flag instead).
    :param value: the value refused.
    :param expected: what was expected; other parameters it names go in backticks.
    """
    return RTSInputError(f"{name}={value!r} is invalid: expected {expected}", name, value, expected)
