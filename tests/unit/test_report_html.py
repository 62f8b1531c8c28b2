"""Unit tests of the HTML report builder (eegctl.report.html)."""

from __future__ import annotations

import ast
import base64
import html
import re
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from report_helpers import (  # noqa: E402
    HOSTILE,
    IDENTIFIERS,
    InputInfo,
    Provenance,
    TypedResult,
    build_sample_report,
    make_typed_result,
    parse_html,
    static_problems,
)

from eegctl.io.paths import safe_name  # noqa: E402
from eegctl.report.html import Report, format_value, safe_filename  # noqa: E402
from eegctl.report.style import figure  # noqa: E402

ESCAPED = html.escape(HOSTILE, quote=True)


@pytest.fixture()
def sample(tmp_path: Path) -> tuple[Path, str]:
    path = build_sample_report(tmp_path)
    return path, path.read_text(encoding="utf-8")


#: A result that recorded nothing: no configuration, no input, no provenance.
_EMPTY = types.SimpleNamespace(config={}, input=None, provenance=None)


def _report(**kw) -> Report:
    return Report("Title", "identify", make_typed_result(), **kw)


# -- escaping ---------------------------------------------------------------------------------
def test_hostile_label_never_appears_unescaped(sample):
    _, page = sample
    assert HOSTILE not in page
    assert "<script" not in page.lower()
    assert static_problems(page, hostile_text=HOSTILE) == []


@pytest.mark.parametrize(
    "where",
    ["title", "summary", "warning", "section", "text", "equation", "bullets", "note",
     "table_cell", "table_column", "caption", "figure_alt", "figure_caption", "csv_description",
     "df_index"],
)
def test_each_entry_point_escapes(where, tmp_path):
    h = HOSTILE
    rep = Report(h if where == "title" else "T", "identify", _EMPTY)
    rep.summary([h] if where == "summary" else ["s"], warnings=[h] if where == "warning" else [])
    sec = rep.section(h if where == "section" else "S")
    if where == "text":
        sec.text(h)
    if where == "equation":
        sec.equation(h)
    if where == "bullets":
        sec.bullets([h])
    if where == "note":
        sec.note(h, warning=True)
    if where == "table_cell":
        sec.table([{"a": h}])
    if where == "table_column":
        sec.table(pd.DataFrame({h: [1.0]}))
    if where == "caption":
        sec.table([{"a": 1}], caption=h)
    if where in ("figure_alt", "figure_caption"):
        fig, ax = figure()
        ax.plot([0, 1])
        sec.figure(fig, alt=h if where == "figure_alt" else "a line",
                   caption=h if where == "figure_caption" else None)
    if where == "csv_description":
        sec.csv_export("x", pd.DataFrame({"a": [1]}), h)
    if where == "df_index":
        sec.table(pd.DataFrame({"a": [1.0]}, index=pd.Index([h], name=h)))
    page = rep.to_html()
    assert HOSTILE not in page
    assert ESCAPED in page
    assert static_problems(page) == []


def _benign(h: str, where: str) -> TypedResult:
    """A result with ``h`` in exactly one place of config, input or provenance."""
    config = {"seed": 1, "normalize": "minmax", "identify": {"degree": 3}}
    if where == "config_key":
        config[h] = 1
    if where == "config_value":
        config["normalize"] = h
    if where == "config_nested_key":
        config["identify"][h] = 3
    if where == "config_nested_value":
        config["identify"]["label"] = [h, "x"]
    inp = InputInfo(path=f"/data/{h}.edf" if where == "input_path" else "/data/a.edf",
                    sha256="ab" * 32, sfreq=256.0, n_channels=2, duration_s=10.0,
                    format=h if where == "input_format" else "EDF", start_time=None,
                    identifiers={"patient": h if where == "identifiers" else "P"})
    prov = Provenance(
        command_line=f"eegctl identify '{h}'" if where == "command_line" else "eegctl identify a",
        seeds={"seed": h} if where == "seeds" else {"seed": 1},
        versions={"numpy": h} if where == "versions" else {"numpy": "2"},
        created=h if where == "created" else "2025-05-01T12:00:00+00:00", platform="Linux")
    return TypedResult(schema_version=2, eegctl_version=h if where == "version" else "0.1.0",
                       config=config, input=inp, provenance=prov)


