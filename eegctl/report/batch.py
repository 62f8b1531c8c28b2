"""The cohort report of a batch: rendered from its :class:`~eegctl.results.batch.BatchResult`
(``OUT/batch/result.json``, version 1 or 2) and its Parquet rows alone.

Shows the coefficient distributions across recordings, pre-ictal vs ictal per coefficient, the
share of degenerate models (the simulated model collapses or blows up), the failures and the
batch's provenance. Nothing is recomputed: every number is read from the saved rows.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from eegctl.results.batch import BatchResult

from .html import Report
from .style import PALETTE, box_strip, figure

__all__ = ["render_batch", "load_rows"]

DEGENERATE = ("collapses", "blows up")
_REGIME_COLORS = {"window": PALETTE[0], "pre-ictal": PALETTE[2], "ictal": PALETTE[3]}


def load_rows(result_dir: str | os.PathLike[str], result: BatchResult) -> pd.DataFrame:
    """The rows of the recordings this batch holds (done or skipped), with its config hash."""
    folder = Path(result_dir) / result.run.results_dir
    frames = []
    for rec in result.recordings:
        name = rec.results_file
        if rec.status in ("done", "skipped") and name and (folder / name).is_file():
            frames.append(pd.read_parquet(folder / name))
    if not frames:
        return pd.DataFrame(columns=["recording", "recording_name", "channel", "regime", "skipped", "verdict"])
    rows = pd.concat(frames, ignore_index=True)
    return rows[rows["config_hash"] == result.run.config_hash].reset_index(drop=True)


def _coef_columns(rows: pd.DataFrame) -> list[str]:
    cols = [c for c in rows.columns if c.startswith(("drift_c", "diffusion_c"))]
    return sorted(cols, key=lambda c: (not c.startswith("drift"), int(c.rsplit("c", 1)[1])))


def _label(col: str) -> str:
    part, k = col.rsplit("_c", 1)
    term = "1" if k == "0" else ("x" if k == "1" else f"x^{k}")
    return f"{'f' if part == 'drift' else 'g^2'}: coefficient of {term}"


def _summary(rep: Report, result: BatchResult, fitted: pd.DataFrame) -> None:
    b = result.run
    c = b.counts
    paras = [
        f"{c.total} recording(s) through the {b.stage} stage on {b.n_workers} worker(s) "
        f"({b.scheduler}) in {b.seconds:.1f} s: {c.done} computed now, {c.skipped} already done "
        f"with the same input file and configuration (reused), {c.failed} failed.",
    ]
    warnings = []
    if len(fitted):
        for regime, grp in fitted.groupby("regime", sort=False):
            share = grp["verdict"].isin(DEGENERATE).mean()
            paras.append(
                f"{regime}: {len(grp)} channel model(s) from {grp['recording'].nunique()} recording(s); "
                f"{100 * share:.1f} % are degenerate (the simulated model collapses or blows up)."
            )
            if share > 0:
                warnings.append(f"{100 * share:.1f} % of the {regime} models are degenerate: they cannot stand in for the recording in simulation or control.")
        neg = fitted["negative_g2_fraction"].fillna(0) > 0 if "negative_g2_fraction" in fitted else pd.Series(dtype=bool)
        if neg.any():
            warnings.append(f"{int(neg.sum())} model(s) have a fitted g^2 that is negative on part of the data; simulations clip it at 0.")
    clipped = _clipped_recordings(result, fitted)
    if clipped:
        warnings.append(f"The analysis window was clipped (it did not fit the recording) in {len(clipped)} recording(s): "
                        f"{', '.join(clipped)}. Their models cover a shorter window than the configured one.")
    if c.failed:
        warnings.append(f"{c.failed} recording(s) failed (see Failures and failures.csv); they are not in the cohort figures.")
    rep.summary(paras, warnings)


def _clipped_recordings(result: BatchResult, fitted: pd.DataFrame) -> list[str]:
    """Names of the recordings whose analysis window was clipped: from this run's outcomes and,
    for recordings reused from an earlier run, from their rows."""
    names = {Path(r.path).name for r in result.recordings if r.window_clipped}
    if "window_clipped" in fitted and "recording_name" in fitted:
        names |= set(fitted.loc[fitted["window_clipped"].fillna(False).astype(bool), "recording_name"])
    return sorted(names)


def _recordings(rep: Report, result: BatchResult) -> None:
    sec = rep.section("Recordings")
    table = [{"recording": Path(r.path).name, "status": r.status, "rows": r.n_rows,
              "window clipped": r.window_clipped,
              "task time (s)": r.seconds, "worker": r.worker, "worker peak RSS (MiB)": r.peak_rss_mb}
             for r in result.recordings]
    sec.text("One task per recording. Task time is measured on the worker; the worker's peak resident memory "
             "is its whole process so far (Python, libraries and the largest recording it has held).")
    sec.table(table, caption="Recordings of this batch")


def _distributions(rep: Report, fitted: pd.DataFrame, coefs: list[str]) -> None:
    sec = rep.section("Coefficient distributions across recordings")
    win = fitted[fitted["regime"] == "window"]
    if win.empty:
        sec.text("No fitted channel model: nothing to show.")
        return
    sec.text("Each value is one channel of one recording over the analysis window (the paper's layout). "
             "f(x) = sum_k a_k x^k is the drift and g^2(x) = sum_k b_k x^k the squared diffusion of dX = f dt + g dW, "
             "with X the normalized signal.")
    fig, axes = figure(2, len(coefs) // 2, figsize=(9.0, 5.8), squeeze=False)
    for ax, col in zip(axes.ravel(), coefs, strict=False):
        _box_panel(ax, {"window": win[col].dropna().to_numpy()}, _label(col), points=True)
    sec.figure(fig, alt=f"Box plots of each of the {len(coefs)} drift and diffusion coefficients across {len(win)} channel models, "
                        "with every model as a dot.",
               caption="One dot per channel model (recordings and channels of the analysis window, spread sideways to "
                       "be seen); box: quartiles; line: median; whiskers: 1.5 IQR. Coefficients that the sparse fit set "
                       "to 0 sit on the 0 line. Some panels use a symmetric-log axis (linear near 0, within one IQR or up to "
                       "the smallest nonzero value) because outliers span orders of magnitude.")
    stats = [{"coefficient": _label(c), "n": int(win[c].notna().sum()), "median": win[c].median(),
              "25 %": win[c].quantile(0.25), "75 %": win[c].quantile(0.75), "share zero": float((win[c] == 0).mean())}
             for c in coefs]
    sec.table(stats, caption="Coefficient statistics (analysis window)")


def _box_panel(ax, data: dict, title: str, *, points: bool = False) -> None:
    """Box plots of ``data`` (regime -> values) side by side on ``ax``, optionally with every
    value as a dot; a symmetric-log axis when outliers span orders of magnitude."""
    box_strip(ax, data, colors=_REGIME_COLORS, points=points)
    ax.set_title(title, fontsize=8)


def _regimes(rep: Report, fitted: pd.DataFrame, coefs: list[str]) -> None:
    sec = rep.section("Pre-ictal vs ictal")
    reg = fitted[fitted["regime"].isin(["pre-ictal", "ictal"])]
    if reg.empty:
        sec.text("No regime fits in this batch (run it with --regimes on recordings with a seizure inside the window).")
        return
    fig, axes = figure(2, len(coefs) // 2, figsize=(9.0, 5.8), squeeze=False)
    for ax, col in zip(axes.ravel(), coefs, strict=False):
        _box_panel(ax, {r: reg.loc[reg["regime"] == r, col].dropna().to_numpy() for r in ("pre-ictal", "ictal")}, _label(col))
    sec.figure(fig, alt="Box plots of each coefficient, pre-ictal next to ictal, across channels and recordings.",
               caption="Box: quartiles; line: median; whiskers: 1.5 IQR; dots: beyond. Some panels use a "
                       "symmetric-log axis (linear near 0, within one IQR or up to the smallest nonzero value) because "
                       "outliers span orders of magnitude.")
    paired = reg.pivot_table(index=["recording", "channel"], columns="regime", values=coefs, aggfunc="first")
    table = []
    for c in coefs:
        pre = reg.loc[reg["regime"] == "pre-ictal", c]
        ict = reg.loc[reg["regime"] == "ictal", c]
        change = (paired[(c, "ictal")] - paired[(c, "pre-ictal")]).dropna() if (c, "ictal") in paired and (c, "pre-ictal") in paired else pd.Series(dtype=float)
        table.append({"coefficient": _label(c), "median pre-ictal": pre.median(), "median ictal": ict.median(),
                      "pairs": int(change.size), "median change (ictal - pre-ictal)": change.median() if change.size else None,
                      "share increased": float((change > 0).mean()) if change.size else None})
    sec.table(table, caption="Per coefficient: medians per regime and the change within the same recording and channel")


def _verdicts(rep: Report, fitted: pd.DataFrame) -> None:
    sec = rep.section("Degenerate models")
    if fitted.empty:
        sec.text("No fitted channel model.")
        return
    counts = pd.crosstab(fitted["regime"], fitted["verdict"])
    counts["share degenerate"] = fitted.groupby("regime")["verdict"].apply(lambda v: float(v.isin(DEGENERATE).mean()))
    sec.text("Verdict of the diagnostics of each identified model (simulated paths of the fitted SDE): 'collapses' "
             "and 'blows up' mark degenerate models, which cannot generate EEG-like signals.")
    sec.table(counts.rename_axis("regime"), caption="Model verdicts per regime")


def render_batch(
    result: BatchResult,
    arrays: Mapping[str, np.ndarray] | None,
    out: str | os.PathLike[str],
    *,
    show_identifiers: bool = False,
    result_path: str | os.PathLike[str] | None = None,
) -> Path:
    """Write the cohort report of a batch to ``out``, from its result and the Parquet rows
    beside ``result_path`` (default ``out``'s folder / result.json); the renderer interface of
    :func:`eegctl.report.render.render` (``arrays`` and ``show_identifiers`` are unused: a
    batch saves no arrays and no EDF identifiers)."""
    target = Path(out)
    result_json = Path(result_path) if result_path is not None else target.parent / "result.json"
    rows = load_rows(result_json.parent, result)
    fitted = rows[rows["skipped"].isna()] if "skipped" in rows else rows
    coefs = _coef_columns(rows)
    rep = Report(f"Batch of {result.run.counts.total} recordings ({result.run.stage})", "batch",
                 result, show_identifiers=show_identifiers, result_path=result_json)
    if coefs:  # the coefficient distributions, over the window and by regime
        rep.expect_figures(int((fitted["regime"] == "window").any())
                           + int(fitted["regime"].isin(["pre-ictal", "ictal"]).any()))
    _summary(rep, result, fitted)
    _recordings(rep, result)
    if coefs:
        _distributions(rep, fitted, coefs)
        _regimes(rep, fitted, coefs)
    if "verdict" in fitted:
        _verdicts(rep, fitted)
    sec = rep.section("Failures")
    if result.failures:
        sec.table([asdict(f) for f in result.failures], caption="Recordings that failed (also in failures.csv)")
    else:
        sec.text("No recording failed.")
    skipped = rows[rows["skipped"].notna()] if "skipped" in rows else rows.iloc[:0]
    if len(skipped):
        sec.table(skipped[["recording_name", "channel", "regime", "skipped"]], caption="Channels and regimes not modelled")
    data = rep.section("Data")
    data.text("The rows behind this report are the Parquet files in results/ (one per recording, one row per "
              "recording x channel x regime); read them with pandas.read_parquet('results').")
    data.csv_export("batch_rows", rows, "all rows of this batch")
    rep.write(target)
    return target
