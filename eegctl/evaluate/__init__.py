"""Metrics of control quality: RMSE, causal floor, distribution distances (generic n_dim)."""

from .metrics import (
    amplitude_ratio,
    causal_floor,
    causal_floor_additive,
    kde_overlap,
    rmse,
    wasserstein_1,
)

__all__ = [
    "amplitude_ratio",
    "causal_floor",
    "causal_floor_additive",
    "kde_overlap",
    "rmse",
    "wasserstein_1",
]
