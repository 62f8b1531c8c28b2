"""Issue 14 acceptance on the paper's VdP at the control steps 1/16, 1/64, 1/256 s (S-NGRC trained at each step).

(a) oracle control at k = 0 stays exact (<= 1e-6); (b) with u_max = inf, causal RMSE over the realized
floor within 5 % at every control rate, at the fixed closed-loop rate a = 16 ln 2 per second (k = 0.5 at
16 Hz; chosen before any run). Through the VdP validation machinery (eegctl.control.vdp), the case files of
pipelines/ with only dt, the gain and the seed count changed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from eegctl.control.rates import gain_at_rate
from eegctl.control.vdp import run_vdp_setting
from eegctl.evaluate.metrics import causal_floor, rmse
from eegctl.pipeline.validate import load_case
from eegctl.seeds import spawn

RATES = (16.0, 64.0, 256.0)
A = 16.0 * np.log(2.0)  # 1/s: k = exp(-A / 16) = 0.5 at 16 Hz
CASES = ("low-noise", "ngrc-vs-sngrc")


def _setting(case: str, rate: float, gain: float, mode: str):
    cfg = load_case(case)
    cfg = replace(cfg, dt=1.0 / rate, n_seeds=3, control=replace(cfg.control, gain=gain, u_max=np.inf,
                                                                   noise_modes=(mode,)))
    runs = run_vdp_setting(cfg, cfg.settings()[0], spawn(cfg.seed, cfg.n_seeds))
    assert len(runs.used) == 3  # no seed lost to the uncontrolled plant at this step
    return cfg, runs


def _runs(case: str, rate: float, gain: float, mode: str):
    return _setting(case, rate, gain, mode)[1].runs[("sngrc", mode)]


# Measured, not hidden: with the case grid's bottom alpha_min = 1e-12 as the last alpha tried, the low-noise
# case at 1/256 s missed the bound (max |e| 1.6e-6 at the 1.2x -> 0.8x switch, |u| ~ jump / dt there): ridge
# shrinkage of the exact model on the nearly collinear lag features (X_i, X_(i-1)) of a small step,
# proportional to the bottom (1.7e-8 at 1e-14). NGRC continues a grid whose bottom is the best downward while
# the validation error falls; the run records by how much, for every seed.
@pytest.mark.parametrize(("case", "rate"), [(c, r) for c in CASES for r in RATES])
def test_oracle_control_stays_exact_at_the_control_step(case, rate):
    cfg, runs = _setting(case, rate, 0.0, "oracle")
    run = runs.runs[("sngrc", "oracle")]
    assert not run.diverged.any()
    assert np.max(np.abs(run.e[1:])) <= 1e-6
    assert np.all(runs.ridge_alphas["sngrc"] < cfg.model.alpha_min) and np.all(runs.ridge_continued["sngrc"] > 0)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("rate", RATES)
def test_causal_rmse_is_on_the_realized_floor_at_fixed_closed_loop_rate(case, rate):
    k = float(gain_at_rate(A, 1.0 / rate))
    run = _runs(case, rate, k, "causal")
    assert not run.diverged.any()
    got = rmse(run.e)["total"]
    floor = causal_floor(run.e[0], run.noise, k)["total"]
    np.testing.assert_allclose(got / floor, 1.0, atol=0.05)
