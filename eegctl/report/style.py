"""One figure style for every eegctl report, applied per figure.

Figures are created with :func:`figure`, which returns a :class:`matplotlib.figure.Figure` on an
Agg canvas (no GUI backend, no pyplot state), so reports render the same on a headless server,
in a worker thread and on a laptop. :data:`PALETTE` is the Okabe-Ito colour-blind-safe palette,
the default colour cycle.

The style (:data:`STYLE_RC`) never touches matplotlib's global ``rcParams`` outside a call:
matplotlib reads rc settings when an artist is created (line widths, title and legend fonts)
and when a figure is drawn (tick labels), so the figure and axes that :func:`figure` returns
run exactly those calls inside :func:`context` (a light ``matplotlib.rc_context``), which
restores the previous settings on return. A renderer therefore gets the report style on its report figures
and nowhere else.

:func:`kde_plot` draws kernel density estimates (scipy's ``gaussian_kde``, the curve seaborn's
``kdeplot`` draws, without its per-call overhead) and states the bandwidth in the legend, because a KDE without its bandwidth cannot be read; :func:`box_strip` draws box plots
with every value as a dot. Both only display values the result already holds.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["PALETTE", "STYLE_RC", "bandwidth_rule", "box_strip", "color", "context", "figure",
           "kde_bandwidth", "kde_curve", "kde_plot"]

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
    "axes.prop_cycle": f"cycler('color', {list(PALETTE)!r})",
    "lines.linewidth": 1.3,
    "image.cmap": "viridis",
    "svg.fonttype": "none",
}

#: Methods of report axes and figures that create or draw artists (and so read rc settings):
#: they run inside :func:`context`.
_AXES_CALLS = (
    "annotate", "axhline", "axhspan", "axline", "axvline", "axvspan", "bar", "barh", "boxplot",
    "bxp", "clear", "contour", "contourf", "errorbar", "fill", "fill_between", "fill_betweenx",
    "hexbin", "hist", "hlines", "imshow", "legend", "loglog", "matshow", "pcolormesh", "pie",
    "plot", "scatter", "semilogx", "semilogy", "set_title", "set_xlabel", "set_ylabel", "stairs",
    "stem", "step", "table", "text", "twinx", "twiny", "violinplot", "vlines",
)
_FIGURE_CALLS = (
    "add_axes", "add_subplot", "colorbar", "draw", "legend", "savefig", "subplots", "suptitle",
    "supxlabel", "supylabel", "text",
)
_RULE_NAMES = {"scott": "Scott's rule", "silverman": "Silverman's rule"}
_LOCK = threading.RLock()  # rcParams are process-global: one styled call at a time
_ACTIVE = threading.local()


def color(i: int) -> str:
    """Return the ``i``-th palette colour (cycling)."""
    return PALETTE[i % len(PALETTE)]


@contextmanager
def context() -> Iterator[None]:
    """Apply the report style for the duration of a ``with`` block (re-entrant).

    Like ``matplotlib.rc_context(STYLE_RC)``, but it saves and restores only the style's own
    settings, already validated once (:func:`_validated_style`): entering costs microseconds,
    not the millisecond of copying and validating every rc setting, and report figures enter
    it on each call that creates an artist. While the block runs no other thread holds the
    style, so the global settings are never left changed.
    """
    if getattr(_ACTIVE, "on", False):
        yield
        return
    import matplotlib as mpl

    rc: Any = mpl.rcParams  # (matplotlib types rc names as a Literal of every one)
    style = _validated_style()
    with _LOCK:
        saved = {k: rc[k] for k in style}
        dict.update(rc, style)  # without validating again, as rc_context restores
        _ACTIVE.on = True
        try:
            yield
        finally:
            _ACTIVE.on = False
            dict.update(rc, saved)


@functools.cache
def _validated_style() -> dict[str, Any]:
    """:data:`STYLE_RC` as matplotlib's validators turn it (e.g. the cycle into a Cycler)."""
    import matplotlib as mpl

    validated: Any = mpl.RcParams(STYLE_RC)
    return {k: validated[k] for k in STYLE_RC}


