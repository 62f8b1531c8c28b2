"""Parameters, validated series and regression targets of the Kramers-Moyal estimator.

The containers shared by :class:`eegctl.identify.KramersMoyal` and the batched fits of
:mod:`eegctl.identify.km_batch` (method: Cheng, Gao & Duan 2025, arXiv 2505.09327).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from eegctl.errors import ConfigError, InputError, check_option
from eegctl.options import ESTIMATORS

from .lasso_cv import MAX_EXACT_FEATURES

__all__ = [
    "DEFAULT_THRESHOLD",
    "MIN_SAMPLES",
    "N_LAGS",
    "KMSeries",
    "KMSettings",
    "KMTargets",
    "validate_series",
]

#: Lags of the corrected drift (lag-1..3 rates).
N_LAGS = 3
MIN_SAMPLES = 50
#: Default relative sparsity threshold per estimator (``threshold=None``). ``paper``: 1e-3,
#: practically no thresholding (the paper does not state its threshold). ``corrected``: 0.1,
#: with a least-squares refit on the support; chosen on exploration data (16 double-well
#: series, seeds 1000-1015, none used by the tests: 16/16 recover the true support
#: {x, x^3} at 0.1, 15/16 at 0.05, 3/16 at 0.01) and checked on OU series.
DEFAULT_THRESHOLD = {"corrected": 0.1, "paper": 1e-3}


@dataclass(frozen=True)
class KMSettings:
    """Validated parameters of :class:`eegctl.identify.KramersMoyal` (see there); raises
    :class:`eegctl.errors.ConfigError` on construction when one is invalid."""

    degree: int = 3
    estimator: str = "corrected"
    threshold: float | None = None
    n_alphas: int = 100
    cv: int = 5
    test_size: float = 0.2
    block_size: int = 1
    refit: bool = True

    def __post_init__(self) -> None:
        check_option("estimator", self.estimator, ESTIMATORS)
        d = self.degree
        if not isinstance(d, int | np.integer) or not 1 <= d <= MAX_EXACT_FEATURES - 1:
            raise ConfigError(
                f"degree must be an integer from 1 to {MAX_EXACT_FEATURES - 1}, got {d!r}. "
                "Use degree=3 for the paper's cubic basis."
            )
        if not isinstance(self.cv, int | np.integer) or self.cv < 2:
            raise ConfigError(f"cv must be an integer >= 2 (number of folds), got {self.cv!r}.")
        if not isinstance(self.n_alphas, int | np.integer) or self.n_alphas < 1:
            raise ConfigError(f"n_alphas must be a positive integer, got {self.n_alphas!r}.")
        if not 0.0 <= float(self.test_size) < 1.0:
            raise ConfigError(f"test_size must be in [0, 1), got {self.test_size!r}; e.g. 0.2.")
        th = self.threshold
        if th is not None and (
            not isinstance(th, int | float | np.integer | np.floating) or not np.isfinite(th) or th < 0
        ):
            raise ConfigError(f"threshold must be a number >= 0 or None, got {th!r}.")
        if not isinstance(self.refit, bool | np.bool_):
            raise ConfigError(f"refit must be True or False, got {self.refit!r}.")
        b = self.block_size
        if not isinstance(b, int | np.integer) or b < 1:
            raise ConfigError(
                f"block_size must be an integer >= 1 (fine samples per block), got {b!r}; "
                "use 1 for plain samples, 16 for 256 Hz averaged to 16 Hz."
            )

    @property
    def corrected(self) -> bool:
        return self.estimator == "corrected"

    @property
    def resolved_threshold(self) -> float:
        """``threshold``, or the estimator's :data:`DEFAULT_THRESHOLD` when it is None."""
        return DEFAULT_THRESHOLD[self.estimator] if self.threshold is None else float(self.threshold)

    def rows(self, n_samples: int) -> tuple[int, int, int]:
        """``(start, n_rows, n_train)``: the rows regress on samples ``start .. start +
        n_rows - 1`` (``start = 1`` for block means: sample ``j - 1`` is the instrument), the
        first ``n_train`` of them train."""
        start = 1 if self.corrected and self.block_size > 1 else 0
        n_rows = n_samples - (N_LAGS if self.corrected else 1) - start
        return start, n_rows, int(np.floor((1.0 - float(self.test_size)) * n_rows))

    def params(self) -> dict:
        """The parameters as keyword arguments of :class:`eegctl.identify.KramersMoyal`."""
        return asdict(self)


