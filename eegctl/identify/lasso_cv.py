"""Exact Lasso with a cross-validated penalty, computed on per-fold sufficient statistics.

The Kramers-Moyal regressions have very few basis functions (4 for the cubic basis) and many
samples (57,600 per hour at 16 Hz). Everything the Lasso and its cross-validation need is in
the per-fold sufficient statistics ``X^T X``, ``X^T y`` and ``y^T y``; they are computed in one
pass, after which the cost no longer depends on the number of samples.

Objective (scikit-learn's, no intercept: the basis already holds the constant)::

    min_w  1/(2 n) ||y - X w||^2 + alpha ||w||_1
         = 1/2 w^T G w - b^T w + alpha ||w||_1 + const,   G = X^T X / n,  b = X^T y / n

With ``p <= 6`` features the solution is found *exactly*, not iteratively: the minimiser
satisfies ``w_A = G_AA^{-1} (b_A - alpha s_A)`` for its active set ``A`` and its sign vector
``s_A``. For every one of the ``3^p`` (active set, signs) patterns the candidate is affine in
``alpha``; among the sign-consistent candidates the one of lowest objective is the Lasso
solution (the true solution is one of them, and every sign-consistent candidate's objective
is the true Lasso objective at that point). This is evaluated for all folds and all alphas at
once with numpy, so there is no convergence tolerance and no warm-start path.

Cross-validation follows :class:`sklearn.linear_model.LassoCV` semantics: contiguous folds
(``KFold(n_splits=cv, shuffle=False)``), alpha grid ``geomspace(alpha_max, eps * alpha_max,
n_alphas)`` with ``alpha_max = max|X^T y| / n`` on the whole training set, the alpha that
minimises the validation MSE averaged over folds, then a refit on the whole training set.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

__all__ = ["LassoCVResult", "alpha_grid", "contiguous_folds", "lasso_cv", "lasso_gram"]

MAX_EXACT_FEATURES = 6


@dataclass(frozen=True)
class LassoCVResult:
    """Outcome of :func:`lasso_cv`.

    Attributes
    ----------
    coef : ndarray, shape (n_features,)
        Lasso coefficients refitted on all rows at the chosen alpha.
    alpha : float
        Chosen penalty.
    alphas : ndarray, shape (n_alphas,)
        The grid, decreasing.
    mse_path : ndarray, shape (n_alphas, n_folds)
        Validation mean squared error per alpha and fold.
    """

    coef: np.ndarray
    alpha: float
    alphas: np.ndarray
    mse_path: np.ndarray


def contiguous_folds(n: int, cv: int) -> np.ndarray:
    """Fold boundaries of ``KFold(cv, shuffle=False)`` on ``n`` rows, shape (cv + 1,)."""
    sizes = np.full(cv, n // cv, dtype=int)
    sizes[: n % cv] += 1
    return np.concatenate([[0], np.cumsum(sizes)])


def alpha_grid(xty: np.ndarray, n: int, *, n_alphas: int = 100, eps: float = 1e-3) -> np.ndarray:
    """scikit-learn's Lasso alpha grid from ``X^T y`` (shape (p,)) and the row count."""
    alpha_max = float(np.max(np.abs(xty))) / n
    if alpha_max <= np.finfo(float).resolution:
        return np.full(n_alphas, np.finfo(float).resolution)
    return np.geomspace(alpha_max, alpha_max * eps, num=n_alphas)


@functools.cache
def _patterns(p: int) -> tuple[np.ndarray, np.ndarray, tuple[tuple[np.ndarray, np.ndarray], ...]]:
    """All (active mask, sign) patterns: ``mask`` bool (m, p), ``sign`` float (m, p), and the
    groups ``(active indices, pattern rows)`` of patterns sharing an active set."""
    signs = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=p)))
    mask = signs != 0
    groups = []
    for active in sorted({tuple(r) for r in mask}):
        idx = np.flatnonzero(active)
        if idx.size:
            rows = np.flatnonzero((mask == np.array(active)).all(axis=1))
            groups.append((idx, rows))
    return mask, signs, tuple(groups)


def _solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(a) @ b


