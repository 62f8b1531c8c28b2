"""Report content of the coefficient intervals and of the sampling checks (issue 13, items 2, 4).

Hooks of :mod:`eegctl.report.identify`: :func:`summary_warnings` (the sampling warnings in the
summary), :func:`sampling_section` (per-channel rhythm and aliasing table) and
:func:`interval_table` (each channel's coefficients with their 95 % block-bootstrap intervals
and selection frequencies, the uncertain terms marked). Everything shown is read from the
typed result; nothing is recomputed.
"""

from __future__ import annotations

from typing import Any

from eegctl.results.identify import IdentifyResult, Regression, SeriesFit

from .html import Report, Section

__all__ = ["summary_warnings", "sampling_section", "interval_table", "interval_rows"]

#: How the report marks a term whose interval contains 0 or that was kept in fewer than half
#: the resamples.
UNCERTAIN = "uncertain"


def summary_warnings(result: IdentifyResult) -> list[str]:
    """The sampling warnings of the run (empty without a sampling check)."""
    return list(result.sampling.warnings) if result.sampling is not None else []


def _db(v: float | None) -> str:
    return "-" if v is None else f"{v:.1f}"


def _hz(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f}"


def sampling_section(rep: Report, result: IdentifyResult) -> None:
    """The section "Sampling and aliasing": what the downsampling keeps of each channel."""
    s = result.sampling
    if s is None:
        return
    sec = rep.section("Sampling and aliasing")
    filt = (f"an anti-alias low-pass (edge {s.cutoff_hz:.3g} Hz) ran before the averaging"
            if s.antialias and s.cutoff_hz is not None else "no low-pass ran before the averaging (the paper's method)")
    keep = ("" if s.max_downsample is None else
            f" The largest downsample factor that keeps every rhythm below 80 % of the new Nyquist frequency is "
            f"{s.max_downsample}.")
    sec.text(
        f"Native rate {s.sfreq:g} Hz, blocks of {s.downsample} samples: new Nyquist frequency {s.nyquist_hz:.3g} Hz; "
        f"{filt}. The rhythm is the dominant 1-30 Hz peak of the ictal part at the native rate, counted only where "
        "the ictal power is at least twice the pre-ictal power (so background alpha does not count), or of the "
        "window outside 8-13 Hz when no seizure is known. Aliased power: the native-rate PSD above the new Nyquist "
        "frequency, weighted by the block average's transfer function, relative to the power kept below it." + keep
    )
    for w in s.warnings:
        sec.note(w, warning=True)
    rows: list[dict[str, Any]] = [
        {"channel": ch, "rhythm (Hz)": _hz(c.rhythm_hz), "peak / median PSD": None if c.rhythm_ratio is None else round(c.rhythm_ratio, 1),
         "measured on": c.rhythm_source, "aliased power (dB)": _db(c.aliased_db),
         "strongest aliased (Hz)": _hz(c.alias_from_hz), "lands on (Hz)": _hz(c.alias_to_hz),
         "its gain (dB)": _db(c.alias_gain_db)}
        for ch, c in s.channels.items()
    ]
    sec.table(rows, caption="Seizure rhythm and aliasing per channel (native rate)")


def interval_rows(fit: SeriesFit) -> list[dict[str, Any]]:
    """Per term: coefficient, 95 % interval and selection frequency of f and g^2, and the mark
    (:data:`UNCERTAIN`) where the interval contains 0 or the term was kept in fewer than half
    the resamples. Empty without intervals."""
    parts: tuple[tuple[str, Regression], ...] = (("f", fit.drift), ("g^2", fit.diffusion))
    if not all(p.has_intervals for _, p in parts):
        return []
    rows = []
    for k, term in enumerate(fit.basis):
        row: dict[str, Any] = {"term": term}
        for name, p in parts:
            row[f"{name}"] = p.coef[k]
            row[f"{name} 95 % interval"] = f"[{p.ci_low[k]:.4g}, {p.ci_high[k]:.4g}]"
            row[f"{name} selected"] = f"{100 * p.selected_frac[k]:.0f} %"
            row[f"{name} mark"] = UNCERTAIN if p.uncertain_terms()[k] else ""
        rows.append(row)
    return rows


def interval_table(sec: Section, ch: str, fit: SeriesFit, n_resamples: int | None) -> None:
    """The interval table of one channel (nothing without intervals)."""
    rows = interval_rows(fit)
    if not rows:
        return
    n = f"{n_resamples} " if n_resamples else ""
    sec.table(rows, caption=(
        f"{ch}: 95 % block-bootstrap intervals ({n}resamples of contiguous blocks; each resample refitted with "
        "the same Lasso, threshold and refit) and how often each term was kept (stability selection). "
        f"'{UNCERTAIN}': the interval contains 0 or the term was kept in fewer than half the resamples."))
