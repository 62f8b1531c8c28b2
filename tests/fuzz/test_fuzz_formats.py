"""Corrupt BDF, GDF, BrainVision, EEGLAB and FIF recordings, and EDFs that MNE reads wrongly
(mixed rates, gaps), through ``eegctl info`` and ``eegctl identify``.

Every input must end in a clear one-line error (exit 2) or a success (tests/fuzz/runner.py
checks the rest). The inconsistent EDFs must be errors: a success would be a silent wrong read.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.fuzz import corpus_formats as cf
from tests.fuzz.runner import Sandbox, run_cli

FORMATS = ("bdf", "gdf", "fif", "eeglab", "brainvision")
BINARY = [c for fmt in FORMATS
          for c in cf.binary_mutations(fmt, np.random.default_rng(len(fmt)), 12)]
VHDR = cf.vhdr_mutations()


def _run(files: dict[str, bytes], case: str, argv=("info",), main: str | None = None):
    with Sandbox() as sb:
        for name, data in files.items():
            sb.add(name, data)
        rec = sb.inputs / (main or cf.main_file(files))
        uses_out = argv[0] != "info"
        outcome = run_cli(sb, [argv[0], rec, *argv[1:], *(["--json"] if not uses_out else [])], case=case,
                          uses_out=uses_out)
    assert outcome.ok, outcome.describe()
    return outcome


def _ids(cases):
    return [n.encode("ascii", "backslashreplace").decode()[:70] for n, _ in cases]


@pytest.mark.parametrize("fmt", FORMATS)
def test_seed_is_read(fmt):
    files = cf.seed_files(fmt)
    assert _run(files, f"{fmt} seed").kind == "successes"
    out = _run(files, f"{fmt} seed identify", argv=("identify", "--channel", "FP1-F7", "--downsample", "1", "--no-report"))
    assert out.kind in ("successes", "skips")


@pytest.mark.parametrize("case", BINARY, ids=_ids(BINARY))
def test_binary_mutation(case):
    _run(case[1], case[0])


@pytest.mark.parametrize("case", VHDR, ids=_ids(VHDR))
def test_brainvision_header_mutation(case):
    _run(case[1], case[0], main="rec.vhdr")


def test_inconsistent_edfs_are_errors(tmp_path):
    for name, files in cf.inconsistent_edfs(tmp_path):
        for argv in (("info",), ("identify", "--channel", "FP1-F7", "--downsample", "1", "--no-report")):
            out = _run(files, f"{name} {argv[0]}", argv=argv)
            assert out.kind == "errors", f"{name}: {argv[0]} must refuse it, got {out.kind}"
    vmrk_gap = dict(cf.vhdr_mutations())["vmrk new segment (a gap)"]
    assert _run(vmrk_gap, "vmrk gap", main="rec.vhdr").kind == "errors"


def test_hostile_names_and_cut_files_are_errors():
    cases = dict(VHDR) | dict(BINARY)
    for name in ("vhdr 'Ch1='->'Ch1=\\x1b[2J'", "fif truncate rec_raw.fif@13217", "vhdr 'DataFile=rec.eeg'->'DataFile=/dev/zero'"):
        assert _run(cases[name], name, main=cf.main_file(cases[name])).kind == "errors", name
