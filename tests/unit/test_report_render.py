"""Unit tests of result loading and report dispatch (eegctl.report.render)."""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io.atomic import write_json_atomic, write_npz_atomic
from eegctl.report import render as render_mod
from eegctl.report.render import load_result, render_result


def _write(tmp_path: Path, obj, name: str = "result.json") -> Path:
    p = tmp_path / name
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj), encoding="utf-8")
    return p


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        render_result(tmp_path / "nope.json")


def test_invalid_json_names_line_and_column(tmp_path):
    p = _write(tmp_path, '{"kind": "identify",\n  "config": {')
    with pytest.raises(InputError, match=r"not valid JSON .*line 2"):
        render_result(p)


@pytest.mark.parametrize("obj", [[1, 2], "\"text\"", {"config": {}}, {"kind": 3}, {"kind": ""}])
def test_not_a_result(tmp_path, obj):
    p = _write(tmp_path, obj if isinstance(obj, str) else json.dumps(obj))
    with pytest.raises(InputError, match="kind|JSON object"):
        load_result(p)


def test_unknown_kind_suggests(tmp_path):
    p = _write(tmp_path, {"kind": "identfy"})
    with pytest.raises(InputError, match=r"no report renderer.*Did you mean 'identify'"):
        render_result(p)


def test_kind_cannot_import_arbitrary_modules(tmp_path):
    p = _write(tmp_path, {"kind": "html"})
    with pytest.raises(InputError, match="no report renderer"):
        render_result(p)


def test_dispatch_calls_kind_renderer_lazily(tmp_path, monkeypatch):
    calls = []

    def render_control(result_dir, out=None, *, show_identifiers=False):
        calls.append((result_dir, out, show_identifiers))
        Path(out).write_text("<html></html>")
        return Path(out)

    fake = types.ModuleType("eegctl.report.control")
    fake.render_control = render_control
    monkeypatch.setitem(sys.modules, "eegctl.report.control", fake)
    p = _write(tmp_path, {"kind": "control"})
    out = render_result(p, show_identifiers=True)
    assert out == tmp_path / "report.html" and out.exists()
    assert calls == [(tmp_path, tmp_path / "report.html", True)]
    # a folder is accepted too, and --out is honoured
    out2 = render_result(tmp_path, tmp_path / "x.html")
    assert out2 == tmp_path / "x.html" and calls[-1][2] is False


def test_missing_renderer_module_is_an_input_error(tmp_path, monkeypatch):
    def fake_import(name):
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)

    monkeypatch.setattr(render_mod.importlib, "import_module", fake_import)
    p = _write(tmp_path, {"kind": "batch"})
    with pytest.raises(InputError, match="No renderer for result kind 'batch'"):
        render_result(p)


def test_load_result_with_and_without_arrays(tmp_path):
    write_json_atomic(tmp_path / "result.json", {"kind": "identify", "x": 1})
    res, arrays = load_result(tmp_path / "result.json")
    assert res == {"kind": "identify", "x": 1} and arrays == {}
    a = np.arange(12.0).reshape(6, 2)
    write_npz_atomic(tmp_path / "arrays.npz", {"ch0/x": a, "t": np.arange(6)})
    res, arrays = load_result(tmp_path)
    assert set(arrays) == {"ch0/x", "t"}
    np.testing.assert_array_equal(arrays["ch0/x"], a)


def test_corrupt_arrays_is_an_input_error(tmp_path):
    write_json_atomic(tmp_path / "result.json", {"kind": "identify"})
    (tmp_path / "arrays.npz").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(InputError, match="arrays.npz"):
        load_result(tmp_path / "result.json")