def lasso_gram(gram: np.ndarray, b: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Exact Lasso solutions from Gram statistics, vectorised over problems and alphas.

    Parameters
    ----------
    gram : ndarray, shape (k, p, p)
        ``X^T X / n`` of each of ``k`` problems (e.g. the cross-validation folds).
    b : ndarray, shape (k, p)
        ``X^T y / n`` of each problem.
    alphas : ndarray, shape (n_alphas,)
        Penalties.

    Returns
    -------
    ndarray, shape (k, n_alphas, p)
    """
    k, p, _ = gram.shape
    if p > MAX_EXACT_FEATURES:
        raise ValueError(f"exact Lasso supports at most {MAX_EXACT_FEATURES} features, got {p}")
    mask, sign, groups = _patterns(p)  # (m, p)
    m = mask.shape[0]
    u = np.zeros((k, m, p))
    v = np.zeros((k, m, p))
    for idx, rows in groups:
        gaa = gram[:, idx[:, None], idx[None, :]]  # (k, a, a)
        rhs = np.concatenate(
            [b[:, idx, None], np.broadcast_to(sign[rows][:, idx].T, (k, idx.size, rows.size))],
            axis=2,
        )
        sol = _solve(gaa, rhs)  # (k, a, 1 + r)
        u[:, rows[:, None], idx[None, :]] = sol[:, None, :, 0]
        v[:, rows[:, None], idx[None, :]] = np.transpose(sol[:, :, 1:], (0, 2, 1))
    # w(alpha) = u - alpha v ; objective a0 + a1 alpha + a2 alpha^2 on the sign-consistent set
    gu = np.einsum("kij,kmj->kmi", gram, u)
    gv = np.einsum("kij,kmj->kmi", gram, v)
    a0 = 0.5 * np.einsum("kmi,kmi->km", u, gu) - np.einsum("ki,kmi->km", b, u)
    a1 = (
        -np.einsum("kmi,kmi->km", u, gv)
        + np.einsum("ki,kmi->km", b, v)
        + np.einsum("mi,kmi->km", sign, u)
    )
    a2 = 0.5 * np.einsum("kmi,kmi->km", v, gv) - np.einsum("mi,kmi->km", sign, v)
    # sign consistency s_i (u_i - alpha v_i) > 0 on the active set is an interval lo < alpha < hi
    a = sign[None] * u  # (k, m, p); 0 off the active set
    bq = sign[None] * v
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = a / bq
    act = np.broadcast_to(mask[None], a.shape)
    hi = np.min(np.where(act & (bq > 0), ratio, np.inf), axis=-1)  # (k, m)
    lo = np.max(np.where(act & (bq < 0), ratio, -np.inf), axis=-1)
    ok0 = np.all(~act | (bq != 0) | (a > 0), axis=-1)
    al = alphas[None, None, :]
    consistent = ok0[..., None] & (al > lo[..., None]) & (al < hi[..., None])
    obj = a0[..., None] + a1[..., None] * al + a2[..., None] * al**2  # (k, m, n_alphas)
    obj = np.where(consistent, obj, np.inf)
    best = np.argmin(obj, axis=1)  # (k, n_alphas)
    ub = np.take_along_axis(u, best[..., None], axis=1)  # (k, n_alphas, p)
    vb = np.take_along_axis(v, best[..., None], axis=1)
    return ub - alphas[None, :, None] * vb


def lasso_cv(
    x: np.ndarray,
    y: np.ndarray,
    *,
    cv: int = 5,
    n_alphas: int = 100,
    eps: float = 1e-3,
    stats: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> LassoCVResult:
    """Lasso with the penalty chosen by contiguous K-fold cross-validation.

    Parameters
    ----------
    x : ndarray, shape (n_samples, n_features)
        Design matrix (no intercept is added).
    y : ndarray, shape (n_samples,)
        Target.
    cv : int
        Number of contiguous folds (>= 2).
    n_alphas : int
        Length of the alpha grid.
    eps : float
        ``alpha_min / alpha_max``.
    stats : tuple, optional
        Precomputed per-fold ``(XtX (cv, p, p), Xty (cv, p), yty (cv,), counts (cv,))``;
        ``x`` and ``y`` are then not read.

    Returns
    -------
    LassoCVResult
    """
    if stats is None:
        stats = fold_stats(x, y, cv)
    xtx, xty, yty, cnt = stats
    n = cnt.sum()
    tot_xtx, tot_xty = xtx.sum(0), xty.sum(0)
    alphas = alpha_grid(tot_xty, n, n_alphas=n_alphas, eps=eps)
    tr_n = (n - cnt)[:, None]
    gram = (tot_xtx[None] - xtx) / tr_n[..., None]
    bb = (tot_xty[None] - xty) / tr_n
    w = lasso_gram(gram, bb, alphas)  # (cv, n_alphas, p)
    sse = (
        yty[:, None]
        - 2.0 * np.einsum("kap,kp->ka", w, xty)
        + np.einsum("kap,kpq,kaq->ka", w, xtx, w)
    )
    mse = (sse / cnt[:, None]).T  # (n_alphas, cv)
    i_best = int(np.argmin(mse.mean(axis=1)))
    alpha = float(alphas[i_best])
    coef = lasso_gram((tot_xtx / n)[None], (tot_xty / n)[None], np.array([alpha]))[0, 0]
    return LassoCVResult(coef=coef, alpha=alpha, alphas=alphas, mse_path=mse)


def fold_stats(
    x: np.ndarray, y: np.ndarray, cv: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-fold ``X^T X``, ``X^T y``, ``y^T y`` and row counts for contiguous folds."""
    edges = contiguous_folds(x.shape[0], cv)
    p = x.shape[1]
    xtx = np.empty((cv, p, p))
    xty = np.empty((cv, p))
    yty = np.empty(cv)
    for k in range(cv):
        xs, ys = x[edges[k] : edges[k + 1]], y[edges[k] : edges[k + 1]]
        xtx[k] = xs.T @ xs
        xty[k] = xs.T @ ys
        yty[k] = ys @ ys
    return xtx, xty, yty, np.diff(edges).astype(float)
