"""Errors that teach: every bad input names the argument, the value and what was expected."""

from __future__ import annotations

from typing import Any

__all__ = ["RTSInputError", "ArtifactError", "bad_value"]


class RTSInputError(ValueError):
    """A user-supplied argument is invalid. The CLI turns this into exit code 2."""


class ArtifactError(RuntimeError):
    """A shipped or saved artifact is missing, tampered with or unreadable. CLI exit code 2."""


def bad_value(name: str, value: Any, expected: str) -> RTSInputError:
    """Build an :class:`RTSInputError` of the form ``name=value is invalid: expected ...``."""
    return RTSInputError(f"{name}={value!r} is invalid: expected {expected}")
