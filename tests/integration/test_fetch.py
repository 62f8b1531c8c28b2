"""``eegctl fetch`` against a loopback HTTP server started by the test (never the internet)."""

from __future__ import annotations

import hashlib
import http.server
import threading
from pathlib import Path

import pytest

from eegctl.errors import InputError
from eegctl.io.fetch import DATASETS, fetch
from tests.helpers import shared_file


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, files: dict[str, bytes]) -> None:
        super().__init__(("127.0.0.1", 0), _Handler)
        self.files = files
        self.drop_once: set[str] = set()  # paths whose first answer is cut in the middle
        self.ranges = True
        self.log: list[tuple[str, str | None]] = []

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server_address[1]}/"


class _Handler(http.server.BaseHTTPRequestHandler):
    server: _Server

    def log_message(self, *args) -> None:  # keep the test output clean
        pass

    def do_GET(self) -> None:  # noqa: N802
        path = self.path.lstrip("/")
        rng = self.headers.get("Range")
        self.server.log.append((path, rng))
        body = self.server.files.get(path)
        if body is None:
            self.send_error(404)
            return
        start = 0
        if rng and self.server.ranges:
            start = int(rng.removeprefix("bytes=").split("-")[0])
            if start >= len(body):
                self.send_response(416)
                self.end_headers()
                return
            self.send_response(206)
            self.send_header("Content-Range", f"bytes {start}-{len(body) - 1}/{len(body)}")
        else:
            self.send_response(200)
        part = body[start:]
        self.send_header("Content-Length", str(len(part)))
        self.end_headers()
        if path in self.server.drop_once:
            self.server.drop_once.discard(path)
            self.wfile.write(part[: len(part) // 2])
            self.wfile.flush()
            self.connection.shutdown(2)  # the server drops the connection mid-file
            return
        self.wfile.write(part)


@pytest.fixture
def serve():
    servers = []

    def _serve(files: dict[str, bytes]) -> _Server:
        srv = _Server(files)
        threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        servers.append(srv)
        return srv

    yield _serve
    for srv in servers:
        srv.shutdown()
        srv.server_close()


def _sums(files: dict[str, bytes]) -> str:
    return "".join(f"{hashlib.sha256(b).hexdigest()}  {p}\n" for p, b in files.items())


@pytest.fixture
def edf_files(chb01_excerpt):
    seizures = shared_file("chbmit", "chb01_03.edf.seizures").read_bytes()
    return {"chb01/chb01_03.edf": chb01_excerpt.read_bytes(), "chb01/chb01_03.edf.seizures": seizures}


def test_real_list_verifies_the_two_official_files(serve, tmp_path, run_cli):
    sums = shared_file("chbmit", "SHA256SUMS.txt").read_bytes()
    assert hashlib.sha256(sums).hexdigest() == DATASETS["chbmit"].sums_sha256  # the pin
    files = {"SHA256SUMS.txt": sums,
             "chb05/chb05-summary.txt": shared_file("chbmit", "chb05-summary.txt").read_bytes(),
             "chb01/chb01_03.edf.seizures": shared_file("chbmit", "chb01_03.edf.seizures").read_bytes()}
    srv = serve(files)
    code, out, err = run_cli("fetch", "chbmit", "chb05/chb05-summary.txt", "chb01/chb01_03.edf.seizures",
                             "--base-url", srv.url, "--out", tmp_path / "data")
    assert code == 0, err
    assert "2 file(s) downloaded and verified" in out
    for rel in ("chb05/chb05-summary.txt", "chb01/chb01_03.edf.seizures"):
        assert (tmp_path / "data" / rel).read_bytes() == files[rel]
    # a second run skips both, without downloading them again
    n = len(srv.log)
    code, out, err = run_cli("fetch", "chbmit", "chb05/chb05-summary.txt", "chb01/chb01_03.edf.seizures",
                             "--base-url", srv.url, "--out", tmp_path / "data")
    assert code == 0 and "2 already verified" in out
    assert [p for p, _ in srv.log[n:]] == ["SHA256SUMS.txt"]


def test_a_list_that_does_not_match_the_pin_is_refused(serve, tmp_path, edf_files, run_cli):
    srv = serve({"SHA256SUMS.txt": _sums(edf_files).encode(), **edf_files})
    code, out, err = run_cli("fetch", "chbmit", "chb01_03", "--base-url", srv.url, "--out", tmp_path / "data")
    assert code == 2 and "does not match the checksum list eegctl pins" in err
    assert not (tmp_path / "data").exists() or not any((tmp_path / "data").rglob("*"))


def test_record_with_local_list_and_tampered_file(serve, tmp_path, edf_files, run_cli):
    sums = tmp_path / "SHA256SUMS.txt"
    sums.write_text(_sums(edf_files))
    srv = serve(dict(edf_files))
    code, out, err = run_cli("fetch", "chbmit", "chb01_03", "--base-url", srv.url, "--sha256sums", sums,
                             "--out", tmp_path / "data")
    assert code == 0, err
    assert (tmp_path / "data/chb01/chb01_03.edf").read_bytes() == edf_files["chb01/chb01_03.edf"]
    assert (tmp_path / "data/chb01/chb01_03.edf.seizures").is_file()
    # a tampered copy on the server: refused, and nothing of it is kept
    tampered = bytearray(edf_files["chb01/chb01_03.edf"])
    tampered[5000] ^= 0xFF
    srv.files["chb01/chb01_03.edf"] = bytes(tampered)
    (tmp_path / "data/chb01/chb01_03.edf").unlink()
    code, out, err = run_cli("fetch", "chbmit", "chb01_03", "--base-url", srv.url, "--sha256sums", sums,
                             "--out", tmp_path / "data")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "does not match its sha256" in lines[0] and "deleted" in lines[0]
    assert sorted(p.name for p in (tmp_path / "data/chb01").iterdir()) == ["chb01_03.edf.seizures"]


def test_dropped_connection_resumes_with_a_range(serve, tmp_path, edf_files):
    sums = tmp_path / "sums.txt"
    sums.write_text(_sums(edf_files))
    srv = serve(dict(edf_files))
    srv.drop_once.add("chb01/chb01_03.edf")
    seen: list[int] = []
    result = fetch("chbmit", ["chb01/chb01_03.edf"], out=tmp_path / "data", base_url=srv.url, sha256sums=sums,
                   progress=lambda rel, done, total: seen.append(done))
    assert result.downloaded == ("chb01/chb01_03.edf",)
    assert (tmp_path / "data/chb01/chb01_03.edf").read_bytes() == edf_files["chb01/chb01_03.edf"]
    half = len(edf_files["chb01/chb01_03.edf"]) // 2
    # the second request asks for the rest, from the bytes kept (up to the cut, whole chunks)
    assert [r for _, r in srv.log][0] is None and len(srv.log) == 2
    resumed_at = int(srv.log[1][1].removeprefix("bytes=").rstrip("-"))
    assert 0 < resumed_at <= half
    assert seen[-1] == len(edf_files["chb01/chb01_03.edf"])
    assert not list((tmp_path / "data").rglob("*.part"))


def test_dropped_connection_restarts_without_ranges(serve, tmp_path, edf_files):
    sums = tmp_path / "sums.txt"
    sums.write_text(_sums(edf_files))
    srv = serve(dict(edf_files))
    srv.ranges = False
    srv.drop_once.add("chb01/chb01_03.edf")
    fetch("chbmit", ["chb01/chb01_03.edf"], out=tmp_path / "data", base_url=srv.url, sha256sums=sums)
    assert (tmp_path / "data/chb01/chb01_03.edf").read_bytes() == edf_files["chb01/chb01_03.edf"]


@pytest.mark.parametrize("rel", ["../evil.edf", "/etc/evil", "chb01/../../evil", "a//b"])
def test_paths_outside_out_are_refused(serve, tmp_path, rel):
    files = {rel: b"x"}
    sums = tmp_path / "sums.txt"
    sums.write_text(_sums(files))
    srv = serve(files)
    with pytest.raises(InputError, match="outside the output folder"):
        fetch("chbmit", [rel], out=tmp_path / "data", base_url=srv.url, sha256sums=sums)
    assert not (tmp_path / "evil.edf").exists()


def test_unknown_records_and_bad_lists(serve, tmp_path, edf_files, run_cli):
    sums = tmp_path / "sums.txt"
    sums.write_text(_sums(edf_files))
    srv = serve(dict(edf_files))
    with pytest.raises(InputError, match="not a record, patient or file"):
        fetch("chbmit", ["chb99_01"], out=tmp_path / "d", base_url=srv.url, sha256sums=sums)
    with pytest.raises(InputError, match="name the records"):
        fetch("chbmit", [], out=tmp_path / "d", base_url=srv.url, sha256sums=sums)
    bad = tmp_path / "bad.txt"
    bad.write_text("not a checksum line\n")
    with pytest.raises(InputError, match="expected 'SHA256  path'"):
        fetch("chbmit", ["chb01_03"], out=tmp_path / "d", base_url=srv.url, sha256sums=bad)
    with pytest.raises(InputError, match="not a record, patient or file of eegmmidb"):
        fetch("eegmmidb", ["S999R99"], out=tmp_path / "d", base_url=srv.url)
    missing = tmp_path / "missing.txt"
    missing.write_text(_sums({"chb02/chb02_01.edf": b"y"}))
    with pytest.raises(InputError, match="HTTP 404"):
        fetch("chbmit", ["chb02"], out=tmp_path / "d", base_url=srv.url, sha256sums=missing)
    code, out, err = run_cli("fetch", "nosuch", "x")
    assert code == 2


def test_patient_gets_every_file_of_its_folder(serve, tmp_path, edf_files):
    files = {**edf_files, "chb01/chb01-summary.txt": b"summary\n", "chb02/chb02_01.edf": b"other"}
    sums = tmp_path / "sums.txt"
    sums.write_text(_sums(files))
    srv = serve(files)
    result = fetch("chbmit", ["chb01"], out=tmp_path / "data", base_url=srv.url, sha256sums=sums)
    assert sorted(result.downloaded) == ["chb01/chb01-summary.txt", "chb01/chb01_03.edf", "chb01/chb01_03.edf.seizures"]
    assert not (tmp_path / "data/chb02").exists()
    assert Path(result.out_dir) == (tmp_path / "data").resolve()


def test_eegmmidb_verifies_against_the_list_mne_ships(serve, tmp_path, run_cli):
    """EEGMMIDB's trusted checksums are MNE's eegbci registry: the real S001R03 verifies, a
    tampered copy is refused and deleted, and the server's own list is never asked for."""
    real = shared_file("eegmmidb", "S001R03.edf").read_bytes()
    srv = serve({"S001/S001R03.edf": real})
    code, out, err = run_cli("fetch", "eegmmidb", "S001/S001R03.edf", "--base-url", srv.url, "--out", tmp_path / "ok")
    assert code == 0, err
    assert (tmp_path / "ok" / "S001" / "S001R03.edf").read_bytes() == real
    assert [p for p, _ in srv.log] == ["S001/S001R03.edf"]  # no SHA256SUMS.txt from the server
    tampered = bytearray(real)
    tampered[-1] ^= 0xFF
    srv = serve({"S001/S001R03.edf": bytes(tampered)})
    code, out, err = run_cli("fetch", "eegmmidb", "S001/S001R03.edf", "--base-url", srv.url, "--out", tmp_path / "bad")
    assert code == 2 and "sha256" in err.lower(), err
    assert not (tmp_path / "bad" / "S001" / "S001R03.edf").exists()
