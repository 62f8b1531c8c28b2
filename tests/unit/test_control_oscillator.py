"""Control on the oscillator class: two-step inverse law, oracle exactness, the law's causal floor (issue 13, item 8).

Plants: Van der Pol in Liénard form with velocity noise (an exact member of the oscillator class),
additive and multiplicative. With one substep the sampled plant's step is a cubic polynomial of
the state, so the S-NGRC is exact; with the model's stable substeps it is an approximation.
Targets are "reachable": trajectories of the same plant from the control start (other noise).
"""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.control.oscillator import SampledPlant, TwoStepInverse, run_two_step, simulate_plant
from eegctl.control.oscillator_phases import train_oscillator_ngrc
from eegctl.errors import ConfigError, ModelError
from eegctl.evaluate.metrics import causal_floor
from eegctl.model import NGRC
from tests.osc_helpers import vdp_lienard

N_STEPS = 300


def _trained(plant: SampledPlant, seed: int):
    rng = np.random.default_rng(seed)
    return train_oscillator_ngrc(plant, 1.0, 0.0, train_steps=600, validate_steps=150, law="uniform", amplitude=5.0,
                                 rng_u=rng, rng_w=rng, bound=1e3), rng


def _episodes(plant: SampledPlant, seed: int, settings):
    """Train once, then control from the end of the training run toward a reachable target (the same target and
    noise draws for every (mode, k) of ``settings``); returns {(mode, k): (e, floor, run)}."""
    tr, rng = _trained(plant, seed)
    X0, Xm1 = np.array([tr.x[-1], tr.v[-1]]), np.array([tr.x[-2], tr.v[-2]])
    # a reachable target that starts off the controlled state, so that the gain k acts
    target = simulate_plant(plant, X0[0] + 0.02, X0[1], np.zeros(N_STEPS + 1), rng.standard_normal(N_STEPS + 1),
                            bound=1e3)
    xi = rng.standard_normal(N_STEPS)
    out = {}
    for mode, k in settings:
        run = run_two_step(TwoStepInverse.from_model(tr.model, gain=k, noise_mode=mode), plant, X0, Xm1, target.x, xi,
                           bound=1e3)
        assert run.diverged_at == -1
        e = run.x - target.x[: N_STEPS + 1]
        out[mode, k] = e, float(causal_floor(e[1:2], run.floor_c[:, None], k)["total"]), run
    return out


def _episode(plant: SampledPlant, seed: int, mode: str, k: float):
    return _episodes(plant, seed, [(mode, k)])[mode, k]


PLANTS = {
    "additive, Euler": (lambda: SampledPlant(vdp_lienard(omega=2.0, sigma=0.5), 0.02, 1)),
    "multiplicative, Euler": (lambda: SampledPlant(vdp_lienard(omega=2.0, sigma=0.5, multiplicative=True), 0.02, 1)),
}


@pytest.mark.parametrize("name", list(PLANTS))
def test_exact_member_model_is_exact(name):
    tr, _ = _trained(PLANTS[name](), 0)
    s = tr.summary
    assert s.alpha_at_grid_bottom and s.one_step_rmse < 1e-9
    assert s.W_u == pytest.approx(s.W_u_exact, rel=1e-8) and s.W_n == pytest.approx(1.0, rel=1e-8)
    assert abs(tr.extra.W_u_x) < 1e-9 and abs(tr.extra.W_n_x) < 1e-9  # nothing but v receives u and the noise


@pytest.mark.parametrize("name", list(PLANTS))
@pytest.mark.parametrize("k", [0.0, 0.5])
def test_oracle_meets_reachable_targets_exactly(name, k):
    for seed in range(3):
        e, _, run = _episode(PLANTS[name](), seed, "oracle", k)
        # x_(t0+1) is fixed by the start state; from x_(t0+2) on e_(i+2) = k e_(i+1) exactly
        assert np.max(np.abs(e[2:] - k * e[1:-1])) <= 1e-6, (seed, np.max(np.abs(e[2:] - k * e[1:-1])))
        if k == 0.0:
            assert np.max(np.abs(e[2:])) <= 1e-6
        assert run.updated.all() and not run.saturated.any()


@pytest.mark.parametrize("name", list(PLANTS))
@pytest.mark.parametrize("k", [0.0, 0.5])
def test_causal_lands_on_the_floor_of_the_law(name, k):
    ratios = []
    for seed in range(6):
        e, floor, run = _episode(PLANTS[name](), seed, "causal", k)
        ratios.append(np.sqrt(np.mean(e[2:] ** 2)) / floor)
        # one semi-implicit Euler substep (x <- x + (v + F dt) dt): the velocity noise reaches x two steps later
        # as dt * eta * (1 + dt dF/dv), dF/dv = mu (1 - x^2) (mu = 1) for Van der Pol (F is linear in v)
        dt, x1 = 0.02, run.x[1:-1]
        np.testing.assert_allclose(run.floor_c, dt * run.eta[:-1] * (1 + dt * (1 - x1**2)), rtol=1e-9, atol=1e-15)
    # exact model: the causal error IS the floor recursion, to rounding, on every seed
    np.testing.assert_allclose(ratios, 1.0, atol=1e-6)


