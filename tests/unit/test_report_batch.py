"""The cohort report's coefficient panels (eegctl.report.batch._box_panel)."""

import io
import warnings

import numpy as np

from eegctl.report.batch import _box_panel
from eegctl.report.style import figure


def _dots(ax):
    return [ln for ln in ax.get_lines() if ln.get_marker() == "o"]


def test_every_model_is_a_dot_and_zeros_stay_linear():
    fig, ax = figure()
    values = np.array([0.0] * 14 + [0.24, 0.19, -0.36, -0.5, 0.18, -0.3, -0.25, -0.33])
    _box_panel(ax, {"window": values}, "f: coefficient of 1", points=True)
    (dots,) = _dots(ax)
    assert np.array_equal(np.sort(dots.get_ydata()), np.sort(values))
    assert ax.get_yscale() == "linear"  # within 100x of the smallest nonzero value


def test_outliers_over_orders_of_magnitude_get_a_symlog_axis():
    fig, ax = figure()
    _box_panel(ax, {"pre-ictal": np.r_[np.linspace(-1, 1, 20), 5e3], "ictal": np.linspace(-1, 1, 20)}, "t")
    assert ax.get_yscale() == "symlog"


def test_one_model_per_panel_renders_without_layout_warnings():
    fig, axes = figure(2, 4, figsize=(9.0, 5.8), squeeze=False)
    for ax, v in zip(axes.ravel(), [-13.6, 0.0, 0.0, 0.0, 0.411, 0.0, 0.0, 0.0], strict=True):
        _box_panel(ax, {"window": np.array([v])}, "coefficient", points=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig.savefig(io.BytesIO(), format="png")


def test_clipped_windows_are_named_from_outcomes_and_reused_rows():
    from types import SimpleNamespace

    import pandas as pd

    from eegctl.report.batch import _clipped_recordings

    result = SimpleNamespace(recordings=[SimpleNamespace(path="/d/a.edf", window_clipped=True),
                                         SimpleNamespace(path="/d/b.edf", window_clipped=False)])
    rows = pd.DataFrame({"recording_name": ["b.edf", "c.edf", "d.edf"], "window_clipped": [False, True, None]})
    assert _clipped_recordings(result, rows) == ["a.edf", "c.edf"]  # c.edf: reused from an earlier run
    assert _clipped_recordings(result, rows.drop(columns="window_clipped")) == ["a.edf"]  # version-1 rows
