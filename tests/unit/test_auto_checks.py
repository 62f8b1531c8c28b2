"""The auto path's shared work: the oscillator's one-step predictor fitted on its checks' own
paths, both classes checked in one pass, and the 1-D held-out predictor from the drift stage."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.evaluate.model_checks import OneDModel, run_checks_many, run_checks_pairs
from eegctl.identify.km_batch import fit_drift_maps, fit_statistics, km_statistics
from eegctl.identify.km_data import KMSeries, KMSettings
from eegctl.identify.oscillator import simulate_observed
from eegctl.identify.oscillator_model import OscillatorCheckable, one_step_gaussian
from eegctl.simulate.oscillator import OscillatorSDE

SEED = 1307  # fixed before looking
DT, BLOCK = 1 / 16, 16


def damped() -> OscillatorSDE:
    """dv = (-(2 pi 1.2)^2 x - 1.5 v) dt + 2 dW: a damped 1.2 Hz rhythm."""
    return OscillatorSDE(np.array([-(2 * np.pi * 1.2) ** 2, -1.5]), ((1, 0), (0, 1)), np.array([4.0]), ((0, 0),))


@pytest.fixture(scope="module")
def series() -> np.ndarray:
    return simulate_observed(damped(), 0.0, 0.0, 1500, DT, np.random.default_rng(SEED), block_size=BLOCK)[0]


def test_predictor_from_the_checks_paths_matches_a_simulated_one(series):
    """The predictor regressed on the checks' 12 paths of 1500 samples scores the data as the
    separately simulated predictor does (both are Monte Carlo estimates of one regression): mean
    log-likelihood per sample within 0.01 nats, and both far above a wrong model's."""
    model = OscillatorCheckable(damped(), block_size=BLOCK, seed=SEED)
    (paths,) = OscillatorCheckable.simulate_many([model], [series], DT, 12, [np.random.default_rng(SEED + 1)],
                                                 block_size=BLOCK)
    shared = model.with_paths(paths, DT)
    assert shared.predictor is not None and shared.predictor[1] == series[0]
    alone = one_step_gaussian(damped(), DT, BLOCK, np.random.default_rng(SEED + 2), x0=float(series[0]))
    assert not np.allclose(shared.predictor[2], alone[0])  # another simulation, not a copy
    ll_shared = np.nanmean(shared.one_step_loglik(series, DT))
    ll_alone = np.nanmean(model.one_step_loglik(series, DT))
    assert ll_shared == pytest.approx(ll_alone, abs=0.01)
    wrong = OscillatorCheckable(OscillatorSDE(np.array([-(2 * np.pi * 3.0) ** 2, -1.5]), ((1, 0), (0, 1)),
                                              np.array([4.0]), ((0, 0),)), block_size=BLOCK)
    assert ll_shared > np.nanmean(wrong.one_step_loglik(series, DT)) + 0.5
    # too few rows after the burn-in: the model keeps its own simulated predictor
    assert model.with_paths(paths[:2, :300], DT) is model


def test_both_classes_in_one_pass_equal_two_calls(series):
    """run_checks_pairs gives each class the checks of run_checks_many with the other class as
    ``others`` (the oscillator's predictor from the checks' paths in both)."""
    one_d = [OneDModel((0.0, -3.0), (0.5,), block_size=BLOCK)] * 2
    xs = [series, series[::-1].copy()]
    osc = [OscillatorCheckable(damped(), block_size=BLOCK, seed=SEED), None]
    first, second = run_checks_pairs(one_d, osc, xs, DT, [1, 2], [3, None], block_size=BLOCK)
    assert second[1] is None and first[1].predictive.other is None
    (osc_alone,) = run_checks_many([osc[0]], [xs[0]], DT, [3], block_size=BLOCK, others=[one_d[0]])
    assert second[0] == osc_alone
    with_pred = osc[0].with_paths(
        OscillatorCheckable.simulate_many([osc[0]], [xs[0]], DT, 12, [np.random.default_rng(3).spawn(2)[0]],
                                          block_size=BLOCK)[0], DT)
    assert with_pred.predictor is not None
    (one_alone,) = run_checks_many([one_d[0]], [xs[0]], DT, [1], block_size=BLOCK, others=[with_pred])
    assert first[0].predictive == one_alone.predictive and first[0].markov == one_alone.markov
    assert first[0].predictive.other_class == "oscillator" and second[0].predictive.other_class == "1d"
    assert first[0].predictive.other == pytest.approx(second[0].predictive.model)


def test_drift_maps_equal_the_full_fits():
    rng = np.random.default_rng(SEED)
    xs = [np.cumsum(rng.standard_normal(800)) * 0.05 for _ in range(3)]
    xs = [x - np.linspace(0, 1, x.size) * (x[-1] - x[0]) for x in xs]
    for estimator in ("corrected", "paper"):
        settings = KMSettings(estimator=estimator, degree=3, block_size=4)
        stats = [km_statistics(KMSeries.from_array(x, DT, 3), settings) for x in xs]
        full = fit_statistics(stats)
        for f, m in zip(full, fit_drift_maps(stats), strict=True):
            np.testing.assert_array_equal(m, f.drift_map_coef)
