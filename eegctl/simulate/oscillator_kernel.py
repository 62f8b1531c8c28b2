"""Compiled inner loop of the oscillator integrator (:func:`eegctl.simulate.oscillator._integrate`).

The scheme is the semi-implicit Euler-Maruyama step of :mod:`eegctl.simulate.oscillator` on
the state ``(x, w = h v)``: ``w <- w + h^2 (F + b u) + h G dW``, then ``x <- x + w``, with
``h^2 F`` and ``h^2 G^2`` polynomials in ``(x, w)`` (coefficients per monomial row and path).
Written as plain loops over paths, output steps and substeps and compiled by numba on first
use (``cache=True``: later processes load it from the on-disk cache). The numpy version it
replaced cost about a dozen array operations per substep, whatever the number of paths: for
the few hundred short paths of the indirect inference that was Python overhead, not
arithmetic.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["integrate_chunk"]


def _chunk(grid: np.ndarray, px: np.ndarray, pw: np.ndarray, state: np.ndarray, dw: np.ndarray, m: np.ndarray,
           push: np.ndarray, limit: np.ndarray, mean_x: bool, died: np.ndarray, i0: int, xs: np.ndarray,
           ws: np.ndarray) -> None:
    """Integrate ``k = dw.shape[0]`` output steps of every path in place.

    grid (2, R, P): coefficients of ``h^2 F`` and ``h^2 G^2`` over the monomial rows
    ``x^px[r] w^pw[r]``; state (2, P): x and w, updated; dw (k, m_max, P): fine Wiener
    increments; m (P,): substeps per path; push (k, P): ``h^2 b u`` per substep; limit (2, P):
    bounds of |x| and |w|; died (P,): for a path that left its bounds, the output step
    (counted from the start of the run, the chunk's first being ``i0 + 1``) from which it is
    lost, else larger than every step (such a path is not moved again); xs, ws (k, P): x (or its mean over the substeps, ``mean_x``) and w after each
    output step.
    """
    n_rows, n_paths, k = grid.shape[1], grid.shape[2], dw.shape[0]
    deg = max(px.max(), pw.max())
    xp = np.empty(deg + 1)
    wp = np.empty(deg + 1)
    for p in range(n_paths):
        if died[p] <= i0:
            continue
        x, w = state[0, p], state[1, p]
        for i in range(k):
            acc = 0.0
            for j in range(m[p]):
                xp[0], wp[0] = 1.0, 1.0
                for d in range(1, deg + 1):
                    xp[d] = xp[d - 1] * x
                    wp[d] = wp[d - 1] * w
                f, g2 = 0.0, 0.0
                for r in range(n_rows):
                    mono = xp[px[r]] * wp[pw[r]]
                    f += grid[0, r, p] * mono
                    g2 += grid[1, r, p] * mono
                g = np.sqrt(g2) * dw[i, j, p] if g2 > 0.0 else 0.0
                w = w + f + g + push[i, p]
                x = x + w
                acc += x
            if not (abs(x) <= limit[0, p] and abs(w) <= limit[1, p]):  # False for NaN too
                died[p] = i0 + i + 1
                state[0, p], state[1, p] = 0.0, 0.0
                break
            xs[i, p] = acc / m[p] if mean_x else x
            ws[i, p] = w
        else:
            state[0, p], state[1, p] = x, w


@functools.cache
def _compiled():
    import numba

    return numba.njit(cache=True, nogil=True)(_chunk)


def integrate_chunk(grid: np.ndarray, px: np.ndarray, pw: np.ndarray, state: np.ndarray, dw: np.ndarray,
                    m: np.ndarray, push: np.ndarray, limit: np.ndarray, mean_x: bool, died: np.ndarray, i0: int,
                    xs: np.ndarray, ws: np.ndarray) -> None:
    """:func:`_chunk`, compiled (C-contiguous float64 arrays; int64 ``px``, ``pw``, ``m``, ``died``)."""
    _compiled()(grid, px, pw, state, dw, m, push, limit, bool(mean_x), died, int(i0), xs, ws)
