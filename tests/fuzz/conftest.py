"""Fuzz-suite fixtures and the closing summary line.

Every hostile input goes through :func:`tests.fuzz.runner.run_cli`, which records its outcome
in a session-wide collector; at the end of the run pytest prints one summary line and the
run fails if any of the must-be-zero counts (tracebacks, hangs, partial files, files outside
``--out``, modified inputs) is not zero, or if a full fuzz run tried fewer than 500 inputs.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.fuzz.corpus import seed_edf
from tests.fuzz.runner import COLLECTOR, MUST_BE_ZERO, Sandbox

MIN_INPUTS = 500
_state = {"fuzz_files": set(), "fuzz_deselected": False}


def pytest_collection_modifyitems(session, config, items):  # noqa: ARG001
    here = Path(__file__).parent
    _state["fuzz_files"] = {Path(str(it.fspath)).name for it in items if here in Path(str(it.fspath)).parents}


def _full_run() -> bool:
    """True when every fuzz test file was collected and nothing in them was deselected."""
    every = {p.name for p in Path(__file__).parent.glob("test_*.py")}
    return _state["fuzz_files"] == every and not _state["fuzz_deselected"]


def pytest_deselected(items):
    here = Path(__file__).parent
    if any(here in Path(str(it.fspath)).parents for it in items):
        _state["fuzz_deselected"] = True


def _verdict() -> list[str]:
    c = COLLECTOR.counts
    bad = [f"{k} = {c[k]} (must be 0)" for k in MUST_BE_ZERO if c[k]]
    if c["tried"] and _full_run() and c["tried"] < MIN_INPUTS:
        bad.append(f"only {c['tried']} inputs tried (need >= {MIN_INPUTS})")
    return bad


def pytest_terminal_summary(terminalreporter, exitstatus, config):  # noqa: ARG001
    c = COLLECTOR.counts
    if not c["tried"]:
        return
    tr = terminalreporter
    tr.section("eegctl fuzz summary")
    per = ", ".join(f"{k} {v}" for k, v in sorted(COLLECTOR.by_command.items()))
    classes = ", ".join(f"{k} {v}" for k, v in sorted(COLLECTOR.by_class.items()))
    tr.write_line(
        f"fuzz: inputs tried {c['tried']} ({per}){f'; classes: {classes}' if classes else ''}; "
        f"clear errors {c['errors']}; successes {c['successes']}; "
        f"skips {c['skips']}; tracebacks {c['tracebacks']}; hangs>10s {c['hangs']}; partial files "
        f"{c['partial']}; written outside --out {c['outside']}; inputs modified {c['modified']}; "
        f"malformed errors {c['bad_error']}; unreadable outputs {c['bad_output']}; silent wrong results "
        f"{c['wrong']}"
    )
    for line in COLLECTOR.failures[:20]:
        tr.write_line(f"  fuzz failure: {line}")
    for line in _verdict():
        tr.write_line(f"fuzz: FAILED: {line}")


def pytest_sessionfinish(session, exitstatus):
    if _verdict() and exitstatus == 0:
        session.exitstatus = 1


@pytest.fixture
def sandbox():
    with Sandbox() as sb:
        yield sb


@pytest.fixture(scope="session")
def seeds() -> dict[str, bytes]:
    """Valid seed recordings (bytes) for mutation; see :func:`tests.fuzz.corpus.seed_edf`."""
    return {k: seed_edf(k) for k in ("small", "long", "data")}
