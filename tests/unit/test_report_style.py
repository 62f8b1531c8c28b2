"""Unit tests of the report figure style (eegctl.report.style)."""

from __future__ import annotations

import re

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from eegctl.report.style import PALETTE, figure, kde_plot

OKABE_ITO = {"#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442",
             "#000000"}


def test_palette_is_okabe_ito_and_default_cycle():
    assert set(PALETTE) == OKABE_ITO and len(PALETTE) == 8
    fig, ax = figure()
    (line,) = ax.plot([0, 1])
    assert to_rgb(line.get_color()) == to_rgb(PALETTE[0])
    assert mpl.rcParams["axes.grid"] is True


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


def test_kde_curves_are_densities():
    rng = np.random.default_rng(11)
    fig, ax = figure()
    kde_plot(ax, {"x": rng.standard_normal(500)})
    xs, ys = ax.lines[0].get_data()
    assert np.trapezoid(ys, xs) == pytest.approx(1.0, abs=0.01)


def test_kde_degenerate_inputs_do_not_crash():
    fig, ax = figure()
    hs = kde_plot(ax, {"flat": np.full(50, 0.3), "empty": [], "nan": [np.nan, 1.0],
                       "ok": [0.0, 1.0, 2.0, np.inf]})
    assert hs["flat"] is None and hs["empty"] is None and hs["nan"] is None
    assert hs["ok"] is not None
    texts = " | ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert "no KDE" in texts and "no finite values" in texts
    assert re.search(r"ok \(h = [0-9.]+, n = 3\)", texts)
