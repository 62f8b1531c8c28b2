"""``eegctl control --model-class oscillator`` on the bundled sample: phases, typed result, report, CLI.

The oscillator identification is replaced (at its one seam, ``identify_oscillator``) by a known
plant, a damped linear oscillator with velocity noise: its flow is linear, so the S-NGRC on (x, v)
is exact even with the stable substeps, and the oracle/floor statements hold to rounding on the
real phase layout of the sample.
"""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.pipeline import control_oscillator
from eegctl.pipeline.control import run_control
from eegctl.pipeline.identify import load_eeg_config
from eegctl.results import load
from eegctl.results.control import ControlResult
from eegctl.results.oscillator import OscillatorCorrection, OscillatorFit
from eegctl.simulate.oscillator import OscillatorSDE
from tests.helpers import ROOT

SAMPLE = ROOT / "data" / "chb00_01.edf"
# a 1.5 Hz rhythm damped at 2 / s with G^2 = 4 (normalized units^2 / s^3), b = 1
PLANT = OscillatorSDE(np.array([-(2 * np.pi * 1.5) ** 2, -2.0]), ((1, 0), (0, 1)), np.array([4.0]), ((0, 0),))
FIT = OscillatorFit(dt=0.0625, block_size=16, force_terms=("x", "v"), diff2_terms=("1",),
                    force_coef=tuple(PLANT.force_coef), diff2_coef=(4.0,), selected=(True, True), lasso_alpha=0.0,
                    equations=PLANT.equations(), correction=OscillatorCorrection("test", 0, True, 0.001, (), ()),
                    natural_hz=1.5, damping_rate=1.0)


@pytest.fixture()
def known_plant(monkeypatch):
    calls = []

    def fake(x, dt, cfg, *, block_size, name):
        calls.append((name, block_size))
        return control_oscillator.PlantChoice(kept="oscillator", fit=FIT, source="a known plant (test)")

    monkeypatch.setattr(control_oscillator, "identify_oscillator", fake)
    return calls


def _run(tmp_path, mode, **control):
    cfg = load_eeg_config(data={"identify": {"model_class": "oscillator"},
                                "control": {"noise_mode": mode, "u_max": float("inf"), **control}})
    return run_control(SAMPLE, "P8-O2", config=cfg, out=tmp_path)


def test_oracle_exact_and_causal_on_the_floor(known_plant, tmp_path):
    oracle, causal = _run(tmp_path, "oracle"), _run(tmp_path, "causal")
    assert known_plant == [("P8-O2", 16), ("P8-O2", 16)]
    for run in (oracle, causal):
        r = run.result
        assert r.model_class == "oscillator" and r.oscillator is not None
        assert r.oscillator.plant.equations == PLANT.equations() and r.oscillator.plant.substeps == PLANT.default_substeps(0.0625)
        assert r.ngrc.one_step_rmse < 1e-9 and r.ngrc.W_u == pytest.approx(0.0625, rel=1e-6)
        assert r.control.n_steps == 100 and r.control.steps_evaluated == 100 and not r.control.diverged
        assert "1-D fit" in r.model.source  # the 1-D model is kept for comparison only
    o, c = oracle.result.control, causal.result.control
    assert o.noise_mode == "oracle" and o.causal_floor is None and o.rmse <= 1e-6
    assert c.noise_mode == "causal" and c.rmse_over_floor == pytest.approx(1.0, abs=1e-6)
    assert c.rmse < c.uncontrolled_rmse and "two-step law" in c.floor_definition
    # the floor is a factor ~dt below the velocity noise: its stationary value agrees within sampling error
    assert 0.5 < c.causal_floor / causal.result.oscillator.expected_floor < 1.5


def test_result_round_trips_and_report_renders(known_plant, tmp_path):
    run = _run(tmp_path, "causal", gain=0.5)
    loaded = load(run.result_path)
    assert isinstance(loaded, ControlResult) and loaded.oscillator == run.result.oscillator
    assert loaded.oscillator.plant.sde().equations() == PLANT.equations()
    html = run.report_path.read_text()
    assert "Oscillator plant and two-step law" in html and "two-step inverse" in html and "s^2" in html
    assert (run.report_path.parent / "oscillator-series.csv").is_file()


def test_old_control_results_load_as_1d():
    res = load(ROOT / "tests" / "fixtures" / "v1" / "control" / "result.json")  # written before the oscillator class
    assert isinstance(res, ControlResult) and res.model_class == "1d" and res.oscillator is None


def test_cli_model_class_oscillator(known_plant, run_cli, tmp_path):
    code, out, err = run_cli("control", SAMPLE, "-c", "P8-O2", "--model-class", "oscillator", "--u-max", "inf",
                             "--out", tmp_path, "--no-report")
    assert code == 0, err
    assert "model class: oscillator (two-step law)" in out and "causal floor" in out
    code, out, err = run_cli("control", SAMPLE, "-c", "P8-O2", "--model-class", "pendulum", "--out", tmp_path)
    assert code == 2 and "pendulum" in err
