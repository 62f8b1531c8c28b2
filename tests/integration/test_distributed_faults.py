"""The README's scale-out path under faults (issue 17, item 13), on loopback with real processes.

A ``dask scheduler`` and ``dask worker`` processes (one thread each, no nanny: a killed worker
stays dead), and ``eegctl batch --scheduler`` as a subprocess over a few tiny recordings:

- one of two workers is SIGKILLed in the middle of the batch: the scheduler gives its task to
  the other worker; the batch ends with exit 0 and every recording exactly once in the Parquet
  rows (no duplicate, none missing);
- the scheduler is SIGKILLed in the middle: the batch ends with one clear error line (exit 2,
  no traceback), the recordings finished before are kept, and a rerun against a new scheduler
  resumes (reuses them) and completes the set.

Slow (tens of seconds on 2 cores) and time-bounded: every wait has a timeout.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.integration.test_batch import FAST, make_cohort

pytestmark = pytest.mark.slow

DASK = Path(sys.executable).parent / "dask"
N_RECORDINGS = 6
WAIT_S = 240


def _recordings(folder: Path) -> list[Path]:
    """Tiny CHB-MIT-like recordings (60 s, with their summary) and a fast identification file."""
    paths = make_cohort(folder, n=N_RECORDINGS, duration_s=60.0, corrupt=False)
    (folder.parent / "fast.toml").write_text("[identify]\n" + "".join(f"{k} = {v}\n" for k, v in FAST.items()))
    return paths


class Cluster:
    """A loopback scheduler (address from its scheduler file) and its workers, all killed at the end."""

    def __init__(self, root: Path) -> None:
        self.root, self.file, self.procs = root, root / f"scheduler-{time.time_ns()}.json", []
        env = dict(os.environ, DASK_DISTRIBUTED__LOGGING__DISTRIBUTED="error", MPLBACKEND="Agg")
        self.env = env
        self.scheduler = self._spawn([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                      "--no-dashboard", "--scheduler-file", str(self.file)])
        deadline = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert self.file.exists(), "the scheduler did not start"
        import json

        time.sleep(0.3)
        self.address = json.loads(self.file.read_text())["address"]

    def _spawn(self, argv: list[str]) -> subprocess.Popen:
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=self.env, cwd=self.root)
        self.procs.append(proc)
        return proc

    def worker(self) -> subprocess.Popen:
        return self._spawn([str(DASK), "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                            "--name", f"w{len(self.procs)}"])

    def wait_workers(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(n, timeout=90)

    def close(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


def _batch(inputs: Path, out: Path, address: str) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "eegctl.cli.main", "batch", str(inputs), "--scheduler", address,
                             "--channel", "FP1-F7", "--config", str(inputs.parent / "fast.toml"), "--no-report", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)


def _parquets(out: Path) -> list[Path]:
    return sorted(out.glob("batch*/results/*.parquet"))


def _wait_for(cond, what: str, timeout: float = WAIT_S) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.1)


def _rows_per_recording(out: Path) -> dict[str, int]:
    import pandas as pd

    frame = pd.concat([pd.read_parquet(p) for p in _parquets(out)], ignore_index=True)
    assert not frame.duplicated(["recording", "channel", "regime"]).any(), frame
    return frame.groupby("recording").size().to_dict()


def test_a_killed_worker_loses_no_recording_and_duplicates_none(tmp_path):
    paths = _recordings(tmp_path / "in")
    cluster = Cluster(tmp_path)
    try:
        victim = cluster.worker()
        cluster.worker()
        cluster.wait_workers(2)
        out = tmp_path / "out"
        proc = _batch(tmp_path / "in", out, cluster.address)
        _wait_for(lambda: len(_parquets(out)) >= 1 or proc.poll() is not None, "the first finished recording")
        assert proc.poll() is None, f"the batch ended before the kill: {proc.communicate()}"
        victim.send_signal(signal.SIGKILL)  # mid-batch: it holds a task (one recording at a time per worker)
        stdout, stderr = proc.communicate(timeout=WAIT_S)
        assert proc.returncode == 0, stderr
        assert "Traceback" not in stderr, stderr
        rows = _rows_per_recording(out)
        assert sorted(rows) == sorted(str(p.resolve()) for p in paths), rows
        assert set(rows.values()) == {1}, rows  # one channel, window only: one row each
        assert f"{N_RECORDINGS} done" in stdout, stdout
    finally:
        cluster.close()


def test_a_lost_scheduler_is_a_clear_error_and_a_rerun_resumes(tmp_path):
    paths = _recordings(tmp_path / "in")
    out = tmp_path / "out"
    cluster = Cluster(tmp_path)
    try:
        cluster.worker()
        cluster.wait_workers(1)
        proc = _batch(tmp_path / "in", out, cluster.address)
        _wait_for(lambda: len(_parquets(out)) >= 1 or proc.poll() is not None, "the first finished recording")
        assert proc.poll() is None, f"the batch ended before the kill: {proc.communicate()}"
        cluster.scheduler.send_signal(signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=WAIT_S)
    finally:
        cluster.close()
    lines = [ln for ln in stderr.splitlines() if ln.strip() and not ln.startswith("warning:")]
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: "), stderr
    assert "scheduler" in lines[0] and "again" in lines[0], lines
    kept = _parquets(out)
    assert 1 <= len(kept) < N_RECORDINGS, kept
    assert not [p for p in out.rglob("*") if p.name.startswith(".") or p.name.endswith(".tmp")]
    before = {p: p.stat().st_mtime_ns for p in kept}

    cluster = Cluster(tmp_path)  # a new scheduler: the rerun resumes
    try:
        cluster.worker()
        cluster.wait_workers(1)
        proc = _batch(tmp_path / "in", out, cluster.address)
        stdout, stderr = proc.communicate(timeout=WAIT_S)
    finally:
        cluster.close()
    assert proc.returncode == 0, stderr
    assert f"{len(kept)} skipped" in stdout and f"{N_RECORDINGS - len(kept)} done" in stdout, stdout
    assert all(p.stat().st_mtime_ns == t for p, t in before.items())  # reused, not rewritten
    rows = _rows_per_recording(out)
    assert sorted(rows) == sorted(str(p.resolve()) for p in paths) and set(rows.values()) == {1}, rows
