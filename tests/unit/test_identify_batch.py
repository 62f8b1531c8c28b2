"""Batched diagnostics / identification and the fast polynomial Euler-Maruyama path."""

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.identify import diagnose, diagnose_many, identify_many, identify_series
from eegctl.simulate import PolynomialSDE, euler_maruyama


class _Generic:
    """PolynomialSDE without the in-place step: exercises the generic em_step loop."""

    n_dim = 1

    def __init__(self, sde):
        self.sde = sde

    def drift(self, x, u):
        return self.sde.drift(x, u)

    def diffusion(self, x):
        return self.sde.diffusion(x)


def test_inplace_step_matches_generic_and_per_path_coefficients():
    a = PolynomialSDE((0.0, 1.0, 0.0, 3.0), (0.5, 0.0, 0.2))  # blows up
    b = PolynomialSDE((0.1, -2.0, 0.0, -1.0), (0.05,))
    x0 = np.linspace(-1, 1, 6)[:, None]
    for sys_ in (a, b):
        fast = euler_maruyama(sys_, x0, 0.05, 200, rng=1, substeps=3)
        slow = euler_maruyama(_Generic(sys_), x0, 0.05, 200, rng=1, substeps=3)
        np.testing.assert_array_equal(fast.x, slow.x)
        np.testing.assert_array_equal(fast.noise, slow.noise)
        np.testing.assert_array_equal(fast.diverged_at, slow.diverged_at)
    assert (euler_maruyama(a, x0, 0.05, 200, rng=1).diverged_at >= 0).any()
    # per-path rows: paths 0-5 follow a, 6-11 follow b
    both = PolynomialSDE(
        np.array([[0.0, 1.0, 0.0, 3.0]] * 6 + [[0.1, -2.0, 0.0, -1.0]] * 6),
        np.array([[0.5, 0.0, 0.2]] * 6 + [[0.05, 0.0, 0.0]] * 6),
    )
    assert both.n_paths == 12 and a.n_paths is None
    dw = np.random.default_rng(2).standard_normal((200, 12, 1)) * np.sqrt(0.05)
    joint = euler_maruyama(both, np.vstack([x0, x0]), 0.05, 200, dw=dw)
    pa = euler_maruyama(a, x0, 0.05, 200, dw=dw[:, :6])
    pb = euler_maruyama(b, x0, 0.05, 200, dw=dw[:, 6:])
    np.testing.assert_array_equal(joint.x, np.concatenate([pa.x, pb.x], axis=1))
    np.testing.assert_array_equal(joint.diverged_at, np.concatenate([pa.diverged_at, pb.diverged_at]))
    np.testing.assert_allclose(both.f(np.ones(12)), np.r_[[4.0] * 6, [-2.9] * 6])


def test_bound_per_path():
    s = PolynomialSDE((0.0, 1.0), (0.0,))  # x grows as e^t
    p = euler_maruyama(s, np.ones((2, 1)), 0.1, 50, rng=0, bound=np.array([2.0, 1e9]))
    assert p.diverged_at[0] > 0 and p.diverged_at[1] == -1
    with pytest.raises(ValueError, match="bound"):
        euler_maruyama(s, np.ones((2, 1)), 0.1, 5, rng=0, bound=np.ones(3))


def _series(seed, n=3000, theta=5.0, g2=0.1, dt=0.0625):
    rng = np.random.default_rng(seed)
    a = np.exp(-theta * dt)
    sd = np.sqrt(g2 / (2 * theta) * (1 - a * a))
    x = np.empty(n)
    x[0] = 0.0
    for i in range(1, n):
        x[i] = a * x[i - 1] + sd * rng.standard_normal()
    return x


def test_diagnose_many_equals_diagnose_and_default_horizon():
    xs = [_series(1), _series(2, n=2500) * 3]
    models = [((0, -5.0, 0, 0), (0.1, 0, 0, 0), xs[0]), ((0, -5.0, 0, -0.1), (0.9,), xs[1])]
    batch = diagnose_many(models, 0.0625, random_state=[7, 8], n_paths=4, horizon=500)
    for m, d, seed in zip(models, batch, (7, 8), strict=True):
        one = diagnose(*m, 0.0625, random_state=seed, n_paths=4, horizon=500)
        assert d.to_dict() == one.to_dict()
        np.testing.assert_array_equal(d.simulated, one.simulated)
    long = np.tile(xs[0], 3)  # 9000 samples -> capped horizon
    assert diagnose((0, -5.0), (0.1,), long, 0.0625, random_state=0, n_paths=2).horizon == 1500
    assert diagnose((0, -5.0), (0.1,), xs[0][:1000], 0.0625, random_state=0, n_paths=2).horizon == 999
    # "auto" substeps: each model simulated with its own stable step, same as one by one
    stiff = [((0, -40.0), (0.1,), xs[0]), ((0, -5.0), (0.1,), xs[0])]
    batch = diagnose_many(stiff, 0.0625, random_state=[1, 2], n_paths=3, horizon=200, substeps="auto")
    assert [d.substeps for d in batch] == [0, 0]
    for m, d, seed in zip(stiff, batch, (1, 2), strict=True):
        one = diagnose(*m, 0.0625, random_state=seed, n_paths=3, horizon=200, substeps="auto")
        np.testing.assert_array_equal(d.simulated, one.simulated)


def test_identify_many_matches_identify_series_and_reports_bad_series():
    series = {"a": _series(3), "flat": np.ones(3000), "b": _series(4) * 2, "short": _series(5, n=20)}
    seeds = {"a": 11, "flat": 12, "b": 13, "short": 14}
    res = identify_many(series, 0.0625, random_state=seeds, n_paths=4, block_size=1)
    assert list(res) == list(series)
    assert isinstance(res["flat"], InputError) and isinstance(res["short"], InputError)
    for name in ("a", "b"):
        one = identify_series(series[name], 0.0625, random_state=seeds[name], n_paths=4)
        assert res[name].to_dict() == one.to_dict()
    again = identify_many(series, 0.0625, random_state=5, n_paths=4)
    assert again["a"].to_dict() == identify_many(series, 0.0625, random_state=5, n_paths=4)["a"].to_dict()
