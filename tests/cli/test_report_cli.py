import shutil

import numpy as np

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
