"""Per-channel normalization and block-average downsampling (METHOD.md section 1)."""

from __future__ import annotations

import numpy as np

from eegctl.errors import check_option

__all__ = ["NORMALIZATIONS", "normalize", "block_average"]

NORMALIZATIONS = ("minmax", "zscore", "none")


def normalize(x: np.ndarray, method: str = "minmax") -> tuple[np.ndarray, np.ndarray]:
    """Normalize each column of ``x``.

    Parameters
    ----------
    x : ndarray, shape (n_times, n_channels)
    method : {"minmax", "zscore", "none"}
        ``minmax`` maps each channel's [min, max] to [-0.5, 0.5] (the paper's); ``zscore``
        subtracts the mean and divides by the standard deviation.

    Returns
    -------
    y : ndarray, shape (n_times, n_channels)
        Normalized copy (float64). Flat channels (max = min, or zero spread) become 0.
    flat : ndarray of bool, shape (n_channels,)
        Channels with no spread, which cannot be normalized.
    """
    check_option("normalize", method, NORMALIZATIONS)
    x = np.asarray(x, dtype=float)
    if method == "none":
        spread = np.ptp(x, axis=0)
        return x.copy(), ~(spread > 0)
    if method == "minmax":
        lo, hi = x.min(axis=0), x.max(axis=0)
        spread = hi - lo
        flat = ~(spread > 0)
        scale = np.where(flat, 1.0, spread)
        y = (x - (lo + hi) / 2) / scale
    else:
        mu, sd = x.mean(axis=0), x.std(axis=0)
        flat = ~(sd > 0)
        y = (x - mu) / np.where(flat, 1.0, sd)
    y[:, flat] = 0.0
    return y, flat


def block_average(x: np.ndarray, n: int) -> np.ndarray:
    """Average non-overlapping blocks of ``n`` samples along axis 0.

    A trailing partial block is dropped. ``x`` of shape (n_times, ...) gives
    (n_times // n, ...). ``n = 1`` returns ``x`` unchanged.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"block length must be a positive integer, got {n!r}")
    n = int(n)
    if n == 1:
        return np.asarray(x)
    x = np.asarray(x)
    m = x.shape[0] // n
    return x[: m * n].reshape((m, n) + x.shape[1:]).mean(axis=1)
