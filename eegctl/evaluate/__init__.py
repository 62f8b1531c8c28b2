"""Metrics of control quality (RMSE, causal floor, distribution distances) and the model checks
on the recording (spectrum, predictive, Markov, Pawula)."""

import lazy_loader as _lazy

# the names and their modules: __init__.pyi (loaded on first use, SPEC 1)
__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)
