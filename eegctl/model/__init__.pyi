# The public names of eegctl.model and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .features import (
    StateFeatureMap,
    feature_names,
    monomial_index,
    n_features,
    n_state_features,
    state_features,
)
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
    "StateFeatureMap",
]
