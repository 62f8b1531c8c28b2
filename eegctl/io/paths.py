"""Safe output paths built from names that come from input files (channel labels, file names)."""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from eegctl.errors import InputError

__all__ = ["safe_name", "output_dir", "check_out_folder", "check_out_file", "config_folder"]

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


# Settings whose value names itself (``paper``, ``oracle``); others show as ``<name>-<value>``.
_NAMED_BY_VALUE = {"estimator", "noise_mode", "normalize", "perturbation_law"}
_NAMED_BY_KEY = {"model", "summary"}  # paths: the key says it, the hash tells them apart


def _leaves(d: Mapping[str, Any], prefix: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], Any]]:
    for k, v in d.items():
        if isinstance(v, Mapping):
            yield from _leaves(v, (*prefix, k))
        else:
            yield (*prefix, k), v


def _words(key: str, value: Any) -> str:
    leaf = key.replace("_", "-")
    if isinstance(value, bool):
        return leaf if value else f"no-{leaf}"
    if key in _NAMED_BY_KEY:
        return leaf
    if isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
        return "-".join(value)  # channels, cases: the names themselves
    if key in _NAMED_BY_VALUE and isinstance(value, str):
        return value
    return f"{leaf}-{value}"


def config_folder(kind: str, config: Mapping[str, Any], default: Mapping[str, Any]) -> str:
    """The output folder name of a run of ``kind`` with the results-changing ``config``.

    ``kind`` itself (``identify``, ``validate``) when ``config`` equals ``default`` (what the
    command runs with no option); otherwise ``kind-<what differs>-<hash>``, e.g.
    ``identify-paper-regimes-FP1-F7-3f2a1c``: readable from the settings that differ (in
    ``config``'s order) and stable, the short hash of the whole ``config`` telling apart
    configurations whose readable part is alike. Re-running a configuration reuses its folder;
    another configuration never writes into it. Both mappings are nested JSON-able dicts.
    """
    base = dict(_leaves(default))
    named = [_words(key[-1], v) for key, v in _leaves(config) if key not in base or base[key] != v]
    if not named:
        return kind
    blob = json.dumps(config, sort_keys=True, default=str).encode()
    digest = hashlib.sha256(blob).hexdigest()[:6]
    readable = re.sub(r"[^A-Za-z0-9.+-]+", "-", "-".join(named)).replace("..", ".")[:48].strip("-.")
    return f"{kind}-{readable}-{digest}" if readable else f"{kind}-{digest}"
