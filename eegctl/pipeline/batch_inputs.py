"""Inputs of a batch: recordings named by paths, folders, glob patterns or object-store URLs.

Local paths are made absolute (workers may run elsewhere: give paths on a shared filesystem);
``scheme://`` URLs (through fsspec) are kept as URLs and streamed to a local temporary copy on
the worker that reads them (:func:`local_copy`).
"""

from __future__ import annotations

import contextlib
import glob
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from eegctl.errors import InputError
from eegctl.io.bounded import is_regular_file
from eegctl.io.formats import find_recordings, is_recording_name

__all__ = ["is_url", "expand_inputs", "local_copy"]


def is_url(s: str) -> bool:
    """An object-store URL (``s3://...``), not a local path (``file://`` counts as local)."""
    return "://" in s and not s.startswith("file://")


def expand_inputs(inputs: Iterable[str | os.PathLike[str]]) -> list[str]:
    """Recordings named by paths, folders and glob patterns.

    A folder is searched recursively for every format eegctl reads (``*.edf``, ``*.bdf``,
    ``*.vhdr``, ...; :func:`eegctl.io.formats.find_recordings`); a BIDS root gives its EEG
    recordings, without ``sourcedata/`` and ``derivatives/``.

    Returns the recordings in order, each once.

    Raises
    ------
    InputError
        A path that does not exist or is not a regular file (FIFO, device), or a pattern or
        folder that matches no recording. Only regular files are ever listed, so nothing is
        hashed or read before its header is checked on the worker.
    """
    found: list[str] = []
    for item in inputs:
        s = os.fspath(item).removeprefix("file://")
        if is_url(s):
            fs, root = _url_fs(s)
            proto = s.split("://", 1)[0]
            try:
                hits = fs.glob(root) if glob.has_magic(root) else [root]
            except (OSError, ValueError) as exc:  # no such bucket, no credentials, no network
                raise InputError(f"cannot list {s!r}: {' '.join(str(exc).split()) or type(exc).__name__}.") from None
            matched = [f"{proto}://{h}" for h in sorted(hits) if is_recording_name(h)]
        elif glob.has_magic(s):
            matched = [str(Path(p).resolve()) for p in sorted(glob.glob(s, recursive=True)) if Path(p).is_file()]
        elif Path(s).is_dir():
            matched = find_recordings(s)
        elif Path(s).exists():
            if not is_regular_file(s):  # a FIFO or a device would block, or never end, when read
                raise InputError(f"{s!r} is not a regular file (a pipe, a device or a socket); give an EEG "
                                 "recording file, a folder or a glob such as 'data/*.edf'.")
            matched = [str(Path(s).resolve())]
        else:
            raise InputError(f"recording not found: {s!r}; give an EDF file, a folder or a glob such as 'data/*.edf'.")
        if not matched:
            raise InputError(f"{s!r} matches no EDF recording (*.edf); check the pattern or folder.")
        found.extend(m for m in matched if m not in found)
    if not found:
        raise InputError("no recordings given; pass EDF files, folders or globs, e.g. eegctl batch 'data/*.edf'.")
    return found


def _url_fs(url: str):  # noqa: ANN202 - an fsspec file system and the path in it
    """The fsspec file system of ``url``; a scheme without its driver (``s3://`` without
    s3fs) or an unknown scheme is an :class:`InputError` saying what to install."""
    import fsspec

    try:
        return fsspec.core.url_to_fs(url)
    except ImportError as exc:
        raise InputError(f"cannot read {url!r}: {' '.join(str(exc).split())} (e.g. pip install s3fs for s3://).") from None
    except ValueError as exc:
        raise InputError(f"cannot read {url!r}: {' '.join(str(exc).split())}.") from None


@contextlib.contextmanager
def local_copy(path: str) -> Iterator[str]:
    """A local file for ``path``: itself, or an object-store URL streamed to a temporary file."""
    if not is_url(path):
        yield path
        return
    import fsspec

    with tempfile.TemporaryDirectory(prefix="eegctl-in-") as tmp:
        local = os.path.join(tmp, Path(path.split("://", 1)[1]).name)
        fsspec.open(path, "rb").fs.get(path, local)
        yield local
