"""Typed errors for user mistakes.

Every error raised for bad input derives from :class:`EegctlError`. Its message says what
was wrong, what was expected, the value received and how to fix it. The CLI turns these into
one line on stderr and exit code 2; library users catch them like any ``ValueError``.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "EegctlError",
    "InputError",
    "ConfigError",
    "ModelError",
    "suggest",
    "check_option",
]


class EegctlError(ValueError):
    """Base class of every error eegctl raises for a user mistake or unusable input."""


class InputError(EegctlError):
    """An input file (EDF, summary, annotation, result) is missing, unreadable or unusable."""


class ConfigError(EegctlError):
    """A configuration value or pipeline file is invalid.

    ``key`` is the dotted setting the message is about (``control.gain``), when there is one:
    the CLI names the flag instead (``--gain``) when the value came from a flag.
    """

    def __init__(self, message: str, *, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


class ModelError(EegctlError):
    """A fitted model cannot be used (degenerate, ill-conditioned, diverging)."""


def suggest(value: str, options: Iterable[str], *, n: int = 3) -> str:
    """Return a ``" Did you mean ...?"`` phrase for the closest matches, or ``""``.

    Matching is case-insensitive.
    """
    options = list(options)
    lowered = {o.lower(): o for o in options}
    matches = difflib.get_close_matches(value.lower(), list(lowered), n=n, cutoff=0.5)
    if not matches:
        return ""
    quoted = ", ".join(repr(lowered[m]) for m in matches)
    return f" Did you mean {quoted}?"


def check_option(name: str, value: str, allowed: Iterable[str]) -> str:
    """Check that ``value`` is one of ``allowed``; raise :class:`ConfigError` otherwise."""
    allowed = list(allowed)
    if value not in allowed:
        raise ConfigError(
            f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}."
            + suggest(str(value), allowed),
            key=name,
        )
    return value
