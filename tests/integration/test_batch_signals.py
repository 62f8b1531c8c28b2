"""Ctrl-C and SIGTERM to ``eegctl batch`` (issue 17, item 10), as a terminal sends them.

Ctrl-C goes to the whole process group (the driver and its local-cluster workers), SIGTERM to
the driver alone. Either, at any moment (during the cluster's start-up or mid-batch), ends with
one ``error:`` line saying what was kept (no traceback, no Dask log lines, no leaked-semaphore
warnings), exit 130 or 143, no partial file, and no worker process left running. (A Ctrl-C in
the seconds of the start-up itself is ignored, so the workers start deaf to it: the run goes on;
SIGTERM then is held and ends the run once the cluster is up.)
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.fuzz.runner import check_outputs

pytestmark = pytest.mark.slow
SAMPLE = Path(__file__).resolve().parents[2] / "data" / "chb00_01.edf"
# a terminal's shell starts the command with the default SIGINT disposition and its own group
LAUNCH = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.setpgid(0, 0); "
          "os.execv(sys.executable, [sys.executable, '-m', 'eegctl.cli.main', *sys.argv[1:]])")


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _cluster_starting(pid: int, timeout: float = 60) -> None:
    """Wait until the driver has spawned its first cluster process (the start-up is under way)."""
    import psutil

    deadline = time.monotonic() + timeout
    while not psutil.Process(pid).children() and time.monotonic() < deadline:
        time.sleep(0.02)


@pytest.mark.parametrize(("signum", "delay"), [(signal.SIGINT, 0.0), (signal.SIGINT, 2.5), (signal.SIGTERM, 0.0),
                                               (signal.SIGTERM, 2.5)], ids=["ctrl-c-start-up", "ctrl-c-later",
                                                                            "sigterm-start-up", "sigterm-later"])
def test_a_signal_to_batch_ends_in_one_line(tmp_path, signum, delay):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", LAUNCH, "batch", str(SAMPLE), "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    _cluster_starting(proc.pid)
    time.sleep(delay)  # 0: in the middle of the cluster's start-up; later: workers running
    if proc.poll() is None:
        if signum == signal.SIGINT:
            os.killpg(proc.pid, signum)  # Ctrl-C: the driver and its workers
        else:
            proc.send_signal(signum)
    _, err = proc.communicate(timeout=180)
    if proc.returncode == 0:  # the batch finished (a Ctrl-C in the start-up is ignored): whole, quiet
        assert not err.strip() and not check_outputs(out), err
        if signum == signal.SIGINT and delay == 0.0:
            return
        pytest.skip(f"the batch ended within {delay} s of its start-up")
    assert proc.returncode == 128 + signum, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: interrupted; stopped by "), err
    for word in ("Traceback", "leaked", "INFO", "distributed."):
        assert word not in err, err
    assert not check_outputs(out) if out.exists() else True
    deadline = time.monotonic() + 30
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _group_alive(proc.pid), "worker processes outlived the batch"
