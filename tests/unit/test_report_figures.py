"""Figures of the reports (issue 18): encoding and legibility rules, decimation, progress."""

from __future__ import annotations

import base64
import io
import re
from pathlib import Path

import numpy as np
import pytest

from eegctl.report.figures import MIN_DPI, MIN_FONT_PT, encode, minmax_decimate, progress_to
from eegctl.report.style import figure

V1 = Path(__file__).resolve().parents[1] / "fixtures" / "v1"


def test_minmax_decimation_keeps_each_columns_extremes_in_time_order():
    rng = np.random.default_rng(3)
    x = np.arange(10_000) * 0.01
    y = np.cumsum(rng.normal(size=x.size))
    xd, yd = minmax_decimate(x, y, 250)
    assert xd.size <= 500 and np.all(np.diff(xd) > 0)
    for col in np.array_split(np.arange(x.size), 250)[:5]:  # the 40-point columns
        assert y[col].max() in yd and y[col].min() in yd
    assert yd.max() == y.max() and yd.min() == y.min()
    short = np.arange(300.0)
    assert minmax_decimate(short, short, 250)[1] is short  # fewer points than 2 per column: as is
    y[:100] = np.nan  # a column without a finite value keeps one point, no error
    assert np.isfinite(minmax_decimate(x, y, 250)[1][5:]).all()


def test_encode_measures_resolution_and_smallest_text():
    fig, ax = figure(figsize=(4.0, 3.0))
    ax.plot([0, 1], [0, 1], label="line")
    ax.legend(fontsize=6.5)
    png = encode(fig, dpi=120)
    assert (png.width, png.height, png.dpi) == (480, 360, 120.0)
    assert png.min_font_pt == pytest.approx(6.5)  # the legend: caught by the rule below
    raw = base64.b64decode(png.src.split(",", 1)[1])
    from PIL import Image

    with Image.open(io.BytesIO(raw)) as im:
        assert im.mode == "P" and im.size == (480, 360)  # palette PNG
    with pytest.raises(ValueError, match="100 dpi"):
        encode(fig, dpi=72)
    svg = encode(fig, fmt="svg", dpi=110)
    assert svg.src.startswith("data:image/svg+xml;base64,")


def _figure_attrs(html: str) -> list[dict[str, float]]:
    out = []
    for tag in re.findall(r"<img [^>]*>", html):
        attrs = dict(re.findall(r'(data-dpi|data-min-font-pt)="([^"]+)"', tag))
        out.append({k: float(v) for k, v in attrs.items()})
    return out


def assert_legible(html: str) -> None:
    """Every embedded figure: at least MIN_DPI, no text below MIN_FONT_PT (issue 18)."""
    figs = _figure_attrs(html)
    assert figs, "no figure in the report"
    for attrs in figs:
        assert attrs["data-dpi"] >= MIN_DPI
        assert attrs.get("data-min-font-pt", MIN_FONT_PT) >= MIN_FONT_PT, attrs


@pytest.mark.parametrize("kind", ["identify", "control", "validate", "batch"])
def test_every_report_kind_is_legible_and_reports_progress(kind, tmp_path):
    from eegctl.report.render import render_result

    calls: list[tuple[int, int]] = []
    out = render_result(V1 / kind, tmp_path / "report.html", progress=lambda d, t: calls.append((d, t)))
    html = out.read_text()
    assert_legible(html)
    n_img = len(re.findall(r"<img ", html)) + html.count("(identical data), not repeated.")
    done = [d for d, _ in calls]
    assert done == sorted(done) and done[-1] == n_img  # one step per figure drawn
    assert calls[-1][0] == calls[-1][1]  # ends at the total
    assert calls[0][1] == n_img  # the total was announced before the first figure


def test_identify_progress_total_is_announced_before_drawing(tmp_path):
    from eegctl.report.render import load_result, render

    result, arrays = load_result(V1 / "identify")
    calls: list[tuple[int, int]] = []
    with progress_to(lambda d, t: calls.append((d, t))):  # how a CLI command passes its bar
        render(result, arrays, tmp_path / "report.html")
    n = len(result.channels)
    assert calls[0] == (0, 1 + n + n)  # overview + one sparkline and one figure per channel
    assert calls[-1] == (1 + 2 * n, 1 + 2 * n) and len(calls) == 2 + 2 * n


def test_cli_progress_bar_gets_a_rendering_task(tmp_path):
    from rich.console import Console
    from rich.progress import Progress

    from eegctl.cli.common import report_progress
    from eegctl.report.render import render_result

    with Progress(console=Console(file=io.StringIO(), force_terminal=True)) as bar:
        with report_progress(bar):
            render_result(V1 / "identify", tmp_path / "report.html")
    (task,) = bar.tasks
    assert task.description == "rendering report" and task.completed == task.total > 2


def test_detail_blocks_hook_adds_to_each_detail_section(tmp_path):
    from eegctl.report.identify import DETAIL_BLOCKS, DetailBlock
    from eegctl.report.render import render_result

    seen: list[str] = []

    def extra(ctx):
        seen.append(ctx.name)
        fig, ax = ctx.reuse("extra", lambda: figure(figsize=(4.0, 2.0)))
        ax.clear()
        ax.plot(ctx.series["x"])
        ctx.section.figure(fig, alt=f"x of {ctx.name}", close=False)

    block = DetailBlock("x", extra, figures=1)
    DETAIL_BLOCKS.append(block)  # the hook: other modules append their builders
    calls: list[tuple[int, int]] = []
    try:
        out = render_result(V1 / "identify", tmp_path / "report.html", detail=["FP1-F7"],
                            progress=lambda d, t: calls.append((d, t)))
    finally:
        DETAIL_BLOCKS.remove(block)
    html = out.read_text()
    assert seen == ["FP1-F7"] and 'alt="x of FP1-F7"' in html
    assert calls[-1][0] == calls[-1][1]  # the block's figure was in the announced total


def test_an_identical_figure_is_embedded_once(tmp_path):
    from eegctl.report.html import Report
    from tests.report_helpers import make_typed_result

    def draw():
        fig, ax = figure(figsize=(4.0, 2.0))
        ax.plot([0, 1, 0])
        return fig

    rep = Report("t", "identify", make_typed_result())
    rep.section("First").figure(draw(), alt="a zigzag")
    rep.section("Second").figure(draw(), alt="a zigzag again")
    html = rep.to_html()
    assert html.count("<img ") == 1
    assert "a zigzag again: the same image as in section &#39;First&#39;" in html
