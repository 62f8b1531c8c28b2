"""The identify report: rendered from an :class:`~eegctl.results.identify.IdentifyResult` and
its arrays alone (what ``result.json`` + ``arrays.npz`` hold)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.options import ESTIMATOR_LABELS
from eegctl.results.identify import ChannelFit, IdentifyResult, SeriesFit

from .checks import add_checks, rhythm_warnings
from .html import Report
from .style import PALETTE, figure, kde_plot

__all__ = ["render_identify", "PAPER_COEFFICIENTS"]

Arrays = Mapping[str, np.ndarray]

PAPER_COEFFICIENTS = {
    "drift": [0.0, -5.8878, 0.0, 0.0],
    "diffusion": [0.0, -0.1150, 4.0277, 0.0375],
}
"""The paper's reported EEG coefficients (Cheng, Gao, Duan 2025; METHOD.md section 2)."""

_VERDICT_WORDS = {
    "usable": "behaves like the recording and can be used to simulate it",
    "collapses": "decays to a single value when simulated: it cannot stand in for the recording",
    "blows up": "diverges when simulated: it cannot stand in for the recording",
    "poor fit": "simulates, but its distribution differs from the recording's",
}


def _est(name: str) -> str:
    """The reader's name of an estimator (``paper`` is the paper's method, run by eegctl)."""
    return ESTIMATOR_LABELS.get(name, name)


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
        shown = ", ".join(names[:6]) + (f" and {len(names) - 6} more" if len(names) > 6 else "")
        paras.append(f"{len(names)} channel(s) ({shown}): the fitted model {_VERDICT_WORDS.get(verdict, verdict)}.")
    warnings = []
    for ch, d in chans.items():
        dg = d.diagnostics
        if dg.verdict in ("collapses", "blows up"):
            warnings.append(f"{ch}: the model {dg.verdict} in simulation; do not use it for control without changes.")
        if dg.negative_g2_fraction > 0:
            warnings.append(
                f"{ch}: the fitted noise strength g^2 is negative for {100 * dg.negative_g2_fraction:.1f} % of the "
                "samples; simulations clip it at 0 there."
            )
    naive = [ch for ch, d in chans.items() if d.corrections.drift == "naive" and d.estimator == "corrected"]
    if naive:
        warnings.append(
            f"{len(naive)} channel(s) ({', '.join(naive[:6])}{' ...' if len(naive) > 6 else ''}): the finite-dt correction of the "
            "drift was ill-posed for these data, so the naive estimate is shown (biased at this dt); see each channel's fallbacks."
        )
    warnings += rhythm_warnings(chans)
    if result.skipped:
        warnings.append(f"{len(result.skipped)} channel(s) were skipped: " + "; ".join(f"{k}: {v}" for k, v in result.skipped.items()))
    rep.summary(paras, warnings)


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
    fig, ax = figure(figsize=(9.0, max(3.0, 0.32 * n + 1.2)))
    spread = np.nanpercentile(np.abs(data), 99) if np.isfinite(data).any() else 1.0
    spread = spread if spread > 0 else 1.0
    for i, ch in enumerate(names):
        y = data[:, i] / (2.2 * spread) + (n - 1 - i)
        analysed = ch in result.channels
        ax.plot(t, y, lw=0.6, color=PALETTE[0] if analysed else "0.6")
    ax.set_yticks(range(n))
    ax.set_yticklabels(list(reversed(names)), fontsize=7)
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


def _coef_rows(d: SeriesFit) -> list[dict[str, Any]]:
    o = d.other
    rows = []
    for k, term in enumerate(d.basis):
        row: dict[str, Any] = {"term": term,
                               f"f ({_est(d.estimator)})": d.drift.coef[k],
                               f"g^2 ({_est(d.estimator)})": d.diffusion.coef[k],
                               f"f ({_est(o.estimator)})": o.drift.coef[k],
                               f"g^2 ({_est(o.estimator)})": o.diffusion.coef[k]}
        if k < len(PAPER_COEFFICIENTS["drift"]):
            row["f (paper, reported)"] = PAPER_COEFFICIENTS["drift"][k]
            row["g^2 (paper, reported)"] = PAPER_COEFFICIENTS["diffusion"][k]
        rows.append(row)
    return rows


