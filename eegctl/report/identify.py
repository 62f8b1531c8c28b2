"""The identify report: rendered from an :class:`~eegctl.results.identify.IdentifyResult` and
its arrays alone (what ``result.json`` + ``arrays.npz`` hold)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.errors import InputError, suggest
from eegctl.results.identify import IdentifyResult

from .blocks import Cell
from .checks import rhythm_warnings
from .figures import minmax_decimate
from .html import Report, Section
from .identify_detail import (
    DETAIL_BLOCKS,
    PAPER_COEFFICIENTS,
    ChannelContext,
    DetailBlock,
    Sparkline,
    channel_arrays,
    channel_section,
    detail_figures,
    est,
)
from .identify_exports import add_exports
from .intervals import sampling_section, summary_warnings
from .style import PALETTE, figure
from .wellposed import wellposed_section

__all__ = ["DETAIL_ALL_UP_TO", "DETAIL_BLOCKS", "DetailBlock", "PAPER_COEFFICIENTS", "detail_channels",
           "render_identify"]

Arrays = Mapping[str, np.ndarray]

#: A report of at most this many channels shows every channel's detail section; a larger one
#: shows one compact row per channel and the detail of the channels asked for (``detail``).
DETAIL_ALL_UP_TO = 8

_VERDICT_WORDS = {
    "usable": "behaves like the recording and can be used to simulate it",
    "collapses": "decays to a single value when simulated: it cannot stand in for the recording",
    "blows up": "diverges when simulated: it cannot stand in for the recording",
    "poor fit": "simulates, but its distribution differs from the recording's",
    "ill-posed": "is ill-posed (drift not confining or g^2 negative on the data range): it cannot stand in for the recording",
}


def _input_name(result: IdentifyResult) -> str:
    return Path(result.input.path).name if result.input is not None else "the recording"


def _summary(rep: Report, result: IdentifyResult) -> None:
    rec = result.recording
    win = rec.window
    chans = result.channels
    if rec.seizures:
        s0 = rec.seizures[0]
        end = "its end is not known" if s0.stop_s is None else f"ends at {s0.stop_s:g} s"
        where = f"The seizure starts at {s0.start_s:g} s and {end} (from {s0.source})."
    else:
        where = "No seizure time was known for this recording, so the window starts at the beginning."
    paras = [
        f"Recording {_input_name(result)}: {len(chans)} channel(s) modelled over {win.start_s:.1f}-{win.stop_s:.1f} s "
        f"({win.placement}). {where}",
    ]
    verdicts: dict[str, list[str]] = {}
    for ch, d in chans.items():
        verdicts.setdefault(d.diagnostics.verdict, []).append(ch)
    for verdict, names in verdicts.items():
        paras.append(f"{len(names)} channel(s) ({_names(names)}): the fitted model {_VERDICT_WORDS.get(verdict, verdict)}.")
    warnings = _channel_warnings(result) if len(chans) <= DETAIL_ALL_UP_TO else _grouped_warnings(result)
    naive = [ch for ch, d in chans.items() if d.corrections.drift == "naive" and d.estimator == "corrected"]
    if naive:
        warnings.append(
            f"{len(naive)} channel(s) ({', '.join(naive[:6])}{' ...' if len(naive) > 6 else ''}): the finite-dt correction of the "
            "drift was ill-posed for these data, so the naive estimate is shown (biased at this dt); see each channel's fallbacks."
        )
    warnings += summary_warnings(result)
    warnings += rhythm_warnings(chans)
    if result.skipped:
        warnings.append(f"{len(result.skipped)} channel(s) were skipped: " + "; ".join(f"{k}: {v}" for k, v in result.skipped.items()))
    rep.summary(paras, warnings)


def _names(names: Sequence[str], n: int = 6) -> str:
    return ", ".join(names[:n]) + (f" and {len(names) - n} more" if len(names) > n else "")


def _channel_warnings(result: IdentifyResult) -> list[str]:
    """One warning per channel and problem (few channels)."""
    warnings = []
    for ch, d in result.channels.items():
        dg = d.diagnostics
        if dg.verdict in ("collapses", "blows up"):
            warnings.append(f"{ch}: the model {dg.verdict} in simulation; do not use it for control without changes.")
        if dg.negative_g2_fraction > 0:
            warnings.append(
                f"{ch}: the fitted noise strength g^2 is negative for {100 * dg.negative_g2_fraction:.1f} % of the "
                "samples; simulations clip it at 0 there."
            )
    return warnings


def _grouped_warnings(result: IdentifyResult) -> list[str]:
    """One warning per problem, naming the channels (many channels: the summary stays short;
    each channel's value is in its table row and diagnostics.csv)."""
    warnings = []
    for verdict in ("collapses", "blows up"):
        names = [ch for ch, d in result.channels.items() if d.diagnostics.verdict == verdict]
        if names:
            warnings.append(f"{len(names)} channel(s) ({_names(names)}): the model {verdict} in simulation; "
                            "do not use them for control without changes.")
    neg = sorted(((d.diagnostics.negative_g2_fraction, ch) for ch, d in result.channels.items()
                  if d.diagnostics.negative_g2_fraction > 0), reverse=True)
    if neg:
        worst = ", ".join(f"{ch} {100 * f:.1f} %" for f, ch in neg[:3])
        warnings.append(
            f"{len(neg)} channel(s): the fitted noise strength g^2 is negative for part of the samples "
            f"({100 * neg[-1][0]:.1f}-{100 * neg[0][0]:.1f} %; most: {worst}); simulations clip it at 0 there "
            "(per channel: negative_g2_fraction in diagnostics.csv)."
        )
    return warnings


def _overview(rep: Report, result: IdentifyResult, arrays: Arrays) -> None:
    rec = result.recording
    sec = rep.section("Recording overview")
    data = arrays.get("overview")
    t = arrays.get("time")
    if data is None or t is None:
        sec.text("No overview data saved with this result.")
        return
    names = rec.channels
    n = len(names)
    fig, ax = figure(figsize=(9.0, max(3.0, 0.3 * n + 1.2)))
    spread = np.nanpercentile(np.abs(data), 99) if np.isfinite(data).any() else 1.0
    spread = spread if spread > 0 else 1.0
    bins = int(0.85 * 9.0 * 110)  # pixel columns of the axes
    for i, ch in enumerate(names):
        y = data[:, i] / (2.2 * spread) + (n - 1 - i)
        analysed = ch in result.channels
        ax.plot(*minmax_decimate(t, y, bins), lw=0.6, color=PALETTE[0] if analysed else "0.6")
    ax.set_yticks(range(n))
    ax.set_yticklabels(list(reversed(names)), fontsize=8)
    ax.set_ylim(-1, n)
    for s in rec.seizures:
        stop = s.stop_s if s.stop_s is not None else t[-1]
        ax.axvspan(max(s.start_s, t[0]), min(stop, t[-1]), color=PALETTE[3], alpha=0.15, label="seizure")
    if rec.window.onset_s is not None:
        ax.axvline(rec.window.onset_s, color=PALETTE[3], lw=1)
    ax.set_xlabel("time from start of recording (s)")
    ax.set_title(f"All channels over the analysis window (block averages, dt = {rec.dt:g} s)")
    sec.figure(fig, alt=f"Stacked traces of {n} channels over the analysis window with the seizure shaded.",
               caption=f"Analysed channels in colour, skipped ones in grey, the seizure shaded. Amplitude in "
                       f"microvolts, each trace divided by {2.2 * spread:.0f} uV to share a common height.")


def detail_channels(result: IdentifyResult, detail: Sequence[str] | None) -> list[str]:
    """The channels whose full detail section the report shows: ``detail`` (names of
    identified channels, or ``["all"]``); by default every channel when there are at most
    :data:`DETAIL_ALL_UP_TO`, else none.

    Raises
    ------
    InputError
        A name that is not an identified channel of the result.
    """
    names = list(result.channels)
    if detail is None:
        return names if len(names) <= DETAIL_ALL_UP_TO else []
    if [d.lower() for d in detail] == ["all"]:
        return names
    for d in detail:
        if d not in result.channels:
            why = (f"it was skipped ({result.skipped[d]})" if d in result.skipped
                   else "it is not a channel of this result" + suggest(d, names))
            raise InputError(f"--detail {d!r}: no detail for that channel: {why}. "
                             "Give identified channels, or 'all'.")
    return list(dict.fromkeys(detail))


def _models(rep: Report, sec: Section, result: IdentifyResult, arrays: Arrays, anchors: dict[str, str]) -> None:
    rec = result.recording
    sec.text(
        f"Each channel is modelled as dX = f(X) dt + g(X) dW with f and g^2 polynomials in the normalized "
        f"amplitude x, fitted by Kramers-Moyal regression with a cross-validated Lasso penalty. Estimator: "
        f"{est(result.config['identify']['estimator'])} (the other estimator is shown beside it; "
        "'paper, reported' columns hold the coefficients the paper publishes for its own EEG channel). "
        f"dt = {rec.dt:g} s."
    )
    shown = [ch for ch in result.channels if ch in anchors]
    if len(shown) < len(result.channels):
        which = ", ".join(shown) if shown else "none"
        sec.note(f"One row per channel; full per-channel sections (figures, coefficient and diagnostic tables) "
                 f"for: {which}. Re-render with --detail CH (repeatable) or --detail all for others; every "
                 "number of every channel is in the CSV files below.")
    spark = Sparkline()
    rows: list[dict[str, Any]] = []
    ids: list[str] = []
    for ch, d in result.channels.items():
        img = rep.embed(spark.draw(d, arrays, rec.dt), dpi=Sparkline.DPI,
                        alt=f"{ch}: the data above, one path simulated from the model below")
        rows.append({"channel": Cell(ch, href=f"#{anchors[ch]}" if ch in anchors else None),
                     "data | simulated": Cell("", img=img), "verdict": d.overall_verdict,
                     "f(x)": d.equations[0].removeprefix("f(x) = "),
                     "g^2(x)": d.equations[1].removeprefix("g^2(x) = "),
                     "test RMSE f": d.drift.rmse_test, "test RMSE g^2": d.diffusion.rmse_test})
        ids.append(rep.anchor(f"row {ch}"))
    for ch, why in result.skipped.items():
        rows.append({"channel": Cell(ch), "data | simulated": Cell(""), "verdict": f"skipped: {why}",
                     "f(x)": "-", "g^2(x)": "-", "test RMSE f": None, "test RMSE g^2": None})
        ids.append(rep.anchor(f"row {ch}"))
    sec.table(rows, caption="Identified drift f and squared diffusion g^2 per channel (the picture, over the window: "
              "the data in grey above, one path simulated from the model in blue below, on the data's scale)", row_ids=ids,
              css="channels")
    add_exports(sec, result, arrays)


def render_identify(
    result: IdentifyResult,
    arrays: Arrays,
    out: str | os.PathLike[str],
    *,
    show_identifiers: bool = False,
    result_path: str | os.PathLike[str] | None = None,
    detail: Sequence[str] | None = None,
) -> Path:
    """Write the identify report of ``result`` (and its ``arrays.npz`` series) to ``out``.

    ``detail``: the channels with a full section (:func:`detail_channels`). Progress goes to
    the callback of :func:`eegctl.report.figures.progress_to`, if any."""
    chosen = detail_channels(result, detail)
    rep = Report(f"Stochastic models of {_input_name(result)}", "identify", result, show_identifiers=show_identifiers,
                 result_path=result_path)
    rep.expect_figures(1 + len(result.channels) + sum(detail_figures(result.channels[ch]) for ch in chosen))
    _summary(rep, result)
    _overview(rep, result, arrays)
    sampling_section(rep, result)
    models = rep.section("Identified models")
    sections = {ch: rep.section(f"Channel {ch}") for ch in chosen}  # (their ids, for the links)
    _models(rep, models, result, arrays, {ch: sec.id for ch, sec in sections.items()})
    wellposed_section(rep, result)
    cache: dict[str, Any] = {}
    for ch, sec in sections.items():
        d = result.channels[ch]
        channel_section(ChannelContext(sec, ch, d, channel_arrays(d, arrays), arrays, result, cache), result.recording.dt)
    return rep.write(Path(out))
