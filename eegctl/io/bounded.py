"""Bounded reads of the small files beside a recording (summaries, annotation lists, tables).

Every such file is opened only if it is a regular file (a FIFO, a device or a folder is
refused before it is opened, so nothing blocks), and is read only up to a size limit:

================================  ============  ===========================================
file                              limit         constant
================================  ============  ===========================================
CHB-MIT ``chbNN-summary.txt``     4 MiB         :data:`MAX_SUMMARY_BYTES`
Siena list, TUH ``.csv_bi``       4 MiB         :data:`MAX_LIST_BYTES`
WFDB ``.seizures``                16 MiB        :data:`MAX_ANNOTATION_BYTES`
BIDS ``*.tsv``                    16 MiB        :data:`MAX_TABLE_BYTES`
================================  ============  ===========================================

The published files are kilobytes (the largest CHB-MIT summary is 13 kB), so the limits
leave room by three orders of magnitude while keeping memory bounded.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from eegctl.errors import InputError

__all__ = [
    "MAX_SUMMARY_BYTES", "MAX_LIST_BYTES", "MAX_ANNOTATION_BYTES", "MAX_TABLE_BYTES",
    "is_regular_file", "read_bounded", "read_annotation_text",
]

MAX_SUMMARY_BYTES = 4 * 2**20
MAX_LIST_BYTES = 4 * 2**20
MAX_ANNOTATION_BYTES = 16 * 2**20
MAX_TABLE_BYTES = 16 * 2**20


def is_regular_file(path: str | os.PathLike) -> bool:
    """True for a regular file (following symlinks); False for FIFOs, devices, folders, missing paths."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def read_bounded(path: Path, what: str, limit: int) -> bytes:
    """The bytes of ``path``: a regular file of at most ``limit`` bytes (else InputError).

    The file is opened without blocking and checked again once open (it may be swapped for
    a FIFO between the two looks), and at most ``limit + 1`` bytes are read.
    """
    if not is_regular_file(path):
        raise InputError(f"{what} {os.fspath(path)!r} is not a regular file.")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise InputError(f"cannot read {path.name}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{what} {os.fspath(path)!r} is not a regular file.")
        if st.st_size > limit:
            raise InputError(f"{path.name}: {st.st_size} bytes is more than a {what} holds ({limit} at most).")
        try:
            raw = fh.read(limit + 1)
        except OSError as exc:
            raise InputError(f"cannot read {path.name}: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise InputError(f"{path.name}: more than {limit} bytes, more than a {what} holds.")
    return raw


def read_annotation_text(path: Path, what: str, limit: int = MAX_LIST_BYTES) -> str:
    """The text of an annotation file (:func:`read_bounded`), refused if it holds NUL bytes."""
    raw = read_bounded(path, what, limit)
    if b"\x00" in raw:
        raise InputError(f"{path.name} is not a text file (NUL bytes); give the {what} as published.")
    return raw.decode("utf-8-sig", errors="replace")
