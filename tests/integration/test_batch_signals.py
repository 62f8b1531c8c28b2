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


def _problems(out: Path) -> list[str]:
    """Partial or unreadable files (a batch's result.json has no arrays.npz: none is expected)."""
    return [p for p in check_outputs(out) if "without arrays.npz" not in p] if out.exists() else []


@pytest.mark.parametrize(("signum", "moment"), [(signal.SIGINT, "start-up"), (signal.SIGINT, "running"),
                                                (signal.SIGTERM, "start-up"), (signal.SIGTERM, "running")],
                         ids=["ctrl-c-start-up", "ctrl-c-running", "sigterm-start-up", "sigterm-running"])
def test_a_signal_to_batch_ends_in_one_line(tmp_path, signum, moment):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", LAUNCH, "batch", str(SAMPLE), "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    _cluster_starting(proc.pid)  # the cluster's start-up is under way
    if moment == "running":  # the cluster is up (the results folder is made once connected)
        deadline = time.monotonic() + 120
        while not (out / "batch" / "results").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    if proc.poll() is None:
        if signum == signal.SIGINT:
            os.killpg(proc.pid, signum)  # Ctrl-C: the driver and its workers
        else:
            proc.send_signal(signum)
    _, err = proc.communicate(timeout=180)
    noise = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("warning: ")]  # not the recordings' warnings
    if proc.returncode == 0:  # the batch finished (a Ctrl-C in the start-up is ignored): whole, quiet
        assert not noise and not _problems(out), err
        if signum == signal.SIGINT and moment == "start-up":
            return
        pytest.skip(f"the batch ended before the signal ({moment})")
    assert proc.returncode == 128 + signum, err
    assert len(noise) == 1 and noise[0].startswith("error: interrupted; stopped by "), err
    for word in ("Traceback", "leaked", "INFO", "distributed."):
        assert word not in err, err
    assert not _problems(out)
    deadline = time.monotonic() + 30
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _group_alive(proc.pid), "worker processes outlived the batch"
