"""Nothing a user needs is cut off in an 80-column terminal (issue 12, item 5, CLI part):
validate's numbers are whole, and printed output paths stay whole on one line when piped."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.helpers import result_dir


def _run(args, tmp_path, width=80):
    env = {**os.environ, "COLUMNS": str(width)}
    out = subprocess.run([sys.executable, "-m", "eegctl.cli.main", *map(str, args)], capture_output=True,
                         text=True, env=env, check=False, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_validate_at_80_columns_keeps_numbers_and_paths_whole(tmp_path):
    out_dir = tmp_path / ("a-long-folder-name-" * 4) / "results"
    stdout = _run(["validate", "ngrc-vs-sngrc", "--seeds", "2", "--out", out_dir], tmp_path)
    assert "…" not in stdout, stdout
    assert all(len(line) <= 80 for line in stdout.splitlines() if not line.startswith(("result:", "report:"))), stdout
    vdir = result_dir(out_dir, "validate")
    res = json.loads((vdir / "result.json").read_text())
    numbers = []
    for entry in res["cases"]["ngrc-vs-sngrc"]["settings"]:
        numbers.append(entry["causal_floor"])
        for modes in entry["models"].values():
            for st in modes.values():
                numbers.append(st["rmse"]["total"]["mean"])
    for v in numbers:
        assert f"{v:.4g}" in stdout, (v, stdout)
    lines = stdout.splitlines()
    assert f"result: {vdir / 'result.json'}" in lines, stdout
    assert f"report: {vdir / 'report.html'}" in lines, stdout


def test_output_paths_stay_on_one_line_when_piped(tmp_path):
    from tests.helpers import ROOT

    out_dir = tmp_path / ("another-long-folder-name-" * 4)
    stdout = _run(["identify", ROOT / "data" / "chb00_01.edf", "-c", "FP1-F7", "--out", out_dir], tmp_path)
    paths = {ln.split(": ", 1)[0]: ln.split(": ", 1)[1] for ln in stdout.splitlines()
             if ln.startswith(("result: ", "report: "))}
    assert set(paths) == {"result", "report"}, stdout
    for name, p in paths.items():  # the whole path on its line: it exists
        assert p.startswith(str(out_dir)) and os.path.isfile(p) and p.endswith(f"{name}.{'json' if name == 'result' else 'html'}"), stdout
    assert "…" not in stdout, stdout
