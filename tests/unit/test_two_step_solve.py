"""The two-step law's equation as a cubic in u and its root on the monotone branch (eegctl.control.two_step).

Checked against a brute-force solve that never uses the cubic's coefficients: the law's residual
evaluated directly through the S-NGRC's feature map on a dense grid of u, the monotone branch
through 0 read off the grid, and either the sign change on it (refined by bisection on the direct
residual) or, for a target out of reach, the branch's end.
"""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.control.oscillator import SampledPlant, TwoStepInverse
from eegctl.control.oscillator_phases import train_oscillator_ngrc
from eegctl.control.two_step import branch_root
from eegctl.errors import ModelError
from eegctl.model.features import StateFeatureMap
from eegctl.simulate import OscillatorSDE

FM = StateFeatureMap(2)


def _direct(law: TwoStepInverse, X, Xp, xd1, xd2, k, u):
    """R(u) for one lane at many u, straight from the features (no cubic coefficients)."""
    base = law.W_X @ FM(X, Xp) + law.c
    X1 = base[None, :] + np.multiply.outer(u, law.w_u)
    return FM(X1, np.broadcast_to(X, X1.shape)) @ law.W_X[0] + law.c[0] - xd2 - k * (X1[:, 0] - xd1)


def _brute(law, X, Xp, xd1, xd2, k, span, n=100_001):
    """(u, reachable, grid spacing) of one lane by the dense grid on [-span, span] (module docstring); the grid grows
    tenfold while the branch runs to its edge without meeting the target."""
    u = np.linspace(-span, span, n)
    r = _direct(law, X, Xp, xd1, xd2, k, u)
    i0 = n // 2  # u = 0
    slope = np.sign(np.diff(r))
    s0 = slope[i0]
    lo = i0
    while lo > 0 and slope[lo - 1] == s0:
        lo -= 1
    hi = i0
    while hi < n - 2 and slope[hi + 1] == s0:
        hi += 1
    seg_u, seg_r = u[lo : hi + 2], r[lo : hi + 2]
    cross = np.flatnonzero(np.sign(seg_r[:-1]) != np.sign(seg_r[1:]))
    if cross.size == 0:  # out of reach: the end with the smallest |R|
        end = int(np.argmin(np.abs(seg_r)))
        if lo + end in (0, n - 1):
            return _brute(law, X, Xp, xd1, xd2, k, 10 * span, n)
        return seg_u[end], False, u[1] - u[0]
    a, b = seg_u[cross[0]], seg_u[cross[0] + 1]
    fa = _direct(law, X, Xp, xd1, xd2, k, np.array([a]))[0]
    for _ in range(80):
        m = 0.5 * (a + b)
        fm = _direct(law, X, Xp, xd1, xd2, k, np.array([m]))[0]
        if np.sign(fm) == np.sign(fa):
            a, fa = m, fm
        else:
            b = m
    return 0.5 * (a + b), True, u[1] - u[0]


def _random_law(rng) -> TwoStepInverse:
    """An S-NGRC with random weights: cubics of every shape (branches bounded on one, two or no sides)."""
    W = rng.normal(0.0, 1.0, (2, FM.n_features)) * np.r_[np.ones(4), np.full(10, 0.5), np.full(20, 0.2)]
    return TwoStepInverse(W_X=W, w_u=np.array([rng.normal(0, 0.01), 1.0]), w_n=np.array([0.0, 1.0]),
                          c=rng.normal(0, 0.1, 2), gain=0.0, noise_mode="causal")


