"""Self-contained HTML reports: one builder shared by every eegctl command.

A :class:`Report` is built from a saved result (the ``result.json`` dictionary) and filled by a
kind-specific renderer with a clinician summary and researcher sections (text, equations,
tables, figures, CSV exports). :meth:`Report.write` produces one HTML file that needs nothing
else to be read: the stylesheet is inline, figures are PNG data URIs, there is no script and no
external URL (a Content-Security-Policy forbids both), and it prints cleanly.

Safety: every string handed to the builder (channel labels, annotation text, file names,
configuration and result values) is HTML-escaped, so a label ``<script>alert(1)</script>``
appears as text. EDF header identifiers (``result["input"]["identifiers"]``) are shown only when
``show_identifiers=True``.

Layout of the page: title, summary (plain-language paragraphs and a warnings box), table of
contents, the renderer's sections (h2, with h3 subsections), then "Configuration" and
"Provenance", which the report adds itself from the result.
"""

from __future__ import annotations

import base64
import html
import io
import logging
import os
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from eegctl.io.atomic import write_text_atomic

__all__ = ["Report", "Section", "esc", "format_value", "safe_filename"]

log = logging.getLogger("eegctl")

#: Deepest heading level a section may have (h1 is the title; h2 sections; h3 subsections).
MAX_LEVEL = 3

_CSP = (
    "default-src 'none'; img-src data:; style-src 'unsafe-inline'; "
    "base-uri 'none'; form-action 'none'"
)


_INPUT_LABELS = {
    "path": "file",
    "sha256": "SHA-256 of the file",
    "sfreq": "sampling rate (Hz)",
    "n_channels": "channels in the file",
    "duration_s": "duration (s)",
}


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


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def safe_filename(name: str, *, suffix: str = "") -> str:
    """Turn ``name`` into a safe file name: letters, digits, ``.``, ``_``, ``-`` only.

    Path separators, spaces and markup characters become ``_``; leading dots are removed (no
    hidden files, no ``..``); the result is at most 100 characters and never empty.
    """
    base = str(name)
    if suffix and base.lower().endswith(suffix.lower()):
        base = base[: -len(suffix)]
    base = re.sub(r"[^A-Za-z0-9._-]+", "_", base)
    base = re.sub(r"\.{2,}", "_", base)
    base = re.sub(r"_+", "_", base).strip("._-")[:100].rstrip(".") or "data"
    return base + suffix


