"""Is an identified SDE usable as a generator? Plain-language diagnostics of (f, g^2).

Checks (METHOD.md section 2, "what we measured"): where the polynomial g^2 is negative on the
data range (clipped to 0 in simulation); simulation of the identified SDE from the data's first
sample (Euler-Maruyama, several paths) classified as collapsing to a point, blowing up or
stationary; Wasserstein-1 distance and KDE overlap between simulated and data distributions;
lag-1 autocorrelation of data and model; normality of the standardised drift residuals.
All statistics use every sample (no subsampling); the residual skewness, kurtosis and
D'Agostino-Pearson test are scipy's.
The paper (Cheng, Gao, Duan 2025, arXiv 2505.09327) reports f = -5.8878 x,
g^2 = -0.115 x + 4.0277 x^2 + 0.0375 x^3, which these checks flag as collapsing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from eegctl.seeds import spawn

from .basis import polyval, polyval_finite
from .distributions import _normality, acf1, acf1_paths, compare_distributions, std01
from .simulation import path_bound, simulate_models
from .wellposed import WellPosedness, check_well_posed, negative_intervals

__all__ = [
    "Diagnostics",
    "diagnose",
    "diagnose_many",
    "default_horizon",
    "DEFAULT_HORIZON",
    "negative_intervals",
    "VERDICTS",
    "SIMULATED_VERDICTS",
    "model_verdict",
]

VERDICTS = ("usable", "poor fit", "ill-posed", "collapses", "blows up")
#: The verdicts of the simulated check alone (``DiagnosticsSummary.simulated_verdict``).
SIMULATED_VERDICTS = ("usable", "poor fit", "collapses", "blows up")
# Thresholds of the SIMULATED check, frozen (issue 19) as they were before the analytic
# well-posedness check was added; they are not to be tuned to improve a verdict:
#   - a path "is a point" (collapses) when the std of its last 10 % (>= 2 samples) is below
#     COLLAPSE_REL_STD x the data std; "blows up" when it leaves |x| <= 1e3 x max(|min|,
#     |max|, std) of the data (simulation.path_bound); the behaviour is that of >= 50 % of
#     the paths (20 paths by default, pipelines/eeg.toml);
#   - horizon min(n_samples - 1, DEFAULT_HORIZON = 1500) steps, 10 % burn-in;
#   - "poor fit" when the pooled Wasserstein-1 distance exceeds POOR_W1_REL data std or the
#     KDE overlap is below POOR_OVERLAP.
COLLAPSE_REL_STD = 1e-3  # a path "is a point" when its spread < this x data std
POOR_W1_REL = 0.5  # W1 / data std above this: distribution not reproduced
POOR_OVERLAP = 0.5  # KDE overlap below this: distribution not reproduced
COLLAPSE_MAJORITY = 0.5  # fraction of paths that must collapse / blow up for the behaviour


@dataclass(frozen=True)
class DiagnosticsSummary:
    """The findings of :class:`Diagnostics` without the simulated paths (what a saved result
    holds: :class:`eegctl.results.identify.SeriesFit` ``.diagnostics``).

    Attributes
    ----------
    verdict : str
        One of ``VERDICTS`` (:func:`model_verdict`): "blows up" or "collapses" (what the
        simulation showed), "ill-posed" (the analytic check fails: drift not confining or
        g^2 below its margin on the data range, even if no simulated path showed it within
        the horizon), "poor fit" or "usable".
    messages : list of str
        Plain-language sentences with the numbers.
    negative_g2_intervals : list of [float, float]
        Sub-intervals of the data range [min, max] where g^2 < 0.
    negative_g2_fraction : float
        Fraction of data samples where g^2 < 0.
    behaviour : str
        "collapse", "blow-up" or "stationary" (majority of simulated paths).
    n_paths, horizon : int
        Simulated paths and steps (samples of spacing dt) per path.
    substeps : int
        Fine Euler-Maruyama steps per sample used in the simulation; 0 = local-linearization
        scheme, one step per sample.
    collapse_fraction, blowup_fraction : float
        Fraction of paths that collapse / diverge.
    collapse_time_s : float or None
        Median time (s) at which collapsing paths settle within ``1e-3`` data std of their end.
    log_growth_per_sample : float or None
        Mean ``d ln|x - x_end|`` per sample before collapse (negative = decay).
    blowup_time_s : float or None
        Median divergence time (s) of diverging paths.
    wasserstein : float or None
        Wasserstein-1 distance between pooled simulated and data samples (units of x), from
        linear-binned CDFs on the KDE grid (error below about a quarter KDE bandwidth).
    wasserstein_rel : float or None
        The same divided by the data std.
    kde_overlap : float or None
        ``integral min(p_data, p_model)`` of Gaussian KDEs (Scott bandwidth, binned on a
        512-point grid and convolved by FFT, all samples), in [0, 1].
    acf1_data, acf1_model : float or None
        Lag-1 autocorrelation of the data and of the simulated paths (mean over paths).
    residual_skew, residual_excess_kurtosis, residual_normaltest_p : float or None
        Of the standardised residuals ``(dX - f dt) / sqrt(g^2 dt)`` where g^2 > 0.
    residual_verdict : str
        "close to normal", "not normal" or "unavailable".
    simulated_verdict : str
        The verdict of the simulated check alone (frozen thresholds; "" in older results).
    well_posedness : WellPosedness or None
        The analytic check (:func:`eegctl.identify.wellposed.check_well_posed`; None in
        older results).
    """

    verdict: str
    messages: list[str]
    negative_g2_intervals: list[list[float]]
    negative_g2_fraction: float
    behaviour: str
    n_paths: int
    horizon: int
    substeps: int
    collapse_fraction: float
    blowup_fraction: float
    collapse_time_s: float | None
    log_growth_per_sample: float | None
    blowup_time_s: float | None
    wasserstein: float | None
    wasserstein_rel: float | None
    kde_overlap: float | None
    acf1_data: float | None
    acf1_model: float | None
    residual_skew: float | None
    residual_excess_kurtosis: float | None
    residual_normaltest_p: float | None
    residual_verdict: str
    simulated_verdict: str = field(default="", kw_only=True)
    well_posedness: WellPosedness | None = field(default=None, kw_only=True)

    def to_dict(self) -> dict:
        """JSON-ready dict of the summary fields (never the simulated paths)."""
        d = asdict(self)
        d.pop("simulated", None)
        return d


@dataclass(frozen=True)
class Diagnostics(DiagnosticsSummary):
    """Diagnostics of one identified model (see :func:`diagnose`): the findings of
    :class:`DiagnosticsSummary` and the simulated paths they come from.

    Attributes
    ----------
    simulated : ndarray, shape (horizon + 1, n_paths)
        The simulated paths (NaN after divergence); not part of :meth:`to_dict`.
    """

    simulated: np.ndarray = field(repr=False)


DEFAULT_HORIZON = 1500  # simulated steps per path by default: min(n_samples - 1, this)


def default_horizon(n_samples: int) -> int:
    """Default simulation horizon: ``min(n_samples - 1, DEFAULT_HORIZON)`` steps.

    1500 steps (the paper's window, 93.75 s at 16 Hz) is 30x the collapse time of the paper's
    model (< 3 s) and, with 20 paths, gives 27,000 post-burn-in samples for the distribution
    and autocorrelation comparisons, while keeping the cost bounded for hour-long recordings
    (with Euler-Maruyama, ``substeps > 0``, a stiff drift needs several fine steps per sample).
    """
    return max(1, min(int(n_samples) - 1, DEFAULT_HORIZON))


def diagnose(
    drift_coef,
    diffusion_coef,
    x,
    dt: float,
    *,
    random_state: int | np.random.Generator | None = None,
    n_paths: int = 16,
    horizon: int | None = None,
    burn_in: float = 0.1,
    substeps: int | str = 1,
) -> Diagnostics:
    """Diagnose the identified SDE ``dX = f dt + g dW`` against the data it came from.

    Parameters
    ----------
    drift_coef, diffusion_coef : array_like, shape (n_basis,)
        Coefficients of f and g^2 in the basis [1, x, x^2, ...].
    x : array_like, shape (n_samples,)
        The data series.
    dt : float
        Sampling interval, s.
    random_state : int or numpy.random.Generator, optional
        Seed of the simulation noise.
    n_paths : int
        Simulated paths, all from ``x[0]``.
    horizon : int, optional
        Steps per path; default :func:`default_horizon` (``min(n_samples - 1, 1500)``).
    burn_in : float
        Fraction of the horizon discarded before comparing distributions.
    substeps : int or "auto"
        Fine Euler steps per sample. 1 (the paper's plain Euler at ``dt``) re-introduces the
        finite-dt bias the corrected estimator removed (e.g. lag-1 autocorrelation
        ``1 - theta dt`` instead of ``e^{-theta dt}``) and makes stiff drifts blow up
        numerically (explicit Euler needs a fine step ``h`` with ``h max|f'|`` well below 2);
        "auto" (what :func:`eegctl.identify.identify_series` uses) simulates with the
        local-linearization scheme (:func:`eegctl.identify.simulation.local_linear`, exact
        for OU, stable for stiff drift) at one step per sample; ``Diagnostics.substeps`` is
        then 0.

    Returns
    -------
    Diagnostics

    See Also
    --------
    diagnose_many : the same for many models in one vectorized simulation (identical results
        for the same generators).
    """
    return diagnose_many(
        [(drift_coef, diffusion_coef, x)],
        dt,
        random_state=[random_state],
        n_paths=n_paths,
        horizon=horizon,
        burn_in=burn_in,
        substeps=substeps,
    )[0]


def diagnose_many(
    models,
    dt: float,
    *,
    random_state=None,
    n_paths: int = 16,
    horizon: int | None = None,
    burn_in: float = 0.1,
    substeps: int | str = 1,
) -> list[Diagnostics]:
    """:func:`diagnose` for several identified models, simulated in ONE vectorized call.

    The paths of all models are stacked (per-path coefficients of
    :class:`eegctl.simulate.PolynomialSDE`) so that the per-step cost of Euler-Maruyama is
    paid once, not once per model.

    Parameters
    ----------
    models : sequence of (drift_coef, diffusion_coef, x)
        Coefficients (shape (n_basis,), any lengths: padded with zeros) and the data series
        (shape (n_samples,)) of each model; all share ``dt`` (s).
    random_state : int, Generator, None, or sequence of them (one per model)
        A sequence gives each model its own generator, and then model ``m`` gets exactly the
        result ``diagnose(..., random_state=random_state[m])`` would give. A single seed or
        Generator is split into independent per-model generators
        (``numpy.random.SeedSequence`` spawning).
    n_paths, horizon, burn_in, substeps
        As in :func:`diagnose`; ``horizon`` defaults to :func:`default_horizon` of the
        shortest series.

    Returns
    -------
    list of Diagnostics, one per model, in order.
    """
    models = list(models)
    if not models:
        return []
    rngs = spawn(random_state, len(models))
    xs = [np.asarray(m[2], dtype=float) for m in models]
    drifts = [np.asarray(m[0], dtype=float) for m in models]
    diffs = [np.asarray(m[1], dtype=float) for m in models]
    horizon = default_horizon(min(x.size for x in xs)) if horizon is None else int(horizon)
    if substeps == "auto":
        subs = [0] * len(models)  # 0: one local-linearization step per sample
    else:
        subs = [int(substeps)] * len(models)
    groups: dict[int, list[int]] = {}
    for m, s in enumerate(subs):
        groups.setdefault(s, []).append(m)
    out: list = [None] * len(models)
    for s, idx in groups.items():
        paths = simulate_models(
            [drifts[m] for m in idx], [diffs[m] for m in idx], [xs[m] for m in idx],
            [rngs[m] for m in idx], dt, n_paths, horizon, s,
        )
        for pos, m in enumerate(idx):
            cols = slice(pos * n_paths, (pos + 1) * n_paths)
            out[m] = _summarize(
                drifts[m], diffs[m], xs[m], dt, paths.x[:, cols, 0], paths.diverged_at[cols],
                n_paths=n_paths, horizon=horizon, burn_in=burn_in, bound=path_bound(xs[m]),
                substeps=s,
            )
    return out


def _summarize(
    drift_coef, diffusion_coef, x, dt, sim, diverged_at, *, n_paths, horizon, burn_in, bound,
    substeps=1,
) -> Diagnostics:
    """Diagnostics of one model from its simulated paths ``sim`` (horizon + 1, n_paths): one
    helper per check, each giving its fields and message, then the verdict."""
    sd, sd1 = std01(x) if x.size > 1 else (float(np.std(x)), None)
    lo, hi = float(x.min()), float(x.max())
    x_finite = np.isfinite(lo) and np.isfinite(hi)  # min and max are NaN if any sample is
    horner = polyval_finite if x_finite else polyval
    g2_all = horner(diffusion_coef, x)
    checks = [
        _negative_g2(diffusion_coef, g2_all, lo, hi),
        _behaviour(sim, diverged_at, sd, dt, n_paths, horizon, bound),
        _distribution(sim, x, sd, sd1 if x_finite else None, burn_in, horizon),
        _autocorrelation(x, sim, sd if x_finite else None),
        _residuals(drift_coef, g2_all, x, dt, horner),
    ]
    fields: dict = {}
    msgs: list[str] = []
    for values, msg in checks:
        fields.update(values)
        if msg is not None:
            msgs.append(msg)
    well = check_well_posed(drift_coef, diffusion_coef, x)
    msgs.append(well.message())
    simulated = _verdict(fields["behaviour"], fields["wasserstein_rel"], fields["kde_overlap"])
    return Diagnostics(
        verdict=model_verdict(simulated, well),
        simulated_verdict=simulated,
        well_posedness=well,
        messages=msgs,
        n_paths=int(n_paths),
        horizon=int(horizon),
        substeps=int(substeps),
        simulated=sim,
        **fields,
    )


_Check = tuple[dict, "str | None"]  # Diagnostics fields of one check, and its message


def _negative_g2(diffusion_coef, g2_all, lo, hi) -> _Check:
    """Where g^2 < 0 on the data range, and the fraction of samples there."""
    neg = negative_intervals(diffusion_coef, lo, hi)
    neg_frac = float(np.mean(g2_all < 0))
    msg = None
    if neg:
        txt = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in neg)
        msg = (
            f"g^2(x) is negative on {txt} ({100 * neg_frac:.1f} % of the data samples); "
            "the simulation clips it to 0 there."
        )
    return {"negative_g2_intervals": neg, "negative_g2_fraction": neg_frac}, msg


def _behaviour(sim, diverged_at, sd, dt, n_paths, horizon, bound) -> _Check:
    """Collapse to a point / blow-up / stationary (majority of paths), with times and rates."""
    diverged = diverged_at >= 0
    tail = sim[-max(2, horizon // 10) :]
    end = tail[-1]
    # spread of the tail of each path that stayed finite (diverged paths are NaN after
    # divergence and have no spread; computing it would be a variance of < 2 values)
    finite = ~diverged & np.all(np.isfinite(tail), axis=0)
    spread = np.full(n_paths, np.inf)
    if finite.any():
        spread[finite] = np.std(tail[:, finite], axis=0)
    collapsed = finite & (spread < COLLAPSE_REL_STD * sd)
    c_frac, b_frac = float(collapsed.mean()), float(diverged.mean())
    collapse_t = growth = blow_t = None
    if collapsed.any():
        times, rates = [], []
        for p in np.flatnonzero(collapsed):
            far = np.abs(sim[:, p] - end[p]) >= COLLAPSE_REL_STD * sd
            k = int(np.flatnonzero(far)[-1]) + 1 if far.any() else 0
            times.append(k * dt)
            d = np.abs(sim[:, p] - end[p])
            nz = np.flatnonzero((d > 0) & np.isfinite(d))
            if nz.size > 1:
                i0, i1 = nz[0], nz[-1]
                rates.append((np.log(d[i1]) - np.log(d[i0])) / (i1 - i0))
        collapse_t = float(np.median(times))
        growth = float(np.mean(rates)) if rates else None
    if diverged.any():
        blow_t = float(np.median(diverged_at[diverged]) * dt)
    if b_frac >= COLLAPSE_MAJORITY:
        behaviour = "blow-up"
        msg = (
            f"The identified SDE blows up: {int(diverged.sum())} of {n_paths} simulated paths "
            f"leave |x| <= {bound:.3g} (median after {blow_t:.3g} s)."
        )
    elif c_frac >= COLLAPSE_MAJORITY:
        behaviour = "collapse"
        g = "" if growth is None else f", mean log-growth {growth:.3f} per sample"
        msg = (
            f"The identified SDE collapses to a point: {int(collapsed.sum())} of {n_paths} "
            f"paths settle at x = {np.median(end[collapsed]):.3g} within "
            f"{collapse_t:.3g} s (median{g}); it cannot generate EEG-like signals."
        )
    else:
        behaviour = "stationary"
        msg = (
            f"Simulated paths stay bounded and fluctuating ({int(collapsed.sum())} collapsed, "
            f"{int(diverged.sum())} diverged of {n_paths})."
        )
    return {
        "behaviour": behaviour, "collapse_fraction": c_frac, "blowup_fraction": b_frac,
        "collapse_time_s": collapse_t, "log_growth_per_sample": growth, "blowup_time_s": blow_t,
    }, msg


def _distribution(sim, x, sd, x_sd1, burn_in, horizon) -> _Check:
    """Wasserstein-1 and KDE overlap of the pooled simulated samples after burn-in vs the data
    (``x_sd1``: ``np.std(x, ddof=1)`` if known)."""
    pooled = sim[int(burn_in * horizon) + 1 :].ravel()
    pooled = pooled[np.isfinite(pooled)]
    w1 = w1r = overlap = None
    msg = None
    if pooled.size > 1:
        w1, overlap = compare_distributions(pooled, x, x_sd1)
        w1r = w1 / sd
        msg = (
            f"Simulated vs data distribution: Wasserstein-1 = {w1:.3g} ({w1r:.2f} data std), "
            f"KDE overlap = {overlap:.2f}."
        )
    return {"wasserstein": w1, "wasserstein_rel": w1r, "kde_overlap": overlap}, msg


def _autocorrelation(x, sim, sd) -> _Check:
    """Lag-1 autocorrelation of the data and of the simulated paths (mean over paths)."""
    acf_d = acf1(x, sd)
    acf_m_list = acf1_paths(sim)
    acf_m = float(np.mean(acf_m_list)) if acf_m_list.size else None
    msg = None
    if acf_d is not None:
        am = "undefined" if acf_m is None else f"{acf_m:.3f}"
        msg = f"Lag-1 autocorrelation: data {acf_d:.3f}, model {am}."
    return {"acf1_data": acf_d, "acf1_model": acf_m}, msg


def _residuals(drift_coef, g2_all, x, dt, horner) -> _Check:
    """Normality of the standardised drift residuals ``(dX - f dt) / sqrt(g^2 dt)`` where
    g^2 > 0 (at least 20 of them): skewness, excess kurtosis (biased moments, as
    :func:`scipy.stats.skew` and :func:`scipy.stats.kurtosis`) and the D'Agostino-Pearson
    p-value of :func:`scipy.stats.normaltest`."""
    skew = kurt = pval = None
    res_verdict = "unavailable"
    msg = None
    g2 = g2_all[:-1]
    ok = g2 > 0
    n_ok = int(ok.sum())
    if n_ok >= 20:
        z = np.diff(x)
        f_dt = horner(drift_coef, x[:-1])
        f_dt *= dt
        z -= f_dt
        if n_ok < ok.size:
            z, g2 = z[ok], g2[ok]
        g_dt = np.multiply(g2, dt, out=f_dt[: g2.size])
        z /= np.sqrt(g_dt, out=g_dt)
        skew, kurt, pval = _normality(z)
        res_verdict = "close to normal" if abs(skew) < 0.5 and abs(kurt) < 1.0 else "not normal"
        msg = (
            f"Drift residuals are {res_verdict} (skew {skew:.2f}, excess kurtosis {kurt:.2f}, "
            f"normaltest p = {pval:.2g})."
        )
    return {
        "residual_skew": skew, "residual_excess_kurtosis": kurt, "residual_normaltest_p": pval,
        "residual_verdict": res_verdict,
    }, msg


def model_verdict(simulated: str, well: WellPosedness | None) -> str:
    """The verdict of a model (one of :data:`VERDICTS`) from its checks.

    What the simulation showed comes first ("blows up", "collapses"); then the analytic
    check: an ill-posed model is "ill-posed", never "usable" or "poor fit", whatever a
    simulation of finite horizon showed; otherwise the simulated verdict. Further model
    checks that feed the verdict belong here.
    """
    if simulated in ("blows up", "collapses"):
        return simulated
    if well is not None and not well.well_posed:
        return "ill-posed"
    return simulated


def _verdict(behaviour: str, w1r: float | None, overlap: float | None) -> str:
    """One of :data:`SIMULATED_VERDICTS` from the simulated behaviour and the distribution
    comparison (frozen thresholds)."""
    if behaviour == "blow-up":
        return "blows up"
    if behaviour == "collapse":
        return "collapses"
    if w1r is None or w1r > POOR_W1_REL or (overlap is not None and overlap < POOR_OVERLAP):
        return "poor fit"
    return "usable"
