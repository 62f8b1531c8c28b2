import dataclasses
import json

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.pipeline.identify import load_eeg_config, run_identify
from eegctl.results import load, to_json
from eegctl.results.identify import ChannelFit, IdentifyResult
from tests.helpers import count_calls, shared_file

REQUIRED = {"schema_version", "kind", "eegctl_version", "input", "config", "recording", "channels", "skipped",
            "provenance", "sampling"}


def test_identify_sample_result_schema(sample_edf, tmp_path):
    run = run_identify(sample_edf, channels=["FP1-F7", "T8-P8-0", "T8-P8-1"], out=tmp_path)
    res = run.result
    assert isinstance(res, IdentifyResult)
    raw = json.loads(run.result_path.read_text())
    assert set(raw) == REQUIRED and raw["schema_version"] == 2 and raw["kind"] == "identify"
    assert load(run.result_path) == res  # what was saved is what was returned
    assert len(res.input.sha256) == 64 and res.input.path == str(sample_edf) and res.input.n_channels == 23
    assert res.config["seed"] == 0 and res.config["identify"]["estimator"] == "corrected"
    assert res.skipped == {"T8-P8-1": "duplicate of T8-P8-0 (identical data)"}
    assert res.recording.channels == ("FP1-F7", "T8-P8-0", "T8-P8-1")
    ch = res.channels["FP1-F7"]
    assert isinstance(ch, ChannelFit) and ch.index == 0 and res.channels["T8-P8-0"].index == 1
    assert ch.basis == ("1", "x", "x^2", "x^3")
    assert ch.dt == 0.0625 and ch.estimator == "corrected" and ch.block_size == 16
    assert ch.window.onset_s == 100.0 and ch.window == res.recording.window
    assert ch.window.start_s == pytest.approx(100 - 600 * 0.0625)
    for part in (ch.drift, ch.diffusion):
        assert len(part.coef) == 4 and part.alpha > 0 and part.rmse_test > 0
    assert ch.equations[0].startswith("f(x) = ") and ch.equations[1].startswith("g^2(x) = ")
    assert ch.other.estimator == "paper" and len(ch.other.drift.coef) == 4
    assert ch.diagnostics.verdict in {"usable", "collapses", "blows up", "poor fit"}
    assert ch.regimes is None
    sde = ch.sde()
    assert sde.drift_coef == ch.drift.coef and sde.diffusion_coef == ch.diffusion.coef
    # channels other than the default set: a folder of its own, named after them (issue 12)
    assert run.out_dir.parent == (tmp_path / "chb00_01").resolve()
    assert run.out_dir.name.startswith("identify-FP1-F7-T8-P8-0-T8-P8-1-"), run.out_dir
    assert sorted(p.name for p in run.out_dir.iterdir() if not p.name.endswith(".csv")) == [
        "arrays.npz", "report.html", "result.json"]
    html = run.report_path.read_text()
    assert "Synthetic_eegctl_sample" not in html  # identifiers hidden by default


def test_regimes_fit_pre_ictal_and_ictal(sample_edf, tmp_path):
    cfg = load_eeg_config(data={"identify": {"regimes": True}})
    run = run_identify(sample_edf, channels=["FP1-F7"], config=cfg, out=tmp_path, report=False)
    reg = run.result.channels["FP1-F7"].regimes
    assert reg is not None and reg.skipped == {}
    assert len(reg.pre_ictal.drift.coef) == 4 and len(reg.ictal.drift.coef) == 4
    assert reg.pre_ictal.drift.coef != reg.ictal.drift.coef
    assert reg.change.drift_coef == tuple(b - a for a, b in zip(reg.pre_ictal.drift.coef, reg.ictal.drift.coef, strict=True))
    assert reg.change.diffusion_coef == tuple(
        b - a for a, b in zip(reg.pre_ictal.diffusion.coef, reg.ictal.diffusion.coef, strict=True))
    assert run.report_path is None and not (run.out_dir / "report.html").exists()
    assert load(run.result_path) == run.result


def test_regimes_without_an_onset_are_skipped_with_the_reason(make_edf, tmp_path):
    rng = np.random.default_rng(4)
    x = np.cumsum(rng.normal(size=256 * 120)) * 0.5
    path = make_edf("rec_03.edf", (40 * (x - x.mean()) / x.std())[:, None], ["C3-P3"])
    cfg = load_eeg_config(data={"identify": {"regimes": True}})
    reg = run_identify(path, config=cfg, out=tmp_path, report=False).result.channels["C3-P3"].regimes
    assert reg.pre_ictal is None and reg.ictal is None and reg.change is None
    assert reg.skipped == {"pre-ictal": "no seizure onset inside the window", "ictal": "no seizure onset inside the window"}


def test_paper_estimator_selected(sample_edf, tmp_path):
    cfg = load_eeg_config(data={"identify": {"estimator": "paper"}})
    run = run_identify(sample_edf, channels=["FP1-F7"], config=cfg, out=tmp_path, report=False)
    ch = run.result.channels["FP1-F7"]
    assert ch.estimator == "paper" and ch.other.estimator == "corrected"
    assert ch.corrections.drift == "naive" and ch.corrections.fallbacks == ()


def test_bad_channels_skipped_others_run(make_edf, tmp_path):
    rng = np.random.default_rng(3)
    n = 256 * 120
    good = np.cumsum(rng.normal(size=n)) * 0.5
    good = 40 * (good - good.mean()) / good.std()
    data = np.column_stack([good, np.full(n, 12.0), np.zeros(n)])
    path = make_edf("rec_01.edf", data, ["C3-P3", "FLAT", "ZERO"])
    run = run_identify(path, out=tmp_path / "out", report=False)
    assert set(run.result.channels) == {"C3-P3"}
    assert set(run.result.skipped) == {"FLAT", "ZERO"}
    assert "flat" in run.result.skipped["FLAT"]


