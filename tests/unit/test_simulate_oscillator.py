"""The second-order Langevin plant (eegctl.simulate.oscillator) against known truths."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.simulate.oscillator import OscillatorSDE, monomials_2d

SEED = 20261215


def damped(k: float, c: float, sigma: float) -> OscillatorSDE:
    return OscillatorSDE(
        force_coef=np.array([-k, -c]),
        force_terms=((1, 0), (0, 1)),
        diff2_coef=np.array([sigma**2]),
        diff2_terms=((0, 0),),
    )


def vdp_lienard(mu: float, omega: float, sigma: float) -> OscillatorSDE:
    # x'' = mu (1 - x^2) x' - omega^2 x + sigma xi
    return OscillatorSDE(
        force_coef=np.array([-(omega**2), mu, -mu]),
        force_terms=((1, 0), (0, 1), (2, 1)),
        diff2_coef=np.array([sigma**2]),
        diff2_terms=((0, 0),),
    )


def test_monomials_and_names():
    terms = monomials_2d(3)
    assert len(terms) == 10  # (d + 1)(d + 2) / 2
    model = OscillatorSDE(np.zeros(10), terms, np.ones(1), ((0, 0),))
    names = model.term_names()[0]
    assert names == ["1", "x", "v", "x^2", "x v", "v^2", "x^3", "x^2 v", "x v^2", "v^3"]


def test_damped_linear_stationary_variance_and_frequency():
    k, c, sigma, dt = (2 * np.pi * 1.0) ** 2, 1.0, 2.0, 1 / 16
    x, v = damped(k, c, sigma).simulate(0.0, 0.0, 16 * 1200, dt, SEED, n_paths=8)
    x, v = x[400:], v[400:]
    # stationary variances sigma^2/(2c) for v and sigma^2/(2ck) for x
    assert np.var(v) == pytest.approx(sigma**2 / (2 * c), rel=0.06)
    assert np.var(x) == pytest.approx(sigma**2 / (2 * c * k), rel=0.06)
    from scipy.signal import welch

    f, p = welch(x, fs=1 / dt, nperseg=1024, axis=0)
    peak = f[np.argmax(p.mean(axis=1))]
    assert peak == pytest.approx(np.sqrt(k - c**2 / 2) / (2 * np.pi), abs=0.03)


def test_vdp_lienard_limit_cycle_amplitude_two():
    x, _ = vdp_lienard(1.0, 1.0, 0.1).simulate(0.5, 0.0, 4000, 0.05, SEED, n_paths=4)
    tail = x[1000:]
    assert np.max(np.abs(tail)) == pytest.approx(2.0, rel=0.06)
    # amplitude from the rms of a near-sinusoid: A = sqrt(2) * rms
    assert np.sqrt(2 * np.mean(tail**2)) == pytest.approx(2.0, rel=0.1)


def test_known_noise_reproduces_path_and_input_enters_velocity():
    model = damped(4.0, 0.5, 0.3)
    noise = np.random.default_rng(SEED).standard_normal((200, 3))
    a = model.simulate(0.1, 0.0, 200, 0.1, 1, n_paths=3, noise=noise, substeps=1)
    b = model.simulate(0.1, 0.0, 200, 0.1, 2, n_paths=3, noise=noise, substeps=1)
    np.testing.assert_array_equal(a[0], b[0])
    # one semi-implicit step by hand, with an input of gain 2
    m2 = OscillatorSDE(model.force_coef, model.force_terms, model.diff2_coef, model.diff2_terms,
                       input_gain=2.0)
    u = np.full((1, 1), 0.7)
    x, v = m2.simulate(0.1, 0.2, 1, 0.1, 0, noise=np.array([[0.5]]), substeps=1, u=u)
    v1 = 0.2 + (-4.0 * 0.1 - 0.5 * 0.2 + 2.0 * 0.7) * 0.1 + 0.3 * np.sqrt(0.1) * 0.5
    assert v[1, 0] == pytest.approx(v1)
    assert x[1, 0] == pytest.approx(0.1 + v1 * 0.1)


def test_substep_increments_sum_to_the_known_noise():
    total = np.array([0.3, -1.2])
    inc = OscillatorSDE._step_increments(total, 8, 0.01, np.random.default_rng(0))
    np.testing.assert_allclose(inc.sum(axis=0), total)


def test_per_path_models_and_divergence_marked_nan():
    coef = np.array([[-1.0, -0.1], [-1.0, 5.0]])  # second path is unstable
    model = OscillatorSDE(coef, ((1, 0), (0, 1)), np.array([0.01]), ((0, 0),))
    x, _ = model.simulate(1.0, 0.0, 400, 0.1, SEED, bound=1e3)
    assert x.shape == (401, 2)
    assert np.all(np.isfinite(x[:, 0]))
    assert np.isnan(x[-1, 1])


def test_bad_shapes_rejected():
    with pytest.raises(ValueError, match="force_coef"):
        OscillatorSDE(np.zeros(3), ((1, 0),), np.ones(1), ((0, 0),))
    with pytest.raises(ValueError, match="noise"):
        damped(1, 1, 1).simulate(0, 0, 5, 0.1, 0, noise=np.zeros((4, 1)))
