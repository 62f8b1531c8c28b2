"""Data-level hostility through ``eegctl identify --no-report`` and ``eegctl control``.

The headers are valid, the samples are not friendly (constant, digital extremes, square waves,
spikes), or the labels are hostile but legal EDF (``../../x``, ``<script>``, ``/etc/passwd``):
each run must end in a clear error or a success whose outputs are whole and inside ``--out``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.fuzz import corpus
from tests.fuzz.runner import Sandbox, run_cli

DATA = corpus.seed_edf("data")  # 2 channels, 256 Hz, 120 s
ONSET = ["--onset", "60"]
DATA_CASES = corpus.data_mutations(DATA)
SAFE_HOSTILE = ["../../x", "..", ".", "/etc/passwd", "<script>", "a/b\\c", "C:\\evil", "x;rm -rf ~",
                "$(reboot)", "`id`", "%s%s%n", "{0}{1}", "'\"quote", "&amp;&lt;", "CON", "x" * 16,
                "..\\..\\x", "EDF Annotations"]
MARKUP_LABELS = ["[/bold]", "[red]x[/red]"]

def _ids(values):
    return [repr(v).encode("ascii", "backslashreplace").decode() for v in values]


def _run(data: bytes, argv: list[str], case: str):
    with Sandbox() as sb:
        rec = sb.add("rec.edf", data)
        outcome = run_cli(sb, [argv[0], rec, *argv[1:]], case=case)
        results = {p.relative_to(sb.work / "out").as_posix(): json.loads(p.read_text())
                   for p in (sb.work / "out").rglob("result.json")} if outcome.ok else {}
    assert outcome.ok, outcome.describe()
    return outcome, results


@pytest.mark.parametrize("case", DATA_CASES, ids=[c[0] for c in DATA_CASES])
def test_identify_hostile_data(case):
    outcome, results = _run(case[1], ["identify", "--no-report", *ONSET], f"identify {case[0]}")
    if case[0] in ("all zero", "all digital min", "all digital max"):
        assert outcome.kind == "errors" and "flat channel" in outcome.stderr


@pytest.mark.parametrize("case", DATA_CASES, ids=[c[0] for c in DATA_CASES])
def test_control_hostile_data(case):
    _run(case[1], ["control", "--channel", "FP1-F7", "--no-report", *ONSET], f"control {case[0]}")


@pytest.mark.parametrize("label", SAFE_HOSTILE, ids=_ids(SAFE_HOSTILE))
def test_identify_hostile_label(label):
    buf = corpus.set_labels(DATA, [label])
    outcome, results = _run(buf, ["identify", "--no-report", *ONSET], f"identify label {label!r}")
    if outcome.kind != "errors":  # named from the file and the configuration (--onset), never the label
        assert len(results) == 1 and next(iter(results)).startswith("rec/identify-onset-60"), results


@pytest.mark.parametrize("label", SAFE_HOSTILE, ids=_ids(SAFE_HOSTILE))
def test_control_hostile_label(label):
    buf = corpus.set_labels(DATA, [label])
    outcome, results = _run(buf, ["control", f"--channel={label}", "--no-report", *ONSET],
                            f"control label {label!r}")
    for rel in results:  # the folder name is sanitized: one level below rec/, ASCII-safe
        parts = rel.split("/")
        assert len(parts) == 3 and parts[0] == "rec" and parts[1].startswith("control-"), rel
        assert all(c.isalnum() or c in "._+-" for c in parts[1]), rel


@pytest.mark.parametrize("label", MARKUP_LABELS, ids=_ids(MARKUP_LABELS))
@pytest.mark.parametrize("command", ["identify", "control"])
def test_markup_label_in_tables(command, label):
    buf = corpus.set_labels(DATA, [label])
    extra = ["--no-report", *ONSET] + ([f"--channel={label}"] if command == "control" else [])
    outcome, _ = _run(buf, [command, *extra], f"{command} label {label!r}")
    assert label in outcome.stdout


def test_identify_with_report_hostile_label():
    """One full run with the HTML report: a ``<script>`` label is escaped in the page."""
    buf = corpus.set_labels(DATA, ["<script>", "x\"onload='1'"])
    with Sandbox() as sb:
        rec = sb.add("rec.edf", buf)
        outcome = run_cli(sb, ["identify", rec, *ONSET], case="identify report <script>")
        assert outcome.ok, outcome.describe()
        page = next((sb.work / "out" / "rec").glob("identify*/report.html")).read_text()
    assert "<script>" not in page and "&lt;script&gt;" in page


@settings(max_examples=20, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(["noise", "sine", "steps", "spikes", "ramp"]),
       scale=st.sampled_from([1, 2, 100, 32767]), seed=st.integers(0, 2**16),
       command=st.sampled_from(["identify", "control"]))
def test_hypothesis_hostile_samples(kind, scale, seed, command):
    rng = np.random.default_rng(seed)
    n = 256 * 120 * 2
    t = np.arange(n)
    base = {"noise": rng.standard_normal(n), "sine": np.sin(t / 7.0), "steps": np.sign(np.sin(t / 500.0)),
            "spikes": (rng.random(n) < 0.001) * 1.0, "ramp": (t % 4096) / 4096.0 - 0.5}[kind]
    values = np.clip(np.round(base * scale), -32768, 32767)
    argv = [command, "--no-report", *ONSET] + (["--channel", "FP1-F7"] if command == "control" else [])
    _run(corpus.set_data(DATA, values), argv, f"{command} {kind} x{scale} seed {seed}")
