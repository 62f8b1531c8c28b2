"""Open an HTML report in headless Chromium and check it the way a reader sees it.

Talks the Chrome DevTools Protocol over ``--remote-debugging-pipe`` (file descriptors 3 and 4,
NUL-separated JSON messages), so it needs no extra Python package. Reusable for every kind of
report::

    from report_helpers import check_in_browser, browser_problems, find_chromium
    info = check_in_browser(html_path, tmp_path / "shot.png", hostile_text="<script>alert(1)</script>")
    assert not browser_problems(info), browser_problems(info)

What is recorded: every network request the page made (Network.requestWillBeSent), console
errors (Runtime.consoleAPICalled, Runtime.exceptionThrown, Log.entryAdded), JavaScript dialogs
(an ``alert`` fired by injected markup), each image's ``naturalWidth`` and alt text, elements that
must not exist (script, iframe, object, embed, form, base, external links/stylesheets), the
heading outline, and whether the hostile text is visible as text.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import queue
import re
import shutil
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

from eegctl.results.base import InputInfo, Provenance

__all__ = [
    "LOCAL_SCHEMES",
    "make_typed_result",
    "browser_problems",
    "check_in_browser",
    "find_chromium",
    "parse_html",
    "static_problems",
]

#: URL schemes that do not leave the machine.
LOCAL_SCHEMES = ("file:", "data:", "about:", "blob:", "chrome:", "chrome-error:", "devtools:")

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--no-default-browser-check",
    "--disable-extensions",
    "--disable-default-apps",
    "--disable-dev-shm-usage",
    "--disable-features=Translate,MediaRouter,OptimizationHints,AutofillServerCommunication",
    "--password-store=basic",
    "--use-mock-keychain",
    "--mute-audio",
    "--hide-scrollbars",
    "--remote-debugging-pipe",
)

_PAGE_PROBE = r"""
(() => {
  const hostile = %(hostile)s;
  const imgs = Array.from(document.images).map(i => ({
    alt: i.getAttribute('alt'), complete: i.complete, naturalWidth: i.naturalWidth,
    naturalHeight: i.naturalHeight, scheme: (i.getAttribute('src') || '').split(':')[0]}));
  const forbidden = Array.from(document.querySelectorAll(
      'script, iframe, object, embed, form, base, frame, applet, link[rel~="stylesheet"], '
      + 'link[rel~="preload"], link[rel~="import"], meta[http-equiv="refresh" i]'))
      .map(e => e.outerHTML.slice(0, 120));
  const external = Array.from(document.querySelectorAll('[src], [href]'))
      .map(e => e.getAttribute('src') || e.getAttribute('href'))
      .filter(u => /^(https?:|wss?:|ftp:)?\/\//i.test(u) || /^(https?|wss?|ftp):/i.test(u));
  const headings = Array.from(document.querySelectorAll('h1,h2,h3,h4,h5,h6'))
      .map(h => ({level: Number(h.tagName[1]), text: h.textContent.trim().slice(0, 80)}));
  const tables = Array.from(document.querySelectorAll('table'))
      .map(t => t.querySelectorAll('th').length);
  // a table is clipped when its right edge passes its box and the box does not scroll, or
  // when the box itself passes the page's right edge
  const page = document.documentElement.clientWidth;
  const clipped = Array.from(document.querySelectorAll('table')).map((t, i) => {
    const r = t.getBoundingClientRect();
    const box = t.parentElement;
    const b = box.getBoundingClientRect();
    const ox = getComputedStyle(box).overflowX;
    const scrolls = (ox === 'auto' || ox === 'scroll') && box.scrollWidth > box.clientWidth;
    const within = r.right <= Math.min(b.right, page) + 1;
    return {index: i, caption: (t.caption ? t.caption.textContent : '').slice(0, 60),
            table_right: Math.round(r.right), box_right: Math.round(b.right), page: page,
            ok: b.right <= page + 1 && (within || scrolls)};
  }).filter(t => !t.ok);
  return {
    title: document.title,
    clipped_tables: clipped,
    lang: document.documentElement.lang,
    images: imgs,
    forbidden_elements: forbidden,
    external_refs: external,
    headings: headings,
    table_header_counts: tables,
    hostile_text_visible: hostile === null ? null : document.body.innerText.includes(hostile),
    scroll_width: document.documentElement.scrollWidth,
    client_width: document.documentElement.clientWidth,
    alerted: window.__eegctl_alerted === true,
  };
})()
"""


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable (``EEGCTL_CHROMIUM`` overrides), or None."""
    env = os.environ.get("EEGCTL_CHROMIUM")
    if env:
        return env if Path(env).exists() else shutil.which(env)
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


class _Pipe:
    """CDP client over the two pipes of ``--remote-debugging-pipe``."""

    def __init__(self, to_browser: int, from_browser: int) -> None:
        self._w = to_browser
        self._r = from_browser
        self._next_id = 0
        self._responses: dict[int, dict] = {}
        self.events: queue.Queue[dict] = queue.Queue()
        self._cond = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._read_loop, daemon=True)
        self._thread.start()

    def _read_loop(self) -> None:
        buf = b""
        while True:
            try:
                chunk = os.read(self._r, 1 << 16)
            except OSError:
                chunk = b""
            if not chunk:
                with self._cond:
                    self._closed = True
                    self._cond.notify_all()
                return
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "id" in msg:
                    with self._cond:
                        self._responses[msg["id"]] = msg
                        self._cond.notify_all()
                else:
                    self.events.put(msg)

    def send(self, method: str, params: dict | None = None, *, session: str | None = None,
             timeout: float = 30.0) -> dict:
        self._next_id += 1
        mid = self._next_id
        msg: dict[str, Any] = {"id": mid, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        with self._cond:
            while mid not in self._responses:
                left = deadline - time.monotonic()
                if self._closed or left <= 0:
                    raise RuntimeError(f"no CDP answer to {method} (browser closed or timeout)")
                self._cond.wait(left)
            resp = self._responses.pop(mid)
        if "error" in resp:
            raise RuntimeError(f"CDP {method} failed: {resp['error']}")
        return resp.get("result", {})


def check_in_browser(
    html_path: str | os.PathLike,
    screenshot_path: str | os.PathLike,
    *,
    hostile_text: str | None = None,
    width: int = 1280,
    height: int = 900,
    full_page_path: str | os.PathLike | None = None,
    pdf_path: str | os.PathLike | None = None,
    timeout: float = 45.0,
    chromium: str | None = None,
) -> dict[str, Any]:
    """Load ``html_path`` in headless Chromium, probe it, save a screenshot; return findings.

    Parameters
    ----------
    html_path : path
        The report to open (as a ``file://`` URL).
    screenshot_path : path
        PNG of the first screen (``width`` x ``height`` CSS pixels): what a reader sees first.
    hostile_text : str, optional
        Text that must be visible as text (e.g. a hostile channel label).
    full_page_path : path, optional
        Also save a screenshot of the whole page.
    pdf_path : path, optional
        Also print the page to PDF (print stylesheet applied).

    Returns
    -------
    dict
        ``images`` (alt, naturalWidth, ...), ``requests`` (every URL the page asked for),
        ``external_requests`` (those that would leave the machine), ``console_errors``,
        ``dialogs`` (JavaScript dialogs opened), ``forbidden_elements``, ``external_refs``,
        ``headings``, ``table_header_counts``, ``hostile_text_visible``, ``title``, ``lang``,
        ``screenshot`` (path), ``load_event`` (bool), ``print_break_inside`` (computed
        ``break-inside`` of each figure under print media). Pass it to :func:`browser_problems`.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise FileNotFoundError("chromium not found (install Debian's 'chromium' package)")
    url = Path(html_path).resolve().as_uri()
    profile = tempfile.mkdtemp(prefix="eegctl-chromium-")
    to_r, to_w = os.pipe()  # we write to_w; chromium reads fd 3
    from_r, from_w = os.pipe()  # chromium writes fd 4; we read from_r

    def _child_fds() -> None:  # runs in the child between fork and exec
        a = fcntl.fcntl(to_r, fcntl.F_DUPFD, 10)
        b = fcntl.fcntl(from_w, fcntl.F_DUPFD, 10)
        os.dup2(a, 3)
        os.dup2(b, 4)

    stderr_file = open(os.path.join(profile, "chromium-stderr.log"), "wb")  # noqa: SIM115
    proc = subprocess.Popen(
        [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
         f"--window-size={width},{height}", "about:blank"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr_file,
        close_fds=False, preexec_fn=_child_fds,  # noqa: PLW1509 (single-threaded test helper)
    )
    os.close(to_r)
    os.close(from_w)
    cdp = _Pipe(to_w, from_r)
    requests: list[str] = []
    console_errors: list[str] = []
    dialogs: list[str] = []
    load_event = False
    try:
        target = cdp.send("Target.createTarget", {"url": "about:blank"}, timeout=timeout)
        sess = cdp.send("Target.attachToTarget",
                        {"targetId": target["targetId"], "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            cdp.send(f"{domain}.enable", session=sess)
        cdp.send("Emulation.setDeviceMetricsOverride",
                 {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                 session=sess)
        # Record alert()/confirm()/prompt() even if a dialog were suppressed somehow.
        cdp.send("Page.addScriptToEvaluateOnNewDocument", {"source": (
            "for (const f of ['alert','confirm','prompt']) { const o = window[f]; "
            "window[f] = function(...a) { window.__eegctl_alerted = true; return o.apply(this, a); }; }"
        )}, session=sess)
        # drain events caused by setup
        while not cdp.events.empty():
            cdp.events.get_nowait()
        cdp.send("Page.navigate", {"url": url}, session=sess)

        def pump(until: float, stop_on_load: bool) -> None:
            nonlocal load_event
            while time.monotonic() < until:
                try:
                    ev = cdp.events.get(timeout=0.1)
                except queue.Empty:
                    if load_event and stop_on_load:
                        return
                    continue
                m, p = ev.get("method"), ev.get("params", {})
                if m == "Network.requestWillBeSent":
                    u = p.get("request", {}).get("url", "")
                    requests.append(u[:80] + "..." if u.startswith("data:") and len(u) > 80 else u)
                elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                    console_errors.append(" ".join(
                        str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
                elif m == "Runtime.exceptionThrown":
                    d = p.get("exceptionDetails", {})
                    console_errors.append(str(d.get("exception", {}).get("description")
                                              or d.get("text")))
                elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                    e = p["entry"]
                    console_errors.append(f"{e.get('source')}: {e.get('text')} {e.get('url', '')}")
                elif m == "Page.javascriptDialogOpening":
                    dialogs.append(f"{p.get('type')}: {p.get('message')}")
                    cdp.send("Page.handleJavaScriptDialog", {"accept": True}, session=sess)
                elif m == "Page.loadEventFired":
                    load_event = True

        pump(time.monotonic() + timeout, stop_on_load=True)
        pump(time.monotonic() + 0.5, stop_on_load=False)  # late console messages / requests
        probe = cdp.send("Runtime.evaluate", {
            "expression": _PAGE_PROBE % {"hostile": json.dumps(hostile_text)},
            "returnByValue": True}, session=sess)
        if "exceptionDetails" in probe:
            raise RuntimeError(f"page probe failed: {probe['exceptionDetails']}")
        info: dict[str, Any] = dict(probe["result"]["value"])
        # print stylesheet: figures must not split across pages
        cdp.send("Emulation.setEmulatedMedia", {"media": "print"}, session=sess)
        info["print_break_inside"] = cdp.send("Runtime.evaluate", {
            "expression": "Array.from(document.querySelectorAll('figure'))"
                          ".map(f => getComputedStyle(f).breakInside)",
            "returnByValue": True}, session=sess)["result"]["value"]
        if pdf_path is not None:
            pdf = cdp.send("Page.printToPDF", {"printBackground": True}, session=sess)
            Path(pdf_path).write_bytes(base64.b64decode(pdf["data"]))
        cdp.send("Emulation.setEmulatedMedia", {"media": ""}, session=sess)
        shot = cdp.send("Page.captureScreenshot", {"format": "png"}, session=sess)
        Path(screenshot_path).parent.mkdir(parents=True, exist_ok=True)
        Path(screenshot_path).write_bytes(base64.b64decode(shot["data"]))
        if full_page_path is not None:
            metrics = cdp.send("Page.getLayoutMetrics", session=sess)
            size = metrics.get("cssContentSize") or metrics["contentSize"]
            full = cdp.send("Page.captureScreenshot", {
                "format": "png", "captureBeyondViewport": True,
                "clip": {"x": 0, "y": 0, "width": size["width"],
                         "height": min(size["height"], 16000), "scale": 1}}, session=sess)
            Path(full_page_path).write_bytes(base64.b64decode(full["data"]))
        pump(time.monotonic() + 0.2, stop_on_load=False)
        try:
            cdp.send("Browser.close", timeout=5)
        except RuntimeError:
            pass
    finally:
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        os.close(to_w)
        os.close(from_r)
        stderr_file.close()
        shutil.rmtree(profile, ignore_errors=True)
    info.update(
        url=url,
        load_event=load_event,
        requests=requests,
        external_requests=[u for u in requests if not u.startswith(LOCAL_SCHEMES)],
        console_errors=console_errors,
        dialogs=dialogs,
        screenshot=str(screenshot_path),
    )
    return info


def browser_problems(info: dict[str, Any], *, min_images: int = 0) -> list[str]:
    """List everything wrong in a :func:`check_in_browser` result (empty list: all good)."""
    problems = []
    if not info.get("load_event"):
        problems.append("the page never fired its load event")
    imgs = info.get("images", [])
    if len(imgs) < min_images:
        problems.append(f"expected at least {min_images} images, found {len(imgs)}")
    for i, im in enumerate(imgs):
        if not im.get("complete") or not im.get("naturalWidth"):
            problems.append(f"image {i} did not load (naturalWidth={im.get('naturalWidth')})")
        if not (im.get("alt") or "").strip():
            problems.append(f"image {i} has no alt text")
        if im.get("scheme") != "data":
            problems.append(f"image {i} is not embedded (src scheme {im.get('scheme')!r})")
    if info.get("external_requests"):
        problems.append(f"requests left the machine: {info['external_requests']}")
    if info.get("console_errors"):
        problems.append(f"console errors: {info['console_errors']}")
    if info.get("dialogs") or info.get("alerted"):
        problems.append(f"a JavaScript dialog opened (injected script ran): {info.get('dialogs')}")
    if info.get("forbidden_elements"):
        problems.append(f"forbidden elements in the DOM: {info['forbidden_elements']}")
    if info.get("external_refs"):
        problems.append(f"external references: {info['external_refs']}")
    if info.get("hostile_text_visible") is False:
        problems.append("the hostile text is not visible as text")
    if info.get("lang") != "en":
        problems.append(f"html lang is {info.get('lang')!r}, expected 'en'")
    levels = [h["level"] for h in info.get("headings", [])]
    if not levels or levels[0] != 1 or levels.count(1) != 1:
        problems.append(f"the page must start with exactly one h1, headings: {levels}")
    for a, b in zip(levels, levels[1:], strict=False):
        if b > a + 1:
            problems.append(f"heading level skips from h{a} to h{b}")
            break
    if any(v != "avoid" for v in info.get("print_break_inside", [])):
        problems.append(f"figures may split across printed pages: {info['print_break_inside']}")
    if any(n == 0 for n in info.get("table_header_counts", [])):
        problems.append("a table has no header cells")
    if info.get("clipped_tables"):
        problems.append(f"tables cut off at the page's right edge (neither fit nor scroll): {info['clipped_tables']}")
    if info.get("scroll_width", 0) > info.get("client_width", 1) + 1:
        problems.append(
            f"the page scrolls horizontally ({info['scroll_width']} > {info['client_width']} px)")
    return problems


# --------------------------------------------------------------------------------------------
# Static checks of the HTML source (no browser needed)
# --------------------------------------------------------------------------------------------
class _Collector(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.headings: list[int] = []
        self.text: list[str] = []
        self.style_text: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if re.fullmatch(r"h[1-6]", tag):
            self.headings.append(int(tag[1]))
        self._in_style = tag == "style"

    def handle_endtag(self, tag: str) -> None:
        if tag == "style":
            self._in_style = False

    def handle_data(self, data: str) -> None:
        (self.style_text if self._in_style else self.text).append(data)


def parse_html(html_text: str) -> _Collector:
    """Parse ``html_text``; the result has ``tags`` [(tag, attrs)], ``headings`` [levels],
    ``text`` (text nodes outside <style>) and ``style_text``."""
    c = _Collector()
    c.feed(html_text)
    c.close()
    return c


_EXTERNAL = re.compile(r"^\s*(?:[a-z][a-z0-9+.-]*:)?//", re.I)


def static_problems(html_text: str, *, hostile_text: str | None = None) -> list[str]:
    """List self-containment, safety and accessibility problems found in the HTML source."""
    doc = parse_html(html_text)
    problems = []
    tags = [t for t, _ in doc.tags]
    for bad in ("script", "iframe", "object", "embed", "base", "form"):
        if bad in tags:
            problems.append(f"<{bad}> element present")
    for tag, attrs in doc.tags:
        for key in ("src", "href", "srcset", "action", "data", "poster"):
            val = attrs.get(key)
            if val and _EXTERNAL.match(val):
                problems.append(f"external {key} on <{tag}>: {val[:80]}")
            if val and val.strip().lower().startswith("javascript:"):
                problems.append(f"javascript: URL on <{tag}>")
        if tag == "link" and "stylesheet" in (attrs.get("rel") or "").lower():
            problems.append("<link rel=stylesheet> present")
        if any(k.startswith("on") for k in attrs):
            problems.append(f"event handler attribute on <{tag}>: {sorted(attrs)}")
        if tag == "img":
            if not (attrs.get("alt") or "").strip():
                problems.append("<img> without alt text")
            if not (attrs.get("src") or "").startswith("data:image/"):
                problems.append(f"<img> not embedded as a data URI: {(attrs.get('src') or '')[:60]}")
    css = "".join(doc.style_text)
    if re.search(r"@import|url\(\s*['\"]?\s*(?:https?:)?//", css, re.I):
        problems.append("the stylesheet loads an external resource")
    html_attrs = next((a for t, a in doc.tags if t == "html"), {})
    if html_attrs.get("lang") != "en":
        problems.append(f"<html lang> is {html_attrs.get('lang')!r}, expected 'en'")
    metas = [a for t, a in doc.tags if t == "meta"]
    if not any((m.get("charset") or "").lower() == "utf-8" for m in metas):
        problems.append("no <meta charset=utf-8>")
    if not any(m.get("name") == "viewport" for m in metas):
        problems.append("no <meta name=viewport>")
    levels = doc.headings
    if not levels or levels[0] != 1 or levels.count(1) != 1:
        problems.append(f"the page must start with exactly one h1, headings: {levels}")
    for a, b in zip(levels, levels[1:], strict=False):
        if b > a + 1:
            problems.append(f"heading level skips from h{a} to h{b}")
    # every table has header cells
    depth_th: list[int] = []
    for tag, _ in doc.tags:
        if tag == "table":
            depth_th.append(0)
        elif tag == "th" and depth_th:
            depth_th[-1] += 1
    if any(n == 0 for n in depth_th):
        problems.append("a <table> has no <th> header cell")
    if hostile_text is not None:
        if hostile_text in html_text:
            problems.append(f"the hostile text {hostile_text!r} appears unescaped in the source")
        if hostile_text not in "".join(doc.text):
            problems.append(f"the hostile text {hostile_text!r} is not shown as text")
    return problems


# --------------------------------------------------------------------------------------------
# A synthetic result for report tests
# --------------------------------------------------------------------------------------------
HOSTILE = "<script>alert(1)</script>"
IDENTIFIERS = {
    "patient_name": "Jane Q Sample",
    "patient_id": "PID-77341",
    "birth_date": "1987-03-14",
    "recording_id": "REC-XK-5521",
}


def make_result(kind: str = "identify", *, hostile: str = HOSTILE) -> dict[str, Any]:
    """A result.json-like dict with a hostile label in config, input path and versions."""
    return {
        "schema_version": 1,
        "kind": kind,
        "eegctl_version": "0.1.0",
        "config": {
            "seed": 12345,
            "channels": ["FP1-F7", hostile],
            "identify": {"degree": 3, "estimator": "corrected", "label": hostile,
                         "cv": {"folds": 5, "contiguous": True}},
            "normalize": "minmax",
            hostile: "key-is-hostile",
        },
        "input": {
            "path": f"/data/{hostile}.edf",
            "sha256": "9f" * 32,
            "sfreq": 256.0,
            "n_channels": 23,
            "duration_s": 3600.0,
            "identifiers": dict(IDENTIFIERS),
        },
        "provenance": {
            "command_line": f"eegctl identify '/data/{hostile}.edf' --seed 12345",
            "seeds": {"identify": 12345},
            "versions": {"eegctl": "0.1.0", "numpy": "2.1.0", "matplotlib": "3.9.0"},
            "created": "2025-05-01T12:00:00+00:00",
        },
    }


@dataclass(frozen=True)
class TypedResult:
    """A typed result as the report reads it: config, input, provenance (+ versions)."""

    schema_version: int
    eegctl_version: str
    config: dict[str, Any]
    input: InputInfo | None
    provenance: Provenance


def make_typed_result(kind: str = "identify", *, hostile: str = HOSTILE) -> TypedResult:
    """:func:`make_result` as a typed result (same values; format and start time added)."""
    d = make_result(kind, hostile=hostile)
    inp = dict(d["input"], format="EDF", start_time="2000-01-01T10:00:00+00:00")
    inp = {k: inp[k] for k in InputInfo.__dataclass_fields__}
    prov = dict(d["provenance"], platform="Linux")
    return TypedResult(schema_version=2, eegctl_version=d["eegctl_version"], config=d["config"],
                       input=InputInfo(**inp), provenance=Provenance(**prov))


def build_sample_report(out_dir: str | os.PathLike, *, hostile: str = HOSTILE,
                        show_identifiers: bool = False) -> Path:
    """Write a small synthetic report (2 figures, hostile label everywhere) into ``out_dir``."""
    import numpy as np
    import pandas as pd

    from eegctl.report.html import Report
    from eegctl.report.style import figure, kde_plot

    rng = np.random.default_rng(20250501)
    t = np.arange(0, 60, 0.0625)
    x = np.sin(2 * np.pi * 0.2 * t) * 0.3 + 0.05 * rng.standard_normal(t.size)
    rep = Report(f"Identification: {hostile}", "identify", make_typed_result(hostile=hostile),
                 show_identifiers=show_identifiers)
    rep.summary(
        [f"Channel {hostile} of the recording was analysed from 0 s to 60 s.",
         "The identified model reproduces the data distribution."],
        warnings=[f"Channel {hostile}: the fitted diffusion is negative on part of the range "
                  "and was clipped at 0 in simulation."],
    )
    sec = rep.section(f"Channel {hostile}")
    sec.text(f"Label as read from the file: {hostile}\n\nSecond paragraph.")
    sec.equation(f"f(x) = -5.8878 x   [{hostile}]\ng^2(x) = 0.5 + 0.2 x^2")
    sec.table(pd.DataFrame({"term": ["1", "x", hostile], "drift": [0.0, -5.8878, 1e-9],
                            "diffusion": [0.5, 0.0, 0.2]}), caption=f"Coefficients of {hostile}")
    fig, ax = figure()
    ax.plot(t, x, label=hostile)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("amplitude (normalized)")
    ax.set_title(f"Channel {hostile}")
    ax.legend()
    sec.figure(fig, alt=f"Time series of channel {hostile} over 60 s", caption=f"Data of {hostile}")
    sub = sec.subsection("Distribution")
    fig, ax = figure()
    kde_plot(ax, {"data": x, "model": x[::-1] * 0.9}, xlabel="amplitude (normalized)",
             title=f"KDE of {hostile}")
    sub.figure(fig, alt=f"Kernel density of data and model for {hostile}",
               caption="Gaussian KDE")
    sub.csv_export(f"series {hostile}", pd.DataFrame({"t_s": t, "x": x}),
                   f"the plotted series of {hostile}")
    return rep.write(Path(out_dir) / "report.html")
