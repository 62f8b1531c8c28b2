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

All ``2^p - 1`` active sets are solved in one batched linear solve, and only the patterns
that are sign-consistent somewhere on the alpha grid are evaluated. Many independent problems
(the folds, the refit, further right-hand sides, other channels and estimators) are solved in
ONE call: :func:`lasso_cv_batch`, which :func:`eegctl.identify.km_batch.fit_statistics` uses
for the fits of all series and estimators at once, so that identifying 23 channels costs a
few numpy calls for all Lasso problems instead of ~100.

Cross-validation follows :class:`sklearn.linear_model.LassoCV` semantics: contiguous folds
(``KFold(n_splits=cv, shuffle=False)``), alpha grid ``geomspace(alpha_max, eps * alpha_max,
n_alphas)`` with ``alpha_max = max|X^T y| / n`` on the whole training set, the alpha that
minimises the validation MSE averaged over folds, then a refit on the whole training set.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "LassoCVResult",
    "LassoRequest",
    "alpha_grid",
    "contiguous_folds",
    "fold_stats",
    "lasso_cv",
    "fold_gram_blocks",
    "lasso_cv_batch",
    "lasso_gram",
    "solve_lstsq",
]

MAX_EXACT_FEATURES = 6
#: Per-fold sufficient statistics ``(XtX (cv, p, p), Xty (cv, p), yty (cv,), counts (cv,))``.
FoldStats = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
#: One problem of :func:`lasso_cv_batch`: ``(stats, n_alphas, eps, extra_b)``.
LassoRequest = tuple[FoldStats, int, float, "np.ndarray | None"]
_CHUNK = 32  # problems per chunk of the objective evaluation in lasso_gram
_SOLVE_CHUNK = 32  # problems per chunk of lasso_gram's active-set solves (6 features: 8 MB per chunk)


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
def _patterns(p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """All (active mask, sign) patterns: ``mask`` bool (m, p), ``sign`` float (m, p); the
    distinct non-empty active sets ``sets`` bool (g, p); and ``group`` (m,), the row of
    ``sets`` of each pattern (-1 for the empty pattern)."""
    signs = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=p)))
    mask = signs != 0
    sets = np.array(sorted({tuple(r) for r in mask if r.any()}), dtype=bool).reshape(-1, p)
    group = np.full(mask.shape[0], -1)
    for g, active in enumerate(sets):
        group[(mask == active).all(axis=1)] = g
    return mask, signs, sets, group


