"""KramersMoyal API, errors, corrections and the identify_series container."""

import json

import numpy as np
import pytest

from eegctl.errors import ConfigError, InputError
from eegctl.identify import (
    ChannelIdentification,
    KramersMoyal,
    format_polynomial,
    identify_series,
    negative_intervals,
    ou_variance_factor,
)
from eegctl.simulate import PolynomialSDE, euler_maruyama


@pytest.fixture(scope="module")
def series():
    p = euler_maruyama(PolynomialSDE((0.0, -5.89), (0.12,)), [0.0], 0.0625, 3000, rng=11, substeps=2)
    return p.x[:, 0, 0]


def test_fit_attributes_and_dict(series):
    m = KramersMoyal().fit(series, 0.0625)
    assert m.basis_names_ == ["1", "x", "x^2", "x^3"]
    assert m.drift_coef_.shape == m.diffusion_coef_.shape == (4,)
    assert m.n_train_ + m.n_test_ == series.size - 3
    assert m.n_test_ == pytest.approx(0.2 * (series.size - 3), abs=1)
    d = json.loads(json.dumps(m.to_dict()))
    assert set(d) >= {"basis", "estimator", "drift", "diffusion"}
    assert set(d["drift"]) == {"coef", "alpha", "rmse_train", "rmse_test"}
    t = m.targets(series)
    assert t.y1.shape == t.y1_fit.shape == t.y2.shape == t.f.shape
    np.testing.assert_allclose(t.y1, np.diff(series)[t.index] / 0.0625)


def test_equations_format():
    assert format_polynomial("f(x)", [0, -5.8878, 0, 0]) == "f(x) = -5.8878 x"
    assert (
        format_polynomial("g^2(x)", [0, -0.1150, 4.0277, 0.0375])
        == "g^2(x) = -0.115 x + 4.0277 x^2 + 0.0375 x^3"
    )
    assert format_polynomial("f(x)", [0, 0, 0, 0]) == "f(x) = 0"


@pytest.mark.parametrize(
    ("x", "dt", "match"),
    [
        (np.r_[np.zeros(10), np.nan, np.zeros(100)] + np.arange(111), 0.1, "non-finite"),
        (np.ones(200), 0.1, "constant"),
        (np.arange(20.0), 0.1, "too short"),
        (np.arange(200.0), 0.0, "dt"),
        (np.arange(200.0), float("nan"), "dt"),
        (np.zeros((100, 2)), 0.1, "1-D"),
    ],
)
def test_bad_input_raises(x, dt, match):
    with pytest.raises(InputError, match=match):
        KramersMoyal().fit(x, dt)


def test_bad_options_raise(series):
    with pytest.raises(ConfigError, match="Did you mean 'paper'"):
        KramersMoyal(estimator="papr").fit(series, 0.0625)
    with pytest.raises(ConfigError, match="block_size"):
        KramersMoyal(block_size=0).fit(series, 0.0625)


def test_variance_factor_limits_and_simulation():
    # plain samples: exact OU one-step variance ratio
    z = 0.368
    assert ou_variance_factor(z) == pytest.approx(-np.expm1(-2 * z) / (2 * z))
    # block means of Brownian motion: 2/3 + 1/(3 B^2)
    assert ou_variance_factor(1e-4, 16) == pytest.approx(2 / 3 + 1 / (3 * 256), rel=1e-3)
    # Monte Carlo: exact AR(1) fine samples, block means, residual after exact map
    rng = np.random.default_rng(5)
    theta, g2, dt, b, n = 5.89, 0.12, 0.0625, 16, 400_000
    h = dt / b
    rho = np.exp(-theta * h)
    s = np.sqrt(g2 * (1 - rho**2) / (2 * theta))
    e = rng.normal(0, s, n * b)
    from scipy.signal import lfilter

    fine = lfilter([1.0], [1.0, -rho], e)[b * 100 :]
    y = fine[: (fine.size // b) * b].reshape(-1, b).mean(axis=1)
    resid = y[1:] - np.exp(-theta * dt) * y[:-1]
    measured = np.mean(resid**2) / (g2 * dt)
    assert measured == pytest.approx(float(ou_variance_factor(theta * dt, b)), rel=0.01)


def test_negative_intervals():
    (iv,) = negative_intervals([0, -0.1150, 4.0277, 0.0375], -0.5, 0.5)
    assert iv[0] == pytest.approx(0.0, abs=1e-12)
    assert iv[1] == pytest.approx(0.02855, abs=5e-4)
    assert negative_intervals([1.0, 0, 1.0], -1, 1) == []


def test_identify_series(series):
    r = identify_series(series, 0.0625, random_state=3, n_paths=4, horizon=500)
    assert isinstance(r, ChannelIdentification)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["estimator"] == "corrected"
    assert d["other_estimator"]["estimator"] == "paper"
    assert set(d) >= {"dt", "basis", "drift", "diffusion", "diagnostics", "other_estimator"}
    assert "simulated" not in d["diagnostics"]
    assert r.simulated.shape == (501, 4)
    assert r.diagnostics.verdict in {"usable", "poor fit", "collapses", "blows up"}
    assert r.diagnostics.verdict == "usable"  # a well-identified OU is a usable generator
