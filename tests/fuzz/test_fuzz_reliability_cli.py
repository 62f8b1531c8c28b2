"""Issue 17 (second reliability pass), the command-line side: classes the first corpus missed.

- ``os-errors``: an output folder the file system refuses, ``OUT/batch/results`` a file, a
  scheduler that is refused, not an address, or of an unknown scheme, ``s3://`` without s3fs;
- ``values``: out-of-range numbers as flags, in a pipeline file and through ``--set`` (negative
  seeds, NaN and infinite times, zero or a million diagnostic paths);
- ``usage``: command-line usage errors (one ``error:`` line with the hint to ``--help``);
- ``escapes``: terminal escapes in a recording's file name and a summary's ``File Name:``;
- ``results``: hand-edited ``result.json`` of every kind through ``report``, and identify
  results through ``control --model`` (every field deleted or given a wrong type).

Every run must end in a clear error (exit 2, one ``error:`` line naming what is wrong, nothing
under ``--out``) or a success with whole outputs; the runner also fails a run whose output holds
a raw ESC. The counts appear per class in the fuzz summary line.
"""

from __future__ import annotations

import copy
import json
import os
import shutil
from pathlib import Path

import pytest

from eegctl.pipeline.files import pipeline_dir
from tests.fuzz import corpus
from tests.fuzz.runner import Sandbox, run_cli

DATA = corpus.seed_edf("data")  # 2 channels (FP1-F7, F7-T7), 256 Hz, 120 s
ONSET = ["--onset", "60"]
EEG_TOML = os.fspath(pipeline_dir() / "eeg.toml")


def _clear_error(outcome, *words: str) -> None:
    assert outcome.ok and outcome.kind == "errors", outcome.describe()
    for w in words:
        assert w in outcome.stderr, outcome.describe()


# -- os-errors ----------------------------------------------------------------------------------
OS_CASES = {
    "out below /proc (the file system refuses the folder)": (["identify", "{rec}", *ONSET, "--no-report"], "/proc/eegctl-out", "/proc/eegctl-out"),
    "scheduler not a url": (["batch", "{rec}", "--no-report", "--scheduler", "not a url"], "out", "not a url"),
    "scheduler of an unknown scheme": (["batch", "{rec}", "--no-report", "--scheduler", "s3://bucket/x"], "out", "scheduler"),
    "s3 input without s3fs": (["batch", "s3://bucket/*.edf", "--no-report"], "out", "s3fs"),
    "scheduler refused (bounded wait)": (["batch", "{rec}", "--no-report", "--scheduler", "tcp://127.0.0.1:1"], "out", "127.0.0.1:1"),
}


@pytest.mark.parametrize("case", list(OS_CASES))
def test_os_and_connection_errors_are_one_line(case, monkeypatch):
    import eegctl.pipeline.batch as batch

    monkeypatch.setattr(batch, "CONNECT_TIMEOUT_S", 2)  # the bound itself, shortened for the test
    argv, out, word = OS_CASES[case]
    with Sandbox() as sb:
        rec = sb.add("rec.edf", DATA)
        argv = [a.replace("{rec}", os.fspath(rec)) for a in argv]
        outcome = run_cli(sb, [*argv, "--out", out], case=f"os-errors: {case}", uses_out=False, klass="os-errors")
        _clear_error(outcome, word)
        assert not (sb.work / "out").exists(), "a refused run created its output folder"


@pytest.mark.parametrize("blocked", ["batch/results", "batch"])
def test_batch_results_folder_that_is_a_file(blocked):
    with Sandbox() as sb:  # --out in inputs/: the runner checks that nothing there changed
        rec = sb.add("rec.edf", DATA)
        sb.add(f"out/{blocked}", b"in the way\n")
        outcome = run_cli(sb, ["batch", rec, "--no-report", "--workers", "1", "--out", sb.inputs / "out"],
                          case=f"os-errors: OUT/{blocked} a file", uses_out=False, klass="os-errors")
        _clear_error(outcome, "is a file", blocked)


