"""``--intervals N`` and ``--antialias`` on the CLI; the sampling warning printed once (issue 13)."""

from __future__ import annotations

from eegctl.results import load
from tests.helpers import ROOT

SAMPLE = ROOT / "data" / "chb00_01.edf"


def _result(out):
    (path,) = sorted(out.glob("chb00_01/identify*/result.json"))
    return load(path.parent)


def test_intervals_in_result_and_report(run_cli, tmp_path):
    code, out, err = run_cli("identify", SAMPLE, "-c", "P8-O2", "--intervals", "20", "--out", tmp_path)
    assert code == 0, err
    res = _result(tmp_path)
    fit = res.channels["P8-O2"]
    assert res.config["identify"]["intervals"] == 20
    for part in (fit.drift, fit.diffusion):
        assert len(part.ci_low) == len(part.ci_high) == len(part.selected_frac) == len(part.coef)
        assert all(lo <= hi for lo, hi in zip(part.ci_low, part.ci_high, strict=True))
    assert fit.drift.selected_frac[1] > 0.5  # the linear drift term is kept
    html = next(tmp_path.glob("chb00_01/identify*/report.html")).read_text()
    assert "95 % block-bootstrap intervals" in html and "Sampling and aliasing" in html


def test_default_run_has_no_intervals(run_cli, tmp_path):
    code, _, err = run_cli("identify", SAMPLE, "-c", "P8-O2", "--no-report", "--out", tmp_path)
    assert code == 0, err
    fit = _result(tmp_path).channels["P8-O2"]
    assert fit.drift.ci_low == () and fit.drift.selected_frac == ()


def test_too_few_resamples_is_one_error_line(run_cli, tmp_path):
    code, _, err = run_cli("identify", SAMPLE, "--intervals", "5", "--out", tmp_path)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --intervals must be 0"), err
    assert not list(tmp_path.glob("**/result.json"))


def test_sampling_warning_printed_once_in_the_one_style(run_cli, tmp_path):
    code, _, err = run_cli("identify", SAMPLE, "--no-report", "--out", tmp_path)
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if "aliases power" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: chb00_01.edf: block averaging by 16"), err
    assert _result(tmp_path).sampling.warnings == (lines[0].removeprefix("warning: chb00_01.edf: "),)


def test_antialias_flag_filters_and_silences_the_alias_warning(run_cli, tmp_path):
    code, _, err = run_cli("identify", SAMPLE, "--antialias", "--no-report", "--out", tmp_path)
    assert code == 0, err
    res = _result(tmp_path)
    assert res.config["preprocess"]["antialias"] is True and res.sampling.antialias
    assert "aliases power" not in err
    assert max(c.aliased_db for c in res.sampling.channels.values()) < -30


def test_batch_outcome_carries_the_sampling_warning():
    from eegctl.pipeline.batch import process_recording
    from eegctl.pipeline.identify import load_eeg_config

    for antialias, expected in ((False, 1), (True, 0)):
        cfg = load_eeg_config(data={"preprocess": {"antialias": antialias}})
        outcome, rows = process_recording(str(SAMPLE), stage="identify", channels=None, config=cfg,
                                          config_hash="test")
        assert outcome.status == "done", outcome
        assert sum("aliases power" in w for w in outcome.warnings) == expected, outcome.warnings