@pytest.fixture(scope="module")
def osc_law():
    """The S-NGRC of an oscillator with a cubic restoring force and a v^3 damping (as identified models have)
    at 16 Hz: its two-step reach is bounded."""
    sde = OscillatorSDE(force_coef=np.array([-(2 * np.pi * 2.0) ** 2, -1.0, -20.0, -0.5]),
                        force_terms=((1, 0), (0, 1), (3, 0), (0, 3)), diff2_coef=np.array([1.0]),
                        diff2_terms=((0, 0),))
    tr = train_oscillator_ngrc(SampledPlant(sde, 1 / 16), 0.1, 0.0, train_steps=3000, validate_steps=200,
                               law="uniform", amplitude=20.0, rng_u=np.random.default_rng(1),
                               rng_w=np.random.default_rng(2), bound=100.0)
    return TwoStepInverse.from_model(tr.model, gain=0.0)


def _check_lanes(law, X, Xp, xd1, xd2, k, span):
    u = law.solve_lanes(X, Xp, xd1, xd2, k)
    a = law.cubic.coefficients(X, Xp, xd1, xd2, k)
    _, reach = branch_root(a)
    n_out = 0
    for i in range(len(u)):
        ref, ok, grid = _brute(law, X[i], Xp[i], xd1[i], xd2[i], k[i], span)
        assert ok == reach[i], i
        r = _direct(law, X[i], Xp[i], xd1[i], xd2[i], k[i], np.array([u[i]]))[0]
        if ok:  # the root on the branch, to rounding (not a root elsewhere)
            assert u[i] == pytest.approx(ref, rel=1e-9, abs=1e-9)
            scale = np.max(np.abs(_direct(law, X[i], Xp[i], xd1[i], xd2[i], k[i], np.array([0.0, u[i]]))))
            assert abs(r) <= 1e-12 * max(scale, 1.0)
        else:  # the branch's end: within the grid's spacing, where the slope vanishes
            n_out += 1
            assert abs(u[i] - ref) <= grid
            h = 1e-6 * (1 + abs(u[i]))
            rr = _direct(law, X[i], Xp[i], xd1[i], xd2[i], k[i], np.array([u[i] - h, u[i] + h]))
            r0 = _direct(law, X[i], Xp[i], xd1[i], xd2[i], k[i], np.array([0.0, h]))
            assert abs(rr[1] - rr[0]) / (2 * h) <= 1e-5 * abs(r0[1] - r0[0]) / h
    return n_out


def test_cubic_coefficients_are_the_direct_residual(osc_law):
    rng = np.random.default_rng(3)
    for law in (osc_law, _random_law(rng)):
        X, Xp = rng.normal(0, [0.3, 3.0], (50, 2)), rng.normal(0, [0.3, 3.0], (50, 2))
        xd1, xd2, k = rng.normal(0, 0.2, 50), rng.normal(0, 0.2, 50), rng.uniform(-0.9, 0.9, 50)
        a = law.cubic.coefficients(X, Xp, xd1, xd2, k)
        for i in range(50):
            u = np.array([-7.0, -1.0, 0.0, 0.5, 3.0])
            poly = a[0, i] + u * (a[1, i] + u * (a[2, i] + u * a[3, i]))
            np.testing.assert_allclose(poly, _direct(law, X[i], Xp[i], xd1[i], xd2[i], k[i], u), rtol=1e-10,
                                       atol=1e-10)


def test_solver_is_the_dense_grid_solve_on_the_oscillator_model(osc_law):
    """Random states and targets, far ones included (out of the model's two-step reach)."""
    rng = np.random.default_rng(0)
    n = 30
    X, Xp = rng.normal(0, [0.3, 3.0], (n, 2)), rng.normal(0, [0.3, 3.0], (n, 2))
    xd1 = rng.normal(0, 0.2, n)
    xd2 = np.where(np.arange(n) % 2 == 0, rng.normal(0, 0.2, n), rng.choice([-1, 1], n) * rng.uniform(0.5, 5, n))
    k = rng.uniform(-0.9, 0.9, n)
    n_out = _check_lanes(osc_law, X, Xp, xd1, xd2, k, span=400.0)
    assert 5 <= n_out <= n - 5  # both kinds of lane were checked


