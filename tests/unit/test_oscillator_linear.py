"""The exact likelihood of the linear oscillator (eegctl.identify.oscillator_linear)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eegctl.identify.oscillator import fit_oscillators
from eegctl.identify.oscillator_linear import _profile, _profile_kernel, linear_mle, observed_acov
from eegctl.simulate.oscillator import OscillatorSDE
from eegctl.simulate.oscillator_truths import TRUTHS, sample_truth

SEED = 1302  # fixed before looking
K, C, DT = (2 * math.pi) ** 2, 1.0, 1 / 16


@pytest.mark.parametrize(("k", "c"), [(K, C), (1.0, 5.0), (4.0, 0.05)])  # under-, over- and lightly damped
def test_block_mean_autocovariance_is_the_double_sum_of_the_point_autocovariance(k, c):
    b = 16
    point = observed_acov(k, c, DT / b, 1, 8 * b)
    lag = np.abs(np.arange(6)[:, None, None] * b + np.subtract.outer(np.arange(b), np.arange(b))[None])
    want = point[lag].mean(axis=(1, 2))
    np.testing.assert_allclose(observed_acov(k, c, DT, b, 6), want, rtol=1e-9, atol=1e-15)


def test_point_autocovariance_is_the_oscillators():
    g = observed_acov(K, C, DT, 1, 40)
    assert g[0] == pytest.approx(1 / (2 * K * C))  # stationary variance s2 / (2 k c)
    wd = math.sqrt(K - C * C / 4)
    tau = np.arange(40) * DT
    want = np.exp(-C * tau / 2) * (np.cos(wd * tau) + C / (2 * wd) * np.sin(wd * tau)) / (2 * K * C)
    np.testing.assert_allclose(g, want, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("block", [1, 16])
def test_profile_is_the_dense_gaussian_likelihood(block):
    """The banded one-pass likelihood against the dense one: the covariance of y = AR(L) x built
    from observed_acov over all lags, and numpy's Cholesky. Compiled and plain versions agree."""
    from scipy.linalg import toeplitz

    n = 300
    x = np.random.default_rng(SEED).standard_normal(n) * 0.1
    k, c = 30.0, 1.7
    g = observed_acov(k, c, DT, block, n)
    lam = np.roots([1.0, c, k])
    ar = np.real(np.poly(np.exp(lam * DT)))
    cov_x = toeplitz(g)
    a = np.zeros((n - 2, n))
    for j in range(3):
        a[np.arange(n - 2), np.arange(n - 2) + 2 - j] = ar[j]
    cov_y = a @ cov_x @ a.T
    y = a @ x
    chol = np.linalg.cholesky(cov_y)
    z = np.linalg.solve(chol, y)
    s2 = z @ z / (n - 2)
    want = (n - 2) * math.log(s2) + 2 * np.sum(np.log(np.diag(chol)))
    got, got_s2 = _profile(x, k, c, DT, block)
    assert got == pytest.approx(want, rel=1e-9, abs=1e-6) and got_s2 == pytest.approx(s2, rel=1e-9)
    assert _profile_kernel()(x, k, c, DT, block) == pytest.approx((got, got_s2), rel=1e-12)


@pytest.mark.parametrize(("sampling", "block"), [("direct", 1), ("block", 16)])
def test_linear_mle_recovers_the_damped_oscillator(sampling, block):
    smp = sample_truth(TRUTHS["damped"], 4000, 4, np.random.default_rng(SEED))
    data = smp.direct if block == 1 else smp.block
    for x in data:
        k, c, s2, ok, _ = linear_mle(x, DT, block, (30.0, 0.3))
        assert ok
        assert math.sqrt(k) / (2 * math.pi) == pytest.approx(1.0, rel=0.02)
        assert c == pytest.approx(C, rel=0.3)  # sd about 0.09 at 4000 samples
        assert s2 == pytest.approx(1.0, rel=0.1)


def test_linear_fits_use_the_exact_likelihood_nonlinear_ones_the_indirect_inference():
    smp = sample_truth(TRUTHS["damped"], 1500, 2, np.random.default_rng(SEED))
    vdp = sample_truth(TRUTHS["vdp-lienard"], 1500, 1, np.random.default_rng(SEED))
    fits = fit_oscillators({"d0": smp.block[0], "d1": smp.block[1], "vdp": vdp.block[0]}, DT, block_size=16,
                           random_state=SEED)
    for name in ("d0", "d1"):
        assert fits[name].method.startswith("exact Gaussian likelihood") and fits[name].converged
        assert fits[name].mismatch == 0.0
        names = fits[name].model.term_names()[0]
        assert set(np.array(names)[fits[name].model.force_coef != 0]) <= {"1", "x", "v"}
    assert fits["vdp"].method.startswith("indirect inference") and "lag 2" in fits["vdp"].method


def test_multiplicative_noise_level_is_its_stationary_mean():
    """For a linear F the spectrum sees G^2 only through E[G^2]: with G^2 = s (1 + x^2 / var)
    the fitted G^2's mean over the data is that mean, and k, c are still recovered."""
    rng = np.random.default_rng(SEED)
    model = OscillatorSDE(np.array([-K, -C]), ((1, 0), (0, 1)), np.array([1.0, 0.5 * 2 * K * C]), ((0, 0), (2, 0)))
    x = model.simulate(0.0, 0.0, 8000, DT, rng, substeps=16)[0][500:, 0]
    fit = fit_oscillators({"x": x}, DT, random_state=SEED)["x"]
    k, c = fit.model.linear_rates()
    assert math.sqrt(k) / (2 * math.pi) == pytest.approx(1.0, rel=0.02) and c == pytest.approx(C, rel=0.25)
    want = float(np.mean(model.diff2(x, 0 * x)))
    assert float(np.mean(fit.model.diff2(x, 0 * x))) == pytest.approx(want, rel=0.15)
