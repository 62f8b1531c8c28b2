"""``eegctl validate`` and ``eegctl run`` through the CLI (in-process and the console script)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

from eegctl.pipeline.validate import pipelines_dir
from tests.helpers import result_dir


def test_validate_cli(run_cli, tmp_path):
    code, out, err = run_cli("validate", "low-noise", "--seeds", "1", "--noise-mode", "causal", "--out", tmp_path)
    assert code == 0, err
    assert "S-NGRC" in out and "causal" in out and "report.html" in out.replace("\n", "")
    entry = json.loads((result_dir(tmp_path, "validate") / "result.json").read_text())["cases"]["low-noise"]["settings"][0]
    assert set(entry["models"]["sngrc"]) == {"causal"}
    assert entry["models"]["sngrc"]["causal"]["noise_mode"] == "causal"


def test_validate_cli_rejects_bad_choices(run_cli, tmp_path):
    code, _, err = run_cli("validate", "low-nosie", "--out", tmp_path)
    assert code == 2 and "low-nosie" in err
    code, _, err = run_cli("validate", "--noise-mode", "future", "--out", tmp_path)
    assert code == 2
    code, _, err = run_cli("validate", "low-noise", "--gain", "1.5", "--seeds", "1", "--out", tmp_path)
    assert code == 2 and err.startswith("error:") and "spectral radius" in err
    assert not list(tmp_path.glob("validate*"))


def test_run_pipeline_with_overrides(run_cli, tmp_path):
    toml = pipelines_dir() / "low-noise.toml"
    code, out, err = run_cli("run", toml, "--set", "n_seeds=1", "--set", "control.gain=0", "--out", tmp_path)
    assert code == 0, err
    r = json.loads((result_dir(tmp_path, "validate") / "result.json").read_text())
    assert r["config"]["cases"]["low-noise"]["control"]["gain"] == 0.0
    assert r["config"]["cases"]["low-noise"]["n_seeds"] == 1
    assert r["cases"]["low-noise"]["settings"][0]["models"]["sngrc"]["oracle"]["rmse"]["total"]["mean"] < 1e-6


def test_run_unknown_key_is_one_line_error(run_cli, tmp_path):
    toml = pipelines_dir() / "low-noise.toml"
    code, _, err = run_cli("run", toml, "--set", "control.gian=0", "--out", tmp_path)
    assert code == 2
    assert err.count("\n") == 1 and "Did you mean 'gain'" in err


def test_console_script_help():
    exe = shutil.which("eegctl", path=str(Path(sys.executable).parent))
    assert exe is not None
    proc = subprocess.run([exe, "validate", "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "Example: eegctl validate" in proc.stdout
