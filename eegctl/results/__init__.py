"""Typed results: one frozen dataclass per result kind, saved and loaded by :mod:`.base`.

A layer between ``evaluate`` and ``report``: pipelines return these objects, report, CLI and
batch read them by attribute. ``eegctl.results.base`` owns ``schema_version``, the JSON and the
arrays file; each kind lives in its own module (``identify``, ``control``, ``validate``,
``batch``), imported when first used.
"""

from __future__ import annotations

import importlib
from typing import Any

from .base import (
    ARRAYS_NAME,
    KINDS,
    RESULT_NAME,
    SCHEMA_VERSION,
    InputInfo,
    Provenance,
    Result,
    from_json,
    load,
    load_arrays,
    read_json,
    register,
    result_class,
    result_file,
    save,
    to_json,
)

__all__ = [
    "SCHEMA_VERSION", "KINDS", "RESULT_NAME", "ARRAYS_NAME", "InputInfo", "Provenance", "Result",
    "to_json", "from_json", "register", "result_class", "result_file", "read_json", "save", "load",
    "load_arrays",
]

#: Per-kind classes available as ``eegctl.results.<name>`` (their module is imported on first use).
_LAZY = {
    "IdentifyResult": "identify", "ChannelFit": "identify", "RegimeFits": "identify",
    "ControlResult": "control", "ValidateResult": "validate", "BatchRow": "batch", "BatchResult": "batch",
}


def __getattr__(name: str) -> Any:
    """The per-kind result classes, imported on first use (``eegctl.results.IdentifyResult``)."""
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
