"""Output names built from channel labels and file names stay inside --out (issue 8, item 3)."""

from __future__ import annotations

import os

import pytest

from eegctl.errors import InputError
from eegctl.io.paths import output_dir, safe_name

HOSTILE = ["../../x", "..", ".", "/etc/passwd", "a/b\\c", "C:\\evil", "\x01\x02ctl", "\x1b[31m", "x" * 500,
           "<script>", "$(id)", "", " ", "...", ".hidden", "CON", "é日本", "a\u202eb", "-rf", "~root"]


@pytest.mark.parametrize("name", HOSTILE, ids=[repr(h)[:30] for h in HOSTILE])
def test_safe_name_is_one_plain_component(name):
    s = safe_name(name)
    assert s and len(s) <= 64 + 7
    assert all(c.isascii() and (c.isalnum() or c in "._+-") for c in s)
    assert not s.startswith(".")  # never hidden (temporaries are the only dot-files)
    assert ".." not in s and os.sep not in s


def test_safe_name_keeps_plain_names_and_separates_changed_ones():
    assert safe_name("FP1-F7") == "FP1-F7"
    assert safe_name("T8-P8-0") == "T8-P8-0"
    assert safe_name("a/b") != safe_name("a_b")  # a hash keeps distinct names distinct
    assert len({safe_name(h) for h in HOSTILE}) == len(HOSTILE)


@pytest.mark.parametrize("name", HOSTILE, ids=[repr(h)[:30] for h in HOSTILE])
def test_output_dir_stays_inside_out(tmp_path, name):
    root = (tmp_path / "out").resolve()
    for parts in ((name,), (name, "identify"), ("rec", f"control-{name}")):
        p = output_dir(tmp_path / "out", *parts)
        assert root in p.resolve().parents
        assert len(p.relative_to(root).parts) == len(parts)


def test_output_dir_refuses_symlink_escape(tmp_path):
    """A component that already exists as a symlink pointing outside --out is refused."""
    (tmp_path / "out").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "out" / "rec").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(InputError, match="outside the output folder"):
        output_dir(tmp_path / "out", "rec", "identify")


def test_hostile_file_stem_and_label_through_control(tmp_path, run_cli, make_edf):
    """A recording named '..edf'-like and a channel labelled '../../x': outputs stay in --out and
    the inputs are untouched."""
    import numpy as np

    rng = np.random.default_rng(3)
    data = 50 * (np.sin(np.arange(256 * 120) / 13.0)[:, None] + 0.5 * rng.standard_normal((256 * 120, 2)))
    rec = make_edf("..x..edf", data, ["../../x", "F7-T7"])
    before = (rec.read_bytes(), rec.stat().st_mtime_ns)
    out = tmp_path / "out"
    code, _, err = run_cli("control", rec, "--channel=../../x", "--onset", "60", "--no-report", "--out", out)
    assert code == 0, err
    written = [p for p in tmp_path.rglob("*") if p.is_file() and p != rec]
    assert written and all(out.resolve() in p.resolve().parents for p in written), written
    assert (rec.read_bytes(), rec.stat().st_mtime_ns) == before


def test_stale_temps_of_a_killed_writer_are_cleaned(tmp_path):
    import os
    import time

    from eegctl.io.atomic import STALE_TEMP_S, write_text_atomic

    old = tmp_path / ".result.json.abc123.tmp"
    fresh = tmp_path / ".result.json.def456.tmp"  # a concurrent writer's: must survive
    other = tmp_path / ".report.html.xyz.tmp"
    for p in (old, fresh, other):
        p.write_text("partial")
    past = time.time() - STALE_TEMP_S - 60
    os.utime(old, (past, past))
    os.utime(other, (past, past))
    write_text_atomic(tmp_path / "result.json", "{}")
    assert not old.exists() and fresh.exists() and other.exists()
    assert (tmp_path / "result.json").read_text() == "{}"
