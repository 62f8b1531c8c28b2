# The public names of eegctl.identify and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .basis import basis_names, format_polynomial, monomials, polyval
from .corrections import ou_variance_factor
from .diagnostics import (
    VERDICTS,
    Diagnostics,
    default_horizon,
    diagnose,
    diagnose_many,
)
from .kramers_moyal import DEFAULT_THRESHOLD, ESTIMATORS, MIN_SAMPLES, KMTargets, KramersMoyal
from .lasso_cv import LassoCVResult, lasso_cv
from .series import ChannelIdentification, identify_many, identify_series
from .wellposed import WellPosedness, check_well_posed, negative_intervals

__all__ = [
    "KramersMoyal",
    "KMTargets",
    "ESTIMATORS",
    "MIN_SAMPLES",
    "diagnose",
    "diagnose_many",
    "default_horizon",
    "DEFAULT_THRESHOLD",
    "Diagnostics",
    "VERDICTS",
    "negative_intervals",
    "check_well_posed",
    "WellPosedness",
    "identify_series",
    "identify_many",
    "ChannelIdentification",
    "basis_names",
    "format_polynomial",
    "monomials",
    "polyval",
    "ou_variance_factor",
    "lasso_cv",
    "LassoCVResult",
]
