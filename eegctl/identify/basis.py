"""Monomial basis ``[1, x, x^2, ..., x^degree]`` and its names, for Kramers-Moyal regression."""

from __future__ import annotations

import numpy as np

__all__ = [
    "basis_names",
    "monomials",
    "polyval",
    "polyval_finite",
    "polyder",
    "format_polynomial",
    "threshold_terms",
]


def basis_names(degree: int) -> list[str]:
    """Names ``["1", "x", "x^2", ...]`` of the monomials up to ``degree``."""
    return ["1", "x"][: degree + 1] + [f"x^{k}" for k in range(2, degree + 1)]


def monomials(x: np.ndarray, degree: int) -> np.ndarray:
    """Design matrix of monomials, shape (n_samples, degree + 1), column k = x**k."""
    x = np.asarray(x, dtype=float)
    out = np.empty((x.shape[0], degree + 1))
    out[:, 0] = 1.0
    for k in range(1, degree + 1):
        out[:, k] = out[:, k - 1] * x
    return out


def polyval(coef: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Evaluate ``sum_k coef[k] x^k`` elementwise (Horner)."""
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    for c in np.asarray(coef, dtype=float)[::-1]:
        out *= x  # in place: the same operations as ``out = out * x + c``
        if c != 0.0:  # adding 0 changes at most the sign of a zero
            out += c
    return out


def polyval_finite(coef: np.ndarray, x: np.ndarray) -> np.ndarray:
    """:func:`polyval` for an ``x`` known to be finite: Horner from the highest nonzero
    coefficient (the skipped steps give ``0 * x + 0 = 0`` exactly for finite ``x``), so a
    sparse polynomial costs fewer passes; the same values, up to the sign of zeros."""
    coef = np.asarray(coef, dtype=float)
    x = np.asarray(x, dtype=float)
    nonzero = np.flatnonzero(coef)
    if nonzero.size == 0:
        return np.zeros_like(x)
    top = int(nonzero[-1])
    out = np.full_like(x, coef[top])
    for c in coef[:top][::-1]:
        out *= x
        if c != 0.0:
            out += c
    return out


def polyder(coef: np.ndarray) -> np.ndarray:
    """Coefficients of the derivative, same length (last entry 0)."""
    coef = np.asarray(coef, dtype=float)
    d = np.zeros_like(coef)
    d[:-1] = coef[1:] * np.arange(1, coef.size)
    return d


def threshold_terms(coef: np.ndarray, rms: np.ndarray, threshold: float) -> np.ndarray:
    """Zero the terms of ``coef`` whose RMS contribution ``|c_k| rms_k`` is below
    ``threshold`` times the largest one (``rms_k``: RMS of ``x^k`` over the training data).

    Returns ``coef`` itself when ``threshold <= 0``, else a copy.
    """
    if threshold <= 0:
        return coef
    contrib = np.abs(coef) * rms
    out = coef.copy()
    if contrib.max() > 0:
        out[contrib < threshold * contrib.max()] = 0.0
    return out


def format_polynomial(name: str, coef: np.ndarray, precision: int = 4) -> str:
    """Render ``name = c0 + c1 x + ...`` skipping zero terms, e.g. ``f(x) = -5.8878 x``."""
    terms: list[str] = []
    for k, c in enumerate(np.asarray(coef, dtype=float)):
        if c == 0.0:
            continue
        mag = _magnitude(abs(c), precision)
        mono = "" if k == 0 else (" x" if k == 1 else f" x^{k}")
        sign = "-" if c < 0 else "+"
        if not terms:
            terms.append(("-" if c < 0 else "") + mag + mono)
        else:
            terms.append(f"{sign} {mag}{mono}")
    return f"{name} = " + (" ".join(terms) if terms else "0")


def _magnitude(a: float, precision: int) -> str:
    if a >= 10.0**-precision:
        return f"{a:.{precision}f}".rstrip("0").rstrip(".")
    return f"{a:.{precision}g}"