@pytest.mark.parametrize(
    "where",
    ["config_key", "config_value", "config_nested_key", "config_nested_value", "input_path",
     "input_format", "identifiers", "command_line", "seeds", "versions", "created", "version"],
)
def test_result_strings_are_escaped_everywhere(where):
    """Configuration, input and provenance come from a file: a hostile value is text."""
    rep = Report("T", "identify", _benign(HOSTILE, where),
                 show_identifiers=where == "identifiers")
    rep.section("S", level=2).subsection(HOSTILE).text("sub")
    page = rep.to_html()
    assert HOSTILE not in page and "<script" not in page.lower()
    assert page.count(ESCAPED) >= 2  # the subsection title (+ the table of contents) and `where`
    text = "".join(parse_html(page).text)
    assert text.count(HOSTILE) >= 2
    assert static_problems(page) == []


def test_page_has_csp_no_script_and_no_external_url():
    rep = Report(HOSTILE, "identify", make_typed_result(), show_identifiers=True)
    rep.summary([HOSTILE], warnings=[HOSTILE])
    sec = rep.section(HOSTILE)
    sec.text(f"see https://example.org/{HOSTILE}")  # a URL in text stays text
    sec.bullets([HOSTILE]).note(HOSTILE).equation(HOSTILE)
    sec.table([{HOSTILE: HOSTILE}], caption=HOSTILE)
    sec.csv_export(HOSTILE, pd.DataFrame({"a": [1]}), HOSTILE)
    page = rep.to_html()
    doc = parse_html(page)
    assert "<script" not in page.lower() and HOSTILE not in page
    csp = [a["content"] for t, a in doc.tags
           if t == "meta" and a.get("http-equiv") == "Content-Security-Policy"]
    assert csp == ["default-src 'none'; img-src data:; style-src 'unsafe-inline'; "
                   "base-uri 'none'; form-action 'none'"]
    urls = [v for _, a in doc.tags for k, v in a.items() if k in ("src", "href") and v]
    for u in urls:  # in-page anchors, embedded PNGs, or files beside the report
        assert u.startswith(("#", "data:image/png;base64,")) or not re.match(
            r"\s*([a-z][a-z0-9+.-]*:|//)", u, re.I), u
    assert static_problems(page) == []


def test_escaping_is_the_templates_default_and_one_thing_is_marked_safe():
    """Autoescaping is on for every template, no template opts out, and the builder marks
    exactly one text safe (its own stylesheet)."""
    from eegctl.report import html as html_mod

    env = html_mod._environment()
    assert env.autoescape is True
    folder = Path(html_mod.__file__).parent
    templates = sorted((folder / "templates").glob("*.html"))
    assert {t.name for t in templates} >= {"report.html", "blocks.html", "closing.html"}
    for t in templates:
        src = t.read_text()
        assert not re.search(r"\|\s*safe\b|autoescape\s+false|<script", src, re.I), t.name
    code = "".join((folder / f).read_text() for f in ("html.py", "blocks.py"))
    assert code.count("Markup(") == 1
    assert "<p" not in (folder / "html.py").read_text()  # the markup lives in the templates


