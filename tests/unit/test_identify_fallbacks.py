"""Robustness of the corrected estimator: ill-posed corrections are detected, fall back in the
documented order and are recorded (``corrections_``); diagnostics simulate stably.

Seeds were fixed before looking at any result.
"""

import math
import warnings

import numpy as np
import pytest

from eegctl.identify import KramersMoyal, diagnose, identify_many
from eegctl.identify.basis import polyder, polyval
from eegctl.identify.corrections import cragg_donald, map_factor_problem
from eegctl.options import ESTIMATORS
from eegctl.pipeline.identify import load_eeg_config
from eegctl.preprocess import prepare_recording

DT = 0.0625
MAX_STEP_STIFFNESS = 0.5  # fine step h with h * max|f'| <= this on the data range
MAX_SUBSTEPS = 64


def stable_substeps(drift_coef, x, dt: float) -> int:
    """Fine Euler steps per sample so that ``h max|f'(x)| <= 0.5`` on the data range.

    Explicit Euler of ``dx = f dt`` is unstable once ``h |f'| > 2`` and inaccurate well before
    (one step of ``x' = -theta x`` gives ``1 - theta h`` instead of ``e^{-theta h}``). A drift
    fitted to 16 Hz EEG typically has ``|f'| dt`` of 1 to 3, so plain Euler at ``dt`` makes a
    stable SDE "blow up" numerically. ``f'`` is evaluated on a grid over [min x, max x]
    extended by 10 % of the range; at most ``MAX_SUBSTEPS``.
    """
    x = np.asarray(x, dtype=float)
    lo, hi = float(np.min(x)), float(np.max(x))
    pad = 0.1 * (hi - lo)
    grid = np.linspace(lo - pad, hi + pad, 101)
    stiff = float(np.max(np.abs(polyval(polyder(np.asarray(drift_coef, dtype=float)), grid))))
    if not np.isfinite(stiff):
        return MAX_SUBSTEPS
    return int(min(MAX_SUBSTEPS, max(1, np.ceil(stiff * dt / MAX_STEP_STIFFNESS))))


# ---------------------------------------------------------------- (a) bundled EEG sample
@pytest.fixture(scope="module")
def sample_fits():
    """Both estimators on every channel of the bundled sample, with the pipeline's settings."""
    cfg = load_eeg_config()
    pp, ic = cfg.preprocess, cfg.identify
    prep = prepare_recording(
        "data/chb00_01.edf", onset=pp.onset, start=pp.start, duration=pp.duration,
        downsample=pp.downsample, normalization=pp.normalize, n_samples=pp.window_samples,
        onset_sample=pp.onset_sample,
    )
    series = {n: prep.data[:, i] for i, n in enumerate(prep.ch_names) if np.ptp(prep.data[:, i]) > 0}
    kw = dict(
        degree=ic.degree, block_size=prep.downsample, threshold=ic.threshold, n_alphas=ic.n_alphas,
        cv=ic.cv, test_size=ic.test_size, n_paths=ic.diagnostic_paths,
    )
    out = {est: identify_many(series, prep.dt, estimator=est, random_state=cfg.seed, **kw)
           for est in ESTIMATORS}
    return out


def test_sample_corrected_never_worse_than_paper_and_sane(sample_fits):
    """Criterion (chosen before looking at per-channel results): where the paper's model is not
    "blows up", the corrected one is not either, all its coefficients are finite, and its
    linear drift coefficient has the paper's sign and lies within a factor 4 of it. Why 4: the
    lag-1 OU correction turns the naive rate (m - 1)/dt into ln(m)/dt; with the map factor at
    least 4 standard errors (~0.03 on 1200 rows) above 0 that multiplies the rate by at most
    ln(0.12)/(0.12 - 1) = 2.4, and the 2SLS block correction by at most ~1.6 (the OU value at
    16 Hz: 5.9 vs 3.8), 2.4 * 1.6 < 4; below 1 the corrections cannot go (ln m <= m - 1), so
    1/4 only leaves room for a different sparse support."""
    corr, paper = sample_fits["corrected"], sample_fits["paper"]
    checked = 0
    for name, p in paper.items():
        c = corr[name]
        assert not isinstance(c, Exception), f"{name}: {c}"
        d = c.to_dict()
        assert d["corrections"]["summary"], name  # the report can say what was applied
        assert np.all(np.isfinite(c.model.drift_coef_)) and np.all(np.isfinite(c.model.diffusion_coef_))
        if p.diagnostics.verdict == "blows up":
            continue
        checked += 1
        assert c.diagnostics.verdict != "blows up", (name, c.model.drift_coef_, c.model.diffusion_coef_)
        ratio = c.model.drift_coef_[1] / p.model.drift_coef_[1]
        assert 0.25 <= ratio <= 4.0, (name, c.model.drift_coef_, p.model.drift_coef_)
    assert checked >= len(paper) // 2  # the test is not vacuous


