"""Temporary files carry their writer's identity (issue 17, item 10): a dead writer's leftover
goes at once, a live or foreign writer's only by age (a live PID may be a reused one)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from eegctl.io import atomic
from eegctl.io.atomic import STALE_TEMP_S, clean_stale_temps, temp_prefix, write_text_atomic


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid  # reaped: no process has it (until the kernel reuses it, far later)


def _age(path, seconds: float) -> None:
    past = time.time() - seconds
    os.utime(path, (past, past))


def test_temp_names_carry_host_and_pid(tmp_path):
    target = tmp_path / "result.json"
    assert temp_prefix(target) == f".result.json.{atomic._host()}.{os.getpid()}."
    seen = []
    real = atomic.tempfile.mkstemp

    def spy(*args, **kwargs):
        fd, name = real(*args, **kwargs)
        seen.append(os.path.basename(name))
        return fd, name

    atomic.tempfile.mkstemp = spy
    try:
        write_text_atomic(target, "{}")
    finally:
        atomic.tempfile.mkstemp = real
    assert seen and seen[0].startswith(temp_prefix(target)) and seen[0].endswith(".tmp")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_dead_writers_temp_goes_at_once_a_live_ones_by_age(tmp_path):
    target = tmp_path / "arrays.npz"
    host = atomic._host()
    dead = tmp_path / f".arrays.npz.{host}.{_dead_pid()}.abc.tmp"  # fresh, but its writer is gone
    live_fresh = tmp_path / f".arrays.npz.{host}.1.def.tmp"  # PID 1 runs: a concurrent writer
    live_old = tmp_path / f".arrays.npz.{host}.1.ghi.tmp"  # PID 1 runs, but the file is old: a reused PID
    other_host = tmp_path / f".arrays.npz.elsewhere.{_dead_pid()}.jkl.tmp"  # its PID means nothing here
    legacy = tmp_path / ".arrays.npz.mno.tmp"  # an older name without writer identity
    mine = tmp_path / f".arrays.npz.{host}.{os.getpid()}.pqr.tmp"  # this process's own (another thread)
    for p in (dead, live_fresh, live_old, other_host, legacy, mine):
        p.write_bytes(b"partial")
    _age(live_old, STALE_TEMP_S + 60)
    assert clean_stale_temps(target) == 2
    assert not dead.exists() and not live_old.exists()
    assert live_fresh.exists() and other_host.exists() and legacy.exists() and mine.exists()
    _age(other_host, STALE_TEMP_S + 60)
    _age(legacy, STALE_TEMP_S + 60)
    assert clean_stale_temps(target) == 2 and live_fresh.exists() and mine.exists()


def test_written_files_count_what_a_stopped_run_kept(tmp_path):
    atomic.forget_written()
    assert atomic.written_files() == (0, None)
    write_text_atomic(tmp_path / "a.txt", "a")
    write_text_atomic(tmp_path / "b.txt", "b")
    assert atomic.written_files() == (2, tmp_path / "b.txt")


def test_readme_lists_every_range_as_defined():
    """The README's table of ranges is :data:`eegctl.options.RANGES`, row for row."""
    import re
    from pathlib import Path

    from eegctl.options import RANGES

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    table = readme.split("<!-- ranges:start -->", 1)[1].split("<!-- ranges:end -->", 1)[0]
    rows = dict(re.findall(r"^\| `([^`]+)` \| `([^`]+)` \|$", table, re.M))
    assert rows == {k: str(v) for k, v in RANGES.items()}
