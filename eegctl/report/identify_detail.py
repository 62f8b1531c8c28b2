"""The per-channel parts of the identify report: the compact row's sparkline, the full detail
section of a channel, and the hook that lets other modules add blocks to that section.

Figures are drawn on one figure per kind, built once per report and given each channel's data
(:class:`ChannelFigure`, :class:`Sparkline`): matplotlib's cost is in creating artists and
laying out text, not in drawing a line, so reusing the artists costs a fraction of building a
new figure per channel. Time series longer than the panel is wide are cut to their per-pixel
minimum and maximum (:func:`~eegctl.report.figures.minmax_decimate`).

Extra detail blocks (issue 18 hook): :data:`DETAIL_BLOCKS` is a list of :class:`DetailBlock`;
each detail section calls every ``build(ctx)`` in order after its own content, with a
:class:`ChannelContext` (the section to add to, the channel's fit and arrays, and ``reuse`` to
keep one figure across channels). ``figures`` is how many figures a block adds per channel
(for the progress total). Example::

    from eegctl.report.identify_detail import DETAIL_BLOCKS, DetailBlock
    DETAIL_BLOCKS.append(DetailBlock("spectrum", build_spectrum, figures=1))
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eegctl.options import ESTIMATOR_LABELS
from eegctl.results.identify import ChannelFit, IdentifyResult, OtherFit, SeriesFit

from .checks import add_checks
from .figures import minmax_decimate
from .html import Section
from .intervals import interval_table
from .oscillator import oscillator_blocks
from .style import PALETTE, bandwidth_rule, figure, kde_curve

__all__ = ["DETAIL_BLOCKS", "ChannelContext", "ChannelFigure", "DetailBlock", "Sparkline",
           "channel_arrays", "channel_section", "detail_figures"]

Arrays = Mapping[str, np.ndarray]

PAPER_COEFFICIENTS = {
    "drift": [0.0, -5.8878, 0.0, 0.0],
    "diffusion": [0.0, -0.1150, 4.0277, 0.0375],
}
"""The paper's reported EEG coefficients (Cheng, Gao, Duan 2025; METHOD.md section 2)."""

#: The four series of the KDE panel: label -> key in the channel's arrays.
KDE_SERIES = {"dX/dt target (data)": "f_true", "f_pred": "f", "g2 target (data)": "g2_true",
              "g2_pred": "g2_fit"}


def est(name: str) -> str:
    """The reader's name of an estimator (``paper`` is the paper's method, run by eegctl)."""
    return ESTIMATOR_LABELS.get(name, name)


@dataclass
class ChannelContext:
    """What a detail block builder gets for one channel."""

    section: Section  # the channel's detail section: add blocks to it
    name: str
    fit: ChannelFit
    series: Arrays  # the channel's own arrays ("ch<i>/" prefix removed), plus "x"
    arrays: Arrays  # every array of the result
    result: IdentifyResult
    cache: dict[str, Any] = field(default_factory=dict)  # shared by every channel of the report

    def reuse(self, key: str, make: Callable[[], Any]) -> Any:
        """The object ``make()`` built for the first channel under ``key`` (a figure that each
        channel redraws with its own data; pass ``close=False`` to ``Section.figure``)."""
        if key not in self.cache:
            self.cache[key] = make()
        return self.cache[key]


@dataclass(frozen=True)
class DetailBlock:
    """A builder of extra content for each channel's detail section."""

    name: str
    build: Callable[[ChannelContext], None]
    figures: int = 0  # figures it adds per channel


#: Extra blocks of every detail section, in order (see the module docstring).
DETAIL_BLOCKS: list[DetailBlock] = []


def detail_figures(d: ChannelFit) -> int:
    """Figures the detail section of channel fit ``d`` embeds: its own four-panel figure, one
    model-checks figure per checked model class (:func:`eegctl.report.checks.add_checks`) and
    those of the blocks."""
    checked = (d.checks is not None) + (d.oscillator is not None and d.oscillator.checks is not None)
    return 1 + checked + sum(b.figures for b in DETAIL_BLOCKS)


