"""Helpers shared by the tests (importable as ``tests.helpers``)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"


def shared_file(*parts: str) -> Path:
    """Path of a real recording in ../shared/data (read in place), or skip with the reason."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"real recording {path} is absent (../shared/data is not laid out here)")
    return path


def count_calls(monkeypatch: pytest.MonkeyPatch, *targets: tuple[object, str, str]) -> dict[str, int]:
    """Wrap each ``(owner, attribute, label)`` in a call counter (undone after the test);
    returns the counts by label, updated live."""
    calls: dict[str, int] = {}

    def counted(fn, label):
        def wrapper(*args, **kwargs):
            calls[label] = calls.get(label, 0) + 1
            return fn(*args, **kwargs)
        return wrapper

    for owner, name, label in targets:
        monkeypatch.setattr(owner, name, counted(getattr(owner, name), label))
    return calls


def result_dir(parent: Path, kind: str) -> Path:
    """The one output folder of ``kind`` under ``parent``: ``kind/`` (the default configuration)
    or ``kind-<what differs>-<hash>/`` (issue 12: one folder per configuration)."""
    found = [p for p in parent.iterdir() if (p.name == kind or p.name.startswith(f"{kind}-"))
             and (p / "result.json").is_file()]
    assert len(found) == 1, (kind, sorted(p.name for p in parent.iterdir()))
    return found[0]
