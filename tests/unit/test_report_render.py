"""Unit tests of result loading and report dispatch (eegctl.report.render)."""

from __future__ import annotations

import json
import shutil
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io.atomic import write_npz_atomic
from eegctl.report import render as render_mod
from eegctl.report.render import load_result, render, render_result
from eegctl.results import load
from eegctl.results.identify import IdentifyResult

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "v1"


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
    with pytest.raises(InputError, match=r"kind 'identfy', which this eegctl cannot read.*Did you mean 'identify'"):
        render_result(p)


def test_kind_cannot_import_arbitrary_modules(tmp_path):
    p = _write(tmp_path, {"kind": "html"})
    with pytest.raises(InputError, match="cannot read"):
        render_result(p)


def _v1_identify(tmp_path: Path) -> Path:
    for name in ("result.json", "arrays.npz"):
        shutil.copy(FIXTURES / "identify" / name, tmp_path / name)
    return tmp_path / "result.json"


def test_dispatch_calls_kind_renderer_lazily_with_the_typed_result(tmp_path, monkeypatch):
    calls = []

    def render_identify(result, arrays, out, *, show_identifiers=False, result_path=None):
        calls.append((result, set(arrays), out, show_identifiers, result_path))
        Path(out).write_text("<html></html>")
        return Path(out)

    fake = types.ModuleType("eegctl.report.identify")
    fake.render_identify = render_identify
    monkeypatch.setitem(sys.modules, "eegctl.report.identify", fake)
    p = _v1_identify(tmp_path)
    out = render_result(p, show_identifiers=True)
    assert out == tmp_path / "report.html" and out.exists()
    (result, arrays, out_arg, show, rpath), = calls
    assert isinstance(result, IdentifyResult) and result == load(p)
    assert "ch0/f" in arrays and out_arg == tmp_path / "report.html" and show is True and rpath == p
    # a folder is accepted too, and --out is honoured
    out2 = render_result(tmp_path, tmp_path / "x.html")
    assert out2 == tmp_path / "x.html" and calls[-1][3] is False
    # a result in memory goes to the same renderer without reading any file
    assert render(result, {}, tmp_path / "y.html") == tmp_path / "y.html" and calls[-1][0] is result


def test_missing_renderer_module_is_an_input_error(tmp_path, monkeypatch):
    real = render_mod.importlib.import_module

    def fake_import(name, *a):
        if name == "eegctl.report.identify":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *a)

    monkeypatch.setattr(render_mod.importlib, "import_module", fake_import)
    with pytest.raises(InputError, match="No renderer for result kind 'identify'"):
        render_result(_v1_identify(tmp_path))


def test_version_1_fixtures_load_as_typed_results():
    res, arrays = load_result(FIXTURES / "identify" / "result.json")
    assert isinstance(res, IdentifyResult) and res.schema_version == 2
    assert set(res.channels) == {"FP1-F7", "F8-T8"} and "ch1/simulated" in arrays


def test_load_result_with_and_without_arrays(tmp_path):
    p = _v1_identify(tmp_path)
    (tmp_path / "arrays.npz").unlink()
    res, arrays = load_result(p)
    assert isinstance(res, IdentifyResult) and arrays == {}
    a = np.arange(12.0).reshape(6, 2)
    write_npz_atomic(tmp_path / "arrays.npz", {"ch0/x": a, "t": np.arange(6)})
    res, arrays = load_result(tmp_path)
    assert set(arrays) == {"ch0/x", "t"}
    np.testing.assert_array_equal(arrays["ch0/x"], a)


def test_corrupt_arrays_is_an_input_error(tmp_path):
    _v1_identify(tmp_path)
    (tmp_path / "arrays.npz").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(InputError, match="arrays.npz"):
        load_result(tmp_path / "result.json")


def test_invalid_field_is_named(tmp_path):
    p = _v1_identify(tmp_path)
    d = json.loads(p.read_text())
    d["channels"]["F8-T8"]["drift"]["coef"][2] = "abc"
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match=r"channels\.F8-T8\.drift\.coef\[2\] must be a number, got 'abc'"):
        render_result(p)
    assert not (tmp_path / "report.html").exists()