def test_report_modules_import_heavy_libraries_lazily():
    """html, blocks and style import pandas, jinja2, matplotlib, seaborn, scipy only inside
    the functions that need them."""
    heavy = {"pandas", "jinja2", "markupsafe", "matplotlib", "seaborn", "scipy", "pyarrow"}
    folder = Path(__file__).resolve().parents[2] / "eegctl" / "report"
    for name in ("html.py", "blocks.py", "style.py"):
        tree = ast.parse((folder / name).read_text())
        top = []
        for node in tree.body:
            if isinstance(node, ast.Import):
                top += [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                top.append(node.module)
        assert not {m.split(".")[0] for m in top} & heavy, (name, top)


# -- typed results ----------------------------------------------------------------------------
def test_typed_result_closing_sections():
    typed = make_typed_result()
    for show in (False, True):
        page = Report("T", "identify", typed, show_identifiers=show).to_html()
        assert all((v in page) == show for v in IDENTIFIERS.values())
    text = "".join(parse_html(page).text)
    for expected in ("SHA-256 of the file", "9f" * 32, "format", "EDF", "start_time",
                     "2000-01-01T10:00:00+00:00", "--seed 12345", "identify: 12345", "2.1.0",
                     "result schema version", "eegctl 0.1.0"):
        assert expected in text, expected


def test_typed_result_without_input_or_versions():
    prov = Provenance(command_line=None, seeds={}, versions={}, created="2025-05-01", platform="x")
    page = Report("T", "validate", types.SimpleNamespace(config={}, input=None, provenance=prov)
                  ).to_html()
    text = "".join(parse_html(page).text)
    assert "No configuration was recorded" in text and "command line was not recorded" in text
    assert "Input recording" not in text and "Software versions" not in text
    assert "created 2025-05-01" in text
    assert static_problems(page) == []


def test_attribute_breakout_in_alt_is_escaped():
    rep = _report()
    fig, ax = figure()
    ax.plot([0, 1])
    rep.section("S").figure(fig, alt='x" onerror="alert(1)')
    page = rep.to_html()
    imgs = [a for t, a in parse_html(page).tags if t == "img"]
    assert imgs[0]["alt"] == 'x" onerror="alert(1)'
    assert "onerror" not in imgs[0]
    assert static_problems(page) == []


def test_config_keys_values_and_input_path_escaped():
    page = _report().to_html()
    assert HOSTILE not in page
    text = "".join(parse_html(page).text)
    # config value, config key, nested config value, input path, command line
    assert text.count(HOSTILE) >= 5


def test_csv_file_name_sanitized(tmp_path):
    rep = _report()
    rep.section("S").csv_export(f"../../{HOSTILE} series", pd.DataFrame({"a": [1, 2]}), "d")
    out = rep.write(tmp_path / "sub" / "report.html")
    files = sorted(p.name for p in out.parent.iterdir())
    assert files[0] == "report.html" and len(files) == 2
    assert re.fullmatch(r"script_alert_1_script_series-[0-9a-f]{6}\.csv", files[1])
    assert list(tmp_path.iterdir()) == [tmp_path / "sub"]
    assert f'href="{files[1]}"' in out.read_text()


@pytest.mark.parametrize(
    ("name", "expected"),
    [("../../etc/passwd", "etc_passwd-#.csv"), (".hidden", "hidden-#.csv"), ("", "unnamed-#.csv"),
     ("a b/c\\d", "a_b_c_d-#.csv"), ("drift.csv", "drift.csv"), ("T8-P8-0", "T8-P8-0.csv"),
     ("x" * 300, "x" * 64 + "-#.csv")],
)
def test_safe_filename(name, expected):
    """eegctl.io.paths.safe_name makes the name (a changed name gets a hash: '#')."""
    got = safe_filename(name, suffix=".csv")
    assert re.fullmatch(re.escape(expected).replace("\\#", "[0-9a-f]{6}"), got), got
    assert got == safe_name(name.removesuffix(".csv")) + ".csv"
    assert safe_filename("a b") != safe_filename("a/b")  # distinct names stay distinct


def test_csv_names_unique_and_never_overwrite_result_files(tmp_path):
    rep = _report()
    sec = rep.section("S")
    for name in ("a", "a", "report.html", "result.json"):
        sec.csv_export(name, pd.DataFrame({"v": [1]}), "d")
    out = rep.write(tmp_path / "report.html")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["a-2.csv", "a.csv", "report.html", "report.html.csv", "result.json.csv"]
    assert out.read_text().startswith("<!DOCTYPE html>")


# -- identifiers ------------------------------------------------------------------------------
def test_identifiers_hidden_by_default(sample):
    _, page = sample
    for value in IDENTIFIERS.values():
        assert value not in page
    assert "--show-identifiers" in page


def test_identifiers_shown_with_flag(tmp_path):
    page = build_sample_report(tmp_path, show_identifiers=True).read_text()
    for value in IDENTIFIERS.values():
        assert value in page
    assert "--show-identifiers to include" not in page


# -- self-containment -------------------------------------------------------------------------
def test_self_contained(sample):
    _, page = sample
    assert static_problems(page) == []
    assert "<script" not in page.lower()
    assert not re.search(r"(src|href)\s*=\s*[\"']?\s*(https?:)?//", page, re.I)
    assert "http://" not in page and "https://" not in page
    assert not re.search(r"<link[^>]+stylesheet", page, re.I)
    assert "Content-Security-Policy" in page and "default-src 'none'" in page
    assert "@media print" in page and "break-inside: avoid" in page


def test_images_are_png_data_uris_with_alt(sample):
    _, page = sample
    imgs = [a for t, a in parse_html(page).tags if t == "img"]
    assert len(imgs) == 2
    for a in imgs:
        assert a["alt"].strip()
        prefix = "data:image/png;base64,"
        assert a["src"].startswith(prefix)
        png = base64.b64decode(a["src"][len(prefix):], validate=True)
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert int.from_bytes(png[16:20], "big") == int(a["width"]) > 300


def test_figure_needs_alt_text():
    sec = _report().section("S")
    for bad in ("", "   ", None):
        fig, ax = figure()
        with pytest.raises(ValueError, match="alt text"):
            sec.figure(fig, alt=bad)


def test_pyplot_figure_is_closed():
    import matplotlib.pyplot as plt

    fig = plt.figure()
    plt.plot([0, 1])
    num = fig.number
    _report().section("S").figure(fig, alt="a line")
    assert not plt.fignum_exists(num)


# -- structure --------------------------------------------------------------------------------
def test_tables_have_header_cells_and_captions():
    rep = _report()
    sec = rep.section("S")
    sec.table([{"a": 1, "b": 2.5}, {"a": 3, "c": "x"}], caption="rows")
    sec.table(pd.DataFrame({"v": [1.0, np.nan]}, index=pd.Index(["p", "q"], name="ch")))
    sec.table([], caption="empty")
    page = rep.to_html()
    doc = parse_html(page)
    assert static_problems(page) == []
    cols = [a for t, a in doc.tags if t == "th" and a.get("scope") == "col"]
    assert len(cols) >= 5  # a, b, c + ch, v (+ config/provenance tables)
    text = "".join(doc.text)
    assert "rows" in text and "empty" in text and "(no rows)" in text
    assert "\u2014" in text  # NaN shown as a dash
    assert page.index(">ch<") < page.index(">v<")  # named index shown as first column


def test_heading_levels_never_skip(sample):
    _, page = sample
    levels = parse_html(page).headings
    assert levels[0] == 1 and levels.count(1) == 1
    assert all(b <= a + 1 for a, b in zip(levels, levels[1:], strict=False))
    assert max(levels) == 3


def test_outline_rules_enforced():
    rep = _report()
    with pytest.raises(ValueError, match="before any h2"):
        rep.section("orphan", level=3)
    sec = rep.section("A")
    sub = sec.subsection("A.1")
    with pytest.raises(ValueError, match="h3"):
        sub.subsection("A.1.a")
    with pytest.raises(ValueError):
        rep.section("deep", level=4)
    assert rep.section("A.2", level=3).level == 3


def test_summary_first_then_contents_then_sections(sample):
    _, page = sample
    order = [page.index(s) for s in ('id="title"', 'id="summary"', 'id="contents"',
                                     'class="warnings"', "Configuration</h2>", "Provenance</h2>")]
    assert order[0] < order[1] < order[3] < order[2] < order[4] < order[5]


def test_no_warnings_box_says_so():
    rep = _report()
    rep.summary(["all good"])
    page = rep.to_html()
    assert 'class="warnings"' not in page
    assert "No warnings were raised" in page


def test_toc_links_match_unique_section_ids():
    rep = _report()
    rep.section("Same")
    rep.section("Same")
    page = rep.to_html()
    doc = parse_html(page)
    nav_links = [a["href"][1:] for t, a in doc.tags if t == "a" and a.get("href", "").startswith("#")]
    ids = [a["id"] for t, a in doc.tags if t == "h2" and "id" in a]
    assert len(nav_links) == 4 and len(set(nav_links)) == 4
    assert set(nav_links) <= set(ids)


def test_configuration_nested_table():
    page = _report().to_html()
    doc = parse_html(page)
    text = "".join(doc.text)
    assert "identify" in text and "degree" in text and "cv.folds" in text
    assert "FP1-F7, " + HOSTILE in text  # list values joined
    rowgroups = [a for t, a in doc.tags if t == "th" and a.get("scope") == "rowgroup"]
    assert len(rowgroups) == 1  # the "identify" group


def test_provenance_block(tmp_path):
    res_dir = tmp_path / "res"
    res_dir.mkdir()
    (res_dir / "arrays.npz").write_bytes(b"")
    rep = Report("T", "identify", make_typed_result(), result_path=res_dir / "result.json")
    out = rep.write(tmp_path / "elsewhere" / "report.html")
    page = out.read_text()
    text = "".join(parse_html(page).text)
    for expected in ("0.1.0", "2.1.0", "matplotlib", "9f" * 32, "2025-05-01T12:00:00+00:00",
                     "identify: 12345", "--seed 12345", "256"):
        assert expected in text, expected
    assert 'href="../res/result.json"' in page
    # default: result.json beside the report, arrays.npz listed when present
    rep2 = Report("T", "identify", make_typed_result())
    page2 = rep2.write(res_dir / "report.html").read_text()
    assert 'href="result.json"' in page2 and 'href="arrays.npz"' in page2


def test_missing_fields_render_gracefully():
    page = Report("T", "identify", _EMPTY).to_html()
    assert "No configuration was recorded" in page
    assert "command line was not recorded" in page
    assert static_problems(page) == []


# -- writing ----------------------------------------------------------------------------------
def test_write_is_atomic_and_writes_csv(tmp_path):
    out = build_sample_report(tmp_path)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names[0] == "report.html" and len(names) == 2
    assert re.fullmatch(r"series_script_alert_1_script-[0-9a-f]{6}\.csv", names[1])
    assert not any(n.startswith(".") or n.endswith(".tmp") for n in names)
    df = pd.read_csv(tmp_path / names[1])
    assert list(df.columns) == ["t_s", "x"] and len(df) == 960
    assert out == tmp_path / "report.html"


def test_failed_render_writes_nothing(tmp_path, monkeypatch):
    rep = _report()
    rep.section("S").csv_export("x", pd.DataFrame({"a": [1]}), "d")

    def boom(*a, **k):
        raise RuntimeError("render failed")

    monkeypatch.setattr(Report, "to_html", boom)
    with pytest.raises(RuntimeError):
        rep.write(tmp_path / "report.html")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("value", "text"),
    [(None, "\u2014"), (float("nan"), "\u2014"), (True, "yes"), (3, "3"), (0.0, "0"),
     (-5.887812, "-5.888"), (1.23e-7, "1.23e-07"), (float("inf"), "\u221e"),
     ([1, 2.5], "1, 2.5"), ({"a": 1}, "a: 1"), (np.float32(0.5), "0.5"), ("s", "s")],
)
def test_format_value(value, text):
    assert format_value(value) == text


def test_report_package_imports_no_cli_or_mne():
    code = (
        "import sys, eegctl.report, eegctl.report.render, eegctl.report.style;"
        "bad = [m for m in ('typer', 'rich', 'mne', 'matplotlib.pyplot') if m in sys.modules];"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_numbers_right_aligned_text_left_aligned():
    from eegctl.report import blocks

    t = blocks.table([{"metric": "rmse", "value": 0.5}, {"metric": "diverged", "value": None},
                      {"metric": "note", "value": "at step 3"}], None, precision=4)
    cols = {c["name"]: c["num"] for c in t["columns"]}
    assert cols == {"metric": False, "value": False}  # a mixed column
    cells = [[c["num"] for c in row] for row in t["rows"]]
    assert cells == [[False, True], [False, False], [False, False]]
    t = blocks.table([{"metric": "rmse", "value": 0.5}, {"metric": "floor", "value": None}], None, precision=4)
    assert [[c["num"] for c in row] for row in t["rows"]] == [[False, True], [False, True]]  # "-" with the numbers
