import json
import shutil
import subprocess
import sys

from tests.helpers import shared_file


def test_info_json_real_excerpt(run_cli):
    path = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    code, out, err = run_cli("info", path, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["path"] == str(path)
    assert d["sfreq"] == 256 and d["n_channels"] == 23 and d["duration_s"] == 41
    assert d["channels"][14] == "T8-P8-0" and d["channels"][22] == "T8-P8-1"
    assert d["seizures"] == []
    assert "identifiers" not in d


def test_info_table_eegmmidb(run_cli):
    code, out, err = run_cli("info", shared_file("eegmmidb", "S001R03.edf"))
    assert code == 0, err
    assert "64 channels at 160 Hz" in out and "EDF+" in out


def test_info_with_onset_json(run_cli):
    code, out, _ = run_cli("info", shared_file("chbmit", "chb01_03_NonSeizure.edf"), "--onset", "20", "--json")
    assert code == 0
    assert json.loads(out)["seizures"] == [{"start_s": 20.0, "stop_s": None, "source": "--onset"}]


def _one_line_error(code, out, err, needle):
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("error:") and needle in lines[0]
    assert "Traceback" not in err


def test_bad_inputs_one_line(run_cli, tmp_path):
    excerpt = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    summary = shared_file("chbmit", "chb05-summary.txt")
    _one_line_error(*run_cli("info", tmp_path / "missing.edf"), "not found")
    _one_line_error(*run_cli("info", summary), "not an EDF")
    trunc = tmp_path / "t.edf"
    trunc.write_bytes(excerpt.read_bytes()[:100_000])
    _one_line_error(*run_cli("info", trunc), "truncated")
    _one_line_error(*run_cli("info", excerpt, "--summary", summary), "does not mention")
    _one_line_error(*run_cli("info", excerpt, "--onset", "2996"), "beyond the end")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.edf"]  # nothing written


def test_version_and_help(run_cli):
    code, out, _ = run_cli("--version")
    assert code == 0 and out.startswith("eegctl ")
    code, out, _ = run_cli("info", "--help")
    assert code == 0 and "Example: eegctl info" in out


def test_console_script_installed():
    exe = shutil.which("eegctl") or str(__import__("pathlib").Path(sys.executable).with_name("eegctl"))
    res = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.startswith("eegctl ")


def test_info_default_channels_are_what_identify_models(run_cli):
    """``default_channels`` of ``info --json`` is the set identify models: the duplicated
    ``T8-P8-1`` (identical data, skipped by identify) is not in it (issue 12, item 11)."""
    path = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    code, out, err = run_cli("info", path, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["default_channels"] == [c for c in d["channels"] if c != "T8-P8-1"]
