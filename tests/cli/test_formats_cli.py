"""``eegctl info`` and ``identify`` on recordings in other formats (converted with MNE's writers)."""

from __future__ import annotations

import json

from tests import format_helpers as fh


def test_info_on_brainvision_and_identify_on_fif(chb01_excerpt, tmp_path, run_cli):
    vhdr = fh.convert(chb01_excerpt, tmp_path, "brainvision")
    code, out, err = run_cli("info", vhdr, "--json")
    assert code == 0, err
    desc = json.loads(out)
    assert desc["format"] == "BrainVision" and desc["n_channels"] == 23 and desc["sfreq"] == 256.0
    assert {c["name"]: c["duplicate_of"] for c in desc["channel_details"]}["T8-P8-1"] == "T8-P8-0"
    code, out, err = run_cli("info", vhdr)
    assert code == 0 and "(BrainVision)" in out and "duplicate of T8-P8-0" in out
    fif = fh.convert(chb01_excerpt, tmp_path, "fif")
    code, out, err = run_cli("identify", fif, "--channel", "FP1-F7", "--no-report", "--out", tmp_path / "out")
    assert code == 0, err
    result = json.loads(next((tmp_path / "out").rglob("result.json")).read_text())
    assert result["input"]["format"] == "FIF" and list(result["channels"]) == ["FP1-F7"]


def test_mixed_rates_one_error_line(tmp_path, run_cli):
    path = fh.mixed_rate_edf(tmp_path / "mixed.edf")
    for argv in (("info", path), ("identify", path, "--out", tmp_path / "out")):
        code, out, err = run_cli(*argv)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and "different rates" in lines[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*.json"))


def test_control_on_eeglab(chb01_excerpt, tmp_path, run_cli):
    path = fh.convert(chb01_excerpt, tmp_path, "eeglab")
    code, out, err = run_cli("control", path, "--channel", "FP1-F7", "--onset", "20", "--out", tmp_path / "out")
    assert code == 0, err
    result = json.loads(next((tmp_path / "out").rglob("result.json")).read_text())
    assert result["input"]["format"] == "EEGLAB"
