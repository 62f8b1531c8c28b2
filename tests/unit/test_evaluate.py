"""Metrics: RMSE definition, causal floor, distribution distances."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.evaluate import (
    amplitude_ratio,
    causal_floor,
    causal_floor_additive,
    kde_overlap,
    rmse,
    wasserstein_1,
)


def test_rmse_skips_the_start_state_and_averages_components():
    e = np.array([[100.0, 100.0], [1.0, 3.0], [1.0, 3.0]])
    r = rmse(e)
    assert r["total"] == pytest.approx(np.sqrt((1 + 9) / 2))
    np.testing.assert_allclose(r["per_component"], [1.0, 3.0])
    e3 = np.stack([e, 2 * e], axis=1)  # (time, paths, dim)
    r3 = rmse(e3)
    np.testing.assert_allclose(r3["total"], [np.sqrt(5), 2 * np.sqrt(5)])
    assert r3["per_component"].shape == (2, 2)


def test_causal_floor_expected_formula_is_the_long_run_mean_of_the_realized_floor():
    sigma, dt, k = np.array([1.0, 2.0]), 0.02, 0.5
    f = causal_floor_additive(sigma, dt, k)
    np.testing.assert_allclose(f, sigma * np.sqrt(dt) / np.sqrt(1 - k**2))
    noise = np.random.default_rng(0).standard_normal((200_000, 2)) * sigma * np.sqrt(dt)
    real = causal_floor(np.zeros(2), noise, k)
    np.testing.assert_allclose(real["per_component"], f, rtol=0.01)
    assert real["total"] == pytest.approx(np.sqrt(np.mean(f**2)), rel=0.01)


@pytest.mark.parametrize("k", [0.0, 0.5, -0.3, 0.9])
def test_causal_floor_is_the_ideal_recursion_exactly(k):
    """e_(i+1) = k e_i + eta_i from e_0: the floor equals its RMSE to rounding, for any k and
    a short window with a large initial error (where the stationary formula is off)."""
    rng = np.random.default_rng(1)
    n, paths = 50, 3
    eta = rng.standard_normal((n, paths, 2)) * 0.1
    e0 = rng.standard_normal((paths, 2))
    e = np.zeros((n + 1, paths, 2))
    e[0] = e0
    for i in range(n):
        e[i + 1] = k * e[i] + eta[i]
    fl = causal_floor(e0, eta, k)
    np.testing.assert_allclose(fl["total"], rmse(e)["total"], rtol=1e-13)
    np.testing.assert_allclose(fl["per_component"], rmse(e)["per_component"], rtol=1e-13)
    # the matrix form K = k I gives the same
    np.testing.assert_allclose(causal_floor(e0, eta, k * np.eye(2))["total"], fl["total"], rtol=1e-13)
    if k != 0:  # the stationary formula is not the floor of a finite window from e_0
        stationary = np.sqrt(np.mean(np.mean(eta**2, axis=0) / (1 - k**2), axis=-1))
        assert np.max(np.abs(stationary / fl["total"] - 1)) > 0.01


def test_causal_floor_checks_shapes():
    with pytest.raises(InputError, match="e0 must have shape"):
        causal_floor(np.zeros(3), np.zeros((10, 2)), 0.5)


def test_distribution_metrics():
    rng = np.random.default_rng(2)
    a = rng.normal(0, 1, 4000)
    assert wasserstein_1(a, a + 0.5) == pytest.approx(0.5, abs=1e-9)
    ov, bw = kde_overlap(a, rng.normal(0, 1, 4000))
    assert ov > 0.9 and bw > 0
    ov2, _ = kde_overlap(a, a + 20)
    assert ov2 < 0.01
    assert np.isnan(wasserstein_1(np.array([np.nan]), a))
    np.testing.assert_allclose(amplitude_ratio(3 * a[:, None], a[:, None]), [3.0])


@pytest.mark.parametrize("n, shift, scale", [(60, 0.0, 1.0), (800, 0.5, 0.5), (3000, 2.0, 2.0)])
def test_kde_overlap_matches_the_direct_kernel_sum(n, shift, scale):
    """The binned KDE behind kde_overlap agrees with the exact Gaussian kernel sums on the same
    grid and pooled Scott bandwidth (binning error, not rounding: within 2e-3)."""
    rng = np.random.default_rng(n)
    a, b = rng.normal(0, 1, n), shift + scale * rng.standard_t(5, n)
    ov, bw = kde_overlap(a, b)
    pooled = np.concatenate([a, b])
    assert bw == pytest.approx(np.std(pooled, ddof=1) * pooled.size ** -0.2, rel=1e-12)
    grid = np.linspace(pooled.min() - 4 * bw, pooled.max() + 4 * bw, 512)

    def dens(s):
        z = (grid[:, None] - s[None, :]) / bw
        return np.exp(-0.5 * z**2).sum(axis=1) / (s.size * bw * np.sqrt(2 * np.pi))

    assert ov == pytest.approx(np.trapezoid(np.minimum(dens(a), dens(b)), grid), abs=2e-3)
    c = np.full(10, 0.3)
    assert kde_overlap(c, c)[0] == 1.0
