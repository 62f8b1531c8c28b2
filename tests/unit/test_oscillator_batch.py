"""Vectorized oscillator simulation: the integrator against a plain reference loop, and batched
runs (several channels at once) against each channel run alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eegctl.evaluate.model_checks import run_checks_many
from eegctl.identify.oscillator import simulate_observed
from eegctl.identify.oscillator_model import (
    OscillatorCheckable,
    one_step_gaussian,
    one_step_gaussians,
    simulate_observed_many,
)
from eegctl.simulate.oscillator import OscillatorSDE, monomials_2d, simulate_many

SEED = 20261215
TERMS = monomials_2d(3)
DIFF2 = ((0, 0), (1, 0), (2, 0))


def cubic(k: float, c: float, extra: float, sigma2: float) -> OscillatorSDE:
    """A stable oscillator with every cubic monomial of F non-zero (so every row of the
    integrator's monomial matrix, x and v powers and mixed, is used) and G^2 in 1, x, x^2."""
    f = np.array([0.01, -k, -c, 0.05, -0.02 * extra, 0.01 * extra, -extra, -0.3 * extra, -0.02, -0.01])
    return OscillatorSDE(f, TERMS, np.array([sigma2, 0.1 * sigma2, 0.05 * sigma2]), DIFF2)


def reference(model: OscillatorSDE, x0: float, v0: float, n: int, dt: float, m: int, seed: int,
              n_paths: int, u: np.ndarray, mean_x: bool) -> tuple[np.ndarray, np.ndarray]:
    """The semi-implicit Euler-Maruyama scheme of the module docstring written out plainly:
    noise per step first, then each step's m standard normals, bridged to the step's increment."""
    gen = np.random.default_rng(seed)
    noise = gen.standard_normal((n, n_paths))
    h = dt / m
    x, v = np.full(n_paths, x0), np.full(n_paths, v0)
    xs, vs = [x.copy()], [v.copy()]
    for i in range(n):
        z = gen.standard_normal((m, n_paths)) * math.sqrt(h)
        dw = z - z.mean(axis=0) + noise[i] * math.sqrt(dt) / m
        acc = np.zeros(n_paths)
        for j in range(m):
            g = np.sqrt(np.maximum(model.diff2(x, v), 0.0))
            v = v + (model.force(x, v) + model.input_gain * u[i]) * h + g * dw[j]
            x = x + v * h
            acc += x
        xs.append(acc / m if mean_x else x.copy())
        vs.append(v.copy())
    return np.array(xs), np.array(vs)


@pytest.mark.parametrize(("m", "mean_x"), [(1, False), (3, False), (8, True)])
def test_integrator_equals_the_plain_scheme_with_the_same_draws(m, mean_x):
    model = cubic(30.0, 1.5, 0.5, 0.8)
    u = np.linspace(-0.5, 0.5, 150)  # also more steps than one chunk of bridge draws (64)
    x, v = model.simulate(0.2, -0.1, 150, 1 / 16, SEED, n_paths=5, substeps=m, u=u, mean_x=mean_x)
    xr, vr = reference(model, 0.2, -0.1, 150, 1 / 16, m, SEED, 5, u, mean_x)
    np.testing.assert_allclose(x, xr, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(v, vr, rtol=1e-9, atol=1e-11)


def models_and_starts() -> tuple[list[OscillatorSDE], list[float], list[float]]:
    # distinct rhythms (about 0.9, 1.6 and 3.2 Hz), noise levels and starts: mixing up the
    # channels' coefficients, draws or starts would change the paths; the third is stiff
    # enough to need more substeps than the others (a group of its own)
    models = [cubic(30.0, 1.0, 0.3, 0.5), cubic(100.0, 2.0, 1.0, 2.0), cubic(400.0, 4.0, 0.0, 5.0)]
    return models, [0.3, -0.2, 0.05], [0.0, 1.0, -2.0]


def test_simulate_many_equals_each_model_alone():
    models, x0, v0 = models_and_starts()
    subs = [md.default_substeps(1 / 16) for md in models]
    assert len(set(subs)) > 1  # the batch has more than one substep group
    rngs = [np.random.default_rng(SEED + k) for k in range(3)]
    batch = simulate_many(models, x0, v0, 200, 1 / 16, rngs, n_paths=4, substeps=subs, mean_x=True)
    for k, md in enumerate(models):
        alone = md.simulate(x0[k], v0[k], 200, 1 / 16, SEED + k, n_paths=4, substeps=subs[k], mean_x=True)
        for got, want in zip(batch[k], alone, strict=True):
            assert got.shape == (201, 4)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
    # the channels differ: a batch that gave every channel the first one's paths would fail above
    assert not np.allclose(batch[0][0], batch[1][0])


def test_observed_batch_and_predictors_equal_single_channel_runs():
    models, x0, v0 = models_and_starts()
    dt, block = 1 / 16, 16
    batch = simulate_observed_many(models, x0, v0, 300, dt, [np.random.default_rng(SEED + k) for k in range(3)],
                                   block_size=block, n_paths=3)
    for k, md in enumerate(models):
        alone = simulate_observed(md, x0[k], v0[k], 300, dt, np.random.default_rng(SEED + k), block_size=block,
                                  n_paths=3)
        np.testing.assert_allclose(batch[k], alone, rtol=1e-12, atol=1e-14)
    preds = one_step_gaussians(models, dt, block, [np.random.default_rng(SEED + k) for k in range(3)],
                               x0=np.array(x0))
    for k, md in enumerate(models):
        coef, var = one_step_gaussian(md, dt, block, np.random.default_rng(SEED + k), x0=x0[k])
        np.testing.assert_allclose(preds[k][0], coef, rtol=1e-9, atol=1e-12)
        assert preds[k][1] == pytest.approx(var, rel=1e-9)


def test_checks_of_a_batch_equal_each_channel_checked_alone():
    models, _, _ = models_and_starts()
    dt, block = 1 / 16, 16
    series = [simulate_observed(md, 0.0, 0.0, 600, dt, np.random.default_rng(SEED + 10 + k), block_size=block)[0]
              for k, md in enumerate(models)]
    checkables = [OscillatorCheckable(md, block_size=block, seed=SEED) for md in models]
    cached = OscillatorCheckable.with_predictors(checkables, [float(x[0]) for x in series], dt)
    for plain, fast, x in zip(checkables, cached, series, strict=True):
        assert fast.predictor is not None
        np.testing.assert_allclose(fast.one_step_loglik(x, dt), plain.one_step_loglik(x, dt), rtol=1e-9)
        assert plain.one_step_loglik(x[1:], dt).shape == (x.size - 2,)  # another start: computed anew
    rngs = [np.random.default_rng(SEED + 20 + k) for k in range(3)]
    batch = run_checks_many(cached, series, dt, rngs, block_size=block)
    for k in range(3):
        (alone,) = run_checks_many([checkables[k]], [series[k]], dt, [np.random.default_rng(SEED + 20 + k)],
                                   block_size=block)
        assert batch[k].spectrum.model_median == pytest.approx(alone.spectrum.model_median, rel=1e-9)
        assert batch[k].predictive.model == pytest.approx(alone.predictive.model, rel=1e-9)
        assert batch[k].markov.model_mean == pytest.approx(alone.markov.model_mean, rel=1e-9, abs=1e-12)


def test_per_substep_noise_and_divergence_equal_the_plain_scheme():
    """Fine draws given per substep (the indirect inference's common random numbers): the plain
    scheme with exactly those increments; a path that leaves the bound is NaN from the output
    step at whose end it is outside, and the others are unaffected."""
    stable, m, n, dt = cubic(30.0, 1.5, 0.5, 0.8), 4, 120, 1 / 16
    unstable = OscillatorSDE(np.array([-30.0, 3.0]), ((1, 0), (0, 1)), np.array([0.5]), ((0, 0),))
    rng = np.random.default_rng(SEED)
    fine = rng.standard_normal((n, m, 2))
    h = dt / m
    for k, md in enumerate((stable, unstable)):
        x, v = md.simulate(0.2, 0.0, n, dt, None, n_paths=2, substeps=m, noise=fine, bound=50.0)
        xr, vr = 0.2 * np.ones(2), np.zeros(2)
        dead = np.zeros(2, dtype=bool)
        for i in range(n):
            for j in range(m):
                g = np.sqrt(np.maximum(md.diff2(xr, vr), 0.0))
                vr = vr + md.force(xr, vr) * h + g * np.sqrt(h) * fine[i, j]
                xr = xr + vr * h
            dead |= ~((np.abs(xr) <= 50.0) & (np.abs(vr * h) <= 50.0 * h))
            if dead.any():
                assert np.all(np.isnan(x[i + 1, dead])) and np.all(np.isnan(v[i + 1, dead]))
            np.testing.assert_allclose(x[i + 1, ~dead], xr[~dead], rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(v[i + 1, ~dead], vr[~dead], rtol=1e-9, atol=1e-11)
        assert dead.all() == (k == 1)  # the negatively damped model leaves the bound, the stable one does not
