"""The corpus classes of the second reliability pass (tests/fuzz/corpus_reliability.py) through
the real CLI: mixed rates in every format, discontinuous EDF+, ambiguous channel names, FIFOs,
devices and huge files beside a recording, EDF+ seizures past the end, messages in the user's
terms, summary values out of range.

A case that states an expected error must end in exactly that error (else it counts as a
silent wrong result); a case expected to succeed is checked here against what the file holds.
FIFOs would hang a reader that opens them: the runner's alarm turns a hang into a failure
after tests/fuzz/runner.HANG_S seconds.
"""

from __future__ import annotations

import json
import os

import pytest

from tests.fuzz import corpus_reliability as cr
from tests.fuzz.runner import COLLECTOR, Sandbox, run_cli

CASES = cr.cases()
_NO_OUT = ("info",)


def _add(sb: Sandbox, files: dict) -> None:
    for name, data in files.items():
        p = sb.inputs / name
        if data is None:
            os.mkfifo(p)
        elif data == cr.DIR:
            p.mkdir()
        elif isinstance(data, int):
            with open(p, "wb") as fh:
                fh.truncate(data)
        else:
            sb.add(name, data)


def _wrong(outcome, why: str) -> None:
    COLLECTOR.counts["wrong"] += 1
    COLLECTOR.failures.append(f"{outcome.case}: wrong: {why}")
    pytest.fail(f"{why}\n{outcome.describe()}")


def _check_success(case: cr.Case, sb: Sandbox, outcome) -> None:
    """What a successful run must have produced (a success that got it wrong is a failure)."""
    if outcome.kind not in ("successes", "skips"):
        _wrong(outcome, f"expected a success, got {outcome.kind}")
    if case.argv[0] == "identify":
        res = json.loads(next((sb.work / "out").rglob("result.json")).read_text())
        labels = cr._labels(case.files)
        if "--channel" in case.argv:
            wanted = case.argv[case.argv.index("--channel") + 1]
            if list(res["channels"]) != [wanted]:
                _wrong(outcome, f"--channel {wanted} identified {list(res['channels'])}")
        elif sorted([*res["channels"], *res["skipped"]]) != sorted(labels):
            _wrong(outcome, f"channels {list(res['channels'])} + skipped {list(res['skipped'])} != file {labels}")
    if case.klass == "discontinuous" or case.klass == "seizure-beyond-end":
        seizures = json.loads(outcome.stdout)["seizures"]
        if [s["start_s"] for s in seizures] != [110.0 if case.klass == "discontinuous" else 30.0]:
            _wrong(outcome, f"seizures {seizures}")


def _fill(arg: str, sb: Sandbox) -> str:
    """``{name}`` -> the path of input ``name`` in the sandbox."""
    if arg.startswith("{") and arg.endswith("}"):
        return os.fspath(sb.inputs / arg[1:-1])
    return arg


@pytest.mark.parametrize("case", CASES, ids=[f"{c.klass}: {c.name}" for c in CASES])
def test_reliability_case(case):
    with Sandbox() as sb:
        _add(sb, case.files)
        argv = [_fill(a, sb) for a in case.argv]
        uses_out = argv[0] not in _NO_OUT
        if not uses_out:
            argv.append("--json")
        outcome = run_cli(sb, argv, case=f"{case.klass}: {case.name}", uses_out=uses_out, klass=case.klass,
                          expect=case.expect)
        assert outcome.ok, outcome.describe()
        if case.expect is None:
            _check_success(case, sb, outcome)