# -- values -------------------------------------------------------------------------------------
VALUE_CASES = {
    "--seed -1": (["identify", "{rec}", *ONSET, "--seed", "-1"], "--seed"),
    "control --seed -1": (["control", "{rec}", "-c", "FP1-F7", *ONSET, "--seed", "-1"], "--seed"),
    "--seed 2^32": (["identify", "{rec}", *ONSET, "--seed", str(2**32)], "--seed"),
    "--start nan": (["identify", "{rec}", *ONSET, "--start", "nan"], "--start"),
    "--duration nan": (["identify", "{rec}", *ONSET, "--duration", "nan"], "--duration"),
    "--start inf": (["identify", "{rec}", *ONSET, "--start", "inf"], "--start"),
    "--duration -inf": (["identify", "{rec}", *ONSET, "--duration", "-inf"], "--duration"),
    "--onset nan": (["identify", "{rec}", "--onset", "nan"], "--onset"),
    "info --onset inf": (["info", "{rec}", "--onset", "inf"], "--onset"),
    "--gain nan": (["control", "{rec}", "-c", "FP1-F7", *ONSET, "--gain", "nan"], "--gain"),
    "--u-max nan": (["control", "{rec}", "-c", "FP1-F7", *ONSET, "--u-max", "nan"], "--u-max"),
    "--trigger inf": (["control", "{rec}", "-c", "FP1-F7", *ONSET, "--trigger", "inf"], "--trigger"),
    "seed = -5 in a file": (["identify", "{rec}", *ONSET, "--config", "{toml:seed = -5}"], "seed"),
    "diagnostic_paths = 1000000": (["identify", "{rec}", *ONSET, "--config", "{toml:[identify]\ndiagnostic_paths = 1000000}"], "identify.diagnostic_paths"),
    "diagnostic_paths = 0": (["identify", "{rec}", *ONSET, "--config", "{toml:[identify]\ndiagnostic_paths = 0}"], "identify.diagnostic_paths"),
    "test_size = 1": (["identify", "{rec}", *ONSET, "--config", "{toml:[identify]\ntest_size = 1.0}"], "identify.test_size"),
    "downsample = 10^9": (["identify", "{rec}", *ONSET, "--config", "{toml:[preprocess]\ndownsample = 1000000000}"], "preprocess.downsample"),
    "validate --dt nan": (["validate", "ngrc-vs-sngrc", "--seeds", "1", "--dt", "nan"], "--dt"),
    "validate --seeds 10^6": (["validate", "ngrc-vs-sngrc", "--seeds", "1000000"], "--seeds"),
    "run --set seed=-1": (["run", os.fspath(pipeline_dir() / "ngrc-vs-sngrc.toml"), "--set", "seed=-1"], "seed"),
    "run --set system.eps=nan": (["run", os.fspath(pipeline_dir() / "ngrc-vs-sngrc.toml"), "--set", "system.eps=nan"], "system.eps"),
    "run --set sweep.sigma=[0.1,-1]": (["run", os.fspath(pipeline_dir() / "robustness.toml"), "--set", "sweep.sigma=[0.1, -1.0]"], "sweep.sigma"),
}


def _fill(sb: Sandbox, rec: Path, arg: str) -> str:
    if arg.startswith("{toml:"):
        body = arg[len("{toml:"):-1]
        return os.fspath(sb.add("pipeline.toml", f'extends = "{EEG_TOML}"\n{body}\n'.encode()))
    return arg.replace("{rec}", os.fspath(rec))


@pytest.mark.parametrize("case", list(VALUE_CASES))
def test_out_of_range_values_name_the_setting(case):
    argv, word = VALUE_CASES[case]
    with Sandbox() as sb:
        rec = sb.add("rec.edf", DATA)
        outcome = run_cli(sb, [_fill(sb, rec, a) for a in argv], case=f"values: {case}", klass="values",
                          uses_out=argv[0] != "info")
        _clear_error(outcome, word)


# -- usage --------------------------------------------------------------------------------------
USAGE_CASES = {
    "--degree 10": ["identify", "{rec}", "--degree", "10"],
    "--downsample 0": ["identify", "{rec}", "--downsample", "0"],
    "a path starting with -": ["identify", "-x.edf"],
    "info of a path starting with -": ["info", "-rec.edf"],
    "unknown command": ["idenitfy", "{rec}"],
    "unknown option": ["control", "{rec}", "--gian", "0.5"],
    "missing argument": ["identify"],
    "a number that is not one": ["control", "{rec}", "-c", "FP1-F7", "--gain", "half"],
    "--control-steps -1": ["control", "{rec}", "-c", "FP1-F7", "--control-steps", "-1"],
    "--workers 0": ["batch", "{rec}", "--workers", "0"],
}


