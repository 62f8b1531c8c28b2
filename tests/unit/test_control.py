"""Inverse controller and closed loop: exact tracking, causal floor, trigger, saturation, checks."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.control import InverseController, check_gain, run_closed_loop
from eegctl.errors import ConfigError, ModelError
from eegctl.model import NGRC
from eegctl.simulate import PolynomialSDE, VanDerPol, euler_maruyama

DT = 0.02


def _fit(system, seed=0, amp=5.0, noise_feature=True, n=1200):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-amp, amp, (n, system.n_dim))
    p = euler_maruyama(system, rng.uniform(-1, 1, system.n_dim), DT, n, u=u, rng=rng)
    return NGRC(noise_feature=noise_feature).fit(p.x[:, 0], u, p.noise[:, 0])


def _setup(system, n_paths=3, n_steps=400, seed=5):
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-1, 1, (n_paths, system.n_dim))
    dw = rng.standard_normal((n_steps + 1, n_paths, system.n_dim)) * np.sqrt(DT)
    pre = euler_maruyama(system, x0, DT, 1, dw=dw[:1])
    t = np.arange(n_steps + 1) * DT
    x_des = np.stack([np.cos(t), np.sin(t)], axis=1)[:, : system.n_dim]
    return pre.x[1], pre.x[0], x_des, dw[1:]


@pytest.fixture(scope="module")
def vdp():
    system = VanDerPol(0.5, 0.5, 1.0)
    return system, _fit(system)


def test_gain_check():
    np.testing.assert_array_equal(check_gain(0.5, 2), 0.5 * np.eye(2))
    with pytest.raises(ConfigError, match="spectral radius"):
        check_gain(1.0, 2)
    with pytest.raises(ConfigError, match="spectral radius"):
        check_gain(np.array([[0.0, 2.0], [2.0, 0.0]]), 2)


def test_oracle_k0_tracks_exactly(vdp):
    system, model = vdp
    xs, xp, x_des, dw = _setup(system)
    ctrl = InverseController.from_models(model, gain=0.0, noise_mode="oracle")
    res = run_closed_loop(ctrl, system, xs, xp, x_des, DT, dw)
    assert res.noise_mode == "oracle"
    assert np.max(np.abs(res.e[1:])) < 1e-9
    assert (res.n_updates == 400).all() and (res.diverged_at == -1).all()


def test_causal_error_is_the_noise_and_hits_the_floor(vdp):
    system, model = vdp
    xs, xp, x_des, dw = _setup(system, n_paths=20, n_steps=2000)
    for k in (0.0, 0.5):
        ctrl = InverseController.from_models(model, gain=k, noise_mode="causal")
        res = run_closed_loop(ctrl, system, xs, xp, x_des, DT, dw)
        assert res.noise_mode == "causal"
        # exact model: e_{i+1} = k e_i + eta_i
        np.testing.assert_allclose(res.e[1:], k * res.e[:-1] + res.noise, atol=1e-9)
        floor = 0.5 * np.sqrt(DT) / np.sqrt(1 - k**2)
        ms = np.mean(res.e[200:] ** 2)  # after the initial transient
        assert np.sqrt(ms) == pytest.approx(floor, rel=0.03)


def test_plant_matches_euler_maruyama_with_the_same_increments(vdp):
    system, model = vdp
    xs, xp, x_des, dw = _setup(system)
    res = run_closed_loop(InverseController.from_models(model, gain=0.3), system, xs, xp, x_des, DT, dw)
    replay = euler_maruyama(system, xs, DT, dw.shape[0], u=res.u, dw=dw)
    np.testing.assert_allclose(replay.x, res.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(replay.noise, res.noise, rtol=1e-12, atol=1e-14)


def test_event_trigger_holds_and_counts(vdp):
    system, model = vdp
    xs, xp, x_des, dw = _setup(system)
    res = run_closed_loop(
        InverseController.from_models(model, gain=0.0, trigger=0.1), system, xs, xp, x_des, DT, dw
    )
    assert (res.n_updates > 0).all() and (res.n_updates < 400).all()
    held = np.all(res.u[1:] == res.u[:-1], axis=2).sum(axis=0)
    assert (held >= 400 - res.n_updates - 1).all()


def test_saturation_is_enforced_and_counted(vdp):
    system, model = vdp
    xs, xp, x_des, dw = _setup(system)
    res = run_closed_loop(
        InverseController.from_models(model, gain=0.0, u_max=2.0), system, xs, xp, x_des, DT, dw
    )
    assert np.nanmax(np.abs(res.u)) <= 2.0
    assert (res.n_saturated > 0).all()


def test_weak_wu_raises_model_error(vdp):
    _, model = vdp

    import copy

    weak = copy.deepcopy(model)
    weak.W_u_ = np.diag([0.02, 1e-13])
    with pytest.raises(ModelError, match="training perturbation too weak: raise --perturbation-amplitude"):
        InverseController.from_models(weak)


def test_oracle_needs_noise_feature_and_mode_is_checked(vdp):
    system, _ = vdp
    ng = _fit(system, noise_feature=False)
    with pytest.raises(ConfigError, match="oracle"):
        InverseController.from_models(ng, noise_mode="oracle")
    with pytest.raises(ConfigError, match="causal"):
        InverseController.from_models(ng, noise_mode="casual")


def test_divergence_is_detected_per_path(vdp):
    system, model = vdp
    xs, xp, x_des, dw = _setup(system)
    good = InverseController.from_models(model, gain=0.0)
    bad = InverseController.from_models(model, gain=0.0)
    object.__setattr__(bad, "W_u", -model.W_u_[None] * 0.3)  # wrong sign: pushes away
    stacked = InverseController(
        W_X=np.concatenate([good.W_X, bad.W_X, good.W_X]),
        W_u=np.concatenate([good.W_u, bad.W_u, good.W_u]),
        W_n=np.concatenate([good.W_n] * 3),
        intercept=np.concatenate([good.intercept] * 3),
        K=good.K, noise_mode="causal", trigger=0.0, u_max=np.inf, has_noise_feature=True,
    )
    res = run_closed_loop(stacked, system, xs, xp, x_des, DT, dw, bound=100.0)
    assert res.diverged_at[0] == -1 and res.diverged_at[2] == -1
    d = res.diverged_at[1]
    assert d > 0
    assert np.isnan(res.x[d:, 1]).all() and np.isfinite(res.x[:d, 1]).all()
    assert np.isfinite(res.x[:, [0, 2]]).all()


def test_one_dimensional_plant():
    system = PolynomialSDE((0.0, -3.0, 0.0, -1.0), (0.02,))
    model = _fit(system, amp=2.0)
    rng = np.random.default_rng(2)
    dw = rng.standard_normal((300, 4, 1)) * np.sqrt(DT)
    x_des = 0.3 * np.sin(np.arange(301) * DT * 3)[:, None]
    start = np.full((4, 1), 0.2)
    res = run_closed_loop(InverseController.from_models(model, noise_mode="oracle"), system, start, start, x_des, DT, dw)
    assert res.x.shape == (301, 4, 1)
    assert np.max(np.abs(res.e[1:])) < 1e-9


@pytest.mark.parametrize("law", ["uniform", "gaussian"])
@pytest.mark.parametrize(("n", "hold", "n_dim"), [(7, 1, 1), (10, 3, 2), (9, 3, 2)])
def test_perturbation_draws_once_per_hold(law, n, hold, n_dim):
    from eegctl.control import perturbation

    u = perturbation(law, 2.0, n, np.random.default_rng(4), n_dim=n_dim, hold=hold)
    rng = np.random.default_rng(4)
    n_draw = -(-n // hold)
    v = rng.uniform(-2.0, 2.0, (n_draw, n_dim)) if law == "uniform" else rng.normal(0.0, 2.0, (n_draw, n_dim))
    assert u.shape == (n, n_dim)
    np.testing.assert_array_equal(u, np.repeat(v, hold, axis=0)[:n])
    if law == "uniform":
        assert np.all(np.abs(u) <= 2.0)
    with pytest.raises(ValueError, match="law"):
        perturbation("cauchy", 1.0, n, np.random.default_rng(0))


def test_train_ngrc_is_exact_on_a_polynomial_plant():
    from eegctl.control import train_ngrc

    system = PolynomialSDE((0.1, -3.0, 0.0, -1.0), (0.02,))
    tr = train_ngrc(system, 0.2, DT, train_steps=200, validate_steps=50, law="uniform", amplitude=2.0,
                    rng_u=np.random.default_rng(1), rng_w=np.random.default_rng(2), bound=1e3)
    s = tr.summary
    assert tr.x.shape == (251,) and tr.u.shape == tr.noise.shape == (250,) and tr.pred.shape == (50,)
    assert s.one_step_rmse <= 1e-8 < s.one_step_rmse_causal  # the true noise feature makes it exact
    assert s.W_u == pytest.approx(s.W_u_exact, rel=1e-6) and s.W_n == pytest.approx(1.0, rel=1e-6)
    assert s.n_features == NGRC.expected_n_features(1, constant=True) == len(s.features)
    with pytest.raises(ModelError, match="diverged at step"):
        train_ngrc(PolynomialSDE((0.0, 50.0), (0.02,)), 0.5, DT, train_steps=200, validate_steps=50, law="uniform",
                   amplitude=1.0, rng_u=np.random.default_rng(1), rng_w=np.random.default_rng(2), bound=1e3)


def test_control_metrics_oracle():
    from eegctl.evaluate import control_metrics

    system = PolynomialSDE((0.0, -3.0, 0.0, -1.0), (0.02,))
    model = _fit(system, amp=2.0)
    rng = np.random.default_rng(2)
    dw = rng.standard_normal((300, 1, 1)) * np.sqrt(DT)
    x_des = 0.3 * np.sin(np.arange(301) * DT * 3)
    start = np.full((1, 1), 0.2)
    res = run_closed_loop(InverseController.from_models(model, noise_mode="oracle"), system, start, start,
                          x_des[:, None, None].reshape(301, 1), DT, dw)
    unc = euler_maruyama(system, start[0], DT, 300, dw=dw)
    ev = control_metrics(res, unc, x_des, gain=0.0, trigger=0.0, u_max=np.inf, bound=1e3)
    m = ev.metrics
    assert m.noise_mode == "oracle" and m.causal_floor is None and m.causal_floor_reference > 0
    assert m.rmse < 1e-9 < m.uncontrolled_rmse and m.u_max is None and not m.diverged
    assert m.n_steps == m.steps_evaluated == m.n_updates == 300
    assert ev.series["ctrl_x"].shape == (301,) and ev.series["ctrl_u"].shape == (300,)


def test_control_result_v1_upgrade_round_trip_and_damaged_field(tmp_path):
    import json

    from eegctl.errors import InputError
    from eegctl.results import load, save, to_json
    from eegctl.results.control import PAPER_FIGURES, ControlResult
    from tests.helpers import ROOT

    fixture = ROOT / "tests" / "fixtures" / "v1" / "control" / "result.json"
    v1 = json.loads(fixture.read_text())
    res = load(fixture)
    assert isinstance(res, ControlResult) and res.schema_version == 2 and res.noise_mode == "causal"
    assert (res.ngrc.alpha_min, res.ngrc.alpha_max, res.ngrc.n_alphas) == tuple(v1["ngrc"]["alpha_grid"])
    assert res.control.rmse == v1["control"]["rmse"] and res.model.drift_coef == tuple(v1["model"]["drift_coef"])
    assert res.phases.window.placement == v1["phases"]["window"]["placement"] and res.phases.seizures[0].stop_s == 180.0
    assert res.paper == PAPER_FIGURES and res.model.sde().drift(np.array([0.0]), None)[0] == v1["model"]["drift_coef"][0]
    path = save(tmp_path, res)
    assert load(path) == res and json.loads(path.read_text())["control"]["noise_mode"] == "causal"
    bad = to_json(res)
    bad["control"]["rmse"] = "abc"
    (tmp_path / "result.json").write_text(json.dumps(bad))
    with pytest.raises(InputError, match=r"control\.rmse must be a number, got 'abc'"):
        load(tmp_path)
