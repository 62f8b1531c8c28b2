import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from eegctl.report.identify_detail import detail_figures
from tests.helpers import shared_file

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


# --- issue 18: a report that scales with the channel count -------------------------------------

@pytest.fixture(scope="module")
def s001_result(tmp_path_factory):
    """The 64-channel EEGMMIDB S001R03 identified once, without a report."""
    from eegctl.pipeline.identify import run_identify

    path = shared_file("eegmmidb", "S001R03.edf")
    run = run_identify(path, out=tmp_path_factory.mktemp("s001"), report=False)
    return run.result, run.result_path


def _imgs(html: str) -> list[str]:
    import re

    return re.findall(r"<img [^>]*>", html)


def test_64_channel_report_is_one_row_per_channel_with_every_number_in_csv(run_cli, s001_result, tmp_path):
    import pandas as pd

    from eegctl.report.html import safe_filename

    result, path = s001_result
    out = tmp_path / "report.html"
    code, stdout, err = run_cli("report", path, "--out", out)
    assert code == 0, err
    html = out.read_text()
    names = list(result.channels)
    assert len(names) == 64
    # no detail section by default above DETAIL_ALL_UP_TO channels; one anchored row each
    assert "<h2 id=\"s-channel-" not in html
    for d in result.channels.values():
        assert d.equations[0].removeprefix("f(x) = ") in html
    imgs = _imgs(html)
    assert len(imgs) == 1 + 64 and sum('class="spark"' in i for i in imgs) == 64
    assert len(set(imgs)) == len(imgs)  # no duplicate image
    assert html.count('<tr id="s-row-') == 64 + len(result.skipped)
    # every number of the per-channel tables is in the CSV exports
    coefs = pd.read_csv(tmp_path / "coefficients.csv")
    diag = pd.read_csv(tmp_path / "diagnostics.csv").set_index("channel")
    fits = pd.read_csv(tmp_path / "fits.csv")
    for ch in (names[0], names[-1]):
        d = result.channels[ch]
        rows = coefs[coefs.channel == ch]
        np.testing.assert_allclose(rows.filter(like="f (corrected").iloc[:, 0], d.drift.coef)
        np.testing.assert_allclose(rows.filter(like="g^2 (naive").iloc[:, 0], d.other.diffusion.coef)
        assert diag.loc[ch, "negative_g2_fraction"] == pytest.approx(d.diagnostics.negative_g2_fraction)
        assert diag.loc[ch, "verdict"] == d.diagnostics.verdict
        alphas = fits[(fits.channel == ch) & (fits.part == "drift")]["Lasso alpha"].tolist()
        assert alphas == pytest.approx([d.drift.alpha, d.other.drift.alpha])
        csv = safe_filename(f"series-{ch}", suffix=".csv")
        assert f'<a href="{csv}">' in html
        series = pd.read_csv(tmp_path / csv)
        assert list(series.columns) == ["time_s", "x", "dxdt_target", "f_pred", "dx2dt_target", "g2_pred"]
        assert len(series) > 1000
    assert len(diag) == 64 and len(coefs) == 64 * len(result.channels[names[0]].basis)


def test_detail_sections_for_the_channels_asked(run_cli, s001_result, tmp_path):
    result, path = s001_result
    a, b = list(result.channels)[:2]
    out = tmp_path / "report.html"
    code, stdout, err = run_cli("report", path, "--out", out, "--detail", b, "--detail", a)
    assert code == 0, err
    html = out.read_text()
    for ch in (a, b):
        sid = "s-channel-" + "".join(c if c.isalnum() else "-" for c in ch.lower()).strip("-")
        assert f'<h2 id="{sid}">Channel {ch}</h2>' in html
        assert f'<a href="#{sid}">{ch}</a>' in html  # the row links to it
    assert html.count("<h2 id=\"s-channel-") == 2
    assert html.index(f"Channel {b}</h2>") < html.index(f"Channel {a}</h2>")  # in the order asked
    # overview, sparklines, each detail section's figures (its own, and its model checks')
    assert len(_imgs(html)) == 1 + 64 + detail_figures(result.channels[a]) + detail_figures(result.channels[b])
    assert detail_figures(result.channels[a]) == 2


def test_detail_of_an_unknown_channel_is_one_error_line(run_cli, s001_result, tmp_path):
    result, path = s001_result
    out = tmp_path / "report.html"
    code, stdout, err = run_cli("report", path, "--out", out, "--detail", "Fc5")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "error:" in lines[0]
    assert "'Fc5'" in lines[0] and "Fc5." in lines[0]  # a close match is offered
    assert not out.exists() and not (tmp_path / "models.csv").exists()
    code, stdout, err = run_cli("report", V1 / "control", "--out", out, "--detail", "FP1-F7")
    assert code == 2 and "identify reports" in err and not out.exists()


def test_identify_detail_flag_and_a_small_run_shows_every_channel(run_cli, sample_edf, tmp_path):
    out = tmp_path / "out"
    code, stdout, err = run_cli("identify", sample_edf, "-c", "FP1-F7", "-c", "P8-O2", "-c", "T7-P7", "--out", out)
    assert code == 0, err
    (report,) = out.rglob("report.html")
    html = report.read_text()
    assert html.count("<h2 id=\"s-channel-") == 3  # up to DETAIL_ALL_UP_TO channels: all
    code, stdout, err = run_cli("identify", sample_edf, "-c", "FP1-F7", "-c", "P8-O2", "-c", "T7-P7",
                                "--detail", "P8-O2", "--out", out)
    assert code == 0, err
    html = report.read_text()
    assert html.count("<h2 id=\"s-channel-") == 1 and "Channel P8-O2</h2>" in html