@pytest.mark.parametrize("case", list(USAGE_CASES))
def test_usage_errors_are_one_line_with_the_help_hint(case):
    with Sandbox() as sb:
        rec = sb.add("rec.edf", DATA)
        argv = [a.replace("{rec}", os.fspath(rec)) for a in USAGE_CASES[case]]
        outcome = run_cli(sb, argv, case=f"usage: {case}", uses_out=False, klass="usage")
        _clear_error(outcome, "--help'")
        assert "Usage:" not in outcome.stderr and "╭" not in outcome.stderr, outcome.stderr
        if case.startswith(("a path", "info of")):
            assert "after '--'" in outcome.stderr


# -- escapes ------------------------------------------------------------------------------------
ESC_NAMES = ["\x1b[2J\x1b[H", "\x1b]0;owned\x07", "\x9b31m", "\x1b[31mred"]


@pytest.mark.parametrize("esc", ESC_NAMES, ids=["clear-screen", "window-title", "c1-csi", "colour"])
@pytest.mark.parametrize("command", ["info", "identify-unknown-channel", "missing-file", "summary-file-name"])
def test_escapes_from_file_names_never_reach_the_terminal(esc, command):
    with Sandbox() as sb:
        name = f"rec{esc}.edf"
        rec = sb.add(name, DATA)
        if command == "info":
            argv, uses_out = ["info", rec, *ONSET], False
        elif command == "identify-unknown-channel":
            argv, uses_out = ["identify", rec, *ONSET, "-c", f"FP1{esc}"], True
        elif command == "missing-file":
            argv, uses_out = ["identify", sb.inputs / f"gone{esc}.edf"], True
        else:  # a summary whose block of a hostile File Name has a start without an end: the error names it
            summary = sb.add("chb00-summary.txt", (
                f"File Name: other{esc}.edf\nFile Start Time: 10:00:00\nFile End Time: 10:02:00\n"
                "Number of Seizures in File: 1\nSeizure Start Time: 70 seconds\n"
                f"\nFile Name: {name}\nNumber of Seizures in File: 0\n").encode("utf-8", "surrogateescape"))
            argv, uses_out = ["identify", rec, "--summary", summary], True
        outcome = run_cli(sb, argv, case=f"escapes: {command} {esc!r}", uses_out=uses_out, klass="escapes")
        assert outcome.ok, outcome.describe()
        assert "\x1b" not in outcome.stdout + outcome.stderr and "\x9b" not in outcome.stdout + outcome.stderr
        if outcome.kind == "errors" or command == "info":
            assert "\\x1b" in outcome.stdout + outcome.stderr or "\\x9b" in outcome.stdout + outcome.stderr, outcome.describe()


# -- results ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def saved_results(tmp_path_factory):
    """One real result of each kind (identify, control, validate, batch), written by the CLI."""
    from eegctl.cli.main import main

    root = tmp_path_factory.mktemp("results")
    rec = root / "rec.edf"
    rec.write_bytes(DATA)
    runs = {
        "identify": ["identify", rec, *ONSET, "-c", "FP1-F7", "--no-report"],
        "control": ["control", rec, *ONSET, "-c", "FP1-F7", "--no-report"],
        "validate": ["validate", "ngrc-vs-sngrc", "--seeds", "1"],
        "batch": ["batch", rec, "--no-report", "--workers", "1", "--channel", "FP1-F7"],
    }
    found = {}
    for kind, argv in runs.items():
        out = root / kind
        assert main([str(a) for a in [*argv, "--out", out]]) == 0, kind
        found[kind] = next(out.rglob("result.json"))
    return found


