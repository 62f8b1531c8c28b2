"""Kramers-Moyal identification of 1-D SDEs ``dX = f(X) dt + g(X) dW`` (METHOD.md section 2;
Cheng, Gao, Duan 2025, arXiv 2505.09327)."""

from .basis import basis_names, format_polynomial, monomials, polyval
from .corrections import ou_variance_factor
from .diagnostics import VERDICTS, Diagnostics, diagnose, negative_intervals
from .kramers_moyal import ESTIMATORS, MIN_SAMPLES, KMTargets, KramersMoyal
from .lasso_cv import LassoCVResult, lasso_cv
from .series import ChannelIdentification, identify_series

__all__ = [
    "KramersMoyal",
    "KMTargets",
    "ESTIMATORS",
    "MIN_SAMPLES",
    "diagnose",
    "Diagnostics",
    "VERDICTS",
    "negative_intervals",
    "identify_series",
    "ChannelIdentification",
    "basis_names",
    "format_polynomial",
    "monomials",
    "polyval",
    "ou_variance_factor",
    "lasso_cv",
    "LassoCVResult",
]