def test_nothing_identifiable_is_an_error(make_edf, tmp_path):
    n = 256 * 60
    path = make_edf("rec_02.edf", np.full((n, 2), 5.0), ["A1", "A2"])
    with pytest.raises(InputError, match="no channel of rec_02.edf could be identified"):
        run_identify(path, out=tmp_path / "out", report=False)
    assert not (tmp_path / "out" / "rec_02").exists()


def test_nonfinite_samples_skip_the_channel(sample_edf, tmp_path, monkeypatch):
    import eegctl.preprocess.prepare as prep_mod

    real = prep_mod.read_recording

    def poisoned(*a, **k):
        rec = real(*a, **k)
        rec.data[10:20, 0] = np.nan
        return rec

    monkeypatch.setattr(prep_mod, "read_recording", poisoned)
    run = run_identify(sample_edf, channels=["FP1-F7", "F7-T7"], out=tmp_path, report=False)
    assert "non-finite" in run.result.skipped["FP1-F7"]
    assert "F7-T7" in run.result.channels


@pytest.mark.parametrize("parts, report", [(("chbmit", "chb01_03_NonSeizure.edf"), True),
                                           (("eegmmidb", "S001R03.edf"), False)])
def test_identify_real_recordings(parts, report, tmp_path):
    """Every EEG channel of each real recording (the 64-channel report is rendered below)."""
    path = shared_file(*parts)
    run = run_identify(path, out=tmp_path, report=report)
    assert run.result_path.is_file() and (run.report_path is None) != report
    res = run.result
    assert len(res.channels) + len(res.skipped) == len(res.recording.channels)
    assert res.recording.seizures == ()
    assert "no seizure" in res.recording.window.placement


def test_identify_real_edf_plus_report(tmp_path):
    run = run_identify(shared_file("eegmmidb", "S001R03.edf"), channels=["Fc5.", "Cz..", "Iz.."], out=tmp_path)
    html = run.report_path.read_text()
    assert "Fc5." in html and "Iz.." in html and "</html>" in html


def _assert_close(a, b, path="result"):
    """Equal structure, strings and verdicts; floats equal up to rounding (the block average
    of the channels is one BLAS call whose summation order depends on how many there are)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _assert_close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            _assert_close(u, v, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert b == pytest.approx(a, rel=1e-6, abs=1e-12), path
    else:
        assert a == b, path


def test_channel_result_does_not_depend_on_the_other_channels(sample_edf, tmp_path):
    """A channel's diagnostics (a seeded simulation) come from a stream keyed by its label:
    identifying it alone or among others, first or not, gives the same result."""
    alone = run_identify(sample_edf, channels=["F7-T7"], out=tmp_path / "a", report=False, save_arrays=False)
    many = run_identify(sample_edf, channels=["FP1-F7", "F7-T7"], out=tmp_path / "b", report=False, save_arrays=False)
    a = to_json(dataclasses.replace(alone.result.channels["F7-T7"], index=0))
    chans = many.result.channels
    b = to_json(dataclasses.replace(chans["F7-T7"], index=0))
    _assert_close(a, b)
    assert a["diagnostics"]["wasserstein"] != chans["FP1-F7"].diagnostics.wasserstein


def test_input_is_hashed_once_and_opened_by_mne_once(sample_edf, tmp_path, monkeypatch):
    """One identify run: one SHA-256 of the input, one MNE reader (the header's, reused for the samples)."""
    import mne

    import eegctl.pipeline.identify as pipeline

    calls = count_calls(monkeypatch, (mne.io, "read_raw_edf", "open"), (pipeline, "file_sha256", "hash"))
    run = run_identify(sample_edf, channels=["FP1-F7"], out=tmp_path, report=False)
    assert calls == {"open": 1, "hash": 1}
    calls.clear()
    run_identify(sample_edf, channels=["FP1-F7"], out=tmp_path / "b", report=False, sha256=run.result.input.sha256)
    assert calls == {"open": 1}  # a known hash is not recomputed


def test_identify_recording_writes_nothing(sample_edf, tmp_path, monkeypatch):
    from eegctl.io import read_info
    from eegctl.pipeline.identify import identify_recording

    monkeypatch.chdir(tmp_path)
    result, arrays = identify_recording(read_info(sample_edf), channels=["FP1-F7"], sha256="given")
    assert isinstance(result, IdentifyResult) and result.input.sha256 == "given"
    assert "ch0/simulated" in arrays and list(tmp_path.iterdir()) == []


def test_report_wording_names_estimators_and_targets(sample_edf, tmp_path):
    """Issue 12 item 6: the paper's method is not the paper's coefficients; targets are data."""
    import html as html_mod

    import pandas as pd

    run = run_identify(sample_edf, channels=["FP1-F7"], out=tmp_path)
    text = html_mod.unescape(run.report_path.read_text())
    assert "f (naive estimator (the paper's method))" in text and "f (paper, reported)" in text
    assert "f (paper)" not in text and "g^2 (paper)" not in text
    assert "The seizure starts at 100 s and ends at 180 s (from" in text and "100 s (180 s)" not in text
    assert "(1 rows)" not in text
    csv = pd.read_csv(run.out_dir / "series-FP1-F7.csv")
    assert {"dxdt_target", "dx2dt_target"} <= set(csv.columns) and "f_true" not in csv.columns
