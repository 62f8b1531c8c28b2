"""S-NGRC laws as device policies (eegctl.control.sngrc_policy) on identified plants (identified_plant)."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.control import (
    IdentifiedPlant,
    InverseController,
    InversePolicy,
    Normalizer,
    TwoStepPolicy,
    run_closed_loop,
    run_device,
    train_ngrc,
)
from eegctl.control.oscillator import SampledPlant, simulate_plant
from eegctl.control.oscillator_phases import train_oscillator_ngrc
from eegctl.errors import ConfigError
from eegctl.evaluate.metrics import causal_floor
from eegctl.simulate import OscillatorSDE, PolynomialSDE, StimulatedPlant, euler_maruyama, record

OU = PolynomialSDE((0.1, -2.0), (0.04,))  # dX = (0.1 - 2 X + u) dt + 0.2 dW
IDENTITY = Normalizer(center=np.zeros(1), scale=np.ones(1))


def _oscillator() -> OscillatorSDE:
    return OscillatorSDE(force_coef=np.array([-(2 * np.pi * 2.0) ** 2, -1.0, -20.0]),
                         force_terms=((1, 0), (0, 1), (3, 0)), diff2_coef=np.array([1.0]), diff2_terms=((0, 0),))


@pytest.fixture(scope="module")
def ou_model():
    tr = train_ngrc(OU, 0.0, 1 / 64, train_steps=2000, validate_steps=200, law="uniform", amplitude=2.0,
                    rng_u=np.random.default_rng(1), rng_w=np.random.default_rng(2), bound=10.0)
    return tr.model


def _osc_model(dt: float):
    plant = SampledPlant(_oscillator(), dt)
    tr = train_oscillator_ngrc(plant, 0.1, 0.0, train_steps=3000, validate_steps=200, law="uniform", amplitude=20.0,
                               rng_u=np.random.default_rng(1), rng_w=np.random.default_rng(2), bound=100.0)
    return tr.model


@pytest.fixture(scope="module")
def osc_model():
    return _osc_model(1 / 64)


def _device(plant, policy, n, lanes, seed=3, **kw):
    rec = record(plant, n + 2, lanes, np.random.default_rng(seed))
    run = run_device(plant, rec.states[1], 1, rec.noise[1:], rec.exogenous[1:], policy, block=1, n_control=n,
                     normalizer=IDENTITY, y_before=rec.observed[1:2], **kw)
    return rec, run


def test_inverse_policy_is_the_inverse_controller_on_its_own_model(ou_model):
    """Through the device (block 1, b_assumed 1) the policy reproduces run_closed_loop (causal) step for step."""
    n, lanes = 200, 6
    plant = IdentifiedPlant.at_rate(OU, 64.0)
    assert isinstance(plant, StimulatedPlant)
    rec = record(plant, n + 2, lanes, np.random.default_rng(3))
    target = 0.05 * np.sin(np.arange(n + 1) / 7.0)
    pol = InversePolicy(ou_model, gain=0.5, objective="track", target=target, n_lanes=lanes,
                        history=rec.observed[0, :, 0])
    run = run_device(plant, rec.states[1], 1, rec.noise[1:], rec.exogenous[1:], pol, block=1, n_control=n,
                     normalizer=IDENTITY, y_before=rec.observed[1:2])
    ctrl = InverseController.from_models(ou_model, gain=0.5, noise_mode="causal")
    ref = run_closed_loop(ctrl, OU, rec.states[1], rec.states[0], target[:, None], 1 / 64,
                          rec.noise[1 : n + 1] / 8.0)
    np.testing.assert_allclose(run.measured[:, :, 0], ref.x[:, :, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.u[:, :, 0], ref.u[:, :, 0], rtol=1e-10, atol=1e-10)


def test_inverse_policy_sits_on_the_causal_floor_per_lane_gain(ou_model):
    n, lanes = 400, 40
    k = np.repeat([0.0, 0.5, 0.8, 0.95], 10)
    plant = IdentifiedPlant.at_rate(OU, 64.0)
    rec, run = _device(plant, InversePolicy(ou_model, gain=k, objective="suppress", target=0.05, n_lanes=lanes), n,
                       lanes)
    e = run.measured[:, :, 0] - 0.05
    eta = 0.2 * np.sqrt(1 / 64) * rec.noise[1 : n + 1, :, 0]
    rmse = np.sqrt(np.mean(e[1:] ** 2, axis=0))
    floor = np.array([causal_floor(e[0, i : i + 1], eta[:, i : i + 1], k[i])["total"] for i in range(lanes)])
    np.testing.assert_allclose(rmse, floor, rtol=0.01)
    assert rmse[30:].mean() > 2 * rmse[:10].mean()  # the gain is per lane


def test_two_step_policy_suppresses_the_oscillator_on_its_model(osc_model):
    n, lanes = 400, 20
    plant = IdentifiedPlant.at_rate(_oscillator(), 64.0, x_init=(0.1, 0.0))
    rec, unc = _device(plant, None, n, lanes)
    _, ctl = _device(plant, TwoStepPolicy(osc_model, dt=1 / 64, gain=0.5, objective="suppress", target=0.0,
                                          n_lanes=lanes), n, lanes)
    assert not ctl.diverged.any()
    rms_c, rms_u = np.sqrt(np.mean(ctl.measured[5:] ** 2)), np.sqrt(np.mean(unc.measured[5:] ** 2))
    assert rms_c < 0.2 * rms_u
    # with the plain backward difference (no model, no kick) the velocity estimate lags a step: the law,
    # kept on its monotone branch, no longer blows up but stops suppressing
    class NoKick(TwoStepPolicy):
        def states(self, y):
            return np.column_stack((y, (y - self._y1) / self.dt)), np.column_stack((self._y1, self._v1))

    _, bad = _device(plant, NoKick(osc_model, dt=1 / 64, gain=0.5, objective="suppress", target=0.0, n_lanes=lanes),
                     n, lanes)
    rms_bad = np.sqrt(np.nanmean(bad.measured[5:] ** 2)) if not bad.diverged.all() else np.inf
    assert rms_bad > rms_u > 3 * rms_c  # worse than no control


def test_identified_plants_step_as_the_training_plants():
    n, lanes = 50, 3
    p1 = IdentifiedPlant.at_rate(OU, 32.0, substeps=2)
    assert p1.fs == 64.0 and p1.response.tolist() == [[1.0]]
    rec = record(p1, n + 1, lanes, np.random.default_rng(5))
    ref = euler_maruyama(OU, rec.states[0], 1 / 64, n, dw=rec.noise[:n] / 8.0)
    np.testing.assert_allclose(rec.states[:, :, 0], ref.x[:, :, 0], atol=1e-13)
    osc = _oscillator()
    p2 = IdentifiedPlant.at_rate(osc, 64.0, x_init=(0.1, 0.0))
    assert p2.response[0, 0] == pytest.approx(osc.input_gain / 64.0)
    rec = record(p2, n + 1, 1, np.random.default_rng(5))
    u = np.zeros(n)
    ref2 = simulate_plant(SampledPlant(osc, 1 / 64), 0.1, 0.0, u, rec.noise[:n, 0, 0], bound=1e6)
    np.testing.assert_allclose(rec.states[:, 0, 0], ref2.x, atol=1e-13)
    np.testing.assert_allclose(rec.states[:, 0, 1], ref2.v, atol=1e-12)


def test_bad_settings_are_refused(ou_model, osc_model):
    with pytest.raises(ConfigError, match="gain"):
        InversePolicy(ou_model, gain=[0.5, 1.0], target=0.0, objective="suppress", n_lanes=2)
    with pytest.raises(ConfigError, match="gain"):
        InversePolicy(ou_model, gain=[0.5, 0.2, 0.1], target=0.0, objective="suppress", n_lanes=2)
    with pytest.raises(ConfigError, match="objective"):
        InversePolicy(ou_model, gain=0.5, target=0.0, objective="supress", n_lanes=2)
    with pytest.raises(ConfigError, match="track"):
        InversePolicy(ou_model, gain=0.5, target=np.zeros((5, 3)), objective="track", n_lanes=2)
    with pytest.raises(ConfigError, match="one-dimensional"):
        InversePolicy(osc_model, gain=0.5, target=0.0, objective="suppress", n_lanes=2)
    with pytest.raises(ConfigError, match="dt"):
        TwoStepPolicy(osc_model, dt=0.0, gain=0.5, target=0.0, objective="suppress", n_lanes=2)
    with pytest.raises(ConfigError, match="shared"):
        IdentifiedPlant(PolynomialSDE([[0.0, -1.0], [0.0, -2.0]], [[1.0], [1.0]]), fs=64.0)


@pytest.fixture(scope="module")
def osc_model_16():
    """The oscillator at 16 Hz: omega dt = 0.79 rad per step (a 2 Hz rhythm at the paper's rate)."""
    return _osc_model(1 / 16)


def test_two_step_policy_observer_keeps_its_own_model_stable_at_16_hz(osc_model_16):
    """At omega dt ~ 0.8 the model-based velocity observer keeps the law stable on its own model, and its
    velocity error is the step's unforeseeable noise eta_(j-1); the backward difference (+ kick) diverges."""
    n, lanes = 400, 20
    plant = IdentifiedPlant.at_rate(_oscillator(), 16.0, x_init=(0.1, 0.0))
    rec, unc = _device(plant, None, n, lanes)
    kw = dict(dt=1 / 16, gain=float(np.exp(-8.0 / 16)), objective="suppress", target=0.0, n_lanes=lanes,
              history=rec.observed[0, :, 0])
    pol = TwoStepPolicy(osc_model_16, system=_oscillator(), **kw)
    _, ctl = _device(plant, pol, n, lanes)
    assert not ctl.diverged.any()
    assert np.sqrt(np.mean(ctl.measured[5:] ** 2)) < np.sqrt(np.mean(unc.measured[5:] ** 2))
    # the observer's velocity against the true one, on the recording (u = 0): error = eta_(j-1)
    obs = TwoStepPolicy(osc_model_16, system=_oscillator(), **kw)
    y = rec.observed[1:, :, 0]
    obs._start(y[0])
    err, eta = [], []
    sp = SampledPlant(_oscillator(), 1 / 16)
    for j in range(1, 200):
        X, Xp = obs.states(y[j])
        obs.remember(X, np.zeros(lanes))
        if j > 3:
            err.append(X[:, 1] - rec.states[j + 1, :, 1])
            eta.append(sp.noise(rec.states[j, :, 0], rec.states[j, :, 1], rec.noise[j, :, 0]))
    rms_err, rms_eta = np.sqrt(np.mean(np.square(err))), np.sqrt(np.mean(np.square(eta)))
    assert rms_err == pytest.approx(rms_eta, rel=0.1)
    _, bad = _device(plant, TwoStepPolicy(osc_model_16, **kw), n, lanes)  # backward difference + kick
    assert bad.diverged.all()


def test_flow_is_the_models_drift_only_simulation():
    """SampledPlant.flow (OscillatorSDE.drift_flow, set up once) is OscillatorSDE.simulate with G = 0 and no noise, NaN
    beyond the bound included."""
    from dataclasses import replace

    sde = OscillatorSDE(force_coef=np.array([-(2 * np.pi * 2.0) ** 2, -1.0, -20.0, -0.5, 0.3]),
                        force_terms=((1, 0), (0, 1), (3, 0), (0, 3), (2, 1)), diff2_coef=np.array([1.0]),
                        diff2_terms=((0, 0),))
    rng = np.random.default_rng(4)
    x, v = rng.normal(0, 0.3, 50), rng.normal(0, 5.0, 50)
    x[0], v[1] = 2e6, np.nan
    for dt, sub in ((1 / 16, None), (1 / 64, 3)):
        ref = replace(sde, diff2_coef=np.zeros(1)).simulate(x, v, 1, dt, 0, n_paths=50, substeps=sub,
                                                            noise=np.zeros((1, 50)))
        got = SampledPlant(sde, dt, sub).flow(x, v)
        assert np.isnan(got[0][:2]).all()
        np.testing.assert_allclose(got[0], ref[0][1], rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(got[1], ref[1][1], rtol=1e-13, atol=1e-13)


def test_two_step_policy_observer_solves_its_equations(osc_model_16):
    """The observer's (vt_(j-1), v_j) against a bracketing solve of y_j = Phi_x(y_(j-1), vt) and
    v_j = Phi_v(y_(j-1), vt) + b dt u_(j-1), with an input kick, and a diverged lane kept NaN."""
    from scipy.optimize import brentq

    lanes, dt = 8, 1 / 16
    plant = IdentifiedPlant.at_rate(_oscillator(), 16.0, x_init=(0.1, 0.0))
    rec = record(plant, 40, lanes, np.random.default_rng(6))
    y = rec.observed[:, :, 0].copy()
    y[20:, 3] = np.nan
    pol = TwoStepPolicy(osc_model_16, dt=dt, gain=0.5, objective="suppress", target=0.0, n_lanes=lanes,
                        system=_oscillator())
    sp = SampledPlant(_oscillator(), dt)
    rng = np.random.default_rng(7)
    pol._start(y[0])
    for j in range(1, 39):
        u = rng.normal(0, 30.0, lanes)
        vt, vn = pol._observe(y[j])
        for i in range(lanes):
            if not np.isfinite(y[j, i]):
                assert np.isnan(vt[i]) and np.isnan(vn[i])
                continue
            a, b = y[j - 1, i], y[j, i]
            v0 = (b - a) / dt
            ref = brentq(lambda w, a=a, b=b: sp.flow([a], [w])[0][0] - b, v0 - 60, v0 + 60, xtol=1e-14)
            assert vt[i] == pytest.approx(ref, rel=1e-9, abs=1e-9)
            assert vn[i] == pytest.approx(sp.flow([a], [ref])[1][0] + dt * pol._u1[i], rel=1e-9, abs=1e-9)
        pol.remember(np.column_stack((y[j], vn)), u)
