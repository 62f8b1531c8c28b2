"""Atomic file output: write to a temporary file in the target folder, flush, fsync, rename.

A reader (or a killed run) sees either the complete new file or none at all. The temporary
file is named ``.<name>.<host>.<pid>.<random>.tmp``: a later writer removes the leftover of a
writer that died (same host, PID no longer running) at once, and any other leftover once it
is older than :data:`STALE_TEMP_S` (another host's writer, or a PID reused by a live process).
"""

from __future__ import annotations

import json
import os
import socket
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = ["atomic_open", "clean_stale_temps", "forget_written", "temp_prefix", "write_text_atomic", "write_json_atomic",
           "write_npz_atomic", "written_files", "to_jsonable"]

_WRITTEN: dict[str, Any] = {"count": 0, "last": None}  # what this process completed (a stopped CLI run says it)


def written_files() -> tuple[int, Path | None]:
    """How many files :func:`atomic_open` completed in this process since :func:`forget_written`,
    and the last of them (None: none)."""
    return _WRITTEN["count"], _WRITTEN["last"]


def forget_written() -> None:
    """Start counting :func:`written_files` afresh (the CLI does at the start of a command)."""
    _WRITTEN.update(count=0, last=None)


def _host() -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in socket.gethostname())[:32] or "host"


def temp_prefix(path: str | os.PathLike) -> str:
    """The name prefix of this process's temporary siblings of ``path``: ``.<name>.<host>.<pid>.``."""
    return f".{Path(path).name}.{_host()}.{os.getpid()}."


@contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path`` for writing; rename it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_temps(path)
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the usual permissions
        os.replace(tmp, path)
        _WRITTEN.update(count=_WRITTEN["count"] + 1, last=path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


STALE_TEMP_S = 600.0
"""Age in seconds after which a leftover temporary file whose writer may still live is removed."""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def _writer_dead(name: str, prefix: str) -> bool:
    """True when the temporary file ``name`` (``<prefix><host>.<pid>.<random>.tmp``) names this
    host and a PID that runs no process."""
    parts = name[len(prefix):].split(".")
    if len(parts) < 4 or parts[0] != _host() or not parts[1].isdigit():
        return False  # another host's writer, or an older name without writer identity
    pid = int(parts[1])
    return pid != os.getpid() and not _pid_alive(pid)


def clean_stale_temps(path: str | os.PathLike, older_than_s: float = STALE_TEMP_S) -> int:
    """Remove temporary siblings ``.<name>.*.tmp`` of ``path`` left by a killed writer.

    A file of a dead writer (this host, its PID not running) goes at once; any other goes only
    once older than ``older_than_s``, so a concurrent writer's temporary file is never touched
    (a live PID may be a reused one: its old file still goes by age). Returns how many were
    removed.
    """
    import glob

    path = Path(path)
    prefix = f".{path.name}."
    cutoff = time.time() - older_than_s
    removed = 0
    for tmp in path.parent.glob(f"{glob.escape(prefix)}*.tmp"):
        try:
            if _writer_dead(tmp.name, prefix) or tmp.stat().st_mtime < cutoff:
                tmp.unlink()
                removed += 1
        except FileNotFoundError:
            pass
    return removed


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, paths and tuples to plain JSON types; NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        f = float(obj)
        return f if np.isfinite(f) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (numpy types converted, NaN as null)."""
    return write_text_atomic(path, json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n")


def write_npz_atomic(path: str | os.PathLike, arrays: dict[str, np.ndarray], *, compress: bool = False) -> Path:
    """Write an ``.npz`` of named arrays atomically (uncompressed by default: fast)."""
    save = np.savez_compressed if compress else np.savez
    with atomic_open(path, "wb") as fh:
        save(fh, **{k: np.asarray(v) for k, v in arrays.items()})  # type: ignore[arg-type]  # numpy's stubs type **kwds as allow_pickle
    return Path(path)