def channel_arrays(d: ChannelFit, arrays: Arrays) -> dict[str, np.ndarray]:
    """The arrays of one channel without their ``ch<i>/`` prefix, plus ``x``: the normalized
    data at the fitted samples."""
    prefix = f"ch{d.index}/"
    a = {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}
    return {**a, "x": arrays["overview_normalized"][a["index"], d.index]}


def _width_px(ax: Any) -> int:
    return max(1, int(ax.get_window_extent().width))


class Sparkline:
    """The compact row's picture: above, the data (grey); below, one path simulated from the
    model (blue), on the data's scale and clipped at 1.5 times its largest value (a path that
    blows up runs into the edge, one that collapses is a flat line); no text (100 dpi)."""

    DPI = 100
    SIZE = (2.2, 0.6)

    def __init__(self) -> None:
        self.fig, ax = figure(figsize=self.SIZE, margins={"left": 0.01, "right": 0.99,
                                                          "bottom": 0.03, "top": 0.97})
        ax.set_axis_off()
        (self.data,) = ax.plot([], [], lw=0.6, color="0.35")
        (self.sim,) = ax.plot([], [], lw=0.7, color=PALETTE[0])
        ax.set_ylim(-2.6, 2.6)
        self.ax = ax
        self.bins = int(self.SIZE[0] * self.DPI)

    def draw(self, d: ChannelFit, arrays: Arrays, dt: float) -> Any:
        x = arrays["overview_normalized"][:, d.index]
        centre = float(np.nanmedian(x)) if np.isfinite(x).any() else 0.0
        scale = float(np.nanmax(np.abs(x - centre))) if np.isfinite(x).any() else 1.0
        scale = scale if scale > 0 else 1.0
        self.data.set_data(*minmax_decimate(np.arange(x.size) * dt, (x - centre) / scale + 1.25, self.bins))
        sim = arrays[f"ch{d.index}/simulated"]
        path = sim[:, 0] if sim.ndim == 2 and sim.shape[1] else np.array([])
        ok = np.isfinite(path)
        y = np.clip((path[ok] - centre) / scale, -1.5, 1.5) * (1.1 / 1.5) - 1.25
        self.sim.set_data(*minmax_decimate((np.arange(path.size) * dt)[ok], y, self.bins))
        self.ax.set_xlim(0, max(x.size, path.size, 2) * dt)
        return self.fig


#: Fixed margins of the per-channel figure (no constrained layout: drawn once per channel).
_MARGINS = {"left": 0.075, "right": 0.985, "bottom": 0.075, "top": 0.945, "wspace": 0.22,
            "hspace": 0.5}