def test_solver_is_the_dense_grid_solve_on_random_cubics():
    rng = np.random.default_rng(1)
    n_out = 0
    for _ in range(5):
        law = _random_law(rng)
        n = 10
        X, Xp = rng.normal(0, 0.5, (n, 2)), rng.normal(0, 0.5, (n, 2))
        xd1, xd2, k = rng.normal(0, 0.5, n), rng.normal(0, 3.0, n), rng.uniform(-0.9, 0.9, n)
        n_out += _check_lanes(law, X, Xp, xd1, xd2, k, span=60.0)
    assert n_out >= 5


def test_two_step_solve_stays_on_the_monotone_branch():
    """x_(j+2) = 0.1 u - 0.01 u^3 (from X = 0): a target beyond the reach 0.1217 gets the branch's end
    u = sqrt(10 / 3) exactly, not the root u = -4.58 where more negative input would push x up."""
    W = np.zeros((2, FM.n_features))
    W[0, 0], W[0, 1], W[0, 24], W[1, 1] = 1.0, 0.1, -0.01, 1.0  # x + 0.1 v - 0.01 v^3; v
    law = TwoStepInverse(W_X=W, w_u=np.array([0.0, 1.0]), w_n=np.array([0.0, 1.0]), c=np.zeros(2), gain=0.0,
                         noise_mode="causal")
    X = np.zeros((4, 2))
    u = law.solve_lanes(X, X, np.zeros(4), np.array([0.5, 0.1, -0.05, -0.5]), np.zeros(4))
    assert u[0] == pytest.approx(np.sqrt(10 / 3), rel=1e-14)
    assert u[3] == pytest.approx(-np.sqrt(10 / 3), rel=1e-14)
    for i, xd in ((1, 0.1), (2, -0.05)):  # reachable targets: the root itself
        assert 0.1 * u[i] - 0.01 * u[i] ** 3 == pytest.approx(xd, abs=1e-15)


def test_a_root_past_the_branch_is_not_taken():
    """x_(j+2) = u - 0.3 u^2 + 0.025 u^3: R' > 0 on (-inf, 2.367) and (5.633, inf), so a target of 1.2 lies
    above the branch's maximum R(2.367) = 1.018 and is met only past the next minimum, at u = 7.54, where
    the input has turned around twice. The law stops at the branch's end (a Newton step kept to the sign
    of R'(0) can land on the outer root)."""
    W = np.zeros((2, FM.n_features))
    W[0, 1], W[0, 8], W[0, 24], W[1, 1] = 1.0, -0.3, 0.025, 1.0  # v - 0.3 v^2 + 0.025 v^3
    law = TwoStepInverse(W_X=W, w_u=np.array([0.0, 1.0]), w_n=np.array([0.0, 1.0]), c=np.zeros(2), gain=0.0,
                         noise_mode="causal")
    X = np.zeros((2, 2))
    u = law.solve_lanes(X, X, np.zeros(2), np.array([1.2, 0.5]), np.zeros(2))
    assert u[0] == pytest.approx((0.6 - np.sqrt(0.06)) / 0.15, rel=1e-12)
    assert u[1] - 0.3 * u[1] ** 2 + 0.025 * u[1] ** 3 == pytest.approx(0.5, abs=1e-15) and 0 < u[1] < u[0]


def test_dead_lanes_and_unusable_gain():
    law = TwoStepInverse(W_X=np.zeros((2, FM.n_features)), w_u=np.array([0.0, 1.0]), w_n=np.array([0.0, 1.0]),
                         c=np.zeros(2), gain=0.0, noise_mode="causal")
    X = np.array([[np.nan, 0.0]])
    assert law.solve_lanes(X, X, 0.0, 0.1).tolist() == [0.0]  # a diverged lane: no input
    with pytest.raises(ModelError, match="input gain"):  # x_(j+2) does not depend on u
        law.solve_lanes(np.zeros((1, 2)), np.zeros((1, 2)), 0.0, 0.1)
