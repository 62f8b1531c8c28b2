"""Unit tests of the report figure style (eegctl.report.style)."""

from __future__ import annotations

import io
import re
import threading

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from scipy.stats import gaussian_kde

from eegctl.report.style import PALETTE, STYLE_RC, box_strip, context, figure, kde_plot

OKABE_ITO = {"#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442",
             "#000000"}


def _rc() -> dict:
    return {k: repr(v) for k, v in mpl.rcParams.items()}


def _styled_figure_with_everything() -> Figure:
    """A report figure using each kind of call a renderer makes."""
    rng = np.random.default_rng(3)
    fig, axes = figure(1, 3)
    axes[0].plot([0, 1], [1, 0], label="a")
    axes[0].axvline(0.5)
    axes[0].set_title("title")
    axes[0].legend()
    axes[0].text(0.2, 0.2, "note")
    kde_plot(axes[1], {"x": rng.standard_normal(200)}, title="kde")
    box_strip(axes[2], {"window": rng.standard_normal(30)})
    fig.suptitle("figure")
    fig.savefig(io.BytesIO(), format="png")
    return fig


def test_palette_is_okabe_ito_and_default_cycle():
    assert set(PALETTE) == OKABE_ITO and len(PALETTE) == 8
    fig, ax = figure()
    (line,) = ax.plot([0, 1])
    (line2,) = ax.plot([1, 0])
    assert to_rgb(line.get_color()) == to_rgb(PALETTE[0])
    assert to_rgb(line2.get_color()) == to_rgb(PALETTE[1])
    fig.canvas.draw()
    assert ax.xaxis.get_gridlines()[0].get_visible()  # grid on, from the style


def test_report_figures_leave_rcparams_unchanged():
    before = _rc()
    fig = _styled_figure_with_everything()
    assert _rc() == before
    # ... while the figure itself is in the report style, including what was added after
    # figure() returned and what is only created when drawing (tick labels)
    ax = fig.axes[0]
    assert ax.lines[0].get_linewidth() == STYLE_RC["lines.linewidth"] != mpl.rcParams["lines.linewidth"]
    assert ax.title.get_fontsize() == STYLE_RC["axes.titlesize"]
    assert ax.title.get_fontweight() == "bold"
    assert ax.get_legend().get_texts()[0].get_fontsize() == STYLE_RC["legend.fontsize"]
    assert ax.texts[0].get_fontsize() == STYLE_RC["font.size"]
    assert ax.get_xticklabels()[0].get_fontsize() == STYLE_RC["xtick.labelsize"]
    assert not ax.spines["top"].get_visible()
    svg = io.BytesIO()
    fig.savefig(svg, format="svg")  # saving reads the style too (svg.fonttype: text as text)
    assert b"<text" in svg.getvalue() and _rc() == before
    # a figure made outside the report keeps matplotlib's own defaults
    plain = Figure().subplots()
    (line,) = plain.plot([0, 1])
    assert line.get_linewidth() == mpl.rcParams["lines.linewidth"] != STYLE_RC["lines.linewidth"]
    assert to_rgb(line.get_color()) != to_rgb(PALETTE[0])


def test_context_restores_rcparams_and_is_reentrant():
    before = _rc()
    with context():
        assert mpl.rcParams["lines.linewidth"] == STYLE_RC["lines.linewidth"]
        with context():
            assert mpl.rcParams["font.size"] == STYLE_RC["font.size"]
        assert mpl.rcParams["font.size"] == STYLE_RC["font.size"]  # inner exit keeps the style
    assert _rc() == before
    with pytest.raises(RuntimeError), context():
        raise RuntimeError("a failing renderer")
    assert _rc() == before


def test_figures_from_several_threads_leave_rcparams_unchanged():
    before = _rc()
    errors = []

    def work():
        try:
            for _ in range(2):
                _styled_figure_with_everything()
        except Exception as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert _rc() == before


def test_figure_returns_agg_figure_and_axes_grid():
    fig, axes = figure(2, 3, sharex=True)
    assert isinstance(fig, Figure)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert axes.shape == (2, 3)
    w, h = fig.get_size_inches()
    assert w == pytest.approx(9.0) and h == pytest.approx(5.8)
    with pytest.raises(ValueError):
        figure(0, 1)


