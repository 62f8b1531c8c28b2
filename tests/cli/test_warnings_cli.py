"""One warning style (issue 12, item 7): ``warning: <recording>: ...`` on stderr, never the
logging ``eegctl: WARNING:`` style, each warning once; batch carries the clipped window."""

from __future__ import annotations

import subprocess
import sys

from tests.helpers import ROOT

SAMPLE = ROOT / "data" / "chb00_01.edf"
CLIPPED = ["--start", "200", "--duration", "100"]  # the 240 s sample ends inside the window


def test_clipped_window_warning_names_the_recording(tmp_path):
    """Through the console script (a real stderr and the CLI's logging set-up)."""
    out = subprocess.run(
        [sys.executable, "-m", "eegctl.cli.main", "identify", str(SAMPLE), "-c", "FP1-F7", "--no-report",
         *CLIPPED, "--out", str(tmp_path)], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    warnings = [ln for ln in out.stderr.splitlines() if "window" in ln and "clipped" in ln]
    assert len(warnings) == 1, out.stderr
    assert warnings[0].startswith("warning: chb00_01.edf: the analysis window"), warnings
    assert "WARNING" not in out.stderr and "eegctl:" not in out.stderr, out.stderr


def test_control_warnings_once_in_one_style(run_cli, tmp_path):
    code, _, err = run_cli("control", SAMPLE, "-c", "FP1-F7", "--noise-mode", "oracle", "--control-steps", "5000",
                           "--no-report", "--out", tmp_path)
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines and all(ln.startswith("warning: chb00_01.edf: ") for ln in lines), err
    assert len(lines) == len(set(lines)), err  # nothing printed twice
    assert any("Oracle mode" in ln for ln in lines), err


def test_batch_rows_and_outcome_carry_the_clipped_window():
    from eegctl.pipeline.batch import process_recording
    from eegctl.pipeline.identify import load_eeg_config

    for extra, clipped in (({"start": 200.0, "duration": 100.0}, True), ({}, False)):
        cfg = load_eeg_config(data={"preprocess": extra})
        outcome, rows = process_recording(str(SAMPLE), stage="identify", channels=["FP1-F7"], config=cfg,
                                          config_hash="test")
        assert outcome.status == "done", outcome
        assert outcome.window_clipped is clipped
        assert rows and all(r.window_clipped is clipped for r in rows if r.skipped is None)
