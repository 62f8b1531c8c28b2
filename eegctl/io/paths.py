"""Safe output paths built from names that come from input files (channel labels, file names)."""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

from eegctl.errors import InputError

__all__ = ["safe_name", "output_dir", "check_out_folder", "check_out_file"]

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


def _first_existing(path: Path) -> Path | None:
    """The nearest of ``path`` and its parents that exists (``None`` when none does)."""
    for p in (path, *path.parents):
        if p.exists():
            return p
    return None


def check_out_folder(out: str | os.PathLike, *, flag: str = "--out") -> None:
    """Refuse, before any work, an output folder that cannot be one.

    ``out`` (or the nearest existing folder above it) must be a folder: an existing file, or a
    path below a file, raises :class:`~eegctl.errors.InputError` naming ``flag``.
    """
    path = Path(out)
    found = _first_existing(path)
    if found is not None and not found.is_dir():
        where = "is a file" if found == path else f"is below the file {found}"
        raise InputError(f"{flag} {path} {where}; give a folder (it is created if missing).")


def check_out_file(out: str | os.PathLike, *, flag: str = "--out") -> None:
    """Refuse, before any work, an output file path that cannot be written.

    An existing file is a legitimate overwrite; an existing folder, or a path below a file,
    raises :class:`~eegctl.errors.InputError` naming ``flag``.
    """
    path = Path(out)
    if path.is_dir():
        raise InputError(f"{flag} {path} is a folder; give the report file to write, e.g. {path / 'report.html'}.")
    found = _first_existing(path.parent)
    if found is not None and not found.is_dir():
        raise InputError(f"{flag} {path} is below the file {found}; give a path in a folder.")
