import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import shared_file  # noqa: F401

HOSTILE_FILE = "<img src=x onerror=alert(1)>"  # a file name cannot hold "/"
HOSTILE_LABEL = "<b>x</b><script>"  # EDF labels hold 16 characters


def test_hostile_names_render_as_text_and_identifiers_hidden(run_cli, make_edf, tmp_path):
    rng = np.random.default_rng(11)
    n = 256 * 100
    x = np.cumsum(rng.normal(size=(n, 2)), axis=0)
    x = 40 * (x - x.mean(0)) / x.std(0)
    src = make_edf("src.edf", x, [HOSTILE_LABEL, "C3-P3"], patient_id="PATIENT-ID-123 M 01-JAN-1990 Jane_Doe")
    hostile = tmp_path / f"{HOSTILE_FILE}.edf"
    shutil.copy(src, hostile)
    out = tmp_path / "out"
    code, stdout, err = run_cli("identify", hostile, "--out", out)
    assert code == 0, err
    reports = list(out.rglob("report.html"))
    assert len(reports) == 1 and reports[0].resolve().is_relative_to(out.resolve())
    html = reports[0].read_text()
    assert "<script" not in html.lower()
    assert "&lt;img src=x onerror=alert(1)&gt;" in html
    assert "<img src=x" not in html
    assert "&lt;b&gt;x&lt;/b&gt;&lt;script&gt;" in html
    assert "Jane_Doe" not in html and "PATIENT-ID-123" not in html
    # re-rendered with the flag, the identifiers are shown (escaped)
    code, stdout, err = run_cli("report", reports[0].parent / "result.json", "--out", tmp_path / "with-ids.html", "--show-identifiers")
    assert code == 0, err
    assert "Jane_Doe" in (tmp_path / "with-ids.html").read_text()


def test_report_cli_bad_input(run_cli, tmp_path):
    bad = tmp_path / "result.json"
    bad.write_text("{not json")
    code, out, err = run_cli("report", bad)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "error:" in err
    code, out, err = run_cli("report", tmp_path / "missing.json")
    assert code == 2


V1 = Path(__file__).resolve().parents[1] / "fixtures" / "v1"


@pytest.mark.parametrize("kind", ["identify", "control", "validate", "batch"])
def test_report_renders_the_version_1_fixtures(run_cli, kind, tmp_path):
    """A result.json written by eegctl before the typed results (schema_version 1) still renders."""
    src = V1 / kind / "result.json"
    assert json.loads(src.read_text())["schema_version"] == 1
    out = tmp_path / "report.html"
    code, stdout, err = run_cli("report", src, "--out", out)
    assert code == 0, err
    html = out.read_text()
    assert "</html>" in html and "report:" in stdout
    assert not (V1 / kind / "report.html").exists()  # the fixture folder is left as it was


def test_report_of_the_identify_fixture_shows_its_models(run_cli, tmp_path):
    out = tmp_path / "report.html"
    code, stdout, err = run_cli("report", V1 / "identify", "--out", out)
    assert code == 0, err
    html = out.read_text()
    saved = json.loads((V1 / "identify" / "result.json").read_text())
    for name, ch in saved["channels"].items():
        assert f"Channel {name}" in html and ch["equations"][0] in html
        assert ch["regimes"]["ictal"]["equations"][1] in html
    assert (tmp_path / "models.csv").is_file() and (tmp_path / "series-F8-T8.csv").is_file()


def test_report_names_an_invalid_field(run_cli, tmp_path):
    for name in ("result.json", "arrays.npz"):
        shutil.copy(V1 / "identify" / name, tmp_path / name)
    d = json.loads((tmp_path / "result.json").read_text())
    d["channels"]["FP1-F7"]["diagnostics"]["n_paths"] = "twenty"
    (tmp_path / "result.json").write_text(json.dumps(d))
    code, out, err = run_cli("report", tmp_path)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1
    assert "channels.FP1-F7.diagnostics.n_paths must be an integer, got 'twenty'" in lines[0]
    assert not (tmp_path / "report.html").exists()
