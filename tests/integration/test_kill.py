"""SIGKILL a running ``eegctl identify`` / ``eegctl control`` at random moments (seeded).

Afterwards every output under ``--out`` is either complete and valid or absent. Outputs are
written to a hidden temporary sibling (``.<name>.<host>.<pid>.<random>.tmp``) and renamed into
place, so a kill can leave at most such a hidden temporary file behind (the next run's writer
removes it at once: its writer is dead); it is never read as a result
(readers open ``result.json`` / ``arrays.npz`` / ``report.html`` by name only) and this test
checks that no visible file is half-written. A later successful run into the same folder
leaves its outputs whole and valid.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.fuzz.runner import check_outputs

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "chb00_01.edf"
COMMANDS = {
    "identify": ["identify", str(SAMPLE), "-c", "FP1-F7", "-c", "F7-T7"],
    "control": ["control", str(SAMPLE), "-c", "FP1-F7"],
}


def _start(argv, out: Path) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "eegctl.cli.main", *argv, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=out.parent)


def _visible_problems(out: Path) -> list[str]:
    """Problems other than hidden temporaries (which a SIGKILL may leave)."""
    return [p for p in check_outputs(out) if not (p.startswith("partial: ") and p.split("/")[-1].startswith("."))]


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_sigkill_leaves_whole_outputs_or_none(command, tmp_path):
    rng = np.random.default_rng(20250509)  # seed fixed before looking at any result
    # how long a full run takes here, to spread the kills over its whole length
    out = tmp_path / "full" / "out"
    out.parent.mkdir()
    t0 = time.perf_counter()
    proc = _start(COMMANDS[command], out)
    assert proc.wait(timeout=300) == 0, proc.stderr.read().decode()
    full = time.perf_counter() - t0
    assert not check_outputs(out)
    moments = np.sort(rng.uniform(0.3 * full, 1.05 * full, size=5))
    out = tmp_path / "killed" / "out"  # every kill hits the same folder, as a re-run would
    out.parent.mkdir()
    for delay in moments:
        proc = _start(COMMANDS[command], out)
        time.sleep(float(delay))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        problems = _visible_problems(out)
        assert not problems, f"killed after {delay:.2f} s: {problems}"
    # a later run into the same folder ends whole; stale hidden temporaries are never results
    proc = _start(COMMANDS[command], out)
    assert proc.wait(timeout=300) == 0, proc.stderr.read().decode()
    assert not _visible_problems(out)
    assert len(list(out.rglob("result.json"))) == 1
    # the killed writers are dead (their PIDs run nothing): their temporaries went at once (issue 17)
    assert not check_outputs(out), check_outputs(out)
