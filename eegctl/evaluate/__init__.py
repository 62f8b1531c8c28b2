"""Metrics of control quality: RMSE, causal floor, distribution distances (generic n_dim)."""

from .control_metrics import ControlEvaluation, ControlMetrics, clipped_fraction, control_metrics
from .metrics import (
    amplitude_ratio,
    causal_floor,
    causal_floor_additive,
    kde_overlap,
    rmse,
    wasserstein_1,
)

__all__ = [
    "ControlEvaluation",
    "ControlMetrics",
    "amplitude_ratio",
    "causal_floor",
    "causal_floor_additive",
    "clipped_fraction",
    "control_metrics",
    "kde_overlap",
    "rmse",
    "wasserstein_1",
]
