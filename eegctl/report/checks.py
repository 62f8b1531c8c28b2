"""Report content of the model checks (issue 13): rendered from ``ChannelFit.checks`` alone.

:func:`add_checks` adds, to a channel's section, a subsection with the four checks' lines and
keys, the spectrum figure (data Welch PSD against the model's median and 10-90 % band) and the
conditional-moment figure (binned Kramers-Moyal drift and diffusion against x with error bars,
and the fitted polynomials with their band). :func:`rhythm_warnings` gives the summary lines of
the channels whose model misses the data's rhythm.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .style import PALETTE, figure

if TYPE_CHECKING:
    from eegctl.results.checks import ModelChecks
    from eegctl.results.identify import ChannelFit

    from .html import Section

__all__ = ["add_checks", "rhythm_warnings", "check_rows"]

_MARGINS = {"left": 0.07, "right": 0.99, "bottom": 0.17, "top": 0.88, "wspace": 0.3}


def rhythm_warnings(channels: Mapping[str, ChannelFit]) -> list[str]:
    """One summary warning naming the channels whose model misses a clear rhythm (or none)."""
    missed = [(ch, d.checks.spectrum.data_peak_hz) for ch, d in channels.items()
              if d.checks is not None and d.checks.misses_rhythm]
    if not missed:
        return []
    shown = ", ".join(f"{ch} ({hz:.2f} Hz)" for ch, hz in missed[:8]) + (" ..." if len(missed) > 8 else "")
    return [f"{len(missed)} channel(s) carry a clear rhythm that the fitted model does not reproduce: {shown}. "
            "A 1-D diffusion's spectrum is largest at 0 Hz, so it cannot oscillate; see each channel's model checks."]


def check_rows(c: ModelChecks) -> list[dict[str, Any]]:
    """The checks' key numbers, one row per check."""
    s, p, m, w = c.spectrum, c.predictive, c.markov, c.pawula
    return [
        {"check": "spectrum", "verdict": s.verdict,
         "numbers": f"data peak {_hz(s.data_peak_hz)} ({s.data_peak_ratio:.1f}x median), model peak "
                    f"{s.model_peak_hz:.2f} Hz, band power error {_db(s.band_power_error_db)}"},
        {"check": "predictive", "verdict": p.verdict,
         "numbers": f"model {p.model:.3f}, white {p.white_noise:.3f}, AR(1) {p.ar1:.3f}, AR(2) {p.ar2:.3f} nats"
                    + ("" if p.other is None else f", {p.other_class} {p.other:.3f}")},
        {"check": "Markov", "verdict": m.verdict,
         "numbers": f"b = {m.statistic:.3f}, model {m.model_mean:.3f} +- {m.model_sd:.3f}, z = {m.z:.1f}"},
        {"check": "Pawula", "verdict": w.verdict,
         "numbers": f"M4/(3 M2^2) = {w.ratio:.2f} [{w.ci_low:.2f}, {w.ci_high:.2f}]"},
    ]


def _hz(v: float | None) -> str:
    return "none" if v is None else f"{v:.2f} Hz"


def _db(v: float | None) -> str:
    return "n/a" if v is None else f"{v:+.1f} dB"


def _spectrum_axes(ax: Any, c: ModelChecks) -> None:
    s = c.spectrum
    f = np.asarray(s.freqs_hz)
    ax.semilogy(f[1:], np.asarray(s.data_psd)[1:], color="0.25", lw=1.2, label="data (Welch)")
    if s.model_median:
        ax.fill_between(f[1:], np.asarray(s.model_p10)[1:], np.asarray(s.model_p90)[1:], color=PALETTE[0],
                        alpha=0.25, lw=0, label=f"model 10-90 % ({s.n_paths} paths)")
        ax.semilogy(f[1:], np.asarray(s.model_median)[1:], color=PALETTE[0], lw=1.2, label="model median")
    if s.data_peak_hz is not None:
        ax.axvline(s.data_peak_hz, color=PALETTE[3], lw=0.9, ls="--", label=f"data peak {s.data_peak_hz:.2f} Hz")
    ax.set(xlabel="frequency (Hz)", ylabel="PSD (x^2 / Hz)", title="Spectrum: data vs model")
    ax.legend(fontsize=8, loc="upper right")


def _moment_axes(ax: Any, c: ModelChecks, which: str) -> None:
    m = c.moments
    assert m is not None
    est, se = np.asarray(getattr(m, which)), np.asarray(getattr(m, f"{which}_se"))
    ax.errorbar(m.x, est, yerr=1.96 * se, fmt="o", ms=3, color="0.25", lw=0.9, label="binned estimate +- 95 %")
    fit = getattr(m, f"{which}_fit")
    if fit:
        ax.fill_between(m.grid, getattr(m, f"{which}_lo"), getattr(m, f"{which}_hi"), color=PALETTE[1], alpha=0.3,
                        lw=0, label=f"band ({m.n_boot} block resamples)")
        ax.plot(m.grid, fit, color=PALETTE[1], lw=1.3, label="fitted polynomial")
    label = "drift f(x) (x / s)" if which == "drift" else "diffusion g^2(x) (x^2 / s)"
    ax.set(xlabel="x (normalized)", ylabel=label,
           title="Drift: E[dX | x] / dt" if which == "drift" else "Diffusion: Var[dX | x] / dt")
    ax.legend(fontsize=8, loc="upper right" if which == "diffusion" else "lower left")


def add_checks(sec: Section, ch: str, d: ChannelFit) -> None:
    """Add the model checks of channel ``ch`` (fit ``d``) to its section: of the 1-D model, and
    of the oscillator when it was fitted (nothing if unchecked)."""
    if d.checks is not None:
        _add(sec, ch, d.checks, f"Model checks of {ch}")
    if d.oscillator is not None and d.oscillator.checks is not None:
        _add(sec, ch, d.oscillator.checks, f"Model checks of {ch}, oscillator class")


def _add(sec: Section, ch: str, c: ModelChecks, title: str) -> None:
    sub = sec.subsection(title)
    if c.misses_rhythm:
        sub.note(c.spectrum.message, warning=True)
    sub.bullets(c.messages())
    sub.table(check_rows(c), caption=f"Model checks of {ch} ({c.model_class} model)")
    panels = 3 if c.moments is not None else 1
    fig, axes = figure(1, panels, figsize=(9.0 if panels == 3 else 4.5, 3.1), margins=_MARGINS, squeeze=False)
    _spectrum_axes(axes[0, 0], c)
    if c.moments is not None:
        _moment_axes(axes[0, 1], c, "drift")
        _moment_axes(axes[0, 2], c, "diffusion")
    sub.figure(
        fig,
        alt=f"Channel {ch}: the data's Welch power spectrum against the model's median spectrum and 10-90 % band"
            + ("; binned drift and diffusion estimates against x with error bars and the fitted polynomials with "
               "their bands" if c.moments is not None else "") + ".",
        caption="Spectra of the window and of simulated model paths of the same length and dt (block averaged as the "
                "data). Binned estimates: lag-1 conditional mean and variance of the increments (no finite-dt "
                "correction; the fitted polynomial of the corrected estimator includes one, so the two may differ "
                "where dt is large against the drift time). Error bars assume independent increments.",
    )