def test_kde_bandwidths_follow_the_stated_rule():
    rng = np.random.default_rng(7)
    a = rng.normal(0.0, 2.0, 400)
    b = rng.normal(1.0, 0.5, 100)
    fig, ax = figure()
    hs = kde_plot(ax, {"a": a, "b": b}, xlabel="amplitude (normalized)")
    # Scott's rule in 1-D: h = n^(-1/5) * sample std (ddof=1)
    assert hs["a"] == pytest.approx(400 ** -0.2 * a.std(ddof=1), rel=1e-12)
    assert hs["b"] == pytest.approx(100 ** -0.2 * b.std(ddof=1), rel=1e-12)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0] == f"a (h = {hs['a']:.3g}, n = 400)"
    assert "Scott's rule" in ax.get_title()
    assert ax.get_xlabel() == "amplitude (normalized)"
    hs2 = kde_plot(figure()[1], {"a": a}, bw_method="silverman")
    assert hs2["a"] == pytest.approx((400 * 0.75) ** -0.2 * a.std(ddof=1), rel=1e-12)


def test_kde_curves_are_the_stated_gaussian_kde():
    rng = np.random.default_rng(11)
    x = rng.standard_normal(500)
    fig, ax = figure()
    (h,) = kde_plot(ax, {"x": x}, bw_method="silverman").values()
    xs, ys = ax.lines[0].get_data()
    assert np.trapezoid(ys, xs) == pytest.approx(1.0, abs=0.01)
    # the drawn curve is the Gaussian KDE with the bandwidth the legend states
    expected = np.mean(np.exp(-0.5 * ((xs[:, None] - x[None, :]) / h) ** 2), axis=1) / (
        h * np.sqrt(2 * np.pi))
    np.testing.assert_allclose(ys, expected, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ys, gaussian_kde(x, "silverman")(xs), rtol=1e-6, atol=1e-9)
    # shaded below (fill=True), and the x range covers the data plus 3 bandwidths
    assert len(ax.collections) == 1
    assert xs[0] == pytest.approx(x.min() - 3 * h) and xs[-1] == pytest.approx(x.max() + 3 * h)


def test_kde_degenerate_inputs_do_not_crash():
    fig, ax = figure()
    hs = kde_plot(ax, {"flat": np.full(50, 0.3), "empty": [], "nan": [np.nan, 1.0],
                       "ok": [0.0, 1.0, 2.0, np.inf]})
    assert hs["flat"] is None and hs["empty"] is None and hs["nan"] is None
    assert hs["ok"] is not None
    texts = " | ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert "no KDE" in texts and "no finite values" in texts
    assert re.search(r"ok \(h = [0-9.]+, n = 3\)", texts)


def _dots(ax):
    return [ln for ln in ax.get_lines() if ln.get_marker() == "o"]


def test_box_strip_draws_every_value_deterministically_in_its_colour():
    data = {"pre-ictal": np.arange(12.0), "ictal": np.linspace(-1, 1, 5)}
    first, second = figure()[1], figure()[1]
    for ax in (first, second):
        box_strip(ax, data, colors={"ictal": "#D55E00"})
    dots = _dots(first)
    assert [d.get_ydata().tolist() for d in dots] == [v.tolist() for v in data.values()]
    for d, d2 in zip(dots, _dots(second), strict=True):
        np.testing.assert_array_equal(d.get_xdata(), d2.get_xdata())  # same picture every time
    assert [round(float(np.mean(d.get_xdata()))) for d in dots] == [1, 2]  # one column each
    assert [t.get_text() for t in first.get_xticklabels()] == ["pre-ictal", "ictal"]
    faces = [to_rgb(p.get_facecolor()) for p in first.patches]
    assert faces == [to_rgb(PALETTE[0]), to_rgb("#D55E00")]
    assert first.get_yscale() == "linear"


def test_box_strip_symlog_only_when_values_span_orders_of_magnitude():
    ax = figure()[1]
    box_strip(ax, {"a": np.r_[np.linspace(-1, 1, 20), 5e3]}, points=False)
    assert ax.get_yscale() == "symlog"
    assert [d.get_ydata().tolist() for d in _dots(ax)] == [[5e3]]  # only the flier, no strip
    ax = figure()[1]
    box_strip(ax, {"a": np.r_[np.linspace(-1, 1, 20), 5e3]}, symlog=False)
    assert ax.get_yscale() == "linear"
