"""Open reports in headless Chromium and check them as a reader sees them.

Needs Debian's ``chromium`` (``apt-get install chromium``). Skipped with a reason where it is
absent, except in CI (environment variable ``CI`` set), where its absence is a failure.
The checker (:func:`report_helpers.check_in_browser`) is reusable for every kind of report.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from report_helpers import (  # noqa: E402
    HOSTILE,
    browser_problems,
    build_sample_report,
    check_in_browser,
    find_chromium,
)

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def chromium() -> str:
    exe = find_chromium()
    if exe is None:
        msg = ("chromium is not installed (apt-get install chromium, or set EEGCTL_CHROMIUM); "
               "the browser test of the HTML reports cannot run")
        if os.environ.get("CI"):
            pytest.fail(msg + " and CI is set: CI must install it.")
        pytest.skip(msg)
    return exe


def test_sample_report_in_browser(chromium, tmp_path):
    html_path = build_sample_report(tmp_path / "report")
    shot = tmp_path / "screenshot.png"
    info = check_in_browser(html_path, shot, hostile_text=HOSTILE,
                            full_page_path=tmp_path / "full_page.png",
                            pdf_path=tmp_path / "printed.pdf", chromium=chromium)
    assert browser_problems(info, min_images=2) == []
    assert len(info["images"]) == 2
    assert all(im["naturalWidth"] > 300 for im in info["images"])
    assert info["external_requests"] == [] and info["console_errors"] == []
    assert info["dialogs"] == [] and not info["alerted"]
    assert info["hostile_text_visible"] is True
    assert info["title"] == f"Identification: {HOSTILE}"
    assert info["requests"][0] == html_path.resolve().as_uri()
    png = shot.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert (int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")) == (1280, 900)
    assert (tmp_path / "full_page.png").stat().st_size > shot.stat().st_size
    assert info["print_break_inside"] == ["avoid", "avoid"]
    assert (tmp_path / "printed.pdf").read_bytes()[:5] == b"%PDF-"


def test_checker_catches_a_bad_page(chromium, tmp_path):
    """The checker must fail a page that loads remote content, logs errors and runs a script."""
    bad = tmp_path / "bad.html"
    bad.write_text(
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>bad</title></head><body>"
        "<h3>skipped levels</h3>"
        "<img src='http://127.0.0.1:9/remote.png' alt='remote'>"
        "<img src='missing.png' alt=''>"
        "<script>console.error('boom'); alert(1);</script>"
        "<table><tr><td>no header</td></tr></table>"
        "<div style='width:300px;overflow:hidden'><table><tr><th>wide</th>"
        + "<td>0.123456789</td>" * 40 + "</tr></table></div></body></html>",
        encoding="utf-8",
    )
    info = check_in_browser(bad, tmp_path / "bad.png", hostile_text=HOSTILE, chromium=chromium)
    problems = " | ".join(browser_problems(info))
    for expected in ("did not load", "no alt text", "left the machine", "console errors",
                     "JavaScript dialog", "forbidden elements", "external references",
                     "not visible as text", "lang", "exactly one h1", "no header cells",
                     "tables cut off"):
        assert expected in problems, (expected, problems)
    assert "http://127.0.0.1:9/remote.png" in info["external_requests"]
