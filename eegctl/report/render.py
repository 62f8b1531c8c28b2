"""Render any result: the typed result (+ its arrays) -> the renderer of its kind.

Each kind has its renderer in ``eegctl.report.<kind>`` as
``render_<kind>(result, arrays, out, *, show_identifiers=False, result_path=None) -> Path``,
imported only when needed. Renderers draw from the result alone and never recompute the
science. :func:`render` takes a result in memory (what a pipeline just computed);
:func:`render_result` loads a saved one (``eegctl report``), version 1 included.
"""

from __future__ import annotations

import importlib
import inspect
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.errors import InputError
from eegctl.results.base import KINDS, load, load_arrays, read_json, result_file

__all__ = ["KINDS", "load_result", "read_result_json", "render", "render_result", "result_dir_of"]

read_result_json = read_json
"""The raw JSON object of a ``result.json`` (:func:`eegctl.results.read_json`)."""


def result_dir_of(path: str | os.PathLike[str]) -> Path:
    """The folder holding a result: ``path`` itself if a folder, else its parent."""
    return result_file(path).parent


def load_result(path: str | os.PathLike[str]) -> tuple[Any, dict[str, np.ndarray]]:
    """The typed result saved at ``path`` (``result.json`` or its folder) and its arrays
    (``{}`` if there is no ``arrays.npz``)."""
    return load(path), load_arrays(path)


def _renderer(kind: str) -> Any:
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
    fn = getattr(module, f"render_{kind}", None)
    if fn is None:
        raise InputError(f"Module {module_name} has no render_{kind} function.")
    return fn


def render(
    result: Any,
    arrays: Mapping[str, np.ndarray],
    out: str | os.PathLike[str],
    *,
    show_identifiers: bool = False,
    result_path: str | os.PathLike[str] | None = None,
) -> Path:
    """Write the HTML report of a typed result (dispatch on its ``KIND``); returns its path.

    Parameters
    ----------
    result : typed result (``eegctl.results``)
    arrays : mapping of str to ndarray
        The series saved beside it (``arrays.npz``).
    out : path
        Report file to write.
    show_identifiers : bool
        Include EDF header identifiers (patient name, ID, birth date, recording ID).
    result_path : path, optional
        The ``result.json`` the report links to (default: beside ``out``).
    """
    kind = type(result).KIND
    fn = _renderer(kind)
    out = Path(out)
    if next(iter(inspect.signature(fn).parameters)) == "result_dir":  # TODO(issue 15): until every kind is typed
        written = fn(Path(result_path).parent if result_path else out.parent, out=out, show_identifiers=show_identifiers)
    else:
        written = fn(result, arrays, out, show_identifiers=show_identifiers, result_path=result_path)
    return Path(written) if written is not None else out


def render_result(
    result_json: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    show_identifiers: bool = False,
) -> Path:
    """Render the HTML report of a saved result.

    Parameters
    ----------
    result_json : path
        ``result.json`` (or its folder); version-1 files are upgraded when loaded.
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
    p = result_file(result_json)
    out_path = Path(out) if out is not None else p.parent / "report.html"
    try:
        result, arrays = load_result(p)
    except ModuleNotFoundError:  # TODO(issue 15): a kind whose typed result is not written yet
        written = _renderer(read_json(p)["kind"])(p.parent, out=out_path, show_identifiers=show_identifiers)
        return Path(written) if written is not None else out_path
    return render(result, arrays, out_path, show_identifiers=show_identifiers, result_path=p)