def _styled(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def call(self: Any, *args: Any, **kwargs: Any) -> Any:
        with context():
            return method(self, *args, **kwargs)

    return call


@functools.cache
def _report_classes() -> tuple[type[Figure], type[Axes]]:
    """A Figure and an Axes class whose artist-creating methods run in the report style."""
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    axes_cls = type("ReportAxes", (Axes,), {n: _styled(getattr(Axes, n)) for n in _AXES_CALLS})

    def _default_axes(method: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(method)
        def add(self: Any, *args: Any, **kwargs: Any) -> Any:
            if not {"axes_class", "projection", "polar"} & kwargs.keys():
                kwargs["axes_class"] = axes_cls
            return method(self, *args, **kwargs)

        return add

    attrs = {n: _styled(getattr(Figure, n)) for n in _FIGURE_CALLS}
    for n in ("add_axes", "add_subplot"):
        attrs[n] = _default_axes(attrs[n])
    return type("ReportFigure", (Figure,), attrs), axes_cls


def figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    figsize: tuple[float, float] | None = None,
    margins: Mapping[str, float] | None = None,
    **kw: Any,
) -> tuple[Figure, Any]:
    """Create a figure and its axes in the report style, rendered with the Agg backend.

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
        Its axes, and axes added later, draw in the report style (see the module docstring).
    axes : Axes or numpy.ndarray of Axes
        As returned by ``Figure.subplots`` (a single Axes for a 1 x 1 grid by default).
    """
    if nrows < 1 or ncols < 1:
        raise ValueError(f"figure needs nrows >= 1 and ncols >= 1, got {nrows} x {ncols}.")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig_cls, _ = _report_classes()
    if figsize is None:
        figsize = (9.0, max(2.9, 2.9 * nrows))
    with context():
        fig = fig_cls(figsize=figsize, dpi=STYLE_RC["figure.dpi"],
                      layout=None if margins else "constrained")
    FigureCanvasAgg(fig)
    if margins:
        fig.subplots_adjust(**margins)
    axes = fig.subplots(nrows, ncols, **kw)
    return fig, axes


def kde_bandwidth(values: Any, bw_method: str | float | Callable[..., float] = "scott") -> float | None:
    """The kernel standard deviation h of :class:`scipy.stats.gaussian_kde` for the finite
    ``values`` (seaborn's KDE uses the same); None where no KDE exists (fewer than 2 finite
    values, constant data)."""
    return _kde(values, bw_method)[1]


def _kde(values: Any, bw_method: Any) -> tuple[np.ndarray, float | None]:
    from scipy.stats import gaussian_kde

    arr = np.asarray(values, dtype=float).ravel()
    arr = arr[np.isfinite(arr)]
    if arr.size < 2 or np.ptp(arr) == 0:
        return arr, None
    try:
        return arr, float(np.sqrt(gaussian_kde(arr, bw_method=bw_method).covariance[0, 0]))
    except np.linalg.LinAlgError:
        return arr, None


def kde_curve(
    values: Any, bw_method: str | float | Callable[..., float] = "scott", *, n_grid: int = 512,
    cut: float = 3.0,
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The Gaussian KDE of the finite ``values`` with scipy's bandwidth (:func:`kde_bandwidth`),
    as seaborn draws it: ``(grid, density, h)`` over the data range plus ``cut`` bandwidths;
    None where no KDE exists. The density is the kernel sum ``gaussian_kde.evaluate`` computes
    in 1-D, summed directly (several times faster than its whitened general-dimension path)."""
    arr, h = _kde(values, bw_method)
    if h is None:
        return None
    grid = np.linspace(arr.min() - cut * h, arr.max() + cut * h, n_grid)
    z = (grid[:, None] - arr[None, :]) / h
    density = np.exp(-0.5 * z * z).sum(axis=1) / (arr.size * h * np.sqrt(2 * np.pi))
    return grid, density, h


def bandwidth_rule(bw_method: Any) -> str:
    """The legend's words for a bandwidth rule ("Scott's rule", "factor 0.5 x data std")."""
    rule = _RULE_NAMES.get(bw_method.lower()) if isinstance(bw_method, str) else None
    if rule is None:
        rule = (f"factor {bw_method:g} x data std" if isinstance(bw_method, int | float)
                else f"rule {bw_method!s}")
    return rule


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
    """Draw one Gaussian KDE per label on ``ax`` (:func:`kde_curve`), bandwidths in the legend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    data_by_label : mapping of str to array_like
        Values per curve (any shape, flattened; non-finite values are dropped).
    bw_method : {"scott", "silverman"} or float or callable
        Bandwidth rule, as :class:`scipy.stats.gaussian_kde` (which seaborn uses).
    xlabel : str, optional
        Label of the x axis, with units.
    ylabel : str
        Label of the y axis.
    title : str, optional
        Axes title; the bandwidth rule is appended to it.
    fill : bool
        Shade the area under each curve.
    n_grid : int
        Number of evaluation points per curve (over the data range plus 3 bandwidths).
    colors : mapping of str to colour, optional
        Colour per label (default: the palette in order).

    Returns
    -------
    dict of str to float or None
        The bandwidth h (in the units of the data: kernel standard deviation) used per label;
        None where no KDE could be drawn (fewer than 2 finite values or constant data, drawn as
        a vertical line instead).
    """
    bandwidths: dict[str, float | None] = {}
    with context():
        for i, (key, values) in enumerate(data_by_label.items()):
            label = str(key)
            arr = np.asarray(values, dtype=float).ravel()
            arr = arr[np.isfinite(arr)]
            c = colors[label] if colors and label in colors else color(i)
            curve = kde_curve(arr, bw_method, n_grid=n_grid)
            bandwidths[label] = None if curve is None else curve[2]
            if curve is not None:
                grid, density, h = curve
                ax.plot(grid, density, color=c, label=f"{label} (h = {h:.3g}, n = {arr.size})")
                if fill:
                    ax.fill_between(grid, density, color=c, alpha=0.18, linewidth=0)
            elif arr.size:
                ax.axvline(float(arr[0]) if np.ptp(arr) == 0 else float(np.median(arr)), color=c,
                           linestyle="--",
                           label=f"{label} (constant {arr[0]:.3g}: no KDE, n = {arr.size})")
            else:
                ax.plot([], [], color=c, label=f"{label} (no finite values)")
        suffix = f"Gaussian KDE, bandwidth h by {bandwidth_rule(bw_method)}"
        ax.set_title(f"{title}\n({suffix})" if title else f"({suffix})")
        if xlabel:
            ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_ylim(bottom=0)
        if bandwidths:
            ax.legend(loc="best")
    return bandwidths


def box_strip(
    ax: Axes,
    data: Mapping[str, Any],
    *,
    colors: Mapping[str, str] | None = None,
    points: bool = True,
    symlog: bool = True,
) -> None:
    """Box plots of ``data`` (label -> values) side by side, optionally every value as a dot.

    Boxes: quartiles, median line, whiskers at 1.5 IQR (values beyond are drawn as fliers when
    ``points`` is off). The dots are spread sideways by golden-ratio offsets, so the same values
    always give the same picture (seaborn's ``stripplot`` jitters from numpy's global random
    state, and its ``boxplot`` passes an argument matplotlib 3.11 deprecates, hence matplotlib's
    ``boxplot`` here). With ``symlog``, an axis whose values span orders of magnitude becomes
    symmetric-log: linear within one IQR of 0 (or, when most values are 0, up to the smallest
    other one).
    """
    labels = [str(k) for k in data]
    values = [np.asarray(v, dtype=float).ravel() for v in data.values()]
    with context():
        box = ax.boxplot(values, tick_labels=labels, patch_artist=True, widths=0.55,
                         showfliers=not points)
        for i, (patch, label) in enumerate(zip(box["boxes"], labels, strict=True)):
            patch.set_facecolor(colors[label] if colors and label in colors else color(i))
            patch.set_alpha(0.45)
        if points:
            for i, v in enumerate(values, start=1):
                spread = ((np.arange(v.size) * 0.618034) % 1.0 - 0.5) * 0.4
                ax.plot(i + spread, v, "o", ms=2.5, color="0.25", alpha=0.7)
        both = np.concatenate(values) if any(v.size for v in values) else np.zeros(1)
        iqr = float(np.subtract(*np.percentile(both, [75, 25])))
        nonzero = np.abs(both[both != 0])
        lin = iqr if iqr > 0 else (float(nonzero.min()) if nonzero.size else 1.0)
        if symlog and float(np.max(np.abs(both))) > 100 * lin:
            ax.set_yscale("symlog", linthresh=lin)
            ax.set_ylabel("symmetric-log axis", fontsize=8)
