"""NG-RC and stochastic NG-RC one-step models (Cheng, Gao, Duan 2025, arXiv 2505.09327)."""

from .features import feature_names, monomial_index, n_features, n_state_features, state_features
from .ngrc import DEFAULT_ALPHAS, NGRC, design_matrix

__all__ = [
    "NGRC",
    "DEFAULT_ALPHAS",
    "design_matrix",
    "feature_names",
    "monomial_index",
    "n_features",
    "n_state_features",
    "state_features",
]
