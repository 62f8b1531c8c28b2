"""Messages name what the user typed (issue 12, item 8): a bad value given as a flag names the
flag (``--gain``); the same value from a pipeline file or ``--set`` names the key."""

from __future__ import annotations

import pytest

from tests.helpers import ROOT

SAMPLE = ROOT / "data" / "chb00_01.edf"
PIPELINE = ROOT / "pipelines" / "ngrc-vs-sngrc.toml"
CONTROL = ["control", SAMPLE, "-c", "FP1-F7", "--no-report"]


def _error(run_cli, *args) -> str:
    code, _, err = run_cli(*args)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


@pytest.mark.parametrize(("flag", "value", "key"), [
    ("--gain", "-1.5", "control.gain"),
    ("--u-max", "-1", "control.u_max"),
    ("--perturbation-amplitude", "0", "control.perturbation_amplitude"),
    ("--trigger", "inf", "control.trigger"),
])
def test_control_flag_named(run_cli, tmp_path, flag, value, key):
    line = _error(run_cli, *CONTROL, "--out", tmp_path, flag, value)
    assert line.startswith(f"error: {flag} ") and key not in line, line


def test_control_key_from_a_pipeline_file_named(run_cli, tmp_path):
    cfg = tmp_path / "eeg.toml"
    cfg.write_text("[control]\ngain = -1.5\n")
    line = _error(run_cli, *CONTROL, "--out", tmp_path, "--config", cfg)
    assert line.startswith("error: control.gain ") and "--gain" not in line, line


@pytest.mark.parametrize(("args", "flag"), [(["--gain", "1.5"], "--gain"), (["--dt", "-1"], "--dt")])
def test_validate_flag_named(run_cli, tmp_path, args, flag):
    line = _error(run_cli, "validate", "ngrc-vs-sngrc", "--seeds", "1", "--out", tmp_path, *args)
    assert line.startswith(f"error: {flag}"), line


@pytest.mark.parametrize(("override", "key"), [("control.gain=2", "control.gain"), ("dt=-1", "dt")])
def test_run_set_key_named(run_cli, tmp_path, override, key):
    line = _error(run_cli, "run", PIPELINE, "--set", override, "--out", tmp_path)
    assert line.startswith(f"error: {key}") and "--" not in line.split(",")[0], line


def test_identify_choice_from_a_file_names_the_key(run_cli, tmp_path):
    cfg = tmp_path / "eeg.toml"
    cfg.write_text('[identify]\nestimator = "paperr"\n')
    line = _error(run_cli, "identify", SAMPLE, "--no-report", "--out", tmp_path, "--config", cfg)
    assert "identify.estimator" in line and "Did you mean 'paper'" in line, line