def _slug(title: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")
    return s[:60] or "section"


def _paragraphs(text: str) -> list[str]:
    parts = re.split(r"\n\s*\n", str(text).strip())
    return [" ".join(p.split()) for p in parts if p.strip()]


def _load_css() -> str:
    return resources.files("eegctl.report").joinpath("report.css").read_text(encoding="utf-8")


class Section:
    """A titled part of a :class:`Report`; created by :meth:`Report.section`.

    Content is rendered in the order it is added. Subsections (:meth:`subsection`) appear where
    they are created.
    """

    def __init__(self, report: Report, title: str, level: int) -> None:
        if level < 2 or level > MAX_LEVEL:
            raise ValueError(
                f"Section level must be 2 (h2) or 3 (h3), got {level}: the report outline is "
                "h1 (title) > h2 (sections) > h3 (subsections) only."
            )
        self.report = report
        self.title = str(title)
        self.level = level
        self.id = report._unique_id(self.title)
        self._items: list[str | Section] = []

    # -- structure ---------------------------------------------------------------------------
    def subsection(self, title: str) -> Section:
        """Add and return a subsection one heading level below this section."""
        if self.level >= MAX_LEVEL:
            raise ValueError(
                f"Section {self.title!r} is already at h{self.level}; the report outline stops "
                f"at h{MAX_LEVEL}. Add a new section or subsection at a higher level instead."
            )
        child = Section(self.report, title, self.level + 1)
        self._items.append(child)
        return child

    # -- content -----------------------------------------------------------------------------
    def text(self, text: str) -> Section:
        """Add plain text (escaped); blank lines separate paragraphs."""
        for p in _paragraphs(text):
            self._items.append(f"<p>{esc(p)}</p>")
        return self

    def bullets(self, items: Iterable[str]) -> Section:
        """Add a bulleted list of plain-text items (escaped)."""
        lis = "".join(f"<li>{esc(i)}</li>" for i in items)
        if lis:
            self._items.append(f"<ul>{lis}</ul>")
        return self

    def note(self, text: str, *, warning: bool = False) -> Section:
        """Add a highlighted note (``warning=True``: styled as a warning)."""
        cls = "callout warning" if warning else "callout"
        label = "Warning: " if warning else "Note: "
        self._items.append(
            f'<div class="{cls}"><p><strong>{label}</strong>{esc(" ".join(str(text).split()))}'
            "</p></div>"
        )
        return self

    def equation(self, text: str) -> Section:
        """Add an equation or formula as a monospace block (escaped, whitespace kept)."""
        self._items.append(f'<pre class="equation">{esc(str(text).strip(chr(10)))}</pre>')
        return self

    def table(
        self,
        rows: Sequence[Mapping[str, Any]] | pd.DataFrame,
        caption: str | None = None,
        *,
        precision: int = 4,
    ) -> Section:
        """Add a table from a list of row dicts or a DataFrame.

        Column headers are ``<th scope="col">``; numeric cells are right-aligned. A DataFrame with
        a named or non-default index shows the index as its first column.
        """
        self._items.append(_table_html(rows, caption, precision=precision))
        return self

    def figure(self, fig: Any, alt: str, caption: str | None = None) -> Section:
        """Embed a matplotlib figure as a PNG data URI (about 110 dpi) and close it.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            (or an object with a ``.figure`` attribute, such as a seaborn grid).
        alt : str
            Text alternative describing what the figure shows; required.
        caption : str, optional
            Shown under the figure.
        """
        if not isinstance(alt, str) or not alt.strip():
            raise ValueError(
                "figure() needs alt text describing what the figure shows (for screen readers "
                f"and when images are off), got {alt!r}."
            )
        fig = fig if hasattr(fig, "savefig") else getattr(fig, "figure", fig)
        buf = io.BytesIO()
        try:
            fig.savefig(buf, format="png", dpi=110, facecolor="white",
                        metadata={"Software": None})
        finally:
            _close(fig)
        png = buf.getvalue()
        width, height = _png_size(png)
        data = base64.b64encode(png).decode("ascii")
        self.report._n_figures += 1
        cap = f"<figcaption>{esc(caption)}</figcaption>" if caption else ""
        size = f' width="{width}" height="{height}"' if width and height else ""
        self._items.append(
            f'<figure><img src="data:image/png;base64,{data}" alt="{esc(alt.strip())}"{size}>'
            f"{cap}</figure>"
        )
        return self

    def csv_export(self, name: str, data: pd.DataFrame, description: str) -> Section:
        """Queue ``data`` to be written beside the report as ``<name>.csv``, linked from here.

        The file name is sanitized (:func:`safe_filename`) and made unique within the report.
        """
        if not isinstance(data, pd.DataFrame):
            data = pd.DataFrame(data)
        fname = self.report._unique_csv(safe_filename(name, suffix=".csv"))
        self.report._csvs[fname] = data
        self._items.append(
            f'<p class="export">Data: <a href="{esc(fname)}">{esc(fname)}</a> '
            f"({len(data)} rows) \u2014 {esc(description)}</p>"
        )
        return self

    # -- rendering ---------------------------------------------------------------------------
    def _html(self) -> str:
        h = f"h{self.level}"
        body = "".join(i if isinstance(i, str) else i._html() for i in self._items)
        return (
            f'<section class="level{self.level}" aria-labelledby="{self.id}">'
            f'<{h} id="{self.id}">{esc(self.title)}</{h}>{body}</section>'
        )


def _close(fig: Any) -> None:
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        try:
            plt.close(fig)
        except Exception:  # a Figure not managed by pyplot
            pass


def _png_size(png: bytes) -> tuple[int, int]:
    if png[:8] != b"\x89PNG\r\n\x1a\n" or len(png) < 24:
        return 0, 0
    return int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")


def _table_html(
    rows: Sequence[Mapping[str, Any]] | pd.DataFrame, caption: str | None, *, precision: int
) -> str:
    if isinstance(rows, pd.DataFrame):
        df = rows
        if df.index.name is not None or not isinstance(df.index, pd.RangeIndex):
            df = df.reset_index()
        columns = [str(c) for c in df.columns]
        records = [dict(zip(columns, r, strict=True)) for r in df.itertuples(index=False)]
    else:
        records = [dict(r) for r in rows]
        columns = []
        for r in records:
            for k in r:
                if str(k) not in columns:
                    columns.append(str(k))
        records = [{str(k): v for k, v in r.items()} for r in records]
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    if not columns:
        return f'<div class="table-wrap"><table>{cap}<tbody><tr><th scope="row">(no rows)</th></tr></tbody></table></div>'
    numeric = {
        c: any(r.get(c) is not None for r in records)
        and all(_is_number(r.get(c)) or r.get(c) is None for r in records)
        for c in columns
    }
    num_cls = ' class="num"'
    head = "".join(
        f'<th scope="col"{num_cls if numeric[c] else ""}>{esc(c)}</th>' for c in columns
    )
    body = []
    for r in records:
        cells = []
        for c in columns:
            v = r.get(c)
            cls = ' class="num"' if _is_number(v) else ""
            cells.append(f"<td{cls}>{esc(format_value(v, precision=precision))}</td>")
        body.append(f"<tr>{''.join(cells)}</tr>")
    if not body:
        body.append(f'<tr><td colspan="{len(columns)}">(no rows)</td></tr>')
    return (
        f'<div class="table-wrap"><table>{cap}<thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )


def _flatten(d: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and v:
            out.extend(_flatten(v, key + "."))
        else:
            out.append((key, v))
    return out


def _kv_table(pairs: Sequence[tuple[str, Any]], caption: str | None, *, code: bool = False) -> str:
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    rows = []
    for k, v in pairs:
        text = esc(format_value(v, precision=10))
        if code:
            text = f"<code>{text}</code>"
        rows.append(f'<tr><th scope="row">{esc(k)}</th><td>{text}</td></tr>')
    return f'<div class="table-wrap"><table class="kv">{cap}<tbody>{"".join(rows)}</tbody></table></div>'


class Report:
    """Builder of one self-contained HTML report.

    Parameters
    ----------
    title : str
        Page title (h1).
    kind : str
        Result kind ("identify", "control", "validate", "batch").
    result : dict
        The loaded ``result.json`` (keys ``config``, ``input``, ``provenance``, ...). Used for the
        header line and the Configuration and Provenance sections that close the report.
    show_identifiers : bool
        Show EDF header identifiers (``result["input"]["identifiers"]``) in the Provenance
        section. Off by default: they identify a patient.
    result_path : str or Path, optional
        Where ``result.json`` lives; the report links to it relative to its own location
        (default: ``result.json`` in the report's folder).

    Examples
    --------
    >>> rep = Report("Identification of chb01_03", "identify", result)   # doctest: +SKIP
    >>> rep.summary(["Channel FP1-F7 ..."], warnings=["The model collapses ..."])
    >>> sec = rep.section("Drift and diffusion")
    >>> sec.table(rows, caption="Coefficients"); sec.figure(fig, alt="...")
    >>> rep.write(out_dir / "report.html")
    """

    def __init__(
        self,
        title: str,
        kind: str,
        result: Any,
        *,
        show_identifiers: bool = False,
        result_path: str | os.PathLike | None = None,
    ) -> None:
        self.title = str(title)
        self.kind = str(kind)
        if not isinstance(result, Mapping) and hasattr(result, "provenance"):  # a typed result (eegctl.results)
            from eegctl.results import to_json
            result = {k: to_json(getattr(result, k)) for k in ("schema_version", "eegctl_version", "config", "input", "provenance")}
        self.result: Mapping[str, Any] = result if isinstance(result, Mapping) else {}
        self.show_identifiers = bool(show_identifiers)
        self.result_path = Path(result_path) if result_path is not None else None
        self._summary: list[str] = []
        self._warnings: list[str] = []
        self._summary_called = False
        self._sections: list[Section] = []
        self._ids: set[str] = {"title", "summary", "contents"}
        self._csvs: dict[str, pd.DataFrame] = {}
        self._n_figures = 0

    # -- building ----------------------------------------------------------------------------
    def summary(self, paragraphs: Iterable[str], warnings: Iterable[str] = ()) -> Report:
        """Set the clinician summary shown first: plain-language paragraphs and warnings.

        May be called more than once; paragraphs and warnings accumulate.
        """
        if isinstance(paragraphs, str):
            paragraphs = [paragraphs]
        if isinstance(warnings, str):
            warnings = [warnings]
        self._summary_called = True
        self._summary.extend(str(p) for p in paragraphs)
        self._warnings.extend(str(w) for w in warnings)
        return self

    def section(self, title: str, level: int = 2) -> Section:
        """Add and return a section. ``level=2`` is a top-level section (h2, listed in the table
        of contents); ``level=3`` adds a subsection to the most recent h2 section."""
        if level == 2:
            sec = Section(self, title, 2)
            self._sections.append(sec)
            return sec
        if level == 3:
            if not self._sections:
                raise ValueError(
                    f"Cannot add the h3 section {title!r} before any h2 section: headings must "
                    "not skip a level. Call report.section(title) first."
                )
            return self._sections[-1].subsection(title)
        raise ValueError(f"Section level must be 2 or 3, got {level!r}.")

    @property
    def n_figures(self) -> int:
        """Number of figures embedded so far."""
        return self._n_figures

    def _unique_id(self, title: str) -> str:
        base = "s-" + _slug(title)
        uid, n = base, 2
        while uid in self._ids:
            uid, n = f"{base}-{n}", n + 1
        self._ids.add(uid)
        return uid

    def _unique_csv(self, fname: str) -> str:
        stem = fname[:-4]
        out, n = fname, 2
        reserved = {"result.json", "report.html", "arrays.npz"}
        while out in self._csvs or out in reserved:
            out, n = f"{stem}-{n}.csv", n + 1
        return out

    # -- rendering ---------------------------------------------------------------------------
    def _header_line(self) -> str:
        inp = self.result.get("input") or {}
        prov = self.result.get("provenance") or {}
        parts = [f"Report kind: {self.kind}"]
        if isinstance(inp, Mapping) and inp.get("path"):
            parts.append(f"input: {Path(str(inp['path'])).name}")
        version = self.result.get("eegctl_version")
        if version:
            parts.append(f"eegctl {version}")
        if isinstance(prov, Mapping) and prov.get("created"):
            parts.append(f"created {prov['created']}")
        line = " \u00b7 ".join(str(p) for p in parts)
        return f'<p class="meta">{esc(line)}</p>'

    def _summary_html(self) -> str:
        paras = "".join(f"<p>{esc(p)}</p>" for para in self._summary for p in _paragraphs(para))
        if not self._summary_called:
            paras = "<p>(This report has no summary.)</p>"
        if self._warnings:
            items = "".join(f"<li>{esc(w)}</li>" for w in self._warnings)
            n = len(self._warnings)
            warn = (
                '<aside class="warnings" role="note" aria-labelledby="warnings-title">'
                f'<h3 id="warnings-title">Warnings ({n})</h3><ul>{items}</ul></aside>'
            )
        elif self._summary_called:
            warn = '<aside class="no-warnings" role="note"><p>No warnings were raised for this run.</p></aside>'
        else:
            warn = ""
        return (
            '<section class="summary" aria-labelledby="summary">'
            f'<h2 id="summary">Summary</h2>{paras}{warn}</section>'
        )

    def _config_section(self) -> Section:
        sec = Section(self, "Configuration", 2)
        config = self.result.get("config")
        if not isinstance(config, Mapping) or not config:
            sec.text("No configuration was recorded in result.json.")
            return sec
        sec.text(
            "The resolved configuration of this run (defaults, then the pipeline file, then the "
            "command-line options). Re-running with these settings and seeds reproduces it."
        )
        top = [(k, v) for k, v in config.items() if not (isinstance(v, Mapping) and v)]
        groups = [(k, v) for k, v in config.items() if isinstance(v, Mapping) and v]
        parts = []
        if top:
            parts.append(_kv_rows(top))
        for k, v in groups:
            parts.append(
                f'<tbody><tr class="group"><th scope="rowgroup" colspan="2">{esc(k)}</th></tr></tbody>'
                + _kv_rows(_flatten(v))
            )
        sec._items.append(
            '<div class="table-wrap"><table class="kv config"><caption>Resolved configuration'
            '</caption><thead><tr><th scope="col">Setting</th><th scope="col">Value</th></tr>'
            f"</thead>{''.join(parts)}</table></div>"
        )
        return sec

    def _provenance_section(self, out: Path | None) -> Section:
        sec = Section(self, "Provenance", 2)
        prov = self.result.get("provenance")
        prov = prov if isinstance(prov, Mapping) else {}
        inp = self.result.get("input")
        inp = inp if isinstance(inp, Mapping) else {}
        run = [
            ("eegctl version", self.result.get("eegctl_version")),
            ("result schema version", self.result.get("schema_version")),
            ("created", prov.get("created")),
            ("seeds", prov.get("seeds")),
        ]
        sec._items.append(_kv_table([(k, v) for k, v in run], "Run"))
        cmd = prov.get("command_line")
        if cmd:
            if isinstance(cmd, list | tuple):
                cmd = " ".join(str(c) for c in cmd)
            sec._items.append(
                f'<p class="label">Exact command line:</p><pre class="cmd"><code>{esc(cmd)}</code></pre>'
            )
        else:
            sec.text("The command line was not recorded.")
        in_rows = [(_INPUT_LABELS.get(k, k), v) for k, v in inp.items() if k != "identifiers"]
        if in_rows:
            sec._items.append(_kv_table(in_rows, "Input recording", code=False))
        ids = inp.get("identifiers")
        if ids:
            if self.show_identifiers:
                pairs = list(ids.items()) if isinstance(ids, Mapping) else [("identifiers", ids)]
                sec._items.append(_kv_table(pairs, "EDF header identifiers (shown on request)"))
            else:
                sec.text(
                    "EDF header identifiers (patient name, patient ID, birth date, recording ID) "
                    "are hidden. Re-render with --show-identifiers to include them."
                )
        versions = prov.get("versions")
        if isinstance(versions, Mapping) and versions:
            sec._items.append(
                _table_html(
                    [{"package": k, "version": v} for k, v in versions.items()],
                    "Software versions",
                    precision=10,
                )
            )
        files = [self._result_href(out)]
        if out is not None and (out.parent / "arrays.npz").exists():
            files.append("arrays.npz")
        files.extend(self._csvs)
        links = "".join(f'<li><a href="{esc(f)}">{esc(f)}</a></li>' for f in files)
        sec._items.append(
            '<p class="label">Files beside this report (the saved result it was rendered from, '
            f'and CSV exports of the plotted data):</p><ul class="files">{links}</ul>'
        )
        return sec

    def _result_href(self, out: Path | None) -> str:
        if self.result_path is None or out is None:
            return "result.json"
        try:
            rel = os.path.relpath(self.result_path.resolve(), out.resolve().parent)
        except ValueError:  # different drives on Windows
            return self.result_path.name
        return Path(rel).as_posix()

    def to_html(self, out: str | os.PathLike | None = None) -> str:
        """Return the complete HTML page (``out``: where it will be written, for links)."""
        out_path = Path(out) if out is not None else None
        closing = [self._config_section(), self._provenance_section(out_path)]
        sections = self._sections + closing
        toc = "".join(f'<li><a href="#{s.id}">{esc(s.title)}</a></li>' for s in sections)
        body = "".join(s._html() for s in sections)
        return (
            "<!DOCTYPE html>\n"
            '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">\n'
            '<meta name="generator" content="eegctl">\n'
            f"<title>{esc(self.title)}</title>\n<style>\n{_load_css()}\n</style>\n</head>\n"
            f'<body>\n<main>\n<header><h1 id="title">{esc(self.title)}</h1>'
            f"{self._header_line()}</header>\n"
            f"{self._summary_html()}\n"
            '<nav class="toc" aria-labelledby="contents"><h2 id="contents">Contents</h2>'
            f"<ol>{toc}</ol></nav>\n{body}\n"
            "<footer><p>Generated by eegctl from the saved result alone; figures are embedded "
            "and the page needs no network access.</p></footer>\n</main>\n</body>\n</html>\n"
        )

    def write(self, path: str | os.PathLike) -> Path:
        """Write the report (atomically) and its queued CSV exports beside it; return the path."""
        path = Path(path)
        page = self.to_html(path)  # build everything first: a failure writes nothing
        csvs = {}
        for fname, df in self._csvs.items():
            keep_index = df.index.name is not None or not isinstance(df.index, pd.RangeIndex)
            csvs[fname] = df.to_csv(index=keep_index)
        path.parent.mkdir(parents=True, exist_ok=True)
        for fname, text in csvs.items():
            write_text_atomic(path.parent / fname, text)
        write_text_atomic(path, page)
        log.info("report written to %s (%d figures, %d CSV files)", path, self._n_figures,
                 len(self._csvs))
        return path


def _kv_rows(pairs: Sequence[tuple[str, Any]]) -> str:
    rows = "".join(
        f'<tr><th scope="row">{esc(k)}</th><td>{esc(format_value(v, precision=10))}</td></tr>'
        for k, v in pairs
    )
    return f"<tbody>{rows}</tbody>"
