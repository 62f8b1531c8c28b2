"""Provenance recorded in every result: versions, command line, seeds, input hash."""

from __future__ import annotations

import hashlib
import os
import platform
import sys
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from eegctl._version import __version__
from eegctl.results.base import Provenance

__all__ = ["file_sha256", "versions", "provenance"]

_PACKAGES = ("numpy", "scipy", "scikit-learn", "mne", "pandas", "matplotlib", "seaborn", "edfio", "mne-bids", "jinja2")


def file_sha256(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """SHA-256 hex digest of a file, read in chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(chunk):
            h.update(block)
    return h.hexdigest()


def versions() -> dict[str, str]:
    """Versions of eegctl, Python and the scientific dependencies."""
    out = {"eegctl": __version__, "python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def provenance(command_line: list[str] | str | None = None, seeds: dict[str, Any] | None = None) -> Provenance:
    """The provenance of a result made now (``command_line`` default: ``sys.argv`` when run as eegctl)."""
    if command_line is None:
        command_line = ["eegctl", *sys.argv[1:]] if sys.argv and sys.argv[0].endswith("eegctl") else None
    if isinstance(command_line, list):
        import shlex

        command_line = shlex.join(str(c) for c in command_line)
    return Provenance(
        command_line=command_line,
        seeds=dict(seeds or {}),
        versions=versions(),
        created=datetime.now(UTC).isoformat(timespec="seconds"),
        platform=platform.platform(),
    )
