"""Every command's real report, opened in headless Chromium as a reader would."""

from __future__ import annotations

import os

import pytest
from report_helpers import browser_problems, check_in_browser, find_chromium

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def chromium() -> str:
    exe = find_chromium()
    if exe is None:
        msg = "chromium is not installed (apt-get install chromium); the report browser tests cannot run"
        if os.environ.get("CI"):
            pytest.fail(msg + " and CI is set: CI must install it.")
        pytest.skip(msg)
    return exe


@pytest.fixture(scope="module")
def reports(sample_edf, tmp_path_factory) -> dict:
    from eegctl.pipeline.batch import run_batch
    from eegctl.pipeline.control import run_control
    from eegctl.pipeline.identify import run_identify
    from eegctl.pipeline.validate import run_validate

    out = tmp_path_factory.mktemp("reports")
    ident = run_identify(sample_edf, channels=["FP1-F7", "F7-T7"], out=out)
    ctrl = run_control(sample_edf, "FP1-F7", model=ident.result_path, out=out)
    validate_run = run_validate(["low-noise"], seeds=1, out_dir=out)
    return {
        "identify": ident.report_path,
        "control": ctrl.report_path,
        "validate": validate_run.report_path,
        "batch": run_batch([sample_edf], channels=["FP1-F7"], out=out, n_workers=1).report_path,
    }


@pytest.mark.parametrize("kind", ["identify", "control", "validate", "batch"])
def test_report_in_browser(kind, reports, chromium, tmp_path):
    html = reports[kind]
    info = check_in_browser(html, tmp_path / f"{kind}.png", full_page_path=tmp_path / f"{kind}-full.png", chromium=chromium)
    assert browser_problems(info, min_images=1) == []  # includes: no table cut off at 1280 px
    assert info["clipped_tables"] == [] and info["client_width"] == 1280
    assert all(im["naturalWidth"] > 0 for im in info["images"])
    assert info["external_requests"] == [] and info["console_errors"] == []
    assert (tmp_path / f"{kind}.png").stat().st_size > 10_000
    text = html.read_text()
    assert "Summary" in text and "Provenance" in text


def test_64_channel_report_in_browser(chromium, eegmmidb_s001, tmp_path):
    """The shared 64-channel S001R03 (issue 18): one compact row per channel and the detail of
    one, every image loaded, no table cut off, every in-page link has its target, a few MB."""
    import re

    from eegctl.pipeline.identify import run_identify

    run = run_identify(eegmmidb_s001, out=tmp_path / "out", detail=["Cz.."])
    html_path = run.report_path
    info = check_in_browser(html_path, tmp_path / "s001.png", full_page_path=tmp_path / "s001-full.png",
                            pdf_path=tmp_path / "s001.pdf", chromium=chromium)
    assert browser_problems(info, min_images=66) == []
    assert info["clipped_tables"] == [] and info["client_width"] == 1280
    assert len(info["images"]) == 1 + 64 + 2  # overview, sparklines, Cz..'s figure and its model checks
    assert all(im["naturalWidth"] > 0 for im in info["images"])
    assert info["external_requests"] == [] and info["console_errors"] == []
    text = html_path.read_text()
    ids = set(re.findall(r' id="([^"]+)"', text))
    links = re.findall(r'href="#([^"]+)"', text)
    assert "s-channel-cz" in links and set(links) <= ids
    assert html_path.stat().st_size < 6e6
    assert (tmp_path / "s001.pdf").read_bytes()[:5] == b"%PDF-"
