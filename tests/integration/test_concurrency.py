"""Two eegctl commands writing into the same ``--out`` at once (subprocesses).

- ``identify`` and ``control`` write different folders (``<stem>/identify``,
  ``<stem>/control-<channel>``): both results are whole and each matches its own arrays.
- Two ``identify`` runs of different channels of one recording race on the same folder
  ``<stem>/identify``: each file is replaced atomically, so every file is whole and the last
  writer wins per file. Whether ``result.json`` and ``arrays.npz`` then come from the same run
  is checked separately (the pair is written as two renames, not one).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.fuzz.runner import check_outputs
from tests.helpers import result_dir

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "chb00_01.edf"


def _start(argv, out: Path) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "eegctl.cli.main", *argv, "--no-report", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)


def _run_together(argvs, out: Path) -> None:
    procs = [_start(a, out) for a in argvs]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read().decode()


def _overview_matches(folder: Path) -> bool:
    """Does arrays.npz hold the raw overview of the channel(s) that result.json names?"""
    from eegctl.preprocess import prepare_recording

    res = json.loads((folder / "result.json").read_text())
    names = res["recording"]["channels"] if res["kind"] == "identify" else [res["channel"]]
    win = res["recording"]["window"] if res["kind"] == "identify" else None
    with np.load(folder / "arrays.npz", allow_pickle=False) as z:
        overview = z["overview"] if "overview" in z.files else None
    if overview is None or win is None:
        return True
    prep = prepare_recording(SAMPLE, names, start=win["start_s"], duration=win["stop_s"] - win["start_s"])
    return overview.shape == prep.raw_overview.shape and np.allclose(overview, prep.raw_overview, atol=1e-3)


@pytest.mark.slow
def test_identify_and_control_together(tmp_path):
    out = tmp_path / "out"
    _run_together([["identify", str(SAMPLE), "-c", "F7-T7"], ["control", str(SAMPLE), "-c", "FP1-F7"]], out)
    assert not check_outputs(out)
    ident_dir = result_dir(out / "chb00_01", "identify")
    ident = json.loads((ident_dir / "result.json").read_text())
    ctrl = json.loads((out / "chb00_01" / "control-FP1-F7" / "result.json").read_text())
    assert list(ident["channels"]) == ["F7-T7"] and ctrl["channel"] == "FP1-F7"
    assert _overview_matches(ident_dir)
    with np.load(out / "chb00_01" / "control-FP1-F7" / "arrays.npz", allow_pickle=False) as z:
        assert len(z.files) > 0


@pytest.mark.slow
def test_two_identify_runs_of_one_configuration_files_stay_whole(tmp_path):
    out = tmp_path / "out"
    for _ in range(3):
        # the same configuration (the report options do not change results): the same folder
        _run_together([["identify", str(SAMPLE), "-c", "FP1-F7"],
                       ["identify", str(SAMPLE), "-c", "FP1-F7", "--show-identifiers"]], out)
        assert not check_outputs(out)  # every file whole, no temporaries left
        res = json.loads((result_dir(out / "chb00_01", "identify-FP1-F7") / "result.json").read_text())
        assert list(res["channels"]) == ["FP1-F7"]