def solve_lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``a w = b`` (e.g. normal equations from Gram statistics); least squares when
    ``a`` is singular.

    ``a`` has shape (p, p) or a stack (..., p, p); ``np.linalg.solve``, falling back to the
    minimum-norm least-squares solution (``np.linalg.lstsq`` for one system, the
    pseudo-inverse for a stack).
    """
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        if a.ndim == 2:
            return np.linalg.lstsq(a, b, rcond=None)[0]
        return np.linalg.pinv(a) @ b


def lasso_gram(gram: np.ndarray, b: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Exact Lasso solutions from Gram statistics, vectorised over problems and alphas.

    Parameters
    ----------
    gram : ndarray, shape (k, p, p)
        ``X^T X / n`` of each of ``k`` problems (e.g. the cross-validation folds).
    b : ndarray, shape (k, p)
        ``X^T y / n`` of each problem.
    alphas : ndarray, shape (n_alphas,) or (k, n_alphas)
        Penalties (one grid for all problems, or one per problem).

    Returns
    -------
    ndarray, shape (k, n_alphas, p)

    Notes
    -----
    All ``2^p - 1`` active sets are solved in ONE batched call: the system of active set
    ``A`` is ``G`` with the rows and columns outside ``A`` replaced by the identity, and the
    right-hand sides ``[b, e_1 .. e_p]`` restricted to ``A``, so the solution is
    ``G_AA^{-1} b_A`` and the columns ``G_AA^{-1} e_i`` (0 outside ``A``); the sign term of
    a pattern is then ``sum_i s_i G_AA^{-1} e_i``.
    """
    gram = np.asarray(gram, dtype=float)
    b = np.asarray(b, dtype=float)
    alphas = np.asarray(alphas, dtype=float)
    k, p, _ = gram.shape
    if p > MAX_EXACT_FEATURES:
        raise ValueError(f"exact Lasso supports at most {MAX_EXACT_FEATURES} features, got {p}")
    if k > _SOLVE_CHUNK and p == MAX_EXACT_FEATURES:
        # the (k, 3^p, p, p + 1) pattern arrays of many 6-feature problems outgrow the caches
        # (462 problems: 4x slower than in chunks); the problems are independent
        a2 = np.broadcast_to(alphas, (k, alphas.shape[-1]))
        return np.concatenate([lasso_gram(gram[c:c + _SOLVE_CHUNK], b[c:c + _SOLVE_CHUNK], a2[c:c + _SOLVE_CHUNK])
                               for c in range(0, k, _SOLVE_CHUNK)])
    mask, sign, sets, group = _patterns(p)  # (m, p), (m, p), (g, p), (m,)
    pair = sets[:, :, None] & sets[:, None, :]  # (g, p, p)
    eye = np.eye(p)
    sys_ = np.where(pair[None], gram[:, None], eye)  # (k, g, p, p)
    rhs = np.concatenate(
        [
            np.where(sets[None], b[:, None, :], 0.0)[..., None],
            np.broadcast_to(eye * sets[:, :, None], (k, *sets.shape, p)),
        ],
        axis=-1,
    )  # (k, g, p, 1 + p)
    sol = solve_lstsq(sys_, rhs)
    ext = np.concatenate([np.zeros((k, 1, p, 1 + p)), sol], axis=1)  # row 0: empty set
    gi = group + 1
    pat = ext[:, gi]  # (k, m, p, 1 + p)
    u = pat[..., 0]  # (k, m, p)
    v = np.einsum("kmij,mj->kmi", pat[..., 1:], sign)
    # w(alpha) = u - alpha v ; objective a0 + a1 alpha + a2 alpha^2 on the sign-consistent set.
    # With u = G_AA^{-1} b_A, v = G_AA^{-1} s_A (also for the pseudo-inverse): u'Gu = b'u,
    # u'Gv = b'v = s'u, v'Gv = s'v, so 1/2 w'Gw - b'w + alpha s'w has
    a0 = -0.5 * np.einsum("ki,kmi->km", b, u)
    a1 = np.einsum("mi,kmi->km", sign, u)
    a2 = -0.5 * np.einsum("mi,kmi->km", sign, v)
    # sign consistency s_i (u_i - alpha v_i) > 0 on the active set is an interval lo < alpha < hi;
    # feature-first copies (p, k, m) make the reductions over the p features elementwise
    st = sign.T[:, None, :]
    a = st * np.ascontiguousarray(np.moveaxis(u, -1, 0))  # (p, k, m); 0 off the active set
    bq = st * np.ascontiguousarray(np.moveaxis(v, -1, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = a / bq
    act = mask.T[:, None, :]
    hi = np.min(np.where(act & (bq > 0), ratio, np.inf), axis=0)  # (k, m)
    lo = np.max(np.where(act & (bq < 0), ratio, -np.inf), axis=0)
    ok0 = np.all(~act | (bq != 0) | (a > 0), axis=0)
    # only patterns consistent somewhere on the grid can win: evaluate those, in chunks of
    # problems with similar numbers of them (arrays of a chunk stay in cache)
    a2d = np.broadcast_to(alphas, (k, alphas.shape[-1]))  # (k, n_alphas)
    valid = ok0 & (lo < hi) & (hi > a2d.min(axis=1)[:, None]) & (lo < a2d.max(axis=1)[:, None])
    empty = int(np.flatnonzero(group < 0)[0])
    best = np.empty(a2d.shape, dtype=np.intp)
    order = np.argsort(valid.sum(axis=1), kind="stable")
    for c0 in range(0, k, _CHUNK):
        sel = order[c0 : c0 + _CHUNK]
        best[sel] = _best_pattern(valid[sel], lo[sel], hi[sel], a0[sel], a1[sel], a2[sel], a2d[sel], empty)
    rows = np.arange(k)[:, None]
    return u[rows, best] - a2d[:, :, None] * v[rows, best]


def _best_pattern(valid, lo, hi, a0, a1, a2, alphas, empty) -> np.ndarray:
    """Per problem and alpha, the sign-consistent pattern of lowest objective (k, n_alphas).

    Only the ``valid`` patterns (k, m) are evaluated, in pattern order and padded with the
    always-consistent ``empty`` pattern, so that argmin ties break as over all patterns (a
    valid pattern is sign-consistent at some alpha, so only its interval needs checking);
    ``lo < alpha < hi`` is a pattern's consistency interval, ``(a2 alpha + a1) alpha + a0``
    its objective."""
    k, m = valid.shape
    key = np.where(valid, 0, 1) * m + np.arange(m)
    idx = np.sort(key, axis=1)[:, : max(1, int(valid.sum(axis=1).max()))]
    idx = np.where(idx < m, idx, empty)  # (k, c)
    rows = np.arange(k)[:, None]
    take = lambda arr: arr[rows, idx][..., None]  # noqa: E731
    al = alphas[:, None, :]
    consistent = al > take(lo)
    consistent &= al < take(hi)
    obj = take(a2) * al  # shape (k, c, n_alphas)
    obj += take(a1)
    obj *= al
    obj += take(a0)
    obj = np.where(consistent, obj, np.inf)
    return idx[rows, np.argmin(obj, axis=1)]


def lasso_cv(
    x: np.ndarray,
    y: np.ndarray,
    *,
    cv: int = 5,
    n_alphas: int = 100,
    eps: float = 1e-3,
    stats: FoldStats | None = None,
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
    return lasso_cv_batch([(stats, n_alphas, eps, None)])[0][0]


def lasso_cv_batch(
    requests: Sequence[LassoRequest],
) -> list[tuple[LassoCVResult, np.ndarray]]:
    """Many :func:`lasso_cv` problems from per-fold statistics, in as few exact-Lasso calls
    as possible.

    Each request is ``(stats, n_alphas, eps, extra_b)``: ``stats`` the per-fold ``(XtX (cv,
    p, p), Xty (cv, p), yty (cv,), counts (cv,))`` of contiguous folds (:func:`fold_stats`),
    ``n_alphas`` and ``eps`` as in :func:`lasso_cv`, ``extra_b`` (q, p) or None further
    right-hand sides ``X^T y' / n`` on all rows with the same ``X`` (e.g. the lag-2, 3 rates).
    The cv fold problems, the refit on all rows and the extra problems of every request with
    the same number of features and alphas are solved in ONE :func:`lasso_gram` call on the
    whole alpha grid (each problem with its own grid); the refit and the extra problems are
    read at the alpha chosen by CV.

    Returns, per request, ``(LassoCVResult, extra coefficients (q, p))`` (shape (0, p)
    without ``extra_b``): the same values as separate calls.
    """
    out: list = [None] * len(requests)
    groups: dict[tuple[int, int], list[int]] = {}
    for i, (stats, n_alphas, _, _) in enumerate(requests):
        groups.setdefault((stats[0].shape[1], int(n_alphas)), []).append(i)
    for (p, n_alphas), idx in groups.items():
        grams, bs, grids, spans = [], [], [], []
        for i in idx:
            (xtx, xty, _, cnt), _, eps, extra_b = requests[i]
            n = cnt.sum()
            tot_xtx, tot_xty = xtx.sum(0), xty.sum(0)
            alphas = alpha_grid(tot_xty, n, n_alphas=n_alphas, eps=eps)
            tr_n = (n - cnt)[:, None]
            extra = np.zeros((0, p)) if extra_b is None else np.asarray(extra_b, dtype=float).reshape(-1, p)
            g = [(tot_xtx[None] - xtx) / tr_n[..., None], np.broadcast_to(tot_xtx / n, (1 + len(extra), p, p))]
            grams += g
            bs += [(tot_xty[None] - xty) / tr_n, (tot_xty / n)[None], extra]
            k = cnt.size + 1 + len(extra)
            grids.append(np.broadcast_to(alphas, (k, n_alphas)))
            spans.append((k, alphas))
        w_all = lasso_gram(np.concatenate(grams), np.concatenate(bs), np.concatenate(grids))
        pos = 0
        for i, (k, alphas) in zip(idx, spans, strict=True):
            (xtx, xty, yty, cnt) = requests[i][0]
            cv = cnt.size
            w_req = w_all[pos : pos + k]
            pos += k
            w = w_req[:cv]
            sse = (
                yty[:, None]
                - 2.0 * np.einsum("kap,kp->ka", w, xty)
                + np.einsum("kap,kpq,kaq->ka", w, xtx, w)
            )
            mse = (sse / cnt[:, None]).T  # (n_alphas, cv)
            i_best = int(np.argmin(mse.mean(axis=1)))
            res = LassoCVResult(
                coef=w_req[cv, i_best].copy(), alpha=float(alphas[i_best]), alphas=alphas, mse_path=mse
            )
            out[i] = (res, w_req[cv + 1 :, i_best].copy())
    return out


def fold_stats(x: np.ndarray, y: np.ndarray, cv: int) -> FoldStats:
    """Per-fold ``X^T X``, ``X^T y``, ``y^T y`` and row counts for contiguous folds of the
    design ``x`` (n, p) and target ``y`` (n,)."""
    p = x.shape[1]
    s_f, counts = fold_gram_blocks([np.asarray(x, dtype=float).T, np.asarray(y, dtype=float)[None]], cv)
    return s_f[:, :p, :p], s_f[:, :p, p], s_f[:, p, p], counts.astype(float)


def fold_gram_blocks(blocks: list, cv: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-fold ``A_f^T A_f`` (shape (cv, c, c)) and row counts (cv,) of the contiguous folds
    (as :class:`sklearn.model_selection.KFold`) of ``A = [B_1^T, B_2^T, ...]``, given as
    row-major blocks ``B_i`` (shape (c_i, n), e.g. views of one array at different offsets),
    without copying them into one matrix: per fold, ``B_i B_j^T`` for every pair of blocks."""
    n = blocks[0].shape[1]
    edges = contiguous_folds(n, cv)
    sizes = [b.shape[0] for b in blocks]
    off = np.concatenate([[0], np.cumsum(sizes)])
    s_f = np.empty((cv, off[-1], off[-1]))
    for k in range(cv):
        seg = [b[:, edges[k] : edges[k + 1]] for b in blocks]
        for i, bi in enumerate(seg):
            for j in range(i, len(seg)):
                g = bi @ seg[j].T
                s_f[k, off[i] : off[i + 1], off[j] : off[j + 1]] = g
                if j != i:
                    s_f[k, off[j] : off[j + 1], off[i] : off[i + 1]] = g.T
    return s_f, np.diff(edges)