def _leaves(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield (*path, k)
            yield from _leaves(v, (*path, k))
    elif isinstance(obj, list) and obj:
        yield (*path, 0)
        yield from _leaves(obj[0], (*path, 0))


MUTATIONS = {"deleted": None, "a string": "abc", "null": None, "a list": [1, "x"], "an object": {"a": 1}, "NaN-like": -1e308}
REPORT_HANG_S = 40.0  # a success renders the whole report (matplotlib figures) on a loaded 2-core machine
PER_KIND = 14  # fields per kind, spread over the whole file (every mutation of each)


def _value(data: dict, path: tuple):
    for k in path:
        data = data[k]
    return data


def _cases(data: dict) -> list[tuple[tuple, str]]:
    """Fields spread over the file, each deleted or given another type. Free text (provenance,
    input) is left to the report fuzz: a wrong-but-valid edit there renders a whole report."""
    paths = [p for p in _leaves(data) if p[0] not in ("schema_version", "eegctl_version", "provenance", "input")]
    step = max(1, len(paths) // PER_KIND)
    return [(p, m) for p in paths[::step][:PER_KIND] for m in MUTATIONS
            if not (m == "a string" and isinstance(_value(data, p), str))]


def _mutated(data: dict, path: tuple, mutation: str) -> dict:
    d = copy.deepcopy(data)
    node = d
    for k in path[:-1]:
        node = node[k]
    if mutation == "deleted":
        if isinstance(node, list):
            node.pop(path[-1])
        else:
            del node[path[-1]]
    else:
        node[path[-1]] = copy.deepcopy(MUTATIONS[mutation])
    return d


def _run_edited(saved: Path, edited: dict, argv_of, case: str):
    with Sandbox() as sb:
        rec = sb.add("rec.edf", DATA)
        folder = sb.inputs / "result"
        folder.mkdir()
        if (saved.parent / "arrays.npz").exists():
            shutil.copy(saved.parent / "arrays.npz", folder / "arrays.npz")
        (folder / "result.json").write_text(json.dumps(edited))
        outcome = run_cli(sb, argv_of(rec, folder / "result.json"), case=case, uses_out=False, klass="results",
                          hang_s=REPORT_HANG_S)
        assert outcome.ok, outcome.describe()
        if outcome.kind == "errors":  # the message names the field (its last key at least)
            return outcome
        return outcome


@pytest.mark.parametrize("kind", ["identify", "control", "validate", "batch"])
def test_hand_edited_results_through_report(saved_results, kind):
    saved = saved_results[kind]
    data = json.loads(saved.read_text())
    errors = 0
    for path, mutation in _cases(data):
        edited = _mutated(data, path, mutation)
        outcome = _run_edited(saved, edited, lambda rec, res: ["report", res, "--out", res.parent.parent.parent / "work" / "out" / "r.html"],
                              f"results: report {kind} {'.'.join(map(str, path))} {mutation}")
        if outcome.kind == "errors":
            errors += 1
            named = next(str(k) for k in reversed(path) if isinstance(k, str))  # a list item: its list
            assert named in outcome.stderr or "kind" in outcome.stderr, outcome.describe()
    assert errors, "no mutation was refused: the cases test nothing"


MODEL_CASES = {
    "missing drift": lambda c: c.pop("drift"),
    "string dt": lambda c: c.__setitem__("dt", "0.0625"),
    "zero dt": lambda c: c.__setitem__("dt", 0.0),
    "null coefficients": lambda c: c["drift"].__setitem__("coef", None),
    "null coefficient": lambda c: c["diffusion"]["coef"].__setitem__(0, None),
    "too few coefficients": lambda c: c["drift"].__setitem__("coef", [1.0]),
    "basis of another length": lambda c: c.__setitem__("basis", ["1", "x"]),
    "missing basis": lambda c: c.pop("basis"),
}


@pytest.mark.parametrize("case", [*MODEL_CASES, "channels a list", "channels a string", "channels null"])
def test_hand_edited_model_for_control(saved_results, case):
    saved = saved_results["identify"]
    data = json.loads(saved.read_text())
    if case in MODEL_CASES:
        MODEL_CASES[case](data["channels"]["FP1-F7"])
        field = {"missing drift": "drift", "string dt": "dt", "zero dt": "dt", "missing basis": "basis",
                 "null coefficient": "diffusion.coef[0]"}.get(case, "coef")
    else:
        data["channels"] = {"channels a list": list(data["channels"].values()), "channels a string": "FP1-F7",
                            "channels null": None}[case]
        field = "channels"
    outcome = _run_edited(saved, data, lambda rec, res: ["control", rec, *ONSET, "-c", "FP1-F7", "--model", res,
                                                        "--no-report", "--out", res.parent.parent.parent / "work" / "out"],
                          f"results: control --model {case}")
    _clear_error(outcome, field)