#: Fixed margins of the per-channel figure (drawn once per channel: no constrained layout).
_CHANNEL_MARGINS = {"left": 0.075, "right": 0.985, "bottom": 0.075, "top": 0.955, "wspace": 0.22, "hspace": 0.5}


def _channel_figure(ch: str, d: ChannelFit, arrays: Arrays, dt: float) -> tuple[Any, dict[str, Any], dict[str, Any]]:
    i = d.index
    a = {k.split("/", 1)[1]: v for k, v in arrays.items() if k.startswith(f"ch{i}/")}
    idx, n_train = a["index"], int(a["n_train"])
    t = idx * dt
    fig, axes = figure(2, 2, figsize=(9.0, 6.2), margins=_CHANNEL_MARGINS)
    ax = axes[0, 0]
    ax.plot(t, a["f_true"], lw=0.5, color="0.55", label="increment target dX/dt (data)")
    ax.plot(t, a["f"], lw=1.2, color=PALETTE[0], label=f"f_pred ({_est(d.estimator)})")
    to = a["other_index"] * dt
    ax.plot(to, a["other_f"], lw=1.0, ls="--", color=PALETTE[1], label=f"f_pred ({_est(d.other.estimator)})")
    ax.axvline(t[n_train - 1], color="k", lw=0.8, ls=":", label="train | test")
    ax.set(xlabel="time in window (s)", ylabel="drift (normalized units / s)", title="Drift over time")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[0, 1]
    ax.plot(t, a["g2_true"], lw=0.5, color="0.55", label="squared-increment target (data)")
    ax.plot(t, a["g2_fit"], lw=1.2, color=PALETTE[0], label=f"g2_pred ({_est(d.estimator)})")
    ax.plot(to, a["other_g2_fit"], lw=1.0, ls="--", color=PALETTE[1], label=f"g2_pred ({_est(d.other.estimator)})")
    ax.axvline(t[n_train - 1], color="k", lw=0.8, ls=":")
    ax.set(xlabel="time in window (s)", ylabel="g^2 (normalized units^2 / s)", title="Squared diffusion over time")
    ax.legend(fontsize=7, loc="upper right")
    bw = kde_plot(axes[1, 0], {"dX/dt target (data)": a["f_true"], "f_pred": a["f"],
                               "g2 target (data)": a["g2_true"], "g2_pred": a["g2_fit"]},
                  xlabel="value (normalized units / s)", title="KDE of targets and fits")
    sim = a["simulated"]
    ax = axes[1, 1]
    ts = np.arange(sim.shape[0]) * dt
    xdata = arrays["overview_normalized"][:, i]
    ax.plot(np.arange(xdata.size) * dt, xdata, lw=0.6, color="0.4", label="data")
    for j in range(min(2, sim.shape[1])):
        ok = np.isfinite(sim[:, j])
        ax.plot(ts[ok], sim[ok, j], lw=0.8, color=PALETTE[2 + j], label=f"simulated path {j + 1}")
    ax.set(xlabel="time in window (s)", ylabel="x (normalized)", title="Data vs simulated identified SDE")
    ax.legend(fontsize=7, loc="upper right")
    return fig, bw, {**a, "x": arrays["overview_normalized"][a["index"], i]}


def _corrections(d: SeriesFit) -> list[str]:
    corr = d.corrections
    items = [f"Corrections applied ({_est(d.estimator)}): {corr.summary}."]
    items += [f"Fallback: {f}." for f in corr.fallbacks]
    if corr.diffusion.reason:
        items.append(f"Diffusion: {corr.diffusion.method}: {corr.diffusion.reason}.")
    return items


def _diagnostic_rows(d: SeriesFit) -> list[dict[str, Any]]:
    """The scalar diagnostics (the messages and intervals are shown elsewhere)."""
    dg = vars(d.diagnostics)
    return [{"diagnostic": k, "value": v} for k, v in dg.items() if k != "messages" and not isinstance(v, tuple | list | dict)]


def _regime_rows(d: ChannelFit) -> list[dict[str, Any]]:
    if d.regimes is None:
        return []
    rows = []
    for label, part in d.regimes.fits().items():
        if part is not None:
            rows.append({"regime": label, "f(x)": part.equations[0], "g^2(x)": part.equations[1],
                         "verdict": part.diagnostics.verdict})
        elif label in d.regimes.skipped:
            rows.append({"regime": label, "f(x)": "-", "g^2(x)": "-", "verdict": f"skipped: {d.regimes.skipped[label]}"})
    return rows


