"""A batch killed with SIGKILL midway resumes without recomputing finished recordings; --force recomputes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from eegctl.pipeline.batch import batch_folder, run_batch
from eegctl.pipeline.batch_rows import read_manifest
from eegctl.pipeline.identify import load_eeg_config
from eegctl.results.batch import Counts
from tests.integration.test_batch import FAST, fast_toml, local_cluster, make_cohort


def _session_processes(sid: int) -> list[int]:
    out = []
    for p in psutil.process_iter():
        try:
            if os.getsid(p.pid) == sid and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p.pid)
        except (ProcessLookupError, PermissionError, psutil.NoSuchProcess):
            continue
    return out


@pytest.mark.timeout(180)
def test_kill_midway_then_resume_then_force(tmp_path):
    folder = tmp_path / "recordings"
    good = make_cohort(folder, n=4, corrupt=False)
    out = tmp_path / "out"
    toml = fast_toml(tmp_path)
    batch_dir = out / batch_folder(load_eeg_config(toml), "identify", ["FP1-F7"])  # one folder per configuration
    results = batch_dir / "results"
    script = Path(sys.executable).parent / "eegctl"  # the installed console script
    cmd = [str(script), "batch", str(folder), "-c", "FP1-F7", "--workers", "1",
           "--out", str(out), "--config", str(toml)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not list(results.glob("*.parquet")):
            assert proc.poll() is None, "the batch ended before writing a result"
            assert time.monotonic() < deadline, "no result file appeared"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)  # the driver, its scheduler and the worker processes
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    time.sleep(0.5)
    assert _session_processes(proc.pid) == []
    finished = {p.name: p.stat().st_mtime_ns for p in results.glob("*.parquet")}
    assert 1 <= len(finished) < 4, f"kill came too late to test resuming: {finished}"
    for name in finished:  # every visible file is complete (a write in flight is a hidden .tmp file)
        assert read_manifest(results / name)["n_rows"] == 1
    assert not (batch_dir / "result.json").exists()

    cfg = load_eeg_config(toml)
    assert cfg.identify.n_alphas == FAST["n_alphas"]
    with local_cluster(2) as scheduler:
        res = run_batch([folder], channels=["FP1-F7"], config=cfg, out=out, scheduler=scheduler)
        assert res.counts == Counts(done=4 - len(finished), skipped=len(finished), failed=0, total=4)
        assert res.exit_code == 0
        after = {p.name: p.stat().st_mtime_ns for p in results.glob("*.parquet")}
        assert len(after) == 4
        assert all(after[name] == mtime for name, mtime in finished.items())  # not rewritten
        status = {os.path.basename(r["path"]): r["status"] for r in json.loads(res.result_path.read_text())["recordings"]}
        assert sorted(status) == sorted(p.name for p in good)
        assert list(status.values()).count("skipped") == len(finished)

        again = run_batch([folder], channels=["FP1-F7"], config=cfg, out=out, scheduler=scheduler, report=False)
        assert again.counts.skipped == 4 and again.counts.done == 0

        forced = run_batch([folder], channels=["FP1-F7"], config=cfg, out=out, scheduler=scheduler, force=True, report=False)
        assert forced.counts.done == 4
        redone = {p.name: p.stat().st_mtime_ns for p in results.glob("*.parquet")}
        assert all(redone[name] > after[name] for name in after)

        other = load_eeg_config(toml, data={"identify": {"estimator": "paper"}})  # another config: recompute
        changed = run_batch([folder], channels=["FP1-F7"], config=other, out=out, scheduler=scheduler, report=False)
        assert changed.counts.done == 4
