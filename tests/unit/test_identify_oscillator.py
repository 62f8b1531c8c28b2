"""The oscillator model class: selection, finite-dt correction, adapter, typed result, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eegctl.identify.model_select import ClassScores, choose_class
from eegctl.identify.oscillator import OscillatorIdentification, fit_oscillators
from eegctl.identify.oscillator_model import OscillatorCheckable
from eegctl.results.base import from_json, to_json
from eegctl.results.oscillator import OscillatorFit
from eegctl.simulate.oscillator import OscillatorSDE
from eegctl.simulate.oscillator_truths import TRUTHS, sample_truth

SEED = 1301  # fixed before looking


@pytest.fixture(scope="module")
def damped_sample():
    return sample_truth(TRUTHS["damped"], 1500, 6, np.random.default_rng(SEED))


@pytest.fixture(scope="module")
def damped_fits(damped_sample):
    data = {str(i): damped_sample.direct[i] for i in range(6)}
    return fit_oscillators(data, damped_sample.dt, random_state=SEED)


def test_correction_removes_the_finite_difference_damping_bias(damped_fits):
    # truth: F = -(2 pi)^2 x - 1.0 v; the finite-difference estimate of the damping is far off
    c_naive = np.array([f.naive.linear_rates()[1] for f in damped_fits.values()])
    c_fit = np.array([f.model.linear_rates()[1] for f in damped_fits.values()])
    k_fit = np.array([f.model.linear_rates()[0] for f in damped_fits.values()])
    assert np.median(np.abs(c_naive - 1.0)) > 0.25
    assert np.median(np.abs(c_fit - 1.0)) < 0.3
    assert np.median(np.abs(np.sqrt(k_fit) / (2 * np.pi) - 1.0)) < 0.03
    assert all(f.converged for f in damped_fits.values())


def test_exact_member_recovered_from_block_means():
    smp = sample_truth(TRUTHS["vdp-lienard"], 1500, 4, np.random.default_rng(SEED))
    fits = fit_oscillators({str(i): smp.block[i] for i in range(4)}, smp.dt, block_size=16, random_state=SEED)
    truth = TRUTHS["vdp-lienard"].force
    for i, f in fits.items():
        assert isinstance(f, OscillatorIdentification)
        x, v = smp.direct[int(i)], smp.v_direct[int(i)]
        err = np.linalg.norm(f.model.force(x, v) - truth(x, v)) / np.linalg.norm(truth(x, v))
        assert err < 0.15
        names = f.model.term_names()[0]
        assert f.selected[names.index("x^2 v")]  # the Van der Pol term is selected


def test_bad_series_reported_not_raised():
    out = fit_oscillators({"flat": np.zeros(500), "short": np.ones(5)}, 0.0625)
    assert all(isinstance(v, Exception) for v in out.values())


def test_checkable_adapter(damped_sample, damped_fits):
    model = OscillatorCheckable(damped_fits["0"].model, block_size=1)
    x = damped_sample.direct[0]
    sims = model.simulate_observed(x, damped_sample.dt, 3, np.random.default_rng(0))
    assert sims.shape == (3, x.size)
    assert np.all(sims[:, 0] == x[0])
    ll = model.one_step_loglik(x, damped_sample.dt)
    assert ll.shape == (x.size - 1,) and np.isnan(ll[0]) and np.all(np.isfinite(ll[1:]))
    # the true model predicts its own data better than a model with the wrong frequency
    wrong = OscillatorCheckable(OscillatorSDE(np.array([-(2 * np.pi * 1.5) ** 2, -1.0]), ((1, 0), (0, 1)),
                                              np.array([1.0]), ((0, 0),)))
    assert np.nanmean(ll) > np.nanmean(wrong.one_step_loglik(x, damped_sample.dt)) + 0.5


def test_choose_class():
    assert choose_class(ClassScores(oscillator=1.0, one_d=0.5))[0] == "oscillator"
    assert choose_class(ClassScores(oscillator=0.5, one_d=0.5))[0] == "1d"
    assert choose_class(ClassScores(oscillator=None, one_d=0.5))[0] == "1d"


def test_typed_result_roundtrip(damped_fits):
    fit = OscillatorFit.from_identification(damped_fits["0"])
    back = from_json(OscillatorFit, json.loads(json.dumps(to_json(fit))))
    assert back == fit
    np.testing.assert_allclose(back.sde().force_coef, damped_fits["0"].model.force_coef)
    assert back.sde().force_terms == damped_fits["0"].model.force_terms
    assert "embedding" in back.embedding_note
    assert back.natural_hz == pytest.approx(1.0, rel=0.05)


def test_a_series_fit_does_not_depend_on_the_other_series_of_the_call(damped_sample, damped_fits):
    """Each series draws its own noise and keeps its own substeps: fitting it alone, or with other
    series (here a stiffer, 3 Hz oscillator and the other damped paths), gives the same model."""
    fast = sample_truth(TRUTHS["vdp-lienard"], 1500, 1, np.random.default_rng(SEED + 1))
    fast_x = np.interp(np.arange(1500) * 3.0, np.arange(1500), fast.direct[0])  # 3x faster rhythm
    seeds = {str(i): SEED + i for i in range(6)} | {"fast": 7}
    data = {str(i): damped_sample.direct[i] for i in range(6)}
    together = fit_oscillators(data | {"fast": fast_x}, damped_sample.dt, random_state=seeds)
    for name in ("0", "3"):
        alone = fit_oscillators({name: data[name]}, damped_sample.dt, random_state={name: seeds[name]})[name]
        np.testing.assert_array_equal(alone.model.force_coef, together[name].model.force_coef)
        np.testing.assert_array_equal(alone.model.diff2_coef, together[name].model.diff2_coef)
        assert alone.iterations == together[name].iterations


def test_rhythm_on_a_broadband_background_gets_its_band_oscillator():
    """A 4.4 Hz rhythm at 25 Hz on a strong red background (the Ombao ictal case, w dt = 1.1):
    the one-step regression describes the background, so the model is the linear oscillator of
    the rhythm's band, whose resonance is the data's peak."""
    from eegctl.identify.oscillator_aux import aux_lag, rhythm_peak

    dt, n = 0.04, 4000
    rng = np.random.default_rng(SEED)
    w = 2 * np.pi * 4.4
    osc = OscillatorSDE(np.array([-w * w, -3.0]), ((1, 0), (0, 1)), np.array([400.0]), ((0, 0),))
    rhythm = osc.simulate(0.0, 0.0, n - 1, dt, rng, substeps=8)[0][:, 0]
    red = np.zeros(n)
    for i in range(1, n):
        red[i] = 0.97 * red[i - 1] + 0.3 * rng.standard_normal()
    x = rhythm / rhythm.std() + red
    assert abs(rhythm_peak(x, dt, 256) - 4.4) < 0.15
    fit = fit_oscillators({"x": x}, dt, random_state=SEED)["x"]
    assert fit.method.startswith("linear oscillator of the rhythm's band")
    k, c = fit.model.linear_rates()
    assert abs(np.sqrt(k - c * c / 2) / (2 * np.pi) - 4.4) < 0.3
    assert aux_lag(4.4, dt) == 1 and aux_lag(1.0, 0.0625) == 2
    # its typed result survives a save and a reload (a band fit has no mismatch: it is None, not
    # NaN, which JSON writes as null and the loader used to reject), and the report calls it direct
    from types import SimpleNamespace

    from eegctl.report.oscillator import _lines
    from eegctl.results.base import from_json, to_json
    from eegctl.results.oscillator import OscillatorFit

    typed = OscillatorFit.from_identification(fit)
    assert typed.correction.mismatch is None
    assert from_json(OscillatorFit, json.loads(json.dumps(to_json(typed)))) == typed
    channel = SimpleNamespace(oscillator=typed, selection=None, model_class="oscillator")
    assert any("a direct fit, no iterations" in line for line in _lines(channel))


def test_hidden_truth_is_not_anchored_to_a_band(damped_fits):
    # the damped truth is linear: the exact likelihood, not the rhythm's band fit (the indirect
    # inference of nonlinear fits: tests/unit/test_oscillator_linear.py)
    for f in damped_fits.values():
        assert f.method.startswith("exact Gaussian likelihood")
