"""Drift of the ``corrected`` Kramers-Moyal estimator, with checked corrections and fallbacks.

Method of :mod:`eegctl.identify.kramers_moyal` (Cheng, Gao, Duan 2025, arXiv 2505.09327,
corrected for finite ``dt`` and block averaging). Each correction is applied only when it is
well posed on the series at hand; otherwise the next, simpler method is used. Real EEG holds
oscillations (alpha, seizure rhythms) that a 1-D SDE cannot represent: lag-2/3
autocorrelations can be small or negative and the previous sample can be a weak instrument,
and then the multi-lag corrections amplify noise without bound.

Candidates, in order (the first that passes its checks is used)::

    1. multi-lag, 2SLS   (block_size > 1 and a strong instrument only)
    2. lag-1,     2SLS   (block_size > 1 and a strong instrument only)
    3. multi-lag, OLS
    4. lag-1,     OLS
    5. naive,     OLS    (lag-1 rate, no log correction: always well posed)

Checks:

- *instrument* (2SLS): the Cragg-Donald first-stage statistic of the basis at ``X_{i+1}`` on
  the basis at ``X_i`` must be >= :data:`~eegctl.identify.corrections.MIN_FIRST_STAGE_F`;
- *log correction* of lag ``k`` (multi-lag: k = 1, 2, 3; lag-1: k = 1): the map factor
  ``m_k = 1 + b_k k dt`` of the slope ``b_k`` of the lag-k rate's best affine approximation
  over the data (:func:`~eegctl.identify.corrections.ou_affine_correction`, which corrects
  that slope about the data mean) must be positive and at least
  :data:`~eegctl.identify.corrections.MIN_MAP_T` standard errors above 0 (i.i.d. least-squares
  standard error; it understates the error of overlapping lag-2/3 increments, so the check is
  lenient there); for lag-1 the lag-2 factor must also be positive (an OU's is the square
  of its lag-1 factor; a non-positive one means an oscillation, for which the log correction
  is not valid);
- *extrapolation* (multi-lag): the Richardson step may not move ``f`` (RMS over the training
  data) away from the lag-1 estimate by more than the larger of (a) the lag-1 OU correction
  itself and (b) the spread between the log-corrected lag-1 and lag-3 estimates. For a
  smooth ``a_k = f + k h A + (k h)^2 B`` the move is ``h A + h^2 B``, about half the spread
  (b); for a linear drift it is 0 (the log correction is exact). A larger move means the lag
  dependence is not the smooth finite-dt bias the extrapolation assumes (oscillations,
  noise), and extrapolating would amplify it. The move must also exceed
  :data:`MIN_EXTRAPOLATION_Z` times its own sampling noise, estimated by the block jackknife
  over the contiguous CV folds (the move recomputed with each fold left out). The lag-1..3
  estimates share nearly all of their noise (they regress overlapping increments of one path
  on the same samples), so the move is far less noisy than each estimate; an i.i.d. formula
  would overstate its noise and reject a real finite-dt bias (e.g. 3.5 % on both terms of
  the double well at dt = 0.01). Where the move is within its noise (e.g. a linear drift,
  whose log correction is already exact), the lag-1 estimate is kept.

Every check runs again after the least-squares refit of the thresholded support (the
coefficients then change); a candidate failing it there is rejected too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .basis import threshold_terms
from .corrections import (
    MIN_FIRST_STAGE_F,
    affine_projector,
    cragg_donald_gram,
    map_factor_problem,
    ou_affine_correction,
    richardson3,
)
from .lasso_cv import LassoCVResult, LassoRequest, lasso_cv_batch, solve_lstsq

__all__ = [
    "CANDIDATES",
    "DriftDesign",
    "DriftFit",
    "DriftProblem",
    "fit_corrected_drifts",
]

N_LAGS = 3
#: The extrapolation is used only when its change exceeds this many jackknife standard errors:
#: 1 is the mean-squared-error break-even of removing an estimated bias b at the cost of its
#: noise variance s^2 (worth it when b^2 > s^2). Measured on 64 double-well paths (dt = 0.01):
#: the jackknife error (median 0.0096) matches the spread of the change across paths (0.0094).
MIN_EXTRAPOLATION_Z = 1.0
#: (instrumented, method) in the order tried.
CANDIDATES = (
    (True, "multi-lag"),
    (True, "lag-1"),
    (False, "multi-lag"),
    (False, "lag-1"),
    (False, "naive"),
)


def _rms(gram: np.ndarray, c: np.ndarray) -> float:
    """RMS of the polynomial ``c`` over the training data, from its Gram ``Phi^T Phi / n``."""
    return float(np.sqrt(max(c @ gram @ c, 0.0)))


@dataclass(frozen=True, eq=False)
class DriftProblem:
    """The corrected-drift problem of one series, as Gram statistics of its training rows.

    Attributes
    ----------
    s_f : ndarray, shape (cv, c, c)
        Per-fold ``A^T A`` of ``A = [Z, X, r_1 .. r_L]`` (``Z``, the scaled basis at the
        instrument samples ``X_{j-1}``, only if ``has_inst``; ``X`` the scaled basis at the
        regressor samples ``X_j``, ``p`` columns each; ``r_k`` the lag-k rates
        ``(X_{j+k} - X_j) / (k dt)``), see :func:`fold_gram_blocks`.
    counts : ndarray, shape (cv,)
        Rows per fold.
    p, has_inst, n_rates : int, bool, int
        Basis size, whether ``Z`` is present, number of lags ``L``.
    scale : ndarray, shape (p,)
        Column scales of the basis (coefficients are divided by them).
    dt : float
        Sampling interval, s.
    design_tr : ndarray, shape (p, p)
        Gram ``Phi^T Phi / n_train`` of the unscaled basis on the training rows (RMS of f).
    col_rms : ndarray, shape (p,)
        RMS of each unscaled basis column on the training rows (sparsity threshold).
    threshold : float
        Relative sparsity threshold (:func:`eegctl.identify.basis.threshold_terms`).
    refit : bool
        Least-squares refit of the thresholded support (STLSQ).
    n_alphas : int
        Length of the Lasso alpha grid.
    """

    s_f: np.ndarray
    counts: np.ndarray
    p: int
    has_inst: bool
    n_rates: int
    scale: np.ndarray
    dt: float
    design_tr: np.ndarray
    col_rms: np.ndarray
    threshold: float
    refit: bool
    n_alphas: int

    def thresholded(self, coef: np.ndarray) -> np.ndarray:
        """``coef`` (original basis) with its small terms zeroed."""
        return threshold_terms(coef, self.col_rms, self.threshold)


@dataclass(frozen=True, eq=False)
class DriftDesign:
    """Gram statistics of one drift design (2SLS or OLS) on the training rows (scaled basis).

    ``gram = R^T R / n`` and ``bs[k] = R^T r_k / n`` with ``R`` the second-stage regressors
    (projected for 2SLS) and ``r_k`` the lag-``k`` rate; ``gpp``, ``bp``, ``rr`` the same with
    the actual regressors, for residual variances; ``g_f`` (cv, p, p) and ``b_f`` (cv, L, p)
    the per-fold ``R^T R`` and ``R^T r_k`` (block jackknife). ``lasso`` and ``per_lag`` (the
    Lasso coefficients of each lag at the CV penalty of lag 1) are set by :meth:`solved`.
    """

    instrumented: bool
    gram: np.ndarray
    bs: list
    gpp: np.ndarray
    bp: list
    rr: list
    n: int
    g_f: np.ndarray
    b_f: np.ndarray
    request: LassoRequest
    lasso: LassoCVResult | None = None
    per_lag: tuple = ()

    @classmethod
    def from_stats(cls, s_f, counts, z, xs, r0, n_rates, instrumented, proj, n_alphas) -> DriftDesign:
        """Design from per-fold Gram statistics (no pass over the rows), not yet solved.

        ``s_f`` (cv, c, c): per-fold ``A^T A`` of the columns ``A = [.., Z (slice z), X
        (slice xs), r_1 .. r_L (columns r0 ..)]``; the second-stage regressors are ``Z proj``
        (2SLS, ``proj`` the (p, p) first-stage coefficients) or ``Z`` itself (``proj=None``;
        OLS passes ``z = xs``). ``counts``: rows per fold. ``request`` is the Lasso problem
        (:func:`eegctl.identify.lasso_cv.lasso_cv_batch`) of all lags.
        """
        n = int(counts.sum())
        tot = s_f.sum(0)
        rk = [r0 + k for k in range(n_rates)]
        if proj is None:
            g_f = s_f[:, z, z]
            b_f = np.moveaxis(s_f[:, z, rk], 2, 1)
        else:
            g_f = np.einsum("ij,kil,lm->kjm", proj, s_f[:, z, z], proj)
            b_f = np.einsum("ij,kil->klj", proj, s_f[:, z, rk])
        gr_f = b_f[:, 0]
        bs = [v / n for v in b_f.sum(0)]
        stats = (g_f, gr_f, s_f[:, rk[0], rk[0]], counts.astype(float))
        extra_b = np.array(bs[1:]).reshape(-1, g_f.shape[1])
        return cls(
            instrumented=instrumented,
            gram=g_f.sum(0) / n,
            bs=bs,
            gpp=tot[xs, xs] / n,
            bp=[tot[xs, c] / n for c in rk],
            rr=[float(tot[c, c]) / n for c in rk],
            n=n,
            g_f=g_f,
            b_f=b_f,
            request=(stats, n_alphas, 1e-3, extra_b),
        )

    def solved(self, result: tuple[LassoCVResult, np.ndarray]) -> DriftDesign:
        """This design with the solution of its :attr:`request`."""
        lasso, extra = result
        return replace(self, lasso=lasso, per_lag=(lasso.coef, *extra))

    def lstsq(self, support: np.ndarray) -> list:
        """Per-lag least-squares coefficients (scaled basis) on ``support``."""
        out = []
        g = self.gram[np.ix_(support, support)]
        for b in self.bs:
            c = np.zeros(self.gram.shape[0])
            c[support] = solve_lstsq(g, b[support])
            out.append(c)
        return out

    def extrapolation_noise(self, support: np.ndarray, scale: np.ndarray, dt: float,
                            design_tr: np.ndarray) -> float:
        """Block-jackknife standard error of the lag-0 extrapolation's change of ``f`` (RMS
        over the training data, Gram ``design_tr``): the least-squares fit on ``support`` is
        repeated with each CV fold left out. The 2SLS first stage is held fixed. ``inf`` when
        a leave-one-out fit is singular."""
        k_f = self.g_f.shape[0]
        g = (self.g_f.sum(0) - self.g_f)[:, support][:, :, support]
        b = (self.b_f.sum(0) - self.b_f)[:, :N_LAGS, support]
        try:
            sol = np.linalg.solve(g, np.swapaxes(b, 1, 2))  # (cv, s, L)
        except np.linalg.LinAlgError:
            return float("inf")
        proj = affine_projector(design_tr)
        c = np.zeros((k_f, N_LAGS, scale.size))
        c[:, :, support] = np.swapaxes(sol, 1, 2)
        c /= scale
        for f in range(k_f):
            for k in range(1, N_LAGS + 1):
                c[f, k - 1] = ou_affine_correction(c[f, k - 1], k * dt, proj, float(design_tr[0, 1]))
        dev = richardson3(c[:, 0], c[:, 1], c[:, 2]) - c[:, 0]
        dev -= dev.mean(0)
        var = (k_f - 1) / k_f * np.einsum("ki,ij,kj->", dev, design_tr, dev)
        return float(np.sqrt(max(var, 0.0)))

    def se_slope(self, per_lag: list, support: np.ndarray, direction: np.ndarray) -> list:
        """Standard error of ``direction . c`` for each lag's coefficients ``c`` (scaled
        basis; e.g. the slope at the data mean), i.i.d. errors."""
        g = direction[support]
        if not np.any(g):
            return [0.0] * len(per_lag)
        inv = float(g @ np.linalg.pinv(self.gram[np.ix_(support, support)]) @ g)
        out = []
        for c, bp, rr in zip(per_lag, self.bp, self.rr, strict=False):
            s2 = max(rr - 2.0 * c @ bp + c @ self.gpp @ c, 0.0)
            out.append(float(np.sqrt(s2 * max(inv, 0.0) / self.n)))
        return out


@dataclass(frozen=True)
class DriftFit:
    """Outcome of :func:`fit_corrected_drifts` for one series: drift and lag-1 map
    coefficients (original basis), the CV penalty, and ``corrections`` (JSON-ready record of
    what was applied)."""

    drift: np.ndarray
    map_coef: np.ndarray
    alpha: float
    corrections: dict


def fit_corrected_drifts(problems: Sequence[DriftProblem]) -> list[DriftFit]:
    """Corrected drift of each problem, with the fallback order of the module docstring.

    All Lasso problems are solved together, in at most two batched calls: first the design
    of each series' first candidate (2SLS when the instrument is strong, else OLS), then the
    OLS design of the series whose 2SLS candidates all failed.
    """
    first = [_first_design(pb) for pb in problems]
    designs = _solve([d for _, d in first])
    out: list[DriftFit | None] = [
        _first_passing(pb, d, rec) for pb, (rec, _), d in zip(problems, first, designs, strict=True)
    ]
    todo = [i for i, fit in enumerate(out) if fit is None]
    ols = _solve([_ols_design(problems[i]) for i in todo])
    for i, d in zip(todo, ols, strict=True):
        out[i] = _first_passing(problems[i], d, first[i][0])
    return out  # type: ignore[return-value]  # every entry is set: naive always passes


def _slices(pb: DriftProblem) -> tuple[slice, slice, int]:
    """Columns of ``Z``, of ``X`` and the first rate column in :attr:`DriftProblem.s_f`."""
    zo = pb.p if pb.has_inst else 0
    return slice(0, pb.p), slice(zo, zo + pb.p), zo + pb.p


def _ols_design(pb: DriftProblem) -> DriftDesign:
    _, xs, r0 = _slices(pb)
    return DriftDesign.from_stats(pb.s_f, pb.counts, xs, xs, r0, pb.n_rates, False, None, pb.n_alphas)


def _first_design(pb: DriftProblem) -> tuple[dict, DriftDesign]:
    """The corrections record (instrument check) and the design of the first candidate."""
    record: dict = {"instrument": None, "first_stage_cd": None, "fallbacks": []}
    if pb.has_inst:
        z, xs, r0 = _slices(pb)
        tot = pb.s_f.sum(0)
        cd = cragg_donald_gram(tot[z, z], tot[z, xs], tot[xs, xs], int(pb.counts.sum()))
        record["first_stage_cd"] = cd
        if cd >= MIN_FIRST_STAGE_F:
            b_proj = solve_lstsq(tot[z, z], tot[z, xs])
            return record, DriftDesign.from_stats(
                pb.s_f, pb.counts, z, xs, r0, pb.n_rates, True, b_proj, pb.n_alphas
            )
        record["fallbacks"].append(
            f"2SLS (block averages): weak instrument, Cragg-Donald first-stage statistic "
            f"{cd:.3g} < {MIN_FIRST_STAGE_F:g}; ordinary least squares used, so the "
            "block-average bias of the drift is not removed"
        )
    return record, _ols_design(pb)


def _solve(designs: list[DriftDesign]) -> list[DriftDesign]:
    """The designs with their Lasso problems solved, in one batched call."""
    if not designs:
        return []
    results = lasso_cv_batch([d.request for d in designs])
    return [d.solved(r) for d, r in zip(designs, results, strict=True)]


def _first_passing(pb: DriftProblem, design: DriftDesign, record: dict) -> DriftFit | None:
    """The first candidate of ``design`` that passes its checks (failures are appended to
    ``record["fallbacks"]``); None if none does (only possible for 2SLS)."""
    for instrumented, method in CANDIDATES:
        if instrumented != design.instrumented:
            continue
        trace: list = []
        out, problem, factors = _try(design, method, pb, trace)
        if problem is None:
            drift, map_coef = out
            record.update(
                steps=[{"step": step, "drift_coef": [float(v) for v in coef]} for step, coef in trace],
                drift=method,
                instrument="previous sample (2SLS)" if instrumented else "none (OLS)",
                map_factors=[m for m, _ in factors],
                map_factor_se=[se for _, se in factors],
                summary=_summary(method, instrumented, pb.has_inst, record["fallbacks"]),
            )
            assert design.lasso is not None
            return DriftFit(drift, map_coef, float(design.lasso.alpha), record)
        label = f"{method}, {'2SLS' if instrumented else 'OLS'}"
        record["fallbacks"].append(f"{label}: {problem}")
    return None


def _evaluate(per_lag, support, design, method, scale, dt, design_tr, trace=None):
    """Combine per-lag scaled coefficients by ``method``; return (drift, map, problem, m).
    ``trace``: a list to which each intermediate drift is appended as ``(step, coef)``."""
    c = [np.asarray(v, dtype=float) / scale for v in per_lag]
    map_coef = c[0].copy()
    if trace is not None:
        inst = "2SLS" if design.instrumented else "OLS"
        trace.append((f"drift: Lasso lag-1 rate ({inst})", map_coef.copy()))
    if method == "naive":
        return map_coef.copy(), map_coef, None, []
    lags = N_LAGS if method == "multi-lag" else 1
    proj = affine_projector(design_tr)  # row 1: the slope of the best affine approximation
    se = design.se_slope(per_lag[:lags], support, proj[1] / scale)
    factors = []
    for k in range(1, lags + 1):
        m = 1.0 + float(proj[1] @ c[k - 1]) * k * dt
        se_m = se[k - 1] * k * dt
        factors.append((float(m), float(se_m)))
        problem = map_factor_problem(m, se_m, k)
        if problem:
            return None, None, problem, factors
    if method == "lag-1" and len(c) > 1:
        m2 = 1.0 + float(proj[1] @ c[1]) * 2 * dt
        if not m2 > 0.0:
            return None, None, (
                f"lag-2 map factor {m2:.3g} <= 0: the series oscillates within 2 samples, while "
                "the lag-1 OU correction assumes exponential decay (an OU's lag-2 factor is the "
                "square of its lag-1 factor, > 0)"
            ), factors
    logc = [v.copy() for v in c[:lags]]
    for k in range(1, lags + 1):
        logc[k - 1] = ou_affine_correction(c[k - 1], k * dt, proj, float(design_tr[0, 1]))
    if trace is not None:
        trace.append(("drift: OU log correction of the affine part (lag 1)", logc[0].copy()))
    if method == "lag-1":
        return logc[0], map_coef, None, factors
    drift = richardson3(*logc)
    if trace is not None:
        trace.append(("drift: lag-0 extrapolation (Richardson, lags 1-3)", drift.copy()))
    d_ex = _rms(design_tr, drift - logc[0])
    d_ref = max(_rms(design_tr, logc[0] - c[0]), _rms(design_tr, logc[0] - logc[2]))
    if not d_ex <= d_ref:
        return None, None, (
            f"the lag-0 extrapolation changes f by {d_ex:.3g} (RMS), more than both the "
            f"lag-1 OU correction and the lag-1 to lag-3 spread (largest {d_ref:.3g})"
        ), factors
    noise = design.extrapolation_noise(support, scale, dt, design_tr)
    if not d_ex > MIN_EXTRAPOLATION_Z * noise:
        return None, None, (
            f"the lag-0 extrapolation changes f by {d_ex:.3g} (RMS), within {MIN_EXTRAPOLATION_Z:g} "
            f"jackknife standard errors ({noise:.3g}) of its own sampling noise: the finite-dt bias it "
            "would remove is not resolved by these data"
        ), factors
    return drift, map_coef, None, factors


def _try(design: DriftDesign, method: str, pb: DriftProblem, trace: list):
    """Fit one candidate: Lasso per lag, combine, threshold, STLSQ refit (checks each time).
    Returns ``((drift, map_coef) or None, problem or None, map factors)``; the intermediate
    drifts are appended to ``trace`` as ``(step, coef)``."""
    scale, dt, design_tr = pb.scale, pb.dt, pb.design_tr
    full = np.arange(pb.p)
    drift, map_coef, problem, factors = _evaluate(
        design.per_lag, full, design, method, scale, dt, design_tr, trace
    )
    if problem:
        return None, problem, factors
    drift = pb.thresholded(drift)
    trace.append(("drift: sparsity threshold", drift.copy()))
    if not pb.refit:
        return (drift, map_coef), None, factors
    for _ in range(pb.p):
        support = np.flatnonzero(drift != 0.0)
        if support.size == 0:
            return (drift, np.zeros_like(drift)), None, factors
        new, map_coef, problem, factors = _evaluate(
            design.lstsq(support), support, design, method, scale, dt, design_tr
        )
        if problem:
            return None, f"after the least-squares refit, {problem}", factors
        new[drift == 0.0] = 0.0
        new = pb.thresholded(new)
        if np.array_equal(new != 0.0, drift != 0.0):
            trace.append(("drift: least-squares refit of the support (STLSQ)", new.copy()))
            return (new, map_coef), None, factors
        drift = new
    trace.append(("drift: least-squares refit of the support (STLSQ)", drift.copy()))
    return (drift, map_coef), None, factors


def _summary(method, instrumented, block, fallbacks) -> str:
    what = {
        "multi-lag": "lag-1..3 OU log correction and extrapolation to lag 0",
        "lag-1": "lag-1 OU log correction only",
        "naive": "no finite-dt correction (naive lag-1 rate)",
    }[method]
    inst = ""
    if block:
        inst = ", block averages instrumented" if instrumented else ", block averages NOT instrumented"
    n = len(fallbacks)
    fb = f" ({n} correction(s) ill-posed, see fallbacks)" if n else ""
    return f"drift: {what}{inst}{fb}"
