"""NG-RC / S-NGRC model: feature map, exactness with the noise feature, ridge path."""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from eegctl.errors import ConfigError, InputError
from eegctl.model import (
    DEFAULT_ALPHAS,
    NGRC,
    design_matrix,
    feature_names,
    n_features,
    n_state_features,
    state_features,
)
from eegctl.simulate import PolynomialSDE, VanDerPol, euler_maruyama


def _vdp_data(system, n=1500, amp=5.0, seed=1, dt=0.02):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-amp, amp, (n, system.n_dim))
    p = euler_maruyama(system, rng.uniform(-1, 1, system.n_dim), dt, n, u=u, rng=rng)
    assert not p.diverged.any()
    return p.x[:, 0], u, p.noise[:, 0]


@pytest.mark.parametrize("n_dim", [1, 2, 3])
def test_feature_count_matches_combinatorial_formula(n_dim):
    m = 2 * n_dim
    expected_state = m + comb(m + 1, 2) + comb(m + 2, 3)
    assert n_state_features(n_dim) == expected_state
    x = np.random.default_rng(0).normal(size=(7, n_dim))
    assert state_features(x[1:], x[:-1]).shape == (6, expected_state)
    assert n_features(n_dim) == expected_state + 2 * n_dim
    assert n_features(n_dim, noise_feature=False, constant=True) == expected_state + n_dim + 1
    names = feature_names(n_dim, constant=True)
    assert len(names) == len(set(names)) == n_features(n_dim, constant=True)


def test_n2_counts_are_the_papers():
    assert n_state_features(2) == 4 + 10 + 20 == 34
    assert n_features(2) == 38 and n_features(2, noise_feature=False) == 36


def test_monomials_are_unique_products():
    x_cur, x_prev = np.array([[2.0, 3.0]]), np.array([[5.0, 7.0]])
    f = state_features(x_cur, x_prev)[0]
    lin = [2, 3, 5, 7]
    prods2 = sorted(a * b for i, a in enumerate(lin) for b in lin[i:])
    assert sorted(f[4:14]) == prods2
    assert f[14:].max() == 7**3 and f[14:].min() == 2**3


@pytest.mark.parametrize("multiplicative", [False, True])
def test_sngrc_is_exact_and_ngrc_is_not(multiplicative):
    system = VanDerPol(0.5, 0.5, 1.0, multiplicative)
    X, u, noise = _vdp_data(system)
    s = NGRC().fit(X[:1000], u[:1000], noise[:1000])
    err = s.one_step_errors(X[998:], u[998:], noise[998:])
    assert err.shape == (X.shape[0] - 1000, 2)
    assert np.sqrt(np.mean(err**2)) < 1e-9
    np.testing.assert_allclose(s.W_u_, 0.02 * np.eye(2), atol=1e-8)
    np.testing.assert_allclose(s.W_n_, np.eye(2), atol=1e-7)
    assert s.alpha_ == s.alphas_[0]  # exact model: the ridge goes to the bottom of the grid
    assert s.alphas_.size == DEFAULT_ALPHAS.size + s.n_alphas_continued_
    n = NGRC(noise_feature=False).fit(X[:1000], u[:1000], noise[:1000])
    en = n.one_step_errors(X[998:], u[998:])
    assert np.sqrt(np.mean(en**2)) > 1e3 * np.sqrt(np.mean(err**2))
    assert n.W_n_ is None and n.n_features_ == 36


def test_svd_path_matches_direct_ridge_solution():
    system = VanDerPol(0.5, 0.5, 1.0)
    X, u, noise = _vdp_data(system, n=600)
    alpha = 3.0
    m = NGRC(noise_feature=False, alphas=[alpha], val_fraction=0.25).fit(X, u)
    A = design_matrix(X, u, None)
    Y = X[2:] - X[1:-1]
    n_tr = A.shape[0] - int(round(0.25 * A.shape[0]))
    scale = np.sqrt(np.mean(A[:n_tr] ** 2, axis=0))
    As = A[:n_tr] / scale
    w = np.linalg.solve(As.T @ As + alpha * np.eye(As.shape[1]), As.T @ Y[:n_tr])
    coef = (w / scale[:, None]).T
    coef[:, :2] += np.eye(2)
    np.testing.assert_allclose(m.coef_, coef, rtol=1e-6, atol=1e-10)
    assert m.n_alphas_continued_ == 0 and m.alphas_.tolist() == [alpha]  # one value: a fixed penalty
    # validation RMSE of the selected alpha is that of the direct solution on the tail
    pred = A[n_tr:] @ coef.T
    np.testing.assert_allclose(m.val_rmse_, np.sqrt(np.mean((pred - X[2:][n_tr:]) ** 2)), rtol=1e-8)


def test_default_grid_and_selection_path():
    system = VanDerPol(1.0, 1.0, 1.0)
    X, u, noise = _vdp_data(system, n=800)
    m = NGRC(noise_feature=False).fit(X, u)
    assert m.alphas_.size >= 100 and m.alphas_.min() <= 1e-12 and m.alphas_.max() >= 1e2
    assert m.val_rmse_path_.shape == m.alphas_.shape
    assert m.val_rmse_ == pytest.approx(np.min(m.val_rmse_path_))
    assert m.alpha_ > m.alphas_.min() and m.n_alphas_continued_ == 0  # an interior optimum: grid as given
    np.testing.assert_array_equal(m.alphas_, DEFAULT_ALPHAS)


