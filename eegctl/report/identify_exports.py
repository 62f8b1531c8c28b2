"""The CSV exports of the identify report: every number of every channel, whether or not the
page shows that channel's detail section (one row per channel, or per channel and term)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from eegctl.results.identify import IdentifyResult

from .html import Section
from .identify_detail import (
    KDE_SERIES,
    channel_arrays,
    coef_rows,
    diagnostic_rows,
    est,
    penalty_rows,
    regime_rows,
)
from .intervals import interval_rows
from .style import kde_bandwidth

__all__ = ["add_exports"]


def _rows(result: IdentifyResult, arrays: Mapping[str, np.ndarray]) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {k: [] for k in
                                            ("models", "coefficients", "intervals", "fits", "diagnostics", "corrections",
                                             "regimes")}
    for ch, d in result.channels.items():
        out["models"].append({"channel": ch, "f(x)": d.equations[0], "g^2(x)": d.equations[1],
                              "drift test RMSE": d.drift.rmse_test, "diffusion test RMSE": d.diffusion.rmse_test,
                              "verdict": d.diagnostics.verdict})
        out["coefficients"] += [{"channel": ch, **r} for r in coef_rows(d)]
        out["intervals"] += [{"channel": ch, **r} for r in interval_rows(d)]
        out["fits"] += [{"channel": ch, **r} for fit in (d, d.other) for r in penalty_rows(fit)]
        a = channel_arrays(d, arrays)
        bandwidths = {}
        for label, key in KDE_SERIES.items():
            bandwidths[f"KDE h {label} (Scott's rule)"] = kde_bandwidth(a[key])
        out["diagnostics"].append({"channel": ch, **{r["diagnostic"]: r["value"] for r in diagnostic_rows(d)},
                                   "messages": " | ".join(d.diagnostics.messages), **bandwidths})
        corr = d.corrections
        out["corrections"].append({"channel": ch, "estimator": est(d.estimator), "summary": corr.summary,
                                   "fallbacks": " | ".join(corr.fallbacks), "diffusion method": corr.diffusion.method,
                                   "diffusion reason": corr.diffusion.reason})
        out["regimes"] += [{"channel": ch, **r} for r in regime_rows(d)]
    out["models"] += [{"channel": ch, "f(x)": "-", "g^2(x)": "-", "drift test RMSE": None,
                       "diffusion test RMSE": None, "verdict": f"skipped: {why}"} for ch, why in result.skipped.items()]
    return out


_DESCRIPTIONS = {
    "models": "the table above, equations in full",
    "coefficients": "every coefficient of every channel, both estimators, in the paper's layout",
    "intervals": "95 % block-bootstrap intervals and selection frequencies of every term (with --intervals)",
    "fits": "Lasso penalty and train/test RMSE of drift and diffusion, per channel and estimator",
    "diagnostics": "the scalar diagnostics, messages and KDE bandwidths of every channel",
    "corrections": "the corrections and fallbacks applied, per channel",
    "regimes": "the pre-ictal and ictal parts fitted separately",
}


def add_exports(sec: Section, result: IdentifyResult, arrays: Mapping[str, np.ndarray]) -> None:
    """Queue the identify report's CSV files, linked from ``sec``: the per-channel tables of
    every channel, and each channel's plotted series (``series-<channel>.csv``)."""
    import pandas as pd

    for name, rows in _rows(result, arrays).items():
        if rows:
            sec.csv_export(name, pd.DataFrame(rows), _DESCRIPTIONS[name])
    dt = result.recording.dt
    for ch, d in result.channels.items():
        a = channel_arrays(d, arrays)
        sec.csv_export(f"series-{ch}", pd.DataFrame({
            "time_s": a["index"] * dt, "x": a["x"], "dxdt_target": a["f_true"], "f_pred": a["f"],
            "dx2dt_target": a["g2_true"], "g2_pred": a["g2_fit"]}), f"the plotted drift and diffusion series of {ch}")