def test_sample_fallbacks_recorded_with_reasons(sample_fits):
    corr = sample_fits["corrected"]
    methods = {n: c.model.corrections_["drift"] for n, c in corr.items()}
    assert set(methods.values()) <= {"multi-lag", "lag-1", "naive"}
    for name, c in corr.items():
        rec = c.model.corrections_
        n_fall = {"multi-lag": 0, "lag-1": 1, "naive": 2}[rec["drift"]]
        # each rejected drift candidate (OLS, plus 2SLS if it was tried) left a reason
        assert len(rec["fallbacks"]) >= n_fall, name
        assert all(isinstance(r, str) and len(r) > 20 for r in rec["fallbacks"])
        assert rec["diffusion"]["method"]
        if rec["drift"] == "naive":
            assert "Brownian" in rec["diffusion"]["method"]
    # EEG alpha / seizure rhythms make lag-2 and lag-3 factors ill-posed on this sample
    assert sum(m != "multi-lag" for m in methods.values()) > 0


# ---------------------------------------------------------------- (b) oscillatory series
def _damped_oscillator(seed: int, n: int, block: int = 16, substeps: int = 4):
    """x of dx = v dt, dv = (-w^2 x - gamma v) dt + s dW (w = 2 pi 4 Hz, gamma = 6 /s),
    simulated at 256 Hz * substeps, plus 5 % white measurement noise, block-averaged to
    16 Hz. A 4 Hz rhythm sampled at 16 Hz: lag-2 autocorrelation is strongly negative."""
    rng = np.random.default_rng(seed)
    w, gam, s = 2 * math.pi * 4.0, 6.0, 1.0
    h = DT / block / substeps
    z = (rng.standard_normal(n * block * substeps) * math.sqrt(h)).tolist()
    x = v = 0.0
    fine = [0.0] * (n * block)
    k = 0
    for i in range(n * block):
        for _ in range(substeps):
            x, v = x + v * h, v + (-w * w * x - gam * v) * h + s * z[k]
            k += 1
        fine[i] = x
    fine = np.array(fine)
    fine += 0.05 * fine.std() * rng.standard_normal(fine.size)
    return fine.reshape(n, block).mean(axis=1)


@pytest.fixture(scope="module")
def oscillator():
    x = _damped_oscillator(seed=4242, n=3000)
    return (x - x.min()) / np.ptp(x) - 0.5  # the pipeline's min-max normalisation


def test_oscillator_gives_finite_stable_model_with_fallback(oscillator):
    x = oscillator
    xc = x - x.mean()
    assert np.dot(xc[:-2], xc[2:]) / np.dot(xc, xc) < -0.3  # the premise: oscillatory
    m = KramersMoyal(block_size=16).fit(x, DT)
    rec = m.corrections_
    assert rec["drift"] != "multi-lag"
    assert rec["fallbacks"] and any("map factor" in r or "instrument" in r for r in rec["fallbacks"])
    assert np.all(np.isfinite(m.drift_coef_)) and np.all(np.isfinite(m.diffusion_coef_))
    # a stable drift of sane size: negative slope, not stiffer than the sampling can resolve
    assert -2.0 / DT < m.drift_coef_[1] < 0
    d = diagnose(m.drift_coef_, m.diffusion_coef_, x, DT, random_state=5, n_paths=8, substeps="auto")
    assert d.verdict != "blows up", d.messages
    assert m.to_dict()["corrections"] == rec


