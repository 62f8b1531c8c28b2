"""Run one hostile input through the real CLI (in-process) and judge what happened.

Every run happens in a fresh sandbox: ``inputs/`` holds the input files, ``work/`` is the
current directory (empty at the start) and ``work/out`` is ``--out``. After the run the
sandbox is inspected:

- exit code 2 with exactly one ``error: ...`` line on stderr (warnings aside), no traceback
  and no file written under ``--out``  -> a *clear error*;
- exit code 0 with every output whole (``result.json`` parses as strict JSON, ``arrays.npz``
  loads without pickle, ``report.html`` ends with ``</html>``) -> a *success* (or a *skip*
  when the result lists skipped channels);
- anything else is a failure, counted by kind: an exception escaping ``main`` (traceback), a
  run longer than :data:`HANG_S` (hang), a hidden/temporary file left under ``--out``
  (partial), a file created anywhere but ``--out`` (outside), an input whose bytes or mtime
  changed (modified), a malformed error message (bad_error), and for a case that states what
  it expects (``expect``: a regex the error line must match), an exit 0 or another error
  (wrong: a silent wrong result, or the wrong complaint).

Cases of a named corpus class (``klass``) are counted per class in the summary line.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import signal
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HANG_S = 10.0
COUNTERS = ("tried", "errors", "successes", "skips", "tracebacks", "hangs", "partial", "outside",
            "modified", "bad_error", "bad_output", "wrong")
MUST_BE_ZERO = ("tracebacks", "hangs", "partial", "outside", "modified", "bad_error", "bad_output", "wrong")


class Hang(BaseException):
    """Raised by the alarm when one input runs longer than HANG_S."""


@dataclass
class Collector:
    """Session-wide counts (printed by tests/fuzz/conftest.py)."""

    counts: dict = field(default_factory=lambda: dict.fromkeys(COUNTERS, 0))
    by_command: dict = field(default_factory=dict)
    by_class: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)

    def add(self, outcome: Outcome) -> None:
        self.counts["tried"] += 1
        self.by_command[outcome.command] = self.by_command.get(outcome.command, 0) + 1
        if outcome.klass:
            self.by_class[outcome.klass] = self.by_class.get(outcome.klass, 0) + 1
        self.counts[outcome.kind] += 1
        for p in outcome.problems:
            self.counts[p.split(":", 1)[0]] += 1
        if outcome.problems or outcome.kind in ("tracebacks", "hangs"):
            self.failures.append(f"{outcome.case}: {outcome.kind} {outcome.problems} {outcome.detail[-300:]}")


COLLECTOR = Collector()


@dataclass
class Outcome:
    command: str
    case: str
    code: int | None
    stdout: str
    stderr: str
    kind: str  # errors | successes | skips | tracebacks | hangs
    elapsed: float
    problems: list[str]
    detail: str = ""
    klass: str = ""  # the class of hostile input (issue 17: os-errors, values, usage, escapes, results, ...)

    @property
    def ok(self) -> bool:
        return self.kind in ("errors", "successes", "skips") and not self.problems

    def describe(self) -> str:
        return (f"case {self.case!r}: {self.kind}, exit {self.code}, {self.elapsed:.2f} s, problems "
                f"{self.problems}\nstderr: {self.stderr[-2000:]}\n{self.detail[-3000:]}")


def _snapshot(folder: Path) -> dict[str, tuple[int, int, bytes]]:
    snap = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() or p.is_symlink():
            st = p.lstat()
            snap[os.fspath(p.relative_to(folder))] = (st.st_size, st.st_mtime_ns, p.read_bytes() if p.is_file() else b"")
    return snap


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if not p.is_dir()) if folder.exists() else []


def check_outputs(out: Path) -> list[str]:
    """Problems with the files under ``out``: temporaries, or outputs that are not whole."""
    problems = []
    for p in _files(out):
        rel = p.relative_to(out)
        if any(part.startswith(".") for part in rel.parts) or p.name.endswith(".tmp"):
            problems.append(f"partial: {rel}")
            continue
        try:
            if p.name == "result.json":
                json.loads(p.read_text(encoding="utf-8"), parse_constant=_reject_constant)
                if not (p.parent / "arrays.npz").is_file():
                    problems.append(f"bad_output: {rel} without arrays.npz beside it")
            elif p.suffix == ".npz":
                with np.load(p, allow_pickle=False) as z:
                    for k in z.files:
                        z[k]
            elif p.suffix == ".html":
                if not p.read_text(encoding="utf-8").rstrip().endswith("</html>"):
                    problems.append(f"bad_output: {rel} does not end with </html>")
            elif p.suffix == ".csv":
                if not p.read_text(encoding="utf-8").endswith("\n"):
                    problems.append(f"bad_output: {rel} is cut")
        except Exception as exc:  # noqa: BLE001 - any failure to read back is a bad output
            problems.append(f"bad_output: {rel}: {type(exc).__name__}: {exc}")
    return problems


def _reject_constant(name: str):
    raise ValueError(f"non-standard JSON constant {name}")


def _error_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.strip() and not ln.startswith(("warning:", "eegctl: WARNING", "eegctl: INFO"))]


class Sandbox:
    """A fresh ``inputs/`` + empty ``work/`` (the cwd of the run) with ``work/out`` as --out."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="eegctl-fuzz-"))
        self.inputs = self.root / "inputs"
        self.work = self.root / "work"
        self.inputs.mkdir()
        self.work.mkdir()

    def add(self, name: str, data: bytes) -> Path:
        p = self.inputs / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
        return p

    def close(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> Sandbox:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_cli(sandbox: Sandbox, argv: list[str], *, case: str, uses_out: bool = True,
            collector: Collector = COLLECTOR, klass: str = "", expect: str | None = None,
            hang_s: float = HANG_S) -> Outcome:
    """Run ``eegctl argv...`` (``--out out`` appended when ``uses_out``) inside ``sandbox``;
    a run longer than ``hang_s`` is a hang (a whole report of a hand-edited result: longer).

    ``expect``: a regex the one error line must match (the case must be refused so).
    """
    from eegctl.cli.main import main

    argv = [str(a) for a in argv] + (["--out", "out"] if uses_out else [])
    before_inputs = _snapshot(sandbox.inputs)
    out_dir = sandbox.work / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    old_cwd = os.getcwd()
    old_handler = signal.signal(signal.SIGALRM, _alarm)
    code: int | None = None
    kind = ""
    detail = ""
    t0 = time.perf_counter()
    try:
        os.chdir(sandbox.work)
        signal.setitimer(signal.ITIMER_REAL, hang_s)
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = main(argv)
    except Hang:
        kind, detail = "hangs", f"still running after {hang_s} s"
    except BaseException:  # noqa: BLE001 - the point is to see every escape
        kind, detail = "tracebacks", traceback.format_exc()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old_handler)
        os.chdir(old_cwd)
    elapsed = time.perf_counter() - t0
    err = stderr.getvalue()
    problems: list[str] = []
    if "\x1b" in err or "\x1b" in stdout.getvalue():
        problems.append("bad_error: a raw ESC reached the terminal")
    if not kind:
        if "Traceback (most recent call last)" in err or "Traceback" in stdout.getvalue():
            kind, detail = "tracebacks", err
        elif code == 2:
            kind = "errors"
            lines = _error_lines(err)
            if len(lines) != 1 or not lines[0].startswith("error: "):
                problems.append(f"bad_error: stderr is not one 'error: ...' line: {lines!r}")
            written = _files(out_dir)
            if written:
                problems.append(f"partial: an error run left files under --out: {[os.fspath(p) for p in written]}")
        elif code == 0:
            kind = "successes"
            for res in out_dir.rglob("result.json") if out_dir.exists() else []:
                try:
                    if json.loads(res.read_text(encoding="utf-8")).get("skipped"):
                        kind = "skips"
                except (ValueError, OSError):
                    pass
        else:
            kind, detail = "tracebacks", f"unexpected exit code {code}: {err}"
    problems += check_outputs(out_dir)
    after_inputs = _snapshot(sandbox.inputs)
    if after_inputs != before_inputs:
        changed = sorted(set(after_inputs) ^ set(before_inputs)) + sorted(
            k for k in set(after_inputs) & set(before_inputs) if after_inputs[k] != before_inputs[k])
        problems.append(f"modified: inputs folder changed: {changed}")
    stray = [p for p in _files(sandbox.work) if out_dir not in p.parents]
    stray += [p for p in _files(sandbox.root) if sandbox.work not in p.parents and sandbox.inputs not in p.parents]
    if stray:
        problems.append(f"outside: files written outside --out: {[os.fspath(p) for p in stray]}")
    if expect is not None and kind not in ("tracebacks", "hangs"):
        lines = _error_lines(err)
        if kind != "errors" or not lines or not re.search(expect, lines[0]):
            problems.append(f"wrong: expected an error matching {expect!r}, got {kind} (exit {code}): {lines[:1]!r}")
    outcome = Outcome(argv[0], case, code, stdout.getvalue(), err, kind, elapsed, problems, detail, klass)
    collector.add(outcome)
    return outcome


def _alarm(signum, frame):  # noqa: ARG001
    raise Hang()
