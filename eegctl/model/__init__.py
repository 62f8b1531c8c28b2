"""NG-RC and stochastic NG-RC one-step models (Cheng, Gao, Duan 2025, arXiv 2505.09327)."""

import lazy_loader as _lazy

# the names and their modules: __init__.pyi (loaded on first use, SPEC 1)
__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)
