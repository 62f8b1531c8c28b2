"""Kramers-Moyal fits of many series at once, from per-fold sufficient statistics.

The computation behind :meth:`eegctl.identify.KramersMoyal.fit` and
:func:`eegctl.identify.identify_many` (method: :mod:`eegctl.identify.kramers_moyal`, after
Cheng, Gao & Duan 2025, arXiv 2505.09327). A fit is three steps:

1. :func:`km_statistics`: one pass over the rows of one series gives the per-fold Gram
   statistics ``A_f^T A_f`` of the basis (at the instrument and regressor samples) and the
   lag rates, on the training rows; the monomials of a series (:class:`KMSeries`) are shared
   by the estimators fitted to it.
2. :func:`fit_statistics`: the Lasso problems of all fits are solved together, in a few
   batched exact-Lasso calls (:func:`eegctl.identify.lasso_cv.lasso_cv_batch`): the corrected
   drifts (:func:`eegctl.identify.corrected_drift.fit_corrected_drifts`), then the diffusions
   with the paper fits. The corrected diffusion target depends on the fitted drift, so its
   statistics take a second pass over the rows.
3. The result of each fit is a :class:`KMFit` (coefficients, penalties, RMSEs, corrections
   record and, on request, the regression targets).

The results do not depend on which other series are fitted in the same call.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eegctl.errors import InputError

from .basis import polyval_finite, threshold_terms
from .corrected_drift import DriftFit, DriftProblem, fit_corrected_drifts
from .corrections import MIN_MAP_T, ou_variance_factor
from .km_data import N_LAGS, KMSeries, KMSettings, KMTargets, validate_series
from .lasso_cv import (
    FoldStats,
    LassoRequest,
    contiguous_folds,
    fold_gram_blocks,
    lasso_cv_batch,
    solve_lstsq,
)
from .wellposed import Projection, min_on_range, project_well_posed

__all__ = [
    "KMFit",
    "KMStatistics",
    "diffusion_target",
    "fit_drift_maps",
    "fit_statistics",
    "km_statistics",
    "series_targets",
]


@dataclass(frozen=True, eq=False)
class KMStatistics:
    """Sufficient statistics of one estimator (``settings``) on one series (:func:`km_statistics`).

    ``s_f`` (cv, c, c) and ``counts`` (cv,): per-fold Gram statistics of the training rows of
    ``[Z, X, rates]`` (``Z`` the basis at the instrument samples, corrected with block means
    only; ``X`` the basis at the regressor samples; the lag-1..3 rates for corrected, the
    drift and diffusion targets ``y1``, ``y1^2 dt`` for paper), with the basis columns divided
    by ``scale`` (their RMS for corrected, 1 for paper); ``col_rms`` and ``gxx`` (p, p): RMS
    and summed Gram of the unscaled basis on the training rows. ``rates`` (n_rates, n_rows)
    holds the rates on all rows (row 0 = ``y1``) and ``phi`` (p, n_train) the basis on the
    training rows: the corrected diffusion target is computed from them once the drift is
    known. ``xj`` (n_rows,): the regressor samples ``X_j`` of all rows. For a block-bootstrap
    resample (:func:`km_statistics` with ``rows``) the training rows are the resampled ones.
    """

    settings: KMSettings
    series: KMSeries
    start: int
    n_rows: int
    n_train: int
    s_f: np.ndarray
    counts: np.ndarray
    scale: np.ndarray
    col_rms: np.ndarray
    gxx: np.ndarray
    rates: np.ndarray
    phi: np.ndarray
    xj: np.ndarray


@dataclass(frozen=True, eq=False)
class KMFit:
    """Outcome of one fit of :func:`fit_statistics` (the fitted attributes of
    :class:`eegctl.identify.KramersMoyal`, named alike without the trailing ``_``).

    ``diffusion_z_max`` is the largest stiffness ``theta dt`` the corrected diffusion
    factor may use (None for paper); ``targets`` the regression targets on the fitted series
    when requested, else None.
    """

    settings: KMSettings
    dt: float
    drift_coef: np.ndarray
    drift_map_coef: np.ndarray
    diffusion_coef: np.ndarray
    drift_alpha: float
    diffusion_alpha: float
    drift_rmse: dict
    diffusion_rmse: dict
    n_train: int
    n_test: int
    corrections: dict
    diffusion_z_max: float | None
    targets: KMTargets | None


@dataclass(frozen=True, eq=False)
class _Drift:
    """A fitted drift (original basis) and what the diffusion stage derived from it: the
    fitted lag-1 rate ``map_v`` and the diffusion target ``y2`` on all rows."""

    coef: np.ndarray
    map_coef: np.ndarray
    alpha: float
    corrections: dict
    z_max: float | None
    map_v: np.ndarray
    y2: np.ndarray


def km_statistics(series: KMSeries, settings: KMSettings, rows: np.ndarray | None = None) -> KMStatistics:
    """Per-fold sufficient statistics of the estimator ``settings`` on ``series``.

    ``rows``: optional indices (shape (n_train,), each in ``[0, n_train)``) of the training
    rows to use in this order, e.g. a block-bootstrap resample
    (:mod:`eegctl.identify.bootstrap`); the test rows are kept as they are. Raises
    :class:`eegctl.errors.InputError` when the training part has fewer than 2 rows per
    cross-validation fold.
    """
    x, dt, cv = series.x, series.dt, int(settings.cv)
    corrected = settings.corrected
    block = corrected and settings.block_size > 1
    p = int(settings.degree) + 1
    if series.rows.shape[0] != p:
        raise ValueError(f"the series has monomials up to degree {series.rows.shape[0] - 1}, "
                         f"the estimator needs degree {p - 1}")
    n_lags = N_LAGS if corrected else 1
    start, n_rows, n_train = settings.rows(x.size)
    if n_train < 2 * cv:
        raise InputError(
            f"the training part has {n_train} rows, fewer than 2 per fold for cv={cv}; "
            "use a longer series or fewer folds."
        )
    mono = series.rows
    xj = x[start : start + n_rows]
    rate = np.empty((n_lags if corrected else 2, n_rows))
    for k in range(1, n_lags + 1):  # (x_{j+k} - x_j) / (k dt)
        np.subtract(x[start + k : start + k + n_rows], xj, out=rate[k - 1])
        rate[k - 1] /= k * dt
    phi = mono[:, start : start + n_train]
    inst = mono[:, start - 1 : start - 1 + n_train] if block else None
    if rows is not None:  # a resample of the training rows; the test rows stay
        order = np.concatenate([np.asarray(rows, dtype=np.intp), np.arange(n_train, n_rows)])
        xj, rate, phi = xj[order], rate[:, order], phi[:, order[:n_train]]
        inst = None if inst is None else inst[:, order[:n_train]]
    if corrected:
        blocks = ([inst] if inst is not None else []) + [phi]
    else:
        np.multiply(rate[0], rate[0], out=rate[1])  # y2 = y1^2 dt
        rate[1] *= dt
        blocks = [phi]
    s_f, counts = fold_gram_blocks(blocks + [rate[:, :n_train]], cv)
    xo = p if block else 0
    xs = slice(xo, xo + p)
    gxx = s_f[:, xs, xs].sum(0)
    col_rms = np.sqrt(np.diag(gxx) / n_train)  # threshold statistics, once
    scale = col_rms.copy() if corrected else np.ones(p)
    scale[scale == 0] = 1.0
    # statistics of the scaled basis phi / scale
    d = np.ones(s_f.shape[1])
    d[: xo + p] = np.tile(1.0 / scale, 2 if block else 1)
    s_f = s_f * d[None, :, None] * d[None, None, :]
    return KMStatistics(
        settings=settings, series=series, start=start, n_rows=n_rows, n_train=n_train,
        s_f=s_f, counts=counts, scale=scale, col_rms=col_rms, gxx=gxx, rates=rate, phi=phi, xj=xj,
    )


def fit_statistics(stats: Sequence[KMStatistics], *, targets: bool = False) -> list[KMFit]:
    """Fit every estimator from its :func:`km_statistics`, all Lasso problems batched.

    The corrected drifts take one or two batched Lasso calls
    (:func:`eegctl.identify.corrected_drift.fit_corrected_drifts`); the diffusions of all
    fits and the drifts of the paper fits one more. Each fit gives the values it would give
    alone. ``targets``: also return the regression targets on the fitted series
    (:attr:`KMFit.targets`, the same values as :func:`series_targets`).
    """
    corr = [i for i, s in enumerate(stats) if s.settings.corrected]
    drifts = dict(zip(corr, fit_corrected_drifts([_drift_problem(stats[i]) for i in corr]), strict=True))
    requests: list[LassoRequest] = []
    stages = []
    for i, s in enumerate(stats):
        stage = _diffusion_stage(s, drifts.get(i))
        requests += stage[0]
        stages.append(stage)
    results = lasso_cv_batch(requests)
    out, pos = [], 0
    for s, (reqs, drift, diffusion_stats) in zip(stats, stages, strict=True):
        out.append(_finish(s, drift, diffusion_stats, results[pos : pos + len(reqs)], targets))
        pos += len(reqs)
    return out


def fit_drift_maps(stats: Sequence[KMStatistics]) -> list[np.ndarray]:
    """:attr:`KMFit.drift_map_coef` of every fit (the fitted lag-1 rate), without the rest of
    :func:`fit_statistics` (the diffusion stage and the drift's well-posedness projection)
    where the estimator is the corrected one: its map is the corrected drift stage's. The
    same values as ``fit_statistics(stats)[i].drift_map_coef``."""
    corr = [i for i, s in enumerate(stats) if s.settings.corrected]
    rest = [i for i in range(len(stats)) if i not in set(corr)]
    maps = dict(zip(corr, (d.map_coef for d in fit_corrected_drifts([_drift_problem(stats[i]) for i in corr])),
                    strict=True))
    maps.update(zip(rest, (f.drift_map_coef for f in fit_statistics([stats[i] for i in rest])), strict=True))
    return [maps[i] for i in range(len(stats))]


def _xs(s: KMStatistics) -> slice:
    """Columns of the regressor basis ``X`` in ``s.s_f``."""
    xo = s.scale.size if s.settings.corrected and s.settings.block_size > 1 else 0
    return slice(xo, xo + s.scale.size)


def _drift_problem(s: KMStatistics) -> DriftProblem:
    st = s.settings
    return DriftProblem(
        s_f=s.s_f, counts=s.counts, p=s.scale.size, has_inst=st.block_size > 1,
        n_rates=N_LAGS, scale=s.scale, dt=s.series.dt, design_tr=s.gxx / s.n_train,
        col_rms=s.col_rms, threshold=st.resolved_threshold, refit=bool(st.refit),
        n_alphas=int(st.n_alphas),
    )


def _diffusion_stage(
    s: KMStatistics, dfit: DriftFit | None
) -> tuple[list[LassoRequest], _Drift | None, FoldStats]:
    """The Lasso requests of the fit's second stage (corrected: the diffusion; paper: drift
    and diffusion), the corrected drift (None for paper) and the diffusion statistics."""
    p, xs, counts = s.scale.size, _xs(s), s.counts.astype(float)
    nal = int(s.settings.n_alphas)
    gram = s.s_f[:, xs, xs]
    if dfit is None:
        stats1 = (gram, s.s_f[:, xs, p], s.s_f[:, p, p], counts)
        stats2 = (gram, s.s_f[:, xs, p + 1], s.s_f[:, p + 1, p + 1], counts)
        return [(stats1, nal, 1e-3, None), (stats2, nal, 1e-3, None)], None, stats2
    z_max, record = _diffusion_record(dfit.corrections)
    proj = project_well_posed("drift", dfit.drift, s.gxx / s.n_train, s.series.x)
    corrections = {**dfit.corrections, "diffusion": record,
                   "constrained": _constrained_record(proj, "drift")}
    steps = corrections.setdefault("steps", [])
    steps.append(_step("drift: well-posedness constraint", proj.coef))
    xj = s.xj
    map_v = polyval_finite(dfit.map_coef, xj)
    y2 = diffusion_target(xj, s.series.dt, s.rates[0], map_v, proj.coef, s.settings, z_max)
    y2_tr = y2[: s.n_train]
    e = contiguous_folds(s.n_train, int(s.settings.cv))
    folds = list(zip(e[:-1], e[1:], strict=True))
    xy2 = np.stack([s.phi[:, a:b] @ y2_tr[a:b] for a, b in folds]) / s.scale
    yy2 = np.array([y2_tr[a:b] @ y2_tr[a:b] for a, b in folds])
    stats2 = (gram, xy2, yy2, counts)
    # what the OU variance factor does to g^2: least squares on the whole basis with the
    # factor at the stiffness of the best affine drift, and with its Brownian limit only (z = 0)
    y2_b = diffusion_target(xj, s.series.dt, s.rates[0], map_v, proj.coef, s.settings, 0.0)[: s.n_train]
    for label, target in (("Brownian-limit factor", y2_b), ("OU factor at the stiffness of the best affine drift", y2_tr)):
        coef = solve_lstsq(s.gxx / s.n_train, s.phi @ target / s.n_train)
        steps.append(_step(f"g^2: least squares, {label}", coef, s.series.x))
    drift = _Drift(proj.coef, dfit.map_coef, dfit.alpha, corrections, z_max, map_v, y2)
    return [(stats2, nal, 1e-3, None)], drift, stats2


def _finish(s: KMStatistics, drift: _Drift | None, stats2: FoldStats, results: list,
            with_targets: bool) -> KMFit:
    """Threshold (and refit) the diffusion, RMSEs and targets of one fit."""
    st, dt, n_train = s.settings, s.series.dt, s.n_train
    th = st.resolved_threshold
    xj, y1 = s.xj, s.rates[0]
    metric, x_all = s.gxx / n_train, s.series.x
    if drift is None:  # paper
        (res1, _), (res2, _) = results
        naive = threshold_terms(res1.coef / s.scale, s.col_rms, th)
        proj = project_well_posed("drift", naive, metric, x_all)
        coef, map_coef, alpha1, corrections, z_max = proj.coef, proj.coef, res1.alpha, _paper_corrections(), None
        corrections["constrained"] = _constrained_record(proj, "drift")
        corrections["steps"] = [_step("drift: Lasso of the naive rate + sparsity threshold", naive),
                                _step("drift: well-posedness constraint", coef)]
        map_v = polyval_finite(map_coef, xj)
        y2 = s.rates[1]
    else:
        ((res2, _),) = results
        coef, map_coef, alpha1, corrections = drift.coef, drift.map_coef, drift.alpha, drift.corrections
        z_max, map_v, y2 = drift.z_max, drift.map_v, drift.y2
    diffusion = threshold_terms(res2.coef / s.scale, s.col_rms, th)
    steps = corrections["steps"]
    steps.append(_step("g^2: Lasso + sparsity threshold", diffusion, x_all))
    if st.corrected and st.refit:
        diffusion = _refit_diffusion(
            diffusion, stats2[0].sum(0) / n_train, stats2[1].sum(0) / n_train, s.scale, s.col_rms, th
        )
        steps.append(_step("g^2: least-squares refit of the support (STLSQ)", diffusion, x_all))
    proj2 = project_well_posed("diffusion", diffusion, metric, x_all)
    diffusion = proj2.coef
    corrections["constrained"].update(_constrained_record(proj2, "diffusion"))
    steps.append(_step("g^2: well-posedness constraint", diffusion, x_all))
    fit2 = polyval_finite(diffusion, xj)
    targets = None
    if with_targets:
        f = map_v if not st.corrected else polyval_finite(coef, xj)
        targets = _targets(s.start, xj.copy(), y1, map_v, f, y2, fit2, n_train)
    return KMFit(
        settings=st, dt=dt, drift_coef=coef, drift_map_coef=map_coef, diffusion_coef=diffusion,
        drift_alpha=alpha1, diffusion_alpha=res2.alpha, drift_rmse=_split_rmse(y1, map_v, n_train),
        diffusion_rmse=_split_rmse(y2, fit2, n_train), n_train=n_train, n_test=s.n_rows - n_train,
        corrections=corrections, diffusion_z_max=z_max, targets=targets,
    )


def _step(step: str, coef: np.ndarray, x: np.ndarray | None = None) -> dict:
    """One entry of the corrections' ``steps``: a drift (``x`` None) or a g^2 with its
    minimum on the range of the series ``x``."""
    vals = [float(v) for v in coef]
    if x is None:
        return {"step": step, "drift_coef": vals}
    g2_min, _ = min_on_range(coef, float(x.min()), float(x.max()))
    return {"step": step, "diffusion_coef": vals, "g2_min": g2_min}


def _constrained_record(proj: Projection, kind: str) -> dict:
    """The ``constrained`` entries of one projection (:func:`project_well_posed`)."""
    out: dict = {f"{kind}_changed": proj.changed, f"{kind}_change_rms": proj.change_rms}
    if proj.failure is not None:
        out[f"{kind}_failure"] = proj.failure
    return out


def _paper_corrections() -> dict:
    return {
        "drift": "naive",
        "instrument": "none (OLS)",
        "fallbacks": [],
        "summary": "none: the paper's naive estimator",
        "diffusion": {"method": "raw second moment (dX)^2 / dt"},
    }


def _targets(start, xj, y1, map_v, f, y2, fit2, n_train) -> KMTargets:
    return KMTargets(
        index=np.arange(start, start + y1.size), x=xj, y1=y1, y1_fit=map_v, f=f, y2=y2,
        y2_fit=fit2, n_train=n_train,
    )


def series_targets(x, dt, settings: KMSettings, drift_coef, map_coef, diffusion_coef,
                   z_max: float | None) -> KMTargets:
    """Regression targets and fitted values of a fitted model (coefficients, ``z_max`` as in
    :class:`KMFit`) on the series ``x`` (validated here), the train/test boundary by
    ``settings.test_size``."""
    x, dt = validate_series(x, dt)
    start, n_rows, n_train = settings.rows(x.size)
    xj = x[start : start + n_rows]
    y1 = (x[start + 1 : start + 1 + n_rows] - xj) / dt
    map_v = polyval_finite(map_coef, xj)
    y2 = diffusion_target(xj, dt, y1, map_v, drift_coef, settings, z_max)
    f = polyval_finite(drift_coef, xj)
    return _targets(start, xj.copy(), y1, map_v, f, y2, polyval_finite(diffusion_coef, xj), n_train)


def diffusion_target(xj, dt: float, y1, map_v, drift, settings: KMSettings,
                     z_max: float | None) -> np.ndarray:
    """Diffusion regression target of each row (x^2/s).

    ``paper``: ``y1^2 dt``. ``corrected``: the squared residual ``(dt (y1 - map_v))^2`` of
    the fitted lag-1 rate ``map_v`` at ``xj``, divided by ``dt R``, with ``R`` the exact OU
    variance factor (:func:`eegctl.identify.corrections.ou_variance_factor`) at ONE
    stiffness, ``z = -b dt`` with ``b`` the slope of the least-squares affine approximation of
    the corrected drift ``drift`` over ``xj`` (the best OU approximation), clipped to
    ``[0, z_max]``. The factor is exact for OU only; evaluated at the local stiffness
    ``-f'(x)`` of a nonlinear drift it amplified g^2 where the cubic drift is steep (the data
    edges) and made the fitted polynomial dip negative in between (issue 19: 7 more of 64
    S001R03 channels with g^2 < 0), so it is applied to the affine part only.
    """
    if not settings.corrected:
        return y1**2 * dt
    resid = y1 - map_v  # in place below: the same operations as resid**2 / (dt * factor)
    resid *= dt
    resid *= resid
    z = np.clip(-dt * _affine_slope(drift, xj), 0.0, z_max)
    den = float(ou_variance_factor(z, int(settings.block_size))) * dt
    resid /= den
    return resid


def _affine_slope(coef: np.ndarray, xj: np.ndarray) -> float:
    """Slope of the least-squares affine approximation of ``f`` over the samples ``xj``
    (the stiffness of the best OU approximation; 0 if undefined)."""
    if xj.size < 2:
        return 0.0
    xc = xj - xj.mean()
    var = float(xc @ xc)
    return float(xc @ polyval_finite(coef, xj)) / var if var > 0 else 0.0


def _diffusion_record(drift_record: dict) -> tuple[float, dict]:
    """Largest stiffness ``z = theta dt`` the variance factor may use, and why.

    With a log-corrected drift the factor is trusted up to ``z_max = -ln(t_min se)``, the
    stiffest lag-1 map factor ``e^{-z}`` the data could still tell from 0 (the drift check
    of :mod:`eegctl.identify.corrected_drift`). With the naive drift the one-step map is
    not a contraction the OU relation can invert, so only the ``z -> 0`` (Brownian) limit
    is used: ``1`` for plain samples, ``2/3 + 1/(3 B^2)`` for block means.
    """
    if drift_record["drift"] == "naive":
        return 0.0, {
            "method": "conditional variance, Brownian-limit factor only",
            "reason": "the drift fell back to the naive lag-1 rate, so the local OU "
            "stiffness is not identified; g^2 may be biased low",
        }
    se = drift_record["map_factor_se"][0]
    floor = MIN_MAP_T * se
    z_max = float(-np.log(floor)) if floor > 0 else float("inf")
    return z_max, {
        "method": "conditional variance / exact OU factor at the stiffness of the best affine drift",
        "z_max": z_max,
    }


def _refit_diffusion(coef, gram, b, scale, col_rms, th):
    """Least-squares refit of g^2 on its thresholded support (as for the drift), from the
    Gram statistics ``gram = Phi_s^T Phi_s / n`` and ``b = Phi_s^T y / n`` (scaled basis)."""
    for _ in range(coef.size):
        support = np.flatnonzero(coef != 0.0)
        if support.size == 0:
            return coef
        new = np.zeros_like(coef)
        new[support] = solve_lstsq(gram[np.ix_(support, support)], b[support])
        new = threshold_terms(new / scale, col_rms, th)
        if np.array_equal(new != 0.0, coef != 0.0):
            return new
        coef = new
    return coef


def _rmse_sq(sq: np.ndarray) -> float:
    return float(np.sqrt(np.mean(sq))) if sq.size else float("nan")


def _split_rmse(y: np.ndarray, fit: np.ndarray, n_train: int) -> dict:
    """``{"train", "test"}`` RMSE of ``y - fit`` on the rows before / from ``n_train``."""
    sq = y - fit
    sq *= sq
    return {"train": _rmse_sq(sq[:n_train]), "test": _rmse_sq(sq[n_train:])}
