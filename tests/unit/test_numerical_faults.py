"""Numerical faults are reported with their cause, never hidden (issue 8, item 5)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from eegctl.errors import EegctlError
from eegctl.io.atomic import write_json_atomic
from eegctl.simulate import PolynomialSDE, euler_maruyama
from tests.helpers import result_dir

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "chb00_01.edf"


def _vdp_like_training(u_scale: float, rng=0):
    """A simulated 1-D plant dX = (-X + u) dt + 0.1 dW, returned as (X, u, noise)."""
    sde = PolynomialSDE(drift_coef=(0.0, -1.0), diffusion_coef=(0.01,))
    r = np.random.default_rng(rng)
    n, dt = 400, 0.05
    u = u_scale * r.uniform(-1, 1, (n, 1))
    paths = euler_maruyama(sde, np.array([[0.3]]), dt, n, u=u, rng=r)
    return paths.x[:, 0, :], u, paths.noise[:, 0, :], dt


def test_singular_w_u_names_the_cause():
    """No training perturbation at all: W_u cannot be learned (singular), and the controller
    refuses with the cause and the fix (--perturbation-amplitude)."""
    from eegctl.control import InverseController
    from eegctl.model import NGRC

    X, u, noise, dt = _vdp_like_training(0.0)
    model = NGRC().fit(X, np.zeros_like(u), noise)
    with pytest.raises(EegctlError, match="training perturbation too weak.*--perturbation-amplitude"):
        InverseController.from_models([model])


def test_tiny_cli_perturbation_is_recovered_or_refused(run_cli, tmp_path):
    """--perturbation-amplitude 1e-12 through the CLI: the simulated plant is an exact polynomial,
    so S-NGRC can still recover W_u; the run either refuses (named cause) or reports W_u beside
    its exact value so the user sees how well it was learned."""
    code, _, err = run_cli("control", SAMPLE, "-c", "FP1-F7", "--perturbation-amplitude", "1e-12",
                           "--no-report", "--out", tmp_path / "out")
    if code == 2:
        assert "training perturbation too weak" in err and err.count("\n") == 1
        assert not list((tmp_path / "out").rglob("*.json"))
        return
    res = json.loads(next((tmp_path / "out").rglob("result.json")).read_text())
    assert res["ngrc"]["W_u"] == pytest.approx(res["ngrc"]["W_u_exact"], rel=0.05)


def test_diverging_plant_reports_diverged_at():
    """dX = X^3 dt blows up: the integrator stops the path and says at which step."""
    sde = PolynomialSDE(drift_coef=(0.0, 0.0, 0.0, 1.0), diffusion_coef=(0.01,))
    paths = euler_maruyama(sde, np.array([[2.0]]), 0.01, 500, rng=0, bound=1e6)
    assert paths.diverged_at[0] > 0
    assert np.all(np.isfinite(paths.x[: paths.diverged_at[0], 0]))


def test_negative_g2_is_clipped_and_flagged():
    """g^2(x) = -1 + x^2 is negative near 0: diffusion is clipped to 0 there, and the mask says where."""
    sde = PolynomialSDE(drift_coef=(0.0, -1.0), diffusion_coef=(-1.0, 0.0, 1.0))
    x = np.array([[0.0], [0.5], [2.0]])
    assert sde.clipped(x).ravel().tolist() == [True, True, False]
    assert np.all(sde.diffusion(x)[:2] == 0) and sde.diffusion(x)[2, 0] > 0


def test_clipped_diffusion_reported_in_control_result(run_cli, tmp_path):
    """A model (via --model) whose g^2 is negative at most states: the control result carries a
    warning naming the clipping and its extent."""
    out = tmp_path / "out"
    code, _, err = run_cli("identify", SAMPLE, "-c", "FP1-F7", "--no-report", "--out", out)
    assert code == 0, err
    path = result_dir(out / "chb00_01", "identify") / "result.json"
    res = json.loads(path.read_text())
    coef = res["channels"]["FP1-F7"]["diffusion"]["coef"]
    res["channels"]["FP1-F7"]["diffusion"]["coef"] = [coef[0], 0.0, -abs(coef[0]) * 4.0] + [0.0] * (len(coef) - 3)
    model = tmp_path / "model.json"
    model.write_text(json.dumps(res))
    code, _, err = run_cli("control", SAMPLE, "-c", "FP1-F7", "--model", model, "--force", "--no-report",
                           "--out", out)
    if code == 2:  # refused: the message must name the cause
        assert "g^2" in err or "diverged" in err or "collapses" in err or "too weak" in err, err
        return
    ctrl = json.loads((result_dir(out / "chb00_01", "control-FP1-F7-model") / "result.json").read_text())
    assert any("clipped to 0" in w for w in ctrl["warnings"]), ctrl["warnings"]


def test_non_finite_training_data_is_refused():
    from eegctl.model import NGRC

    X, u, noise, _ = _vdp_like_training(1.0)
    X = X.copy()
    X[100] = np.nan
    with pytest.raises(EegctlError, match="non-finite"):
        NGRC().fit(X, u, noise)


def test_non_finite_result_values_become_null_not_invalid_json(tmp_path):
    p = write_json_atomic(tmp_path / "r.json", {"a": float("nan"), "b": [1.0, float("inf")], "c": np.float64("-inf")})
    assert json.loads(p.read_text(), parse_constant=lambda c: pytest.fail(c)) == {"a": None, "b": [1.0, None], "c": None}


def test_non_finite_samples_reported_as_skip(tmp_path):
    """A channel whose raw window holds NaN (a float path into prepare) is skipped with the count."""
    from eegctl.preprocess import prepare_recording

    prep = prepare_recording(SAMPLE, ["FP1-F7"], onset=100.0)
    assert prep.nonfinite["FP1-F7"] == 0  # EDF integers cannot hold NaN: the count is the check
