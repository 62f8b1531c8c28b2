"""The control pipeline on the bundled sample (data/chb00_01.edf, FP1-F7) and on real data."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from eegctl.control import plan_phases
from eegctl.errors import ConfigError, InputError, ModelError
from eegctl.identify import diagnose
from eegctl.pipeline.control import run_control
from eegctl.pipeline.eeg_config import ControlConfig
from eegctl.pipeline.identify import load_eeg_config, run_identify
from eegctl.results import load
from eegctl.results.control import ControlResult
from tests.helpers import ROOT, shared_file

SAMPLE = ROOT / "data" / "chb00_01.edf"
CH = "FP1-F7"
PAPER = {"drift": [0.0, -5.8878, 0.0, 0.0], "diffusion": [0.0, -0.1150, 4.0277, 0.0375]}


def _cfg(**control):
    return load_eeg_config(data={"control": control} if control else None)


@pytest.fixture(scope="module")
def causal(tmp_path_factory):
    return run_control(SAMPLE, CH, config=_cfg(), out=tmp_path_factory.mktemp("causal"), report=True)


@pytest.fixture(scope="module")
def oracle(tmp_path_factory):
    cfg = _cfg(noise_mode="oracle", u_max=float("inf"))
    return run_control(SAMPLE, CH, config=cfg, out=tmp_path_factory.mktemp("oracle"), report=True)


def test_outputs_written_in_both_modes(causal, oracle):
    for run, mode in ((causal, "causal"), (oracle, "oracle")):
        # the default configuration has its plain folder; another (oracle) its own, never the causal one's
        named = run.out_dir.name == f"control-{CH}" if run is causal else run.out_dir.name.startswith(f"control-{CH}-oracle-")
        assert named and run.out_dir.parent.name == "chb00_01", run.out_dir
        res = json.loads(run.result_path.read_text())
        assert res["kind"] == "control" and res["schema_version"] == 2 and res["control"]["noise_mode"] == mode
        for key in ("eegctl_version", "input", "config", "provenance", "channel", "model", "ngrc", "control", "paper"):
            assert key in res
        for key in ("rmse", "uncontrolled_rmse", "causal_floor", "amplitude_ratio", "wasserstein", "kde_overlap",
                    "max_abs_u", "rms_u", "saturated", "n_updates", "diverged", "diverged_at"):
            assert key in res["control"]
        assert res["paper"]["control_rmse"] == 0.0752 and "never used" in res["paper"]["note"]
        assert set(res["input"]) >= {"path", "sha256", "sfreq", "n_channels", "duration_s", "identifiers"}
        assert isinstance(run.result, ControlResult) and load(run.result_path) == run.result  # saved as returned
        html = run.report_path.read_text()
        assert f"{mode} mode" in html and "causal floor" in html and "0.1931" in html
        assert (run.out_dir / "arrays.npz").is_file() and (run.out_dir / "control-series.csv").is_file()


def test_causal_rmse_on_causal_floor(causal):
    c = causal.result.control
    assert c.causal_floor is not None and c.causal_floor > 0
    # the S-NGRC model of a polynomial SDE is exact: the error obeys the ideal recursion
    assert c.rmse == pytest.approx(c.causal_floor, rel=1e-9) and c.rmse >= c.causal_floor * (1 - 1e-12)
    assert "ideal causal recursion" in c.floor_definition


def test_report_says_it_sits_on_the_floor_yet_the_amplitude_grows(causal):
    c = causal.result.control
    html = causal.report_path.read_text()
    assert c.amplitude_ratio is not None and c.amplitude_ratio > 1  # the bundled sample, FP1-F7
    pct = f"{100 * (c.amplitude_ratio - 1):.0f} %"
    assert f"causal control sits on its floor, yet the controlled amplitude grew by {pct}" in html


def test_phase_c_has_its_own_figure(causal):
    html = causal.report_path.read_text()
    assert f"Phase C of {CH} alone" in html and html.count("<figure>") >= 3


def test_oracle_summary_starts_with_the_mode(oracle):
    import re

    html = oracle.report_path.read_text()
    first = re.search(r"<section class=\"summary\"[^>]*>.*?<p>(.*?)</p>", html, re.S)
    assert first is not None and first.group(1).startswith("In the idealized oracle mode"), html[:3000]


def test_control_error_below_uncontrolled(causal):
    c = causal.result.control
    assert c.rmse < c.uncontrolled_rmse
    assert not c.diverged and c.n_updates == c.n_steps == 100


def test_oracle_exact_for_k0(oracle):
    c, ng = oracle.result.control, oracle.result.ngrc
    assert c.rmse <= 1e-6
    assert c.causal_floor is None and c.causal_floor_reference > 0.05  # shown as reference
    assert ng.one_step_rmse <= 1e-8  # S-NGRC exact for a cubic polynomial SDE with the true noise
    # its best alpha was the grid's bottom, so the grid was continued below it, and the result and report say so
    assert ng.alpha_at_grid_bottom and ng.alphas_continued and ng.ridge_alpha == ng.alpha_min < 1e-12
    assert f"continued by {ng.alphas_continued} values below the configured grid" in oracle.report_path.read_text()
    assert ng.W_u == pytest.approx(oracle.result.phases.dt, rel=1e-6)
    assert any("no device" in w for w in oracle.result.warnings)


def test_oracle_at_default_bound_saturates_and_says_so(tmp_path):
    run = run_control(SAMPLE, CH, config=_cfg(noise_mode="oracle"), out=tmp_path, report=False)
    c = run.result.control
    assert c.saturated > 0 and c.max_abs_u == pytest.approx(5.0)
    assert any("bound" in w for w in run.result.warnings)


def test_gain_raises_floor_and_is_met(tmp_path):
    run = run_control(SAMPLE, CH, config=_cfg(gain=0.5, u_max=float("inf")), out=tmp_path, report=False)
    c = run.result.control
    assert c.causal_floor is not None and c.rmse == pytest.approx(c.causal_floor, rel=1e-9)
    # k = 0.5: the stationary formula is not the floor of this 100-step window; the recursion is
    stationary = np.sqrt(np.mean(np.load(run.out_dir / "arrays.npz")["ctrl_noise"] ** 2) / (1 - 0.5**2))
    assert abs(stationary / c.causal_floor - 1) > 1e-3


def test_model_is_identify_model(tmp_path, causal):
    ident = run_identify(SAMPLE, channels=[CH], out=tmp_path, report=False)
    ch = load(ident.result_path).channels[CH]
    assert causal.result.model.drift_coef == ch.drift.coef
    run = run_control(SAMPLE, CH, config=_cfg(), model=ident.result_path, out=tmp_path, report=False)
    assert run.result.control.rmse == pytest.approx(causal.result.control.rmse, rel=1e-12)
    assert run.result.model.source == str(ident.result_path.resolve())


def test_input_hashed_once_and_opened_once(tmp_path, monkeypatch):
    import mne

    import eegctl.pipeline.control as pipeline

    calls = {"open": 0, "hash": 0}

    def counted(fn, key):
        def wrapper(*args, **kwargs):
            calls[key] += 1
            return fn(*args, **kwargs)
        return wrapper

    monkeypatch.setattr(mne.io, "read_raw_edf", counted(mne.io.read_raw_edf, "open"))
    monkeypatch.setattr(pipeline, "file_sha256", counted(pipeline.file_sha256, "hash"))
    run_control(SAMPLE, CH, config=_cfg(), out=tmp_path, report=False)
    assert calls == {"open": 1, "hash": 1}


def test_control_channel_computes_without_writing(tmp_path, monkeypatch, causal):
    from eegctl.io import read_info
    from eegctl.pipeline.control import control_channel

    monkeypatch.chdir(tmp_path)
    run = control_channel(read_info(SAMPLE), CH, config=_cfg(), sha256="given")
    assert run.result.control == causal.result.control and run.result.ngrc == causal.result.ngrc
    assert run.result.input.sha256 == "given" and list(tmp_path.iterdir()) == []
    np.testing.assert_array_equal(run.arrays["ctrl_x"], np.load(causal.out_dir / "arrays.npz")["ctrl_x"])


def _paper_model(tmp_path: Path, drift=PAPER["drift"], diffusion=PAPER["diffusion"]) -> Path:
    """An identify result.json whose FP1-F7 model is replaced (diagnostics recomputed for it)."""
    ident = run_identify(SAMPLE, channels=[CH], out=tmp_path / "ident", report=False)
    res = json.loads(ident.result_path.read_text())
    x = np.load(ident.out_dir / "arrays.npz")["overview_normalized"][:, 0]
    entry = res["channels"][CH]
    entry["drift"]["coef"], entry["diffusion"]["coef"] = list(drift), list(diffusion)
    entry["diagnostics"] = diagnose(drift, diffusion, x, entry["dt"], random_state=0, n_paths=20).to_dict()
    entry["equations"] = [f"f(x) = {drift}", f"g^2(x) = {diffusion}"]
    path = tmp_path / "paper.json"
    path.write_text(json.dumps(res))
    return path


def test_degenerate_model_refused_then_forced(tmp_path):
    path = _paper_model(tmp_path)
    with pytest.raises(ModelError, match="collapses") as exc:
        run_control(SAMPLE, CH, config=_cfg(), model=path, out=tmp_path, report=False)
    msg = str(exc.value)
    assert "--force" in msg and "another channel" in msg and "of 20 simulated paths" in msg
    run = run_control(SAMPLE, CH, config=_cfg(), model=path, out=tmp_path, report=True, force=True)
    assert run.result.model.verdict == "collapses"
    assert any("degenerate" in w for w in run.result.warnings)
    assert run.result.model.clipped_fraction > 0  # g^2 < 0 for 0 < x < 0.03
    assert run.report_path.is_file()


def test_blowing_up_training_trajectory_is_a_clear_error(tmp_path):
    path = _paper_model(tmp_path, drift=[0.0, 8.0, 0.0, 0.0], diffusion=[0.01, 0.0, 0.0, 0.0])
    with pytest.raises(ModelError, match="blows up"):
        run_control(SAMPLE, CH, config=_cfg(), model=path, out=tmp_path, report=False)
    with pytest.raises(ModelError, match="diverged at step"):
        run_control(SAMPLE, CH, config=_cfg(), model=path, out=tmp_path, report=False, force=True)


def test_unknown_channel_in_model(tmp_path):
    path = _paper_model(tmp_path)
    with pytest.raises(InputError, match="no identified channel"):
        run_control(SAMPLE, "F7-T7", config=_cfg(), model=path, out=tmp_path, report=False)


def test_plan_phases_paper_and_scaled():
    cc = ControlConfig()
    ph, warn = plan_phases(cc, 1500, 600, None)
    assert (ph.target_samples, ph.train_steps, ph.control_start, ph.control_steps, ph.scale) == (500, 200, 400, 100, 1.0)
    assert warn == []
    ph, warn = plan_phases(cc, 656, 320, None)
    assert ph.scale == pytest.approx(0.64) and ph.target_samples == 320 and "scaled" in warn[0]
    whole, _ = plan_phases(replace(cc, control_steps=0), 1500, 600, 1400)
    assert whole.control_steps == 1400 - 900
    with pytest.raises(InputError, match="too short"):
        plan_phases(cc, 200, 60, None)


def test_phase_order_is_checked():
    with pytest.raises(ConfigError, match="control_start"):
        ControlConfig(train_steps=1000)


def test_no_seizure_asks_for_onset(tmp_path):
    rec = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    with pytest.raises(InputError, match="--onset"):
        run_control(rec, CH, config=_cfg(), out=tmp_path, report=False)


def test_short_real_recording_scales_phases(tmp_path):
    rec = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    cfg = load_eeg_config(data={"preprocess": {"onset": 20.0}})
    # 41 s cannot hold the paper's 1500-sample window: every phase is scaled by one factor
    run = run_control(rec, "T7-P7", config=cfg, out=tmp_path, report=False)
    assert run.result.phases.scale < 1
    assert any("scaled" in w for w in run.result.warnings)
    assert run.result.control.rmse < run.result.control.uncontrolled_rmse


def test_without_a_channel_the_most_involved_one_is_controlled(tmp_path):
    """Issue 12 item 10: FP1-F7 carries almost none of the sample's seizure; P8-O2 and F8-T8 do."""
    from eegctl.io import read_info
    from eegctl.pipeline.control import choose_channel
    from eegctl.preprocess import prepare_recording
    from eegctl.preprocess.involvement import seizure_involvement

    name, why = choose_channel(read_info(SAMPLE), _cfg())
    assert name in ("P8-O2", "F8-T8")
    assert "no --channel was given" in why and "ictal / pre-ictal power ratio" in why and " dB" in why
    # the stated reason is true: the chosen channel has the largest ratio, FP1-F7 about 0 dB
    prep = prepare_recording(SAMPLE)
    db = dict(zip(prep.ch_names, seizure_involvement(prep.raw_overview, prep.onset_index, None), strict=True))
    assert db[name] == max(db.values()) and db[name] > 10 and abs(db["FP1-F7"]) < 1
    assert f"{name} was chosen" in why and f"{db[name]:+.1f} dB" in why
    run = run_control(SAMPLE, None, config=_cfg(), out=tmp_path, report=True)
    assert run.result.channel == name and run.result.channel_choice == why
    assert run.out_dir.name == f"control-{name}" and f"{name} was chosen" in run.report_path.read_text()
    assert load(run.result_path) == run.result


def test_seizure_involvement_known_values():
    import numpy as np

    from eegctl.preprocess.involvement import seizure_involvement

    rng = np.random.default_rng(0)
    x = rng.standard_normal((2000, 3))
    x[1000:, 0] *= 10  # +20 dB
    x[:, 2] = 0.0  # flat: no ratio
    db = seizure_involvement(x, 1000)
    assert db[0] == pytest.approx(20, abs=0.5) and abs(db[1]) < 0.5 and np.isnan(db[2])
    assert seizure_involvement(x, 1000, stop=1500)[0] == pytest.approx(20, abs=0.7)
