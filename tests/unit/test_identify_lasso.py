"""The sufficient-statistics Lasso CV agrees with scikit-learn's LassoCV."""

import warnings

import numpy as np
import pytest
from sklearn.linear_model import Lasso, LassoCV
from sklearn.model_selection import KFold

from eegctl.identify.lasso_cv import alpha_grid, lasso_cv, lasso_gram


@pytest.fixture(scope="module")
def problem():
    rng = np.random.default_rng(7)
    n = 4000
    x = rng.uniform(-0.5, 0.5, n)
    design = np.column_stack([x**k for k in range(4)])
    y = 0.02 - 5.0 * x + 0.4 * x**3 + rng.normal(0.0, 1.0, n)
    return design, y


def test_matches_sklearn_lassocv(problem):
    design, y = problem
    ours = lasso_cv(design, y, cv=5, n_alphas=100)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = LassoCV(fit_intercept=False, cv=KFold(5), tol=1e-12, max_iter=200_000).fit(design, y)
    np.testing.assert_allclose(ours.alphas, ref.alphas_, rtol=1e-12)
    assert ours.alpha == pytest.approx(ref.alpha_, rel=1e-9)
    np.testing.assert_allclose(ours.mse_path, ref.mse_path_, rtol=1e-6)
    np.testing.assert_allclose(ours.coef, ref.coef_, atol=1e-6)


@pytest.mark.parametrize("alpha", [1e-4, 1e-2, 0.3, 10.0])
def test_exact_solver_matches_sklearn_lasso(problem, alpha):
    design, y = problem
    n = design.shape[0]
    w = lasso_gram((design.T @ design / n)[None], (design.T @ y / n)[None], np.array([alpha]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = Lasso(alpha=alpha, fit_intercept=False, tol=1e-12, max_iter=200_000).fit(design, y)
    np.testing.assert_allclose(w[0, 0], ref.coef_, atol=1e-7)


def test_alpha_grid_top_gives_zero(problem):
    design, y = problem
    n = design.shape[0]
    grid = alpha_grid(design.T @ y, n)
    w = lasso_gram((design.T @ design / n)[None], (design.T @ y / n)[None], grid[:1] * 1.0001)
    assert np.all(w == 0)


def test_solve_lstsq_falls_back_to_least_squares():
    from eegctl.identify.lasso_cv import solve_lstsq

    g = np.array([[2.0, 1.0], [1.0, 3.0]])
    b = np.array([1.0, 2.0])
    np.testing.assert_allclose(solve_lstsq(g, b), np.linalg.solve(g, b))
    singular = np.array([[1.0, 1.0], [1.0, 1.0]])  # minimum-norm solution of w0 + w1 = 2
    np.testing.assert_allclose(solve_lstsq(singular, np.array([2.0, 2.0])), [1.0, 1.0])
    stack = np.stack([g, singular])
    rhs = np.stack([b, [2.0, 2.0]])[..., None]
    np.testing.assert_allclose(solve_lstsq(stack, rhs)[..., 0], [np.linalg.solve(g, b), [1.0, 1.0]])


def test_many_six_feature_problems_solved_in_chunks_equal_each_alone():
    """lasso_gram splits many 6-feature problems into chunks: the same solutions as one by one,
    each against sklearn's coordinate descent."""
    rng = np.random.default_rng(1306)
    k, p, n = 40, 6, 300  # more than one chunk of 32
    a = rng.standard_normal((k, n, p))
    y = a @ np.array([1.0, -0.5, 0.0, 0.2, 0.0, 0.0]) + rng.standard_normal((k, n))
    gram, b = np.einsum("kni,knj->kij", a, a) / n, np.einsum("kni,kn->ki", a, y) / n
    alphas = np.geomspace(1e-3, 0.5, 7)
    many = lasso_gram(gram, b, alphas)
    assert many.shape == (k, 7, p)
    for i in (0, 31, 32, 39):
        np.testing.assert_array_equal(many[i], lasso_gram(gram[i:i + 1], b[i:i + 1], alphas)[0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = Lasso(alpha=alphas[3], fit_intercept=False, tol=1e-12, max_iter=200_000).fit(a[35], y[35])
    np.testing.assert_allclose(many[35, 3], ref.coef_, atol=1e-6)
