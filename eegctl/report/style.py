"""One figure style for every eegctl report.

Figures are created with :func:`figure`, which returns a :class:`matplotlib.figure.Figure`
attached to an Agg canvas (no GUI backend, no pyplot global state), so reports render the same
on a headless server, in a worker thread and on a laptop. :data:`PALETTE` is the Okabe-Ito
colour-blind-safe palette, used as the default colour cycle.

:func:`kde_plot` draws Gaussian kernel density estimates and states the bandwidth it used in the
legend, because a KDE without its bandwidth cannot be read. It is the only computation here, and
it is a display computation (a smoothed histogram of values the result already holds); nothing
in this package recomputes the science of a run.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["PALETTE", "STYLE_RC", "apply_style", "figure", "kde_plot", "color"]

#: Okabe & Ito (2008) colour-blind-safe palette, most distinguishable colours first
#: (blue, orange, bluish green, vermillion, reddish purple, sky blue, yellow, black).
PALETTE: tuple[str, ...] = (
    "#0072B2",
    "#E69F00",
    "#009E73",
    "#D55E00",
    "#CC79A7",
    "#56B4E9",
    "#F0E442",
    "#000000",
)

#: matplotlib rc settings of the report style (readable at ~110 dpi on a laptop screen).
STYLE_RC: dict[str, Any] = {
    "figure.dpi": 110,
    "savefig.dpi": 110,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans", "Liberation Sans", "Arial", "Helvetica"],
    "font.size": 10.5,
    "axes.titlesize": 11.5,
    "axes.titleweight": "bold",
    "axes.labelsize": 10.5,
    "xtick.labelsize": 9.5,
    "ytick.labelsize": 9.5,
    "legend.fontsize": 9.5,
    "legend.framealpha": 0.9,
    "axes.grid": True,
    "grid.color": "#d9d9d9",
    "grid.linewidth": 0.6,
    "grid.alpha": 1.0,
    "axes.axisbelow": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.edgecolor": "#555555",
    "axes.linewidth": 0.8,
    "axes.prop_cycle": mpl.cycler(color=list(PALETTE)),
    "lines.linewidth": 1.3,
    "image.cmap": "viridis",
    "svg.fonttype": "none",
}


_RULE_NAMES = {"scott": "Scott's rule", "silverman": "Silverman's rule"}


def color(i: int) -> str:
    """Return the ``i``-th palette colour (cycling)."""
    return PALETTE[i % len(PALETTE)]


def apply_style() -> None:
    """Set the report style in the global matplotlib rcParams.

    matplotlib reads some settings when an artist is created (font sizes, grid) and others when
    a figure is saved, so the style is applied globally rather than in a context manager.
    Calling it repeatedly is cheap and idempotent.
    """
    mpl.rcParams.update(STYLE_RC)


def figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    figsize: tuple[float, float] | None = None,
    margins: Mapping[str, float] | None = None,
    **kw: Any,
) -> tuple[Figure, Any]:
    """Create a styled figure and its axes, rendered with the Agg backend.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes, as :meth:`matplotlib.figure.Figure.subplots`.
    figsize : (float, float), optional
        Size in inches. Default: 9 in wide (about 990 px at 110 dpi, the report's column) and
        2.9 in per row.
    margins : mapping, optional
        Fixed subplot parameters (``left``, ``right``, ``bottom``, ``top``, ``wspace``,
        ``hspace``, as fractions) instead of matplotlib's constrained layout, which measures
        every label in an extra drawing pass (measured: 0.9 s -> 0.5 s for a 2 x 2 channel
        figure). For figures drawn many times with the same structure.
    **kw
        Passed to :meth:`~matplotlib.figure.Figure.subplots` (``sharex``, ``sharey``,
        ``squeeze``, ``gridspec_kw``, ``subplot_kw``, ...).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : Axes or numpy.ndarray of Axes
        As returned by ``Figure.subplots`` (a single Axes for a 1 x 1 grid by default).
    """
    if nrows < 1 or ncols < 1:
        raise ValueError(f"figure needs nrows >= 1 and ncols >= 1, got {nrows} x {ncols}.")
    apply_style()
    if figsize is None:
        figsize = (9.0, max(2.9, 2.9 * nrows))
    fig = Figure(figsize=figsize, dpi=STYLE_RC["figure.dpi"], layout=None if margins else "constrained")
    FigureCanvasAgg(fig)
    if margins:
        fig.subplots_adjust(**margins)
    axes = fig.subplots(nrows, ncols, **kw)
    return fig, axes


def kde_plot(
    ax: Axes,
    data_by_label: Mapping[str, Any],
    bw_method: str | float | Callable[..., float] = "scott",
    xlabel: str | None = None,
    *,
    ylabel: str = "density",
    title: str | None = None,
    fill: bool = True,
    n_grid: int = 512,
    colors: Mapping[str, str] | None = None,
) -> dict[str, float | None]:
    """Draw one Gaussian KDE per label on ``ax`` and state each bandwidth in the legend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    data_by_label : mapping of str to array_like
        Values per curve (any shape, flattened; non-finite values are dropped).
    bw_method : {"scott", "silverman"} or float or callable
        Bandwidth rule, as :class:`scipy.stats.gaussian_kde`.
    xlabel : str, optional
        Label of the x axis, with units.
    ylabel : str
        Label of the y axis.
    title : str, optional
        Axes title; the bandwidth rule is appended to it.
    fill : bool
        Shade the area under each curve.
    n_grid : int
        Number of evaluation points on the common x grid.
    colors : mapping of str to colour, optional
        Colour per label (default: the palette in order).

    Returns
    -------
    dict of str to float or None
        The bandwidth h (in the units of the data: kernel standard deviation) used per label;
        None where no KDE could be drawn (fewer than 2 finite values or constant data, drawn as
        a vertical line instead).
    """
    from scipy.stats import gaussian_kde

    clean: dict[str, np.ndarray] = {}
    for label, values in data_by_label.items():
        arr = np.asarray(values, dtype=float).ravel()
        clean[str(label)] = arr[np.isfinite(arr)]
    kdes: dict[str, Any] = {}
    bandwidths: dict[str, float | None] = {}
    for label, arr in clean.items():
        if arr.size < 2 or np.ptp(arr) == 0:
            bandwidths[label] = None
            continue
        try:
            kde = gaussian_kde(arr, bw_method=bw_method)
        except np.linalg.LinAlgError:
            bandwidths[label] = None
            continue
        kdes[label] = kde
        bandwidths[label] = float(np.sqrt(kde.covariance[0, 0]))
    nonempty = [a for a in clean.values() if a.size]
    if nonempty:
        lo = min(float(a.min()) for a in nonempty)
        hi = max(float(a.max()) for a in nonempty)
        pad = max([3.0 * h for h in bandwidths.values() if h] + [0.05 * (hi - lo), 1e-12])
        grid = np.linspace(lo - pad, hi + pad, n_grid)
    else:
        grid = np.linspace(-1.0, 1.0, n_grid)
    for i, (label, arr) in enumerate(clean.items()):
        c = colors[label] if colors and label in colors else color(i)
        h = bandwidths[label]
        if label in kdes:
            dens = kdes[label](grid)
            ax.plot(grid, dens, color=c, label=f"{label} (h = {h:.3g}, n = {arr.size})")
            if fill:
                ax.fill_between(grid, dens, color=c, alpha=0.18, linewidth=0)
        elif arr.size:
            ax.axvline(float(arr[0]) if np.ptp(arr) == 0 else float(np.median(arr)), color=c,
                       linestyle="--", label=f"{label} (constant {arr[0]:.3g}: no KDE, n = {arr.size})")
        else:
            ax.plot([], [], color=c, label=f"{label} (no finite values)")
    rule = _RULE_NAMES.get(str(bw_method).lower(), None) if isinstance(bw_method, str) else None
    if rule is None:
        rule = (f"factor {bw_method:g} x data std" if isinstance(bw_method, int | float)
                else f"rule {bw_method!s}")
    suffix = f"Gaussian KDE, bandwidth h by {rule}"
    ax.set_title(f"{title}\n({suffix})" if title else f"({suffix})")
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    if clean:
        ax.legend(loc="best")
    return bandwidths