def test_best_grid_bottom_is_continued_while_the_validation_error_falls():
    """At a small step the lag features (X_i, X_(i-1)) are nearly collinear: a fixed grid bottom shrinks the
    exact model; continuing the grid downward (in its own step, while validation improves) removes that."""
    dt = 1.0 / 256
    X, u, noise = _vdp_data(VanDerPol(0.1, 0.1, 1.0), n=1000, dt=dt)
    m = NGRC().fit(X[:800], u[:800], noise[:800])
    n = m.n_alphas_continued_
    assert n > 0 and m.alphas_.size == DEFAULT_ALPHAS.size + n and m.alpha_ == m.alphas_[0]
    np.testing.assert_allclose(m.alphas_[n:], DEFAULT_ALPHAS)
    step = DEFAULT_ALPHAS[1] / DEFAULT_ALPHAS[0]
    np.testing.assert_allclose(m.alphas_[1 : n + 1] / m.alphas_[:n], step)
    assert np.all(np.diff(m.val_rmse_path_[: n + 1]) >= 0)  # falling all the way down
    # the fixed bottom 1e-12 leaves a shrinkage error orders of magnitude above the continued fit's
    fixed = NGRC(alphas=[DEFAULT_ALPHAS[0]]).fit(X[:800], u[:800], noise[:800])
    err = m.one_step_errors(X[798:], u[798:], noise[798:])
    err_fixed = fixed.one_step_errors(X[798:], u[798:], noise[798:])
    assert np.sqrt(np.mean(err**2)) < 1e-3 * np.sqrt(np.mean(err_fixed**2))


def _val_se(m, X, u, noise=None, val_fraction=0.2):
    """Validation RMSE of a fitted model and its standard error (delta method), recomputed from its tail."""
    e2 = (m.one_step_errors(X, u, noise) ** 2)
    n_val = int(round(val_fraction * e2.shape[0]))
    e2 = e2[-n_val:].ravel()
    r = np.sqrt(e2.mean())
    return r, e2.std(ddof=1) / (2 * r * np.sqrt(e2.size))


def test_continuation_goes_on_by_decades_while_validation_improves_beyond_its_standard_error():
    """NG-RC on noisy data has an interior optimum (near 0.16 here, where the validation RMSE is flat); from a
    grid far above it, each decade of the continuation lowered the validation RMSE by more than its standard
    error, and the next decade would not."""
    X, u, _ = _vdp_data(VanDerPol(0.3, 0.3, 1.0), n=800, seed=2)
    wide = NGRC(noise_feature=False).fit(X, u)
    high = NGRC(noise_feature=False, alphas=np.logspace(3, 6, 31)).fit(X, u)
    n = high.n_alphas_continued_
    assert n > 0 and n % 10 == 0 and wide.alpha_ < high.alpha_ < 1e3
    np.testing.assert_allclose(high.alphas_[1 : n + 1] / high.alphas_[:n], 10**0.1)  # the grid's own step
    assert high.alpha_ == high.alphas_[0] and high.val_rmse_ < 1.1 * wide.val_rmse_

    def r_se(alpha):  # a one-value grid is a fixed penalty, never continued
        m = NGRC(noise_feature=False, alphas=[alpha]).fit(X, u)
        assert m.n_alphas_continued_ == 0
        return _val_se(m, X, u)

    for d in range(n // 10):  # decade alphas_[n - 10 d] -> alphas_[n - 10 (d + 1)] was significant
        r, se = r_se(high.alphas_[n - 10 * d])
        r_next, _ = r_se(high.alphas_[n - 10 * (d + 1)])
        assert r == pytest.approx(high.val_rmse_path_[n - 10 * d], rel=1e-9) and r_next < r - se
    r, se = r_se(high.alphas_[0])
    assert r_se(high.alphas_[0] / 10)[0] >= r - se  # where it stopped


def test_predict_step_agrees_with_predict():
    system = VanDerPol(0.3, 0.3, 1.0)
    X, u, noise = _vdp_data(system, n=400)
    m = NGRC(constant=True).fit(X, u, noise)
    p1 = m.predict(X, u, noise)
    n = X.shape[0]
    p2 = m.predict_step(X[1:-1], X[:-2], u[1 : n - 1], noise[1 : n - 1])
    np.testing.assert_allclose(p1, p2, rtol=1e-12, atol=1e-12)


def test_one_dimensional_polynomial_sde():
    system = PolynomialSDE((0.0, -2.0, 0.0, -1.0), (0.01, 0.0, 0.05))
    rng = np.random.default_rng(3)
    u = rng.uniform(-1, 1, (1200, 1))
    p = euler_maruyama(system, [0.1], 0.0625, 1200, u=u, rng=rng)
    m = NGRC().fit(p.x[:, 0], u, p.noise[:, 0])
    assert m.n_features_ == n_features(1) == 2 + 3 + 4 + 1 + 1
    assert m.W_u_[0, 0] == pytest.approx(0.0625, rel=1e-6)


def test_estimator_contract_and_errors():
    m = NGRC(noise_feature=True, alphas=[1e-3, 1e-2])
    assert clone(m).get_params()["alphas"] == [1e-3, 1e-2]
    with pytest.raises(NotFittedError):
        m.predict(np.zeros((10, 2)), np.zeros((10, 2)), np.zeros((10, 2)))
    X = np.random.default_rng(0).normal(size=(200, 2))
    with pytest.raises(InputError, match="noise is required"):
        NGRC().fit(X, X)
    with pytest.raises(ConfigError, match="val_fraction"):
        NGRC(noise_feature=False, val_fraction=1.5).fit(X, X)
    with pytest.raises(InputError, match="u must have shape"):
        NGRC(noise_feature=False).fit(X, X[:50])
    with pytest.raises(InputError, match="too few samples"):
        NGRC(noise_feature=False).fit(X[:30], X[:30])
    bad = X.copy()
    bad[5, 0] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        NGRC(noise_feature=False).fit(bad, X)
