"""Acceptance of the Van der Pol validation (issue 4 item 9), from runs on the recorded seeds.

Fast tests check each criterion on a subset (one case or the hardest grid cells); the tests
marked slow run the whole suite. Seeds come from the pipeline files (base seed 20250514),
fixed before any result was looked at.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from eegctl.pipeline.validate import load_case, run_setting, run_validate
from eegctl.pipeline.validate_config import CASES

ROBUST_CORNERS = ["sweep.sigma=[2.0]", "sweep.eps=[1.0, 0.1]"]  # the noisiest cells


def _entries(case, overrides=(), **kw):
    cfg = load_case(case, list(overrides))
    return [run_setting(cfg, s, **kw)[0] for s in cfg.settings()]


def _check_oracle(entries):
    for e in entries:
        st = e["models"]["sngrc"]["oracle"]
        assert st["diverged"] == 0
        assert st["rmse"]["total"]["mean"] <= 1e-6, e["params"]


def _check_causal(entries):
    for e in entries:
        st = e["models"]["sngrc"]["causal"]
        assert st["diverged"] == 0
        ratio = st["rmse"]["total"]["mean"] / e["causal_floor"]
        assert abs(ratio - 1.0) <= 0.05, (e["params"], ratio)


# ------------------------------------------------------------------ fast, one per criterion
@pytest.mark.parametrize("case", CASES)
def test_oracle_k0_is_exact(case):
    ov = ["n_seeds=2", 'control.noise_modes=["oracle"]'] + (ROBUST_CORNERS if case == "robustness" else [])
    _check_oracle(_entries(case, ov, gain=0.0))


def test_ngrc_diverges_with_weak_excitation_and_sngrc_does_not():
    (e,) = _entries("ngrc-vs-sngrc", ['control.noise_modes=["causal"]'])
    ng, sn = e["models"]["ngrc"]["causal"], e["models"]["sngrc"]["causal"]
    assert ng["diverged"] >= 1 and len(ng["diverged_at"]) == ng["diverged"]
    assert all(s > 0 for s in ng["diverged_at"])
    assert sn["diverged"] == 0


def test_result_schema_and_report(tmp_path):
    path = run_validate(["low-noise"], seeds=1, out_dir=tmp_path, command_line=["eegctl", "validate"])
    assert path == tmp_path / "validate" / "result.json"
    r = json.loads(path.read_text())
    assert r["schema_version"] == 1 and r["kind"] == "validate" and r["eegctl_version"]
    assert set(r["config"]["cases"]) == {"low-noise"}
    (entry,) = r["cases"]["low-noise"]
    assert {"s1", "s2", "eps", "dt", "noise", "gain"} <= set(entry["params"])
    assert entry["paper"] == 0.1654 and entry["causal_floor"] > 0
    assert set(entry["models"]) == {"sngrc", "ngrc"}
    assert set(entry["models"]["sngrc"]) == {"oracle", "causal"} and set(entry["models"]["ngrc"]) == {"causal"}
    for st in (entry["models"]["sngrc"]["oracle"], entry["models"]["ngrc"]["causal"]):
        assert {"rmse", "diverged", "diverged_at", "max_abs_u", "n_updates", "one_step_rmse", "ridge_alpha"} <= set(st)
        assert set(st["rmse"]) == {"total", "x", "y"} and set(st["rmse"]["x"]) == {"mean", "std"}
    assert r["provenance"]["seeds"]["low-noise"]["base_seed"] == 20250514
    with np.load(path.parent / "arrays.npz") as a:
        assert a["low-noise__ctrl_sngrc_causal_x"].shape == (1301, 2)
        assert a["low-noise__onestep_err_sngrc"].shape == (500, 2)
    html = (path.parent / "report.html").read_text()
    assert "Paper vs ours" in html and "causal floor" in html


# ------------------------------------------------------------------------------- full suite
@pytest.mark.slow
def test_full_suite_acceptance(tmp_path):
    r = json.loads(run_validate(out_dir=tmp_path / "k05").read_text())
    for case in CASES:
        _check_causal(r["cases"][case])
    assert len(r["cases"]["robustness"]) == 12
    ng = r["cases"]["ngrc-vs-sngrc"][0]["models"]["ngrc"]["causal"]
    assert ng["diverged"] >= 1
    r0 = json.loads(run_validate(out_dir=tmp_path / "k0", gain=0.0, noise_mode="oracle").read_text())
    for case in CASES:
        _check_oracle(r0["cases"][case])
