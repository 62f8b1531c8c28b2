"""Per-channel normalization and block-average downsampling (METHOD.md section 1)."""

from __future__ import annotations

import numpy as np

from eegctl.errors import check_option
from eegctl.options import NORMALIZATIONS

__all__ = ["NORMALIZATIONS", "normalize", "normalization_params", "apply_normalization", "block_average"]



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
    center, scale, flat = normalization_params(x, method)
    return apply_normalization(x, center, scale, flat), flat


def normalization_params(
    x: np.ndarray, method: str = "minmax", *, minmax: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-channel affine normalization ``y = (x - center) / scale`` without copying ``x``.

    Returns ``(center, scale, flat)`` for each column; flat columns get scale 1 (and are set
    to 0 by :func:`apply_normalization`). Because the map is affine it commutes with block
    averaging: normalizing then averaging equals averaging then normalizing. ``minmax`` passes
    per-column minima and maxima already computed (saves a pass over ``x``).
    """
    check_option("normalize", method, NORMALIZATIONS)
    x = np.asarray(x, dtype=float)
    if method == "minmax":
        lo, hi = minmax if minmax is not None else (x.min(axis=0), x.max(axis=0))
        center, spread = (lo + hi) / 2, hi - lo
    elif method == "zscore":
        center, spread = x.mean(axis=0), x.std(axis=0)
    else:
        center, spread = np.zeros(x.shape[1]), np.ptp(x, axis=0)
        flat = ~(spread > 0)
        return center, np.ones(x.shape[1]), flat
    flat = ~(spread > 0)
    return center, np.where(flat, 1.0, spread), flat


def apply_normalization(y: np.ndarray, center: np.ndarray, scale: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """``(y - center) / scale`` per column, flat columns set to 0 (a new array)."""
    out = (np.asarray(y, dtype=float) - center) / scale
    out[:, flat] = 0.0
    return out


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
    weights = np.full(n, 1.0 / n)
    if x.ndim == 2 and x.flags.f_contiguous and not x.flags.c_contiguous:
        # samples-first view of channels-first memory (what the loader returns): average
        # along the contiguous axis, as one BLAS matrix-vector product, without a copy
        blocks = x.T[:, : m * n].reshape(-1, n)
        return (blocks @ weights).reshape(x.shape[1], m).T
    if x.ndim == 2 and x.flags.c_contiguous:
        return np.einsum("mnc,n->mc", x[: m * n].reshape(m, n, x.shape[1]), weights)
    return x[: m * n].reshape((m, n) + x.shape[1:]).mean(axis=1)