class ChannelFigure:
    """The four-panel figure of a detail section, built once and redrawn per channel: drift
    and squared diffusion over time (targets, both estimators, the train/test split), the
    KDEs of targets and fits, and the data beside two simulated paths."""

    def __init__(self) -> None:
        fig, axes = figure(2, 2, figsize=(9.0, 6.2), margins=_MARGINS)
        self.fig, self.axes = fig, axes
        lines: dict[str, Any] = {}
        for row, (part, unit) in enumerate((("f", "drift (normalized units / s)"),
                                            ("g2", "g^2 (normalized units^2 / s)"))):
            ax = axes[0, row]
            target = "increment target dX/dt (data)" if part == "f" else "squared-increment target (data)"
            (lines[f"{part}_true"],) = ax.plot([], [], lw=0.5, color="0.55", label=target)
            (lines[part],) = ax.plot([], [], lw=1.2, color=PALETTE[0], label=part)
            (lines[f"other_{part}"],) = ax.plot([], [], lw=1.0, ls="--", color=PALETTE[1], label=part)
            lines[f"split_{part}"] = ax.axvline(0, color="k", lw=0.8, ls=":", label="train | test")
            ax.set(xlabel="time in window (s)", ylabel=unit,
                   title="Drift over time" if part == "f" else "Squared diffusion over time")
            ax.legend(fontsize=8, loc="upper right")
        ax = axes[1, 0]
        for i, label in enumerate(KDE_SERIES):
            (lines[f"kde{i}"],) = ax.plot([], [], color=PALETTE[i], label=label)
        ax.set(xlabel="value (normalized units / s)", ylabel="density",
               title=f"KDE of targets and fits\n(Gaussian KDE, bandwidth h by {bandwidth_rule('scott')})")
        ax.legend(fontsize=8, loc="upper right")
        self.fills: list[Any] = []
        ax = axes[1, 1]
        (lines["data"],) = ax.plot([], [], lw=0.6, color="0.4", label="data")
        for j in range(2):
            (lines[f"sim{j}"],) = ax.plot([], [], lw=0.8, color=PALETTE[2 + j], label=f"simulated path {j + 1}")
        ax.set(xlabel="time in window (s)", ylabel="x (normalized)", title="Data vs simulated identified SDE")
        ax.legend(fontsize=8, loc="upper right")
        self.lines = lines

    def _legend(self, ax: Any, labels: list[str]) -> None:
        for text, label in zip(ax.get_legend().get_texts(), labels, strict=False):
            text.set_text(label)

    def draw(self, d: ChannelFit, a: Arrays, arrays: Arrays, dt: float) -> tuple[Any, dict[str, float | None]]:
        """The figure with channel ``d``'s data (``a``: :func:`channel_arrays`) and the KDE
        bandwidths per series."""
        ln, axes = self.lines, self.axes
        t, to = a["index"] * dt, a["other_index"] * dt
        n_train = int(a["n_train"])
        bins = _width_px(axes[0, 0])
        for part, fit_key in (("f", "f"), ("g2", "g2_fit")):
            ln[f"{part}_true"].set_data(*minmax_decimate(t, a[f"{part}_true"], bins))
            ln[part].set_data(*minmax_decimate(t, a[fit_key], bins))
            ln[f"other_{part}"].set_data(*minmax_decimate(to, a[f"other_{fit_key}"], bins))
            ln[f"split_{part}"].set_xdata([t[n_train - 1]] * 2)
        for k, part in enumerate(("f_pred", "g2_pred")):
            ax = axes[0, k]
            self._legend(ax, [ax.get_legend().get_texts()[0].get_text(), f"{part} ({est(d.estimator)})",
                              f"{part} ({est(d.other.estimator)})", "train | test"])
        bw = self._kdes(a)
        xdata = arrays["overview_normalized"][:, d.index]
        ln["data"].set_data(*minmax_decimate(np.arange(xdata.size) * dt, xdata, bins))
        sim = a["simulated"]
        ts = np.arange(sim.shape[0]) * dt
        for j in range(2):
            path = sim[:, j] if j < sim.shape[1] else np.array([])
            ok = np.isfinite(path)
            ln[f"sim{j}"].set_data(*minmax_decimate(ts[: path.size][ok], path[ok], bins))
        for ax in axes.flat:
            ax.relim()
            ax.autoscale_view()
        axes[1, 0].set_ylim(bottom=0)
        return self.fig, bw

    def _kdes(self, a: Arrays) -> dict[str, float | None]:
        ax = self.axes[1, 0]
        for fill in self.fills:
            fill.remove()
        self.fills = []
        bw: dict[str, float | None] = {}
        labels = []
        for i, (label, key) in enumerate(KDE_SERIES.items()):
            values = np.asarray(a[key], dtype=float)
            n = int(np.isfinite(values).sum())
            curve = kde_curve(values, n_grid=256)  # (the panel is ~420 px wide)
            line = self.lines[f"kde{i}"]
            if curve is None:
                bw[label] = None
                line.set_data([], [])
                labels.append(f"{label} (no KDE: constant or too few values, n = {n})")
                continue
            grid, density, h = curve
            bw[label] = h
            line.set_data(grid, density)
            self.fills.append(ax.fill_between(grid, density, color=PALETTE[i], alpha=0.18, linewidth=0))
            labels.append(f"{label} (h = {h:.3g}, n = {n})")
        self._legend(ax, labels)
        return bw


def corrections(d: SeriesFit) -> list[str]:
    corr = d.corrections
    items = [f"Corrections applied ({est(d.estimator)}): {corr.summary}."]
    items += [f"Fallback: {f}." for f in corr.fallbacks]
    if corr.diffusion.reason:
        items.append(f"Diffusion: {corr.diffusion.method}: {corr.diffusion.reason}.")
    return items


