"""The content blocks of a report page: plain data (formatted text, flags) for the macros of
``templates/blocks.html``, which escape it. Nothing here produces markup (:func:`esc` is kept
for callers that need escaped text outside the templates)."""

from __future__ import annotations

import html
import os
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Cell", "esc", "flatten", "format_value", "keeps_index", "kv", "paragraphs", "table"]


@dataclass(frozen=True)
class Cell:
    """A table cell that is more than a value: ``text``, shown as a link to ``href`` (a page
    anchor such as ``#s-channel-fp1``) and/or after an image ``img`` (a dict with ``src``,
    ``alt``, ``width``, ``height``, as :class:`eegctl.report.figures.Encoded` gives)."""

    text: str
    href: str | None = None
    img: Mapping[str, Any] | None = None


def esc(value: Any) -> str:
    """Escape any value for HTML text or attribute content (``&<>"'`` all escaped)."""
    return html.escape(value if isinstance(value, str) else str(value), quote=True)


def format_value(value: Any, *, precision: int = 4) -> str:
    """Format a cell value as plain text (not yet escaped).

    Floats use ``precision`` significant digits, None/NaN become an em dash, lists of scalars are
    comma-joined, nested containers are shown compactly.
    """
    if value is None:
        return "\u2014"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        f = float(value)
        if np.isnan(f):
            return "\u2014"
        if np.isinf(f):
            return "\u221e" if f > 0 else "\u2212\u221e"
        if f == 0:
            return "0"
        return f"{f:.{precision}g}"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return ", ".join(format_value(v, precision=precision) for v in value) or "(empty)"
    if isinstance(value, Mapping):
        return "; ".join(f"{k}: {format_value(v, precision=precision)}" for k, v in value.items())
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


def is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def paragraphs(text: str) -> list[str]:
    parts = re.split(r"\n\s*\n", str(text).strip())
    return [" ".join(p.split()) for p in parts if p.strip()]


def keeps_index(df: pd.DataFrame) -> bool:
    import pandas as pd

    return df.index.name is not None or not isinstance(df.index, pd.RangeIndex)


def _cell(value: Any, num: bool, precision: int) -> dict[str, Any]:
    if isinstance(value, Cell):
        return {"text": value.text, "num": False, "href": value.href, "img": value.img}
    return {"text": format_value(value, precision=precision), "num": num, "href": None, "img": None}


def table(
    rows: Sequence[Mapping[str, Any]] | pd.DataFrame, caption: str | None, *, precision: int,
    row_ids: Sequence[str] | None = None, css: str = "",
) -> dict[str, Any]:
    """The table block: column names with a numeric flag, and the cells as formatted text.

    Numbers are right-aligned and text left-aligned, cell by cell; an empty cell of a numeric
    column ("-") aligns with the numbers. A :class:`Cell` value carries a link or an image;
    ``row_ids`` gives each row an anchor id (links can point at it)."""
    pd = sys.modules.get("pandas")  # a DataFrame means pandas is loaded already
    if pd is not None and isinstance(rows, pd.DataFrame):
        df = rows.reset_index() if keeps_index(rows) else rows
        columns = [str(c) for c in df.columns]
        records = [dict(zip(columns, r, strict=True)) for r in df.itertuples(index=False)]
    else:
        records = [{str(k): v for k, v in r.items()} for r in rows]
        columns = list(dict.fromkeys(k for r in records for k in r))
    cols = [
        {"name": c, "num": any(r.get(c) is not None for r in records)
         and all(is_number(r.get(c)) or r.get(c) is None for r in records)}
        for c in columns
    ]
    cells = [
        [_cell(r.get(c), is_number(r.get(c)) or (r.get(c) is None and bool(col["num"])), precision)
         for c, col in zip(columns, cols, strict=True)]
        for r in records
    ]
    ids = list(row_ids) if row_ids is not None else [None] * len(cells)
    return {"kind": "table", "caption": caption, "css": css, "columns": cols, "rows": cells,
            "ids": ids}


def kv(groups: Sequence[tuple[str | None, Sequence[tuple[Any, Any]]]], caption: str | None,
        *, css: str = "kv", head: tuple[str, str] | None = None) -> dict[str, Any]:
    """A key/value table block; each group is (name or None, [(key, value), ...])."""
    text = [(name, [(str(k), format_value(v, precision=10)) for k, v in pairs])
            for name, pairs in groups]
    return {"kind": "kv", "caption": caption, "css": css, "head": head, "groups": text}


def flatten(d: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and v:
            out.extend(flatten(v, key + "."))
        else:
            out.append((key, v))
    return out