def _channel_section(rep: Report, ch: str, d: ChannelFit, arrays: Arrays, dt: float) -> None:
    import pandas as pd

    sec = rep.section(f"Channel {ch}")
    sec.equation("\n".join(d.equations))
    sec.bullets(_corrections(d))
    sec.table(_coef_rows(d), caption=f"Coefficients of {ch} in the paper's layout (the paper's column is its own EEG channel, for comparison)")
    penalties = [{"part": name, "estimator": _est(d.estimator), "Lasso alpha": part.alpha, "RMSE train": part.rmse_train,
                  "RMSE test": part.rmse_test} for name, part in (("drift", d.drift), ("diffusion", d.diffusion))]
    sec.table(penalties, caption="Penalties and regression RMSE (targets: dX/dt and (dX)^2/dt)")
    fig, bw, a = _channel_figure(ch, d, arrays, dt)
    bws = ", ".join(f"{k} h = {v:.3g}" for k, v in bw.items() if v is not None)
    sec.figure(fig, alt=f"Four panels for channel {ch}: drift and squared diffusion over time, true versus predicted with the "
               "train/test split (the grey targets are the data's increments, not a true f); their kernel density estimates; the data beside simulated paths of the model.",
               caption=f"KDE bandwidths (Scott's rule): {bws}.")
    sec.bullets([f"Verdict: {d.overall_verdict}."] + list(d.diagnostics.messages))
    sec.table(_diagnostic_rows(d), caption=f"Diagnostics of {ch}")
    add_checks(sec, ch, d)
    rrows = _regime_rows(d)
    if rrows:
        sec.table(rrows, caption=f"{ch}: pre-ictal and ictal parts fitted separately")
    sec.csv_export(f"series-{ch}", pd.DataFrame({
        "time_s": a["index"] * dt, "x": a["x"], "dxdt_target": a["f_true"], "f_pred": a["f"],
        "dx2dt_target": a["g2_true"], "g2_pred": a["g2_fit"]}), f"the plotted drift and diffusion series of {ch}")


def render_identify(
    result: IdentifyResult,
    arrays: Arrays,
    out: str | os.PathLike[str],
    *,
    show_identifiers: bool = False,
    result_path: str | os.PathLike[str] | None = None,
) -> Path:
    """Write the identify report of ``result`` (and its ``arrays.npz`` series) to ``out``."""
    import pandas as pd

    rep = Report(f"Stochastic models of {_input_name(result)}", "identify", result, show_identifiers=show_identifiers,
                 result_path=result_path)
    _summary(rep, result)
    _overview(rep, result, arrays)
    rec = result.recording
    table = rep.section("Identified models")
    table.text(
        f"Each channel is modelled as dX = f(X) dt + g(X) dW with f and g^2 polynomials in the normalized "
        f"amplitude x, fitted by Kramers-Moyal regression with a cross-validated Lasso penalty. Estimator: "
        f"{_est(result.config['identify']['estimator'])} (the other estimator is shown beside it; "
        "'paper, reported' columns hold the coefficients the paper publishes for its own EEG channel). "
        f"dt = {rec.dt:g} s."
    )
    rows: list[dict[str, Any]] = [
        {"channel": ch, "f(x)": d.equations[0], "g^2(x)": d.equations[1], "drift test RMSE": d.drift.rmse_test,
         "diffusion test RMSE": d.diffusion.rmse_test, "verdict": d.overall_verdict}
        for ch, d in result.channels.items()
    ]
    rows += [{"channel": ch, "f(x)": "-", "g^2(x)": "-", "drift test RMSE": None, "diffusion test RMSE": None,
              "verdict": f"skipped: {why}"} for ch, why in result.skipped.items()]
    table.table(rows, caption="Identified drift f and squared diffusion g^2 per channel")
    table.csv_export("models", pd.DataFrame(rows), "the table above")
    for ch, d in result.channels.items():
        _channel_section(rep, ch, d, arrays, rec.dt)
    return rep.write(Path(out))
