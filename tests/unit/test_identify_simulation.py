"""The chunked local-linearization scheme gives the paths of checking every step."""

import numpy as np
import pytest

from eegctl.identify import simulation
from eegctl.identify.simulation import local_linear


def _models(seed: int, n: int = 48):
    rng = np.random.default_rng(seed)
    fc = rng.normal(size=(n, 4)) * [0.1, 3.0, 0.5, 0.5]  # some cubic drifts diverge
    fc[::4, 1:] = 0.0  # constant drift: J = 0 everywhere (series form of phi)
    fc[1::6, 1:] = [0.0, 0.0, -0.02]  # J ~ 0 near x = 0
    gc = np.abs(rng.normal(size=(n, 4))) * [1.0, 0.1, 0.3, 0.05]
    x0 = rng.normal(size=n)
    x0[2], x0[3] = np.nan, 1e9  # stopped at step 0
    xi = rng.standard_normal((301, n))
    bound = np.full(n, 40.0)
    bound[::5] = np.inf
    return fc, gc, x0, xi, bound


@pytest.mark.parametrize("seed", [11, 12])
def test_chunked_steps_equal_per_step_checks(monkeypatch, seed):
    fc, gc, x0, xi, bound = _models(seed)
    chunked = local_linear(fc, gc, x0, 0.0625, xi, bound)
    monkeypatch.setattr(simulation, "CHECK_EVERY", 1)
    per_step = local_linear(fc, gc, x0, 0.0625, xi, bound)
    assert np.array_equal(chunked.x, per_step.x, equal_nan=True)
    assert np.array_equal(chunked.diverged_at, per_step.diverged_at)
    stopped = chunked.diverged_at >= 0
    assert 3 <= stopped.sum() < stopped.size  # the case covers divergence mid-chunk
    for p in np.flatnonzero(stopped):  # NaN from the step it left its bound (x0 is kept)
        k = chunked.diverged_at[p]
        assert np.all(np.isnan(chunked.x[max(k, 1) :, p, 0]))
        assert np.all(np.isfinite(chunked.x[:k, p, 0]))
    alive = ~stopped
    assert np.all(np.isfinite(chunked.x[:, alive, 0]))


def test_ou_step_is_exact():
    """For OU (f = -theta x, g^2 constant) one step has the exact conditional mean and variance."""
    theta, g2, dt = 5.0, 2.0, 0.0625
    n = 4
    fc = np.tile([0.0, -theta], (n, 1))
    gc = np.tile([g2, 0.0], (n, 1))
    x0 = np.array([1.0, -0.5, 0.0, 2.0])
    xi = np.ones((1, n))
    paths = local_linear(fc, gc, x0, dt, xi, 1e3)
    sd = np.sqrt(g2 * (1 - np.exp(-2 * theta * dt)) / (2 * theta))
    np.testing.assert_allclose(paths.x[1, :, 0], x0 * np.exp(-theta * dt) + sd, rtol=1e-12)