def validate_series(x, dt) -> tuple[np.ndarray, float]:
    """``(x, dt)`` as a float array of shape (n_samples,) and seconds, or an
    :class:`eegctl.errors.InputError` saying what is wrong with them."""
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise InputError(f"dt must be a positive number of seconds, got {dt!r}.") from None
    if not np.isfinite(dt) or dt <= 0:
        raise InputError(
            f"dt must be a positive, finite number of seconds, got {dt!r}; "
            "pass 1 / sfreq (e.g. 0.0625 for 16 Hz)."
        )
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise InputError(
            f"x must be a 1-D series (n_samples,), got shape {x.shape}; fit one channel."
        )
    if x.size < MIN_SAMPLES:
        raise InputError(
            f"the series is too short: {x.size} samples, at least {MIN_SAMPLES} are needed "
            "for the train/test split and cross-validation; use a longer window."
        )
    bad = ~np.isfinite(x)
    if bad.any():
        raise InputError(
            f"the series has {int(bad.sum())} non-finite samples (NaN/inf), first at index "
            f"{int(np.flatnonzero(bad)[0])}; remove or interpolate them before fitting."
        )
    if np.ptp(x) == 0.0:
        raise InputError(
            f"the series is constant (every sample = {x[0]!r}); a flat channel has no "
            "dynamics to identify."
        )
    return x, dt


@dataclass(frozen=True, eq=False)
class KMSeries:
    """A validated series ``x`` (n_samples,) sampled every ``dt`` s, and its monomials
    ``rows`` (degree + 1, n_samples), row k = x**k (:func:`eegctl.identify.basis.monomials`,
    transposed), shared by the estimators fitted to it."""

    x: np.ndarray
    dt: float
    rows: np.ndarray

    @classmethod
    def from_array(cls, x, dt, degree: int) -> KMSeries:
        """Validate ``x`` and ``dt`` (:func:`validate_series`) and compute the monomials."""
        x, dt = validate_series(x, dt)
        rows = np.empty((int(degree) + 1, x.size))
        rows[0] = 1.0
        for k in range(1, int(degree) + 1):
            np.multiply(rows[k - 1], x, out=rows[k])
        return cls(x, dt, rows)


@dataclass(frozen=True)
class KMTargets:
    """Regression targets of a fitted :class:`KramersMoyal` on one series, for plotting.

    Attributes
    ----------
    index : ndarray of int, shape (n_rows,)
        Sample index (into the series) of the state each row is regressed on.
    x : ndarray, shape (n_rows,)
        That state.
    y1, y1_fit : ndarray, shape (n_rows,)
        Drift target ``(X_{j+1} - X_j) / dt`` (``j = index``) and its fitted value: the
        fitted one-step rate (corrected) or ``f(x)`` (paper). Units of x per second.
    f : ndarray, shape (n_rows,)
        The identified drift ``f(x)``.
    y2, y2_fit : ndarray, shape (n_rows,)
        Diffusion target (``(dX)^2 / dt`` for paper, the corrected squared residual for
        corrected) and the fitted ``g^2(x)``. Units of x^2 per second.
    n_train : int
        Rows ``[:n_train]`` are the training part, the rest the test part.
    """

    index: np.ndarray
    x: np.ndarray
    y1: np.ndarray
    y1_fit: np.ndarray
    f: np.ndarray
    y2: np.ndarray
    y2_fit: np.ndarray
    n_train: int


