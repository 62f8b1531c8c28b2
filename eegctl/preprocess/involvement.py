"""How much of a seizure each channel carries: the ictal / pre-ictal power ratio in the window.

``eegctl control`` without ``--channel`` controls the channel with the largest ratio (issue 12):
a channel that carries almost none of the seizure gives a control demonstration with nothing
to suppress.
"""

from __future__ import annotations

import numpy as np

__all__ = ["INVOLVEMENT_MEASURE", "seizure_involvement"]

INVOLVEMENT_MEASURE = (
    "ictal / pre-ictal power ratio in the analysis window: variance of the block-averaged signal "
    "from the seizure onset to the seizure end (or the window end), over its variance before the onset, in dB"
)
"""The measure :func:`seizure_involvement` computes, in words (recorded in results)."""


def seizure_involvement(x: np.ndarray, onset: int, stop: int | None = None) -> np.ndarray:
    """Ictal over pre-ictal power of each channel, in dB.

    Parameters
    ----------
    x : ndarray, shape (n_samples, n_channels)
        The analysis window (any per-channel affine scaling: the ratio does not depend on it).
    onset : int
        Index of the seizure onset in ``x`` (0 < onset < n_samples).
    stop : int, optional
        Index of the seizure end (default: the window end).

    Returns
    -------
    ndarray, shape (n_channels,)
        ``10 log10(var(x[onset:stop]) / var(x[:onset]))``; NaN for a channel that is not finite
        or has no pre-ictal variance.
    """
    x = np.asarray(x, dtype=float)
    stop = x.shape[0] if stop is None else max(min(int(stop), x.shape[0]), onset + 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        pre, ictal = np.var(x[:onset], axis=0), np.var(x[onset:stop], axis=0)
        db = 10.0 * np.log10(ictal / pre)
    return np.where(np.isfinite(db) & (pre > 0), db, np.nan)
