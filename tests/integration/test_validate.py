"""Acceptance of the Van der Pol validation (issue 4 item 9), from runs on the recorded seeds.

Fast tests check each criterion on a subset (one case or the hardest grid cells); the tests
marked slow run the whole suite. Seeds come from the pipeline files (base seed 20250514),
fixed before any result was looked at.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.evaluate.vdp import ModeStats, causal_floor_window
from eegctl.pipeline.validate import load_case, run_setting, run_validate
from eegctl.pipeline.validate_config import CASES
from eegctl.report.render import render_result
from eegctl.results import load
from eegctl.results.validate import ValidateResult

V1 = Path(__file__).resolve().parents[1] / "fixtures" / "v1" / "validate"

ROBUST_CORNERS = ["sweep.sigma=[2.0]", "sweep.eps=[1.0, 0.1]"]  # the noisiest cells


def _entries(case, overrides=(), **kw):
    cfg = load_case(case, list(overrides))
    return [run_setting(cfg, s, **kw)[0] for s in cfg.settings()]


def _check_oracle(entries):
    for e in entries:
        st = e.models["sngrc"]["oracle"]
        assert st.diverged == 0
        assert st.rmse.total.mean <= 1e-6, e.params


def _check_causal(entries):
    for e in entries:
        st = e.models["sngrc"]["causal"]
        assert st.diverged == 0
        ratio = st.rmse.total.mean / e.causal_floor
        assert 1.0 - 1e-9 <= ratio <= 1.0 + 1e-6, (e.params, ratio)  # exact model: on the floor


# ------------------------------------------------------------------ fast, one per criterion
@pytest.mark.parametrize("case", CASES)
def test_oracle_k0_is_exact(case):
    ov = ["n_seeds=2", 'control.noise_modes=["oracle"]'] + (ROBUST_CORNERS if case == "robustness" else [])
    _check_oracle(_entries(case, ov, gain=0.0))


def test_ngrc_diverges_with_weak_excitation_and_sngrc_does_not():
    (e,) = _entries("ngrc-vs-sngrc", ['control.noise_modes=["causal"]'])
    ng, sn = e.models["ngrc"]["causal"], e.models["sngrc"]["causal"]
    assert ng.diverged >= 1 and len(ng.diverged_at) == ng.diverged
    assert all(s > 0 for s in ng.diverged_at)
    assert sn.diverged == 0


def test_result_schema_and_report(tmp_path):
    run = run_validate(["low-noise"], seeds=1, out_dir=tmp_path, command_line=["eegctl", "validate"])
    path = run.result_path
    assert path.name == "result.json" and path.parent.parent == tmp_path
    assert path.parent.name.startswith("validate-low-noise-n-seeds-1-")  # not the default run's folder
    assert run.report_path == path.parent / "report.html"
    r = json.loads(path.read_text())
    assert r["schema_version"] == 2 and r["kind"] == "validate" and r["eegctl_version"] and r["input"] is None
    assert set(r["config"]["cases"]) == {"low-noise"}
    case = r["cases"]["low-noise"]
    assert case["paper"]["rmse"] == 0.1654 and "note" in case["paper"]
    (entry,) = case["settings"]
    assert {"s1", "s2", "eps", "dt", "noise", "gain"} <= set(entry["params"])
    assert entry["paper_rmse"] == 0.1654 and entry["causal_floor"] > 0
    assert set(entry["models"]) == {"sngrc", "ngrc"}
    assert set(entry["models"]["sngrc"]) == {"oracle", "causal"} and set(entry["models"]["ngrc"]) == {"causal"}
    for st in (entry["models"]["sngrc"]["oracle"], entry["models"]["ngrc"]["causal"]):
        assert {"rmse", "diverged", "diverged_at", "max_abs_u", "n_updates", "one_step_rmse", "ridge_alpha"} <= set(st)
        assert set(st["rmse"]) == {"total", "x", "y"} and set(st["rmse"]["x"]) == {"mean", "std"}
    assert r["provenance"]["seeds"]["low-noise"]["base_seed"] == 20250514
    # the file reads back as the object the run returned
    assert load(path) == run.result
    (setting,) = run.result.cases["low-noise"].settings
    assert isinstance(setting.models["sngrc"]["causal"], ModeStats)
    with np.load(path.parent / "arrays.npz") as a:
        assert a["low-noise__ctrl_sngrc_causal_x"].shape == (1301, 2)
        assert a["low-noise__onestep_err_sngrc"].shape == (500, 2)
    html = (path.parent / "report.html").read_text()
    assert "Paper vs ours" in html and "causal floor" in html and "base seed 20250514" in html
    assert "expected floor" in html and "Floor definition: causal floor = RMSE over X_t0+1..X_end of the ideal" in html
    assert run.result.cases["low-noise"].base_seed == 20250514


def test_version_1_fixture_loads_and_renders(tmp_path):
    """A result.json + arrays.npz written by eegctl 0.1 (schema 1) upgrade and render."""
    res = load(V1 / "result.json")
    assert isinstance(res, ValidateResult) and res.schema_version == 2 and res.input is None
    assert set(res.cases) == {"robustness", "multiplicative"}
    assert len(res.cases["robustness"].settings) == 12 and res.cases["robustness"].paper.rmse is None
    assert res.cases["robustness"].base_seed == 20250514
    (mult,) = res.cases["multiplicative"].settings
    assert mult.paper_rmse == 0.2359 and res.cases["multiplicative"].paper.rmse == 0.2359
    ng = mult.models["ngrc"]["causal"]
    assert ng.diverged == 1 and ng.diverged_at == [59] and ng.rmse.total.mean is None
    assert mult.models["sngrc"]["oracle"].causal_floor is None
    assert mult.models["sngrc"]["causal"].causal_floor == pytest.approx(mult.causal_floor)
    out = render_result(V1 / "result.json", tmp_path / "report.html")
    html = out.read_text()
    assert "Robustness over noise level" in html and "diverges at control step 59" in html
    assert "Floor definition: not recorded (eegctl &lt;= 0.1): stationary floor" in html  # v1: the old floor, named
    assert "Paper vs ours" in html and "0.2359" in html


def test_damaged_result_names_the_field(tmp_path):
    data = json.loads((V1 / "result.json").read_text())
    data["cases"]["multiplicative"][0]["models"]["sngrc"]["causal"]["diverged"] = "two"
    (tmp_path / "result.json").write_text(json.dumps(data))
    with pytest.raises(InputError, match=r"cases\.multiplicative\.settings\[0\]\.models\.sngrc\.causal\.diverged must be an integer"):
        load(tmp_path / "result.json")


def test_finite_window_floor_known_values():
    e0 = np.array([[0.3, -0.4]])
    floor_sq = np.array([0.01, 0.04])
    # k = 0: the first step already removes the initial error; the window floor is the floor
    assert causal_floor_window(0.0, e0, floor_sq, 100) == pytest.approx(np.sqrt(floor_sq.mean()))
    # no initial error, k = 0.5, one step: (1 - k^2) of the stationary floor
    assert causal_floor_window(0.5, np.zeros((1, 2)), floor_sq, 1) == pytest.approx(np.sqrt(0.75 * floor_sq.mean()))
    # no noise: the initial error decays as k^j
    k, n = 0.5, 3
    want = np.sqrt(np.mean(k ** (2 * np.arange(1, n + 1))) * np.mean(e0**2))
    assert causal_floor_window(k, e0, np.zeros(2), n) == pytest.approx(want)


# ------------------------------------------------------------------------------- full suite
@pytest.mark.slow
def test_full_suite_acceptance(tmp_path):
    r = run_validate(out_dir=tmp_path / "k05").result
    for case in CASES:
        _check_causal(r.cases[case].settings)
    assert len(r.cases["robustness"].settings) == 12
    ng = r.cases["ngrc-vs-sngrc"].settings[0].models["ngrc"]["causal"]
    assert ng.diverged >= 1
    r0 = run_validate(out_dir=tmp_path / "k0", gain=0.0, noise_mode="oracle").result
    for case in CASES:
        _check_oracle(r0.cases[case].settings)


def test_robustness_heatmaps_show_rmse_over_floor(tmp_path):
    """The robustness section shows what the controller achieves (RMSE / floor) beside the raw RMSE."""
    import pandas as pd

    run = run_validate(["robustness"], seeds=1, noise_mode="causal", out_dir=tmp_path,
                       overrides=["sweep.sigma=[0.5, 2.0]", "sweep.eps=[1.0]"])
    html = run.report_path.read_text()
    assert "RMSE divided by the causal floor" in html and "raw total, x and y RMSE" in html
    csv = next(run.report_path.parent.glob("*robustness*.csv"))
    df = pd.read_csv(csv)
    np.testing.assert_allclose(df["total / floor"], df["total"] / df["floor"])
    np.testing.assert_allclose(df["total / floor"], 1.0, rtol=1e-6)  # S-NGRC causal: on the floor
