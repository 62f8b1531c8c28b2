"""Re-render any saved result: load ``result.json`` (+ ``arrays.npz``) and dispatch on its kind.

Each kind has its renderer in ``eegctl.report.<kind>`` as
``render_<kind>(result_dir, out=None, *, show_identifiers=False) -> Path``; it is imported only
when needed. Renderers draw from the saved result alone and never recompute the science.
"""

from __future__ import annotations

import importlib
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.errors import InputError, suggest

__all__ = ["KINDS", "load_result", "read_result_json", "render_result", "result_dir_of"]

#: Result kinds that have a renderer.
KINDS: tuple[str, ...] = ("identify", "control", "validate", "batch")

RESULT_NAME = "result.json"
ARRAYS_NAME = "arrays.npz"


def _result_file(path: str | os.PathLike) -> Path:
    p = Path(path)
    if p.is_dir():
        p = p / RESULT_NAME
    return p


def result_dir_of(path: str | os.PathLike) -> Path:
    """The folder holding a result: ``path`` itself if a folder, else its parent."""
    return _result_file(path).parent


def read_result_json(path: str | os.PathLike) -> dict[str, Any]:
    """Read and minimally validate ``result.json`` (a file, or a folder containing one).

    Raises
    ------
    InputError
        If the file is missing, unreadable, not JSON, not an object, or has no string ``kind``.
    """
    p = _result_file(path)
    if not p.is_file():
        raise InputError(
            f"Result file {str(p)!r} does not exist. Expected the result.json written by an "
            "eegctl command (e.g. reports/<recording>/identify/result.json); check the path."
        )
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"Cannot read result file {str(p)!r}: {exc}.") from exc
    try:
        result = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"Result file {str(p)!r} is not valid JSON ({exc.msg} at line {exc.lineno}, "
            f"column {exc.colno}). It may be truncated or edited by hand; re-run the command "
            "that produced it."
        ) from exc
    if not isinstance(result, dict):
        raise InputError(
            f"Result file {str(p)!r} must hold a JSON object with a 'kind' key, got a JSON "
            f"{type(result).__name__}."
        )
    kind = result.get("kind")
    if not isinstance(kind, str) or not kind:
        raise InputError(
            f"Result file {str(p)!r} has no 'kind' (expected one of {', '.join(KINDS)}), got "
            f"{kind!r}. Is this an eegctl result.json?"
        )
    return result


def load_result(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Load ``result.json`` and, if present, ``arrays.npz`` beside it.

    Parameters
    ----------
    path : path
        The ``result.json`` file or the folder that contains it.

    Returns
    -------
    result : dict
        The parsed JSON.
    arrays : dict of str to numpy.ndarray
        The arrays of ``arrays.npz`` (loaded eagerly, no pickles); empty if there is none.
    """
    p = _result_file(path)
    result = read_result_json(p)
    npz = p.parent / ARRAYS_NAME
    arrays: dict[str, np.ndarray] = {}
    if npz.is_file():
        try:
            with np.load(npz, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise InputError(
                f"Array file {str(npz)!r} beside the result cannot be read ({exc}). It may be "
                "truncated; re-run the command that produced it."
            ) from exc
    return result, arrays


def render_result(
    result_json: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    show_identifiers: bool = False,
) -> Path:
    """Render the HTML report of a saved result.

    Parameters
    ----------
    result_json : path
        ``result.json`` (or its folder).
    out : path, optional
        Report file to write; default ``report.html`` beside the result.
    show_identifiers : bool
        Include EDF header identifiers (patient name, ID, birth date, recording ID).

    Returns
    -------
    Path
        The written report.

    Raises
    ------
    InputError
        Missing or invalid result file, or a kind with no renderer.
    """
    p = _result_file(result_json)
    result = read_result_json(p)
    kind = result["kind"]
    if kind not in KINDS:
        raise InputError(
            f"Result file {str(p)!r} has kind {kind!r}, which has no report renderer; expected "
            f"one of {', '.join(map(repr, KINDS))}.{suggest(kind, KINDS)}"
        )
    module_name = f"eegctl.report.{kind}"
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise
        raise InputError(
            f"No renderer for result kind {kind!r} is installed in this eegctl version "
            f"(module {module_name} is missing); upgrade eegctl."
        ) from exc
    render = getattr(module, f"render_{kind}", None)
    if render is None:
        raise InputError(f"Module {module_name} has no render_{kind} function.")
    out_path = Path(out) if out is not None else p.parent / "report.html"
    written = render(p.parent, out=out_path, show_identifiers=show_identifiers)
    return Path(written) if written is not None else out_path
