"""Block-bootstrap intervals and stability selection of the Kramers-Moyal coefficients.

A fit of one series (:mod:`eegctl.identify.kramers_moyal`, after Cheng, Gao & Duan 2025,
arXiv 2505.09327) gives one coefficient per basis term; this module says how much it could
have differed. The training rows of the regression (each row: the state ``X_j`` with its
lag-1..3 increments and, for block means, the instrument ``X_{j-1}``) are resampled by the
moving-block bootstrap (Kunsch 1989): ``ceil(n_train / L)`` blocks of ``L`` contiguous rows,
each starting at a uniformly drawn row, concatenated and cut to ``n_train`` rows. Contiguous
blocks keep the serial dependence of the increments within a block (block means correlate
successive increments; EEG holds rhythms); the block length is
:func:`block_length` (``L = ceil(2 n_train^(1/3))``, 22 rows for the paper's 1200: about
1.4 s at 16 Hz, several correlation times of the fitted drifts).

Each resample is fitted by the same estimator, through the same batched sufficient-statistics
path (:func:`eegctl.identify.km_batch.km_statistics` with ``rows``, then one
:func:`~eegctl.identify.km_batch.fit_statistics` call for the original fits and all
resamples together): cross-validated Lasso, threshold and, for ``corrected``, the
least-squares refit of the kept terms. Per term:

- ``selected_frac``: the fraction of resamples in which the term was kept (stability
  selection, Meinshausen & Buhlmann 2010). A Lasso-zeroed term has a degenerate interval
  ``[0, 0]`` on its own; its selection frequency says how close it came.
- ``ci_low``, ``ci_high``: the 2.5 and 97.5 % percentiles of the coefficient over the resamples
  (the refitted value where the term was kept, 0 where it was dropped). So the interval of a
  term dropped in more than 2.5 % of the resamples contains 0. ``paper`` does not refit: its
  intervals are those of its Lasso coefficients.

Limits: the percentile interval of a biased estimator is shifted by that bias; with few
resamples the 2.5/97.5 % percentiles are coarse (at least :data:`MIN_RESAMPLES`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eegctl.errors import ConfigError
from eegctl.options import MIN_INTERVAL_RESAMPLES as MIN_RESAMPLES

from .km_batch import KMFit, KMStatistics, km_statistics

__all__ = [
    "LEVEL",
    "MIN_RESAMPLES",
    "CoefIntervals",
    "FitIntervals",
    "block_length",
    "block_resample",
    "check_intervals",
    "resample_statistics",
    "summarize_resamples",
]

#: Coverage of the percentile intervals.
LEVEL = 0.95


def block_length(n_train: int) -> int:
    """Rows per bootstrap block: ``ceil(2 n_train^(1/3))`` (the ``n^(1/3)`` rate of Hall,
    Horowitz & Jing 1995 for variance estimation, doubled for the slowly decaying
    correlation of seizure rhythms), at most ``n_train``."""
    return int(min(n_train, np.ceil(2.0 * n_train ** (1.0 / 3.0))))


def block_resample(n_train: int, length: int, rng: np.random.Generator) -> np.ndarray:
    """Moving-block bootstrap row indices, shape (n_train,): blocks of ``length`` contiguous
    rows starting at uniform positions in ``[0, n_train - length]``, concatenated."""
    n_blocks = -(-n_train // length)
    starts = rng.integers(0, n_train - length + 1, size=n_blocks)
    return (starts[:, None] + np.arange(length)[None, :]).ravel()[:n_train]


def resample_statistics(stats: KMStatistics, n_resamples: int, rng: np.random.Generator) -> list[KMStatistics]:
    """``n_resamples`` block-bootstrap resamples of the training rows of one fit's statistics,
    each as the :class:`~eegctl.identify.km_batch.KMStatistics` of the same estimator."""
    length = block_length(stats.n_train)
    return [
        km_statistics(stats.series, stats.settings, rows=block_resample(stats.n_train, length, rng))
        for _ in range(int(n_resamples))
    ]


@dataclass(frozen=True)
class CoefIntervals:
    """Bootstrap summary of one coefficient vector (one entry per basis term).

    ``low``, ``high``: the percentile interval at :data:`LEVEL`; ``selected_frac``: fraction of
    resamples in which the term was nonzero.
    """

    low: np.ndarray
    high: np.ndarray
    selected_frac: np.ndarray

    @classmethod
    def of(cls, coefs: np.ndarray) -> CoefIntervals:
        """From the resampled coefficients, shape (n_resamples, n_terms)."""
        tail = 100.0 * (1.0 - LEVEL) / 2.0
        low, high = np.percentile(coefs, [tail, 100.0 - tail], axis=0)
        return cls(low=low, high=high, selected_frac=np.mean(coefs != 0.0, axis=0))

    def to_dict(self) -> dict:
        """``{"ci_low", "ci_high", "selected_frac"}`` as lists of float (the
        :class:`eegctl.results.identify.Regression` fields)."""
        return {
            "ci_low": [float(v) for v in self.low],
            "ci_high": [float(v) for v in self.high],
            "selected_frac": [float(v) for v in self.selected_frac],
        }


@dataclass(frozen=True)
class FitIntervals:
    """Intervals of the drift and diffusion coefficients of one fit, and how they were made."""

    drift: CoefIntervals
    diffusion: CoefIntervals
    n_resamples: int
    block_length: int


def summarize_resamples(fits: Sequence[KMFit], n_train: int) -> FitIntervals:
    """The :class:`FitIntervals` of the resampled fits of one series (``n_train`` training rows)."""
    return FitIntervals(
        drift=CoefIntervals.of(np.array([f.drift_coef for f in fits])),
        diffusion=CoefIntervals.of(np.array([f.diffusion_coef for f in fits])),
        n_resamples=len(fits),
        block_length=block_length(n_train),
    )


def check_intervals(n: int) -> int:
    """``n`` resamples as an int: 0 (no intervals) or at least :data:`MIN_RESAMPLES`; raises
    :class:`eegctl.errors.ConfigError` otherwise."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or (n != 0 and n < MIN_RESAMPLES):
        raise ConfigError(
            f"intervals must be 0 (none) or a number of bootstrap resamples >= {MIN_RESAMPLES}, "
            f"got {n!r}; e.g. 50.", key="identify.intervals",
        )
    return int(n)
