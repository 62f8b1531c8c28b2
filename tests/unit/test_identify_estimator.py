"""KramersMoyal follows the parts of the scikit-learn estimator contract that apply to
``fit(x, dt)`` (a series and its sampling interval, not ``(X, y)``)."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from eegctl.errors import ConfigError
from eegctl.identify import KramersMoyal
from eegctl.identify.km_batch import fit_statistics, km_statistics
from eegctl.identify.km_data import KMSeries, KMSettings
from eegctl.simulate import PolynomialSDE, euler_maruyama

DT = 0.0625
PARAMS = dict(
    degree=2, estimator="paper", threshold=0.05, n_alphas=30, cv=4, test_size=0.25,
    block_size=16, refit=False,
)


@pytest.fixture(scope="module")
def x():
    p = euler_maruyama(PolynomialSDE((0.0, -5.89), (0.12,)), [0.0], DT, 3000, rng=21, substeps=4)
    return p.x[:, 0, 0]


def _fitted(m: KramersMoyal) -> dict:
    return {k: v for k, v in vars(m).items() if k.endswith("_") and not k.startswith("_")}


def _same(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    for k in a:
        if isinstance(a[k], np.ndarray):
            if not np.array_equal(a[k], b[k]):
                return False
        elif a[k] != b[k]:
            return False
    return True


def test_get_set_params_round_trip_and_clone():
    m = KramersMoyal(**PARAMS)
    assert m.get_params() == PARAMS
    assert KramersMoyal().set_params(**PARAMS).get_params() == PARAMS
    c = clone(m)
    assert c is not m and c.get_params() == PARAMS


def test_init_stores_only_its_arguments_and_validates_nothing():
    m = KramersMoyal(estimator="nonsense", degree=-1, cv=1, threshold="x")  # no error here
    assert vars(m) == m.get_params()
    with pytest.raises(ConfigError, match="estimator"):
        m.fit(np.arange(100.0), DT)


def test_unfitted_methods_are_guarded(x):
    m = KramersMoyal()
    for call in (
        lambda: m.predict_drift(x), lambda: m.predict_diffusion(x), lambda: m.targets(x),
        m.equations, m.to_dict,
    ):
        with pytest.raises(NotFittedError):
            call()


def test_fit_returns_self_and_is_idempotent(x):
    m = KramersMoyal()
    assert m.fit(x, DT) is m
    first = _fitted(m)
    assert first and "drift_coef_" in first
    m.fit(x, DT)
    assert _same(first, _fitted(m))
    assert _same(first, _fitted(KramersMoyal().fit(x, DT)))


@pytest.mark.parametrize(("before", "after"), [
    ({"estimator": "corrected", "block_size": 16}, {"estimator": "paper"}),
    ({"estimator": "paper"}, {"estimator": "corrected", "degree": 2}),
])
def test_refit_with_other_params_leaves_nothing_of_the_earlier_fit(x, before, after):
    m = KramersMoyal(**before).fit(x, DT)
    m.set_params(**after).fit(x, DT)
    fresh = KramersMoyal(**{**before, **after}).fit(x, DT)
    assert _same(_fitted(m), _fitted(fresh))
    if after["estimator"] == "paper":
        assert m.diffusion_z_max_ is None and m.corrections_["drift"] == "naive"


def test_failed_fit_leaves_the_estimator_unfitted(x):
    m = KramersMoyal().fit(x, DT)
    with pytest.raises(ConfigError):
        m.set_params(cv=1).fit(x, DT)
    assert _fitted(m) == {}
    with pytest.raises(NotFittedError):
        m.predict_drift(x)


def test_from_fit_equals_fit(x):
    settings = KMSettings(block_size=16)
    (fit,) = fit_statistics([km_statistics(KMSeries.from_array(x, DT, 3), settings)])
    m = KramersMoyal.from_fit(fit)
    assert m.get_params() == KramersMoyal(block_size=16).get_params()
    assert _same(_fitted(m), _fitted(KramersMoyal(block_size=16).fit(x, DT)))