def test_plain_ou_uses_the_exact_lag1_correction():
    """OU, plain samples: every correction is well posed; the lag-0 extrapolation moves a
    linear drift by nothing (the log correction is already exact), so it is not worth its
    variance and the OU-corrected lag-1 estimate is used, with the reason recorded."""
    from eegctl.simulate import PolynomialSDE, euler_maruyama

    p = euler_maruyama(PolynomialSDE((0.0, -5.89), (0.12,)), [0.0], DT, 20_000, rng=31, substeps=2)
    m = KramersMoyal().fit(p.x[:, 0, 0], DT)
    assert m.corrections_["drift"] == "lag-1"
    assert len(m.corrections_["fallbacks"]) == 1 and "sampling noise" in m.corrections_["fallbacks"][0]


# ---------------------------------------------------------------- the checks themselves
def test_cragg_donald_single_regressor_is_first_stage_f():
    rng = np.random.default_rng(3)
    z = rng.standard_normal(500)
    xr = 0.3 * z + rng.standard_normal(500)
    cd = cragg_donald(np.column_stack([np.ones(500), z]), np.column_stack([np.ones(500), xr]))
    zc, xc = z - z.mean(), xr - xr.mean()
    b = zc @ xc / (zc @ zc)
    resid = xc - b * zc
    f = (b * zc) @ (b * zc) / (resid @ resid / (500 - 2))
    assert cd == pytest.approx(f, rel=1e-10)
    weak = cragg_donald(np.column_stack([np.ones(500), rng.standard_normal(500)]),
                        np.column_stack([np.ones(500), xr]))
    assert weak < 10 < cd


@pytest.mark.parametrize(
    "m, se, bad",
    [(0.5, 0.01, None), (1.02, 0.01, None), (-0.2, 0.01, "<= 0"), (0.03, 0.02, "standard errors"),
     (float("nan"), 0.01, "not finite")],
)
def test_map_factor_problem(m, se, bad):
    r = map_factor_problem(m, se, 2)
    assert (r is None) if bad is None else (bad in r)


def test_stable_substeps_and_no_dof_warning():
    x = np.random.default_rng(0).uniform(-0.5, 0.5, 400)
    assert stable_substeps([0, -5.0], x, DT) == 1
    assert stable_substeps([0, -40.0], x, DT) == 5  # 40 * 0.0625 / 0.5
    # a model whose paths diverge: no numpy "Degrees of freedom <= 0" warning may leak
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = diagnose([0, 30.0, 0, 50.0], [0.01], x, DT, random_state=1, n_paths=4, horizon=300)
    assert d.verdict == "blows up"


@pytest.mark.parametrize("shift, scale", [(0.0, 1.0), (0.5, 1.0), (0.0, 2.0), (3.0, 0.5)])
def test_binned_kde_overlap_matches_scipy(shift, scale):
    """The binned FFT KDE overlap agrees with scipy.stats.gaussian_kde on the same samples."""
    from scipy import stats

    from eegctl.identify.distributions import compare_distributions

    rng = np.random.default_rng(11)
    a = rng.standard_normal(1500)
    b = shift + scale * rng.standard_t(5, 1500)
    lo, hi = min(a.min(), b.min()), max(a.max(), b.max())
    grid = np.linspace(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo), 4000)
    ref = np.trapezoid(np.minimum(stats.gaussian_kde(a)(grid), stats.gaussian_kde(b)(grid)), grid)
    assert compare_distributions(a, b)[1] == pytest.approx(ref, abs=0.01)
    assert compare_distributions(a, np.full(10, 0.3))[1] == 0.0


def test_binned_wasserstein_matches_scipy():
    from scipy import stats

    from eegctl.identify.distributions import compare_distributions

    rng = np.random.default_rng(12)
    a, b = rng.standard_normal(20_000), 0.3 + 1.5 * rng.standard_normal(8000)
    w1, _ = compare_distributions(a, b)
    assert w1 == pytest.approx(stats.wasserstein_distance(a, b), rel=0.01)
