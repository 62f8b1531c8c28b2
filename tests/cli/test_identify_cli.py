import json

from tests.helpers import shared_file


def test_identify_cli_table_and_outputs(run_cli, sample_edf, tmp_path):
    code, out, err = run_cli("identify", sample_edf, "--channel", "fp1-f7", "--out", tmp_path, "--estimator", "paper")
    assert code == 0, err
    assert "FP1-F7" in out and "verdict" in out and "report:" in out
    r = json.loads((tmp_path / "chb00_01" / "identify" / "result.json").read_text())
    assert r["config"]["identify"]["estimator"] == "paper"
    assert r["provenance"]["command_line"].startswith("eegctl")


def test_identify_cli_unknown_channel(run_cli, sample_edf, tmp_path):
    code, out, err = run_cli("identify", sample_edf, "--channel", "FP1-F9", "--out", tmp_path)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "unknown channel 'FP1-F9'" in lines[0] and "Did you mean" in lines[0]
    assert not any(tmp_path.iterdir())


def test_identify_cli_bad_choice(run_cli, sample_edf, tmp_path):
    code, out, err = run_cli("identify", sample_edf, "--estimator", "naive", "--out", tmp_path)
    assert code == 2 and "naive" in err


def test_identify_cli_short_window(run_cli, tmp_path):
    path = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    code, out, err = run_cli("identify", path, "--duration", "5", "--out", tmp_path)
    assert code == 2 and "at least 200" in err
