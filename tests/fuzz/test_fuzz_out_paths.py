"""Hostile ``--out`` paths in every writing command (issue 12, item 1).

An output folder that is an existing file, or a path below a file (for ``report``, whose
``--out`` names a file: an existing folder, or a path below a file), must end in one
``error:`` line and exit 2 before any work, with nothing written anywhere: the blocking
file and folder live in the sandbox's ``inputs/``, which the runner checks for changes.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from eegctl.pipeline.files import pipeline_dir
from tests.fuzz import corpus
from tests.fuzz.runner import Sandbox, run_cli

DATA = corpus.seed_edf("data")
ONSET = ["--onset", "60"]
FILE_TARGETS = {"an existing file": "../inputs/blocker", "a path below a file": "../inputs/blocker/sub/dir"}
REPORT_TARGETS = {"an existing folder": "../inputs/folder", "a path below a file": "../inputs/blocker/report.html"}


def _commands(rec: Path) -> dict[str, list[str]]:
    pipeline = pipeline_dir() / "ngrc-vs-sngrc.toml"
    return {
        "identify": ["identify", rec, "--no-report", *ONSET],
        "control": ["control", rec, "--channel", "FP1-F7", "--no-report", *ONSET],
        "batch": ["batch", rec, "--no-report", "--workers", "1"],
        "validate": ["validate", "ngrc-vs-sngrc", "--seeds", "1"],
        "run": ["run", pipeline, "--set", "n_seeds=1"],
        "demo": ["demo"],
        "sample-data": ["sample-data"],
    }


def _sandbox() -> Sandbox:
    sb = Sandbox()
    sb.add("rec.edf", DATA)
    sb.add("blocker", b"not a folder\n")
    sb.add("folder/keep.txt", b"keep\n")
    return sb


def _assert_clear_error(outcome, target: str) -> None:
    assert outcome.ok and outcome.kind == "errors", outcome.describe()
    assert "--out" in outcome.stderr or "out_dir" in outcome.stderr, outcome.stderr
    assert Path(target).name in outcome.stderr or "blocker" in outcome.stderr, outcome.stderr


@pytest.mark.parametrize("target", list(FILE_TARGETS), ids=list(FILE_TARGETS))
@pytest.mark.parametrize("command", ["identify", "control", "batch", "validate", "run", "demo", "sample-data"])
def test_out_that_cannot_be_a_folder(command, target):
    with _sandbox() as sb:
        argv = _commands(sb.inputs / "rec.edf")[command]
        out = FILE_TARGETS[target]
        outcome = run_cli(sb, [*argv, "--out", out], case=f"{command} --out {target}", uses_out=False)
        _assert_clear_error(outcome, out)


@pytest.mark.parametrize("target", list(FILE_TARGETS), ids=list(FILE_TARGETS))
def test_run_out_dir_from_the_pipeline_that_cannot_be_a_folder(target):
    """``eegctl run`` without ``--out`` writes to the file's ``execution.out_dir``: checked too."""
    with _sandbox() as sb:
        argv = _commands(sb.inputs / "rec.edf")["run"]
        out = FILE_TARGETS[target]
        outcome = run_cli(sb, [*argv, "--set", f"execution.out_dir={out}"], case=f"run out_dir {target}",
                          uses_out=False)
        _assert_clear_error(outcome, out)


@pytest.fixture(scope="module")
def saved_result(tmp_path_factory) -> Path:
    """A real identify result folder (result.json + arrays.npz) to re-render."""
    with Sandbox() as sb:
        rec = sb.add("rec.edf", DATA)
        outcome = run_cli(sb, ["identify", rec, "--no-report", *ONSET, "-c", "FP1-F7"], case="report fixture")
        assert outcome.ok and outcome.kind == "successes", outcome.describe()
        keep = tmp_path_factory.mktemp("saved") / "identify"
        shutil.copytree(next((sb.work / "out" / "rec").glob("identify*")), keep)
    return keep


@pytest.mark.parametrize("target", list(REPORT_TARGETS), ids=list(REPORT_TARGETS))
def test_report_out_that_cannot_be_a_file(saved_result, target):
    with _sandbox() as sb:
        for p in saved_result.iterdir():
            sb.add(f"saved/{p.name}", p.read_bytes())
        out = REPORT_TARGETS[target]
        outcome = run_cli(sb, ["report", sb.inputs / "saved" / "result.json", "--out", out],
                          case=f"report --out {target}", uses_out=False)
        _assert_clear_error(outcome, out)


def test_report_out_that_is_an_existing_file_is_overwritten(saved_result):
    """The legitimate case stays one: an existing report file is replaced."""
    with _sandbox() as sb:
        for p in saved_result.iterdir():
            sb.add(f"saved/{p.name}", p.read_bytes())
        (sb.work / "out").mkdir()
        (sb.work / "out" / "old.html").write_text("old\n")
        outcome = run_cli(sb, ["report", sb.inputs / "saved" / "result.json", "--out", "out/old.html"],
                          case="report --out existing file", uses_out=False)
        assert outcome.ok and outcome.kind == "successes", outcome.describe()
        assert (sb.work / "out" / "old.html").read_text().rstrip().endswith("</html>")