def coef_rows(d: SeriesFit) -> list[dict[str, Any]]:
    o = d.other
    rows = []
    for k, term in enumerate(d.basis):
        row: dict[str, Any] = {"term": term,
                               f"f ({est(d.estimator)})": d.drift.coef[k],
                               f"g^2 ({est(d.estimator)})": d.diffusion.coef[k],
                               f"f ({est(o.estimator)})": o.drift.coef[k],
                               f"g^2 ({est(o.estimator)})": o.diffusion.coef[k]}
        if k < len(PAPER_COEFFICIENTS["drift"]):
            row["f (paper, reported)"] = PAPER_COEFFICIENTS["drift"][k]
            row["g^2 (paper, reported)"] = PAPER_COEFFICIENTS["diffusion"][k]
        rows.append(row)
    return rows


def penalty_rows(d: SeriesFit | OtherFit) -> list[dict[str, Any]]:
    return [{"part": name, "estimator": est(d.estimator), "Lasso alpha": part.alpha,
             "RMSE train": part.rmse_train, "RMSE test": part.rmse_test}
            for name, part in (("drift", d.drift), ("diffusion", d.diffusion))]


def diagnostic_rows(d: SeriesFit) -> list[dict[str, Any]]:
    """The scalar diagnostics (the messages and intervals are shown elsewhere)."""
    dg = vars(d.diagnostics)
    return [{"diagnostic": k, "value": v} for k, v in dg.items()
            if k != "messages" and not isinstance(v, tuple | list | dict) and not hasattr(v, "__dataclass_fields__")]


def regime_rows(d: ChannelFit) -> list[dict[str, Any]]:
    if d.regimes is None:
        return []
    rows = []
    for label, part in d.regimes.fits().items():
        if part is not None:
            rows.append({"regime": label, "f(x)": part.equations[0], "g^2(x)": part.equations[1],
                         "verdict": part.diagnostics.verdict})
        elif label in d.regimes.skipped:
            rows.append({"regime": label, "f(x)": "-", "g^2(x)": "-",
                         "verdict": f"skipped: {d.regimes.skipped[label]}"})
    return rows


def channel_section(ctx: ChannelContext, dt: float) -> None:
    """Fill one channel's detail section: equations, corrections, coefficient and penalty
    tables, the four-panel figure, verdict and diagnostics, regimes, then :data:`DETAIL_BLOCKS`."""
    sec, ch, d, a = ctx.section, ctx.name, ctx.fit, ctx.series
    sec.equation("\n".join(d.equations))
    sec.bullets(corrections(d))
    sec.table(coef_rows(d), caption=f"Coefficients of {ch} in the paper's layout (the paper's column is its own EEG channel, for comparison)")
    interval_table(sec, ch, d, ctx.result.config["identify"].get("intervals"))
    sec.table(penalty_rows(d), caption="Penalties and regression RMSE (targets: dX/dt and (dX)^2/dt)")
    fig, bw = ctx.reuse("channel figure", ChannelFigure).draw(d, a, ctx.arrays, dt)
    bws = ", ".join(f"{k} h = {v:.3g}" for k, v in bw.items() if v is not None)
    sec.figure(fig, close=False,
               alt=f"Four panels for channel {ch}: drift and squared diffusion over time, true versus predicted with the "
               "train/test split (the grey targets are the data's increments, not a true f); their kernel density estimates; "
               "the data beside simulated paths of the model.",
               caption=f"KDE bandwidths (Scott's rule): {bws}.")
    sec.bullets([f"Verdict: {d.overall_verdict}."] + list(d.diagnostics.messages))
    sec.table(diagnostic_rows(d), caption=f"Diagnostics of {ch}")
    add_checks(sec, ch, d)
    oscillator_blocks(sec, ch, d)
    rrows = regime_rows(d)
    if rrows:
        sec.table(rrows, caption=f"{ch}: pre-ictal and ictal parts fitted separately")
    for block in DETAIL_BLOCKS:
        block.build(ctx)
