"""Safe output paths built from names that come from input files (channel labels, file names)."""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

from eegctl.errors import InputError

__all__ = ["safe_name", "output_dir"]

_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def safe_name(name: str, *, max_len: int = 64) -> str:
    """A file-name-safe version of ``name``: ASCII letters, digits and ``._+-`` only.

    Path separators, ``..``, control characters and leading dots are removed; when anything
    had to change a short hash of the original is appended so distinct names stay distinct.
    """
    cleaned = _UNSAFE.sub("_", str(name)).strip("._") or "unnamed"
    cleaned = cleaned.replace("..", "_")[:max_len]
    if cleaned != name:
        digest = hashlib.sha1(str(name).encode("utf-8", "surrogatepass")).hexdigest()[:6]
        cleaned = f"{cleaned}-{digest}"
    return cleaned


def output_dir(out: str | os.PathLike, *parts: str) -> Path:
    """``out/part1/part2...`` with each part made safe; guaranteed to stay inside ``out``."""
    root = Path(out).resolve()
    path = root.joinpath(*(safe_name(p) for p in parts))
    if root != path and root not in path.resolve().parents:
        raise InputError(f"refusing to write outside the output folder {root}: {path}")
    return path