def test_causal_floor_with_the_stable_substeps():
    """The model's own substeps (not a cubic flow: the S-NGRC is approximate): on the floor within 1 %."""
    plant = SampledPlant(vdp_lienard(omega=2.0, sigma=0.5, multiplicative=True), 0.0625, None)
    settings = [(m, k) for m in ("causal", "oracle") for k in (0.0, 0.5)]
    runs = [_episodes(plant, seed, settings) for seed in range(10)]
    for k in (0.0, 0.5):
        ratios = [np.sqrt(np.mean(r["causal", k][0][2:] ** 2)) / r["causal", k][1] for r in runs]
        assert abs(np.median(ratios) - 1) <= 0.01 and min(ratios) >= 0.99, ratios
        # oracle: not exact (the S-NGRC's one-step error, ~1e-5 here), but an order of magnitude below the floor
        # (measured 0.04-0.05 of it with 600 training steps)
        oracle_rel = [np.sqrt(np.mean(r["oracle", k][0][2:] ** 2)) / r["oracle", k][1] for r in runs]
        assert max(oracle_rel) <= 0.1, oracle_rel


def _exact_controller_run(plant: SampledPlant, X0, x_des, xi, k):
    """The ideal causal two-step law with the plant's own flow as its model (no S-NGRC)."""
    from scipy.optimize import brentq

    b, dt = plant.system.input_gain, plant.dt
    x, v, eta = [X0[0]], [X0[1]], []
    for i in range(len(xi)):
        x1, v1 = (a[0] for a in plant.flow([x[i]], [v[i]]))
        goal = x_des[i + 2] + k * (x1 - x_des[i + 1])

        def miss(u, x1=x1, v1=v1, goal=goal):
            return plant.flow([x1], [v1 + b * dt * u])[0][0] - goal

        u = brentq(miss, -2e3, 2e3, xtol=1e-13)
        eta.append(plant.noise(x[i], v[i], xi[i]))
        x.append(x1)
        v.append(v1 + b * dt * u + eta[-1])
    return np.array(x), np.array(v), np.array(eta)


def test_floor_is_the_error_of_the_ideal_causal_law():
    """The floor recursion equals the error of the causal law run with the exact (nonlinear, substepped) flow."""
    from eegctl.control.oscillator import floor_increments

    plant = SampledPlant(vdp_lienard(mu=2.0, omega=2.0, sigma=0.8, multiplicative=True), 0.0625, None)
    rng = np.random.default_rng(3)
    n = 150
    target = simulate_plant(plant, 1.5, 0.0, np.zeros(n + 1), rng.standard_normal(n + 1), bound=1e3).x
    for k in (0.0, 0.6):
        x, v, eta = _exact_controller_run(plant, (1.4, 0.3), target, rng.standard_normal(n), k)
        e = x - target[: n + 1]
        c = floor_increments(plant, x, v, eta)
        floor = float(causal_floor(e[1:2], c[:, None], k)["total"])
        assert np.sqrt(np.mean(e[2:] ** 2)) == pytest.approx(floor, rel=1e-7)
        assert not np.allclose(c, plant.dt * eta[:-1], rtol=1e-3)  # the substepped flow is not dt * eta


def test_law_refuses_unusable_models():
    plant = SampledPlant(vdp_lienard(), 0.02, 1)
    tr, _ = _trained(plant, 0)
    with pytest.raises(ConfigError, match="spectral radius"):
        TwoStepInverse.from_model(tr.model, gain=1.0)
    rng = np.random.default_rng(0)
    X = rng.standard_normal((300, 1))
    one_d = NGRC().fit(X, rng.standard_normal((300, 1)), rng.standard_normal((300, 1)))
    with pytest.raises(ConfigError, match=r"\(x, v\)"):
        TwoStepInverse.from_model(one_d)
    run = simulate_plant(plant, 1.0, 0.0, np.zeros(400), rng.standard_normal(400), bound=1e3)
    XV = np.column_stack((run.x, run.v))
    blind = NGRC().fit(XV, np.zeros((401, 2)), np.column_stack((np.zeros(400), run.eta)))  # never saw an input
    with pytest.raises(ModelError, match="perturbation too weak"):
        TwoStepInverse.from_model(blind)


def test_saturation_and_trigger_are_counted():
    plant = SampledPlant(vdp_lienard(omega=2.0, sigma=0.5), 0.02, 1)
    tr, rng = _trained(plant, 1)
    X0, Xm1 = np.array([tr.x[-1], tr.v[-1]]), np.array([tr.x[-2], tr.v[-2]])
    x_des = np.zeros(N_STEPS + 2)
    law = TwoStepInverse.from_model(tr.model, u_max=2.0, trigger=0.05)
    run = run_two_step(law, plant, X0, Xm1, x_des, rng.standard_normal(N_STEPS), bound=1e3)
    assert np.nanmax(np.abs(run.u)) <= 2.0 and run.saturated.any()
    assert 0 < run.updated.sum() < N_STEPS
