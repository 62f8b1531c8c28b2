"""Choosing channels by name: exact names first, loose matches only when unique."""

from __future__ import annotations

from typing import TYPE_CHECKING

from eegctl.errors import InputError, suggest

if TYPE_CHECKING:
    from .edf import RecordingInfo

__all__ = ["resolve_channels"]


def _key(name: str) -> str:
    return name.strip().rstrip(".").lower()


def resolve_channels(info: RecordingInfo, names: list[str] | None = None, *, include_non_eeg: bool = False) -> list[str]:
    """Map user channel names to exposed names.

    An exact name (or header label) always wins. Otherwise the match is loose (case
    ignored, trailing dots ignored) and must be unique: two channels that differ only by
    case or a trailing dot (``FP1-F7`` / ``fp1-f7``, ``C3`` / ``C3.``) make a loose name
    ambiguous, which is an error listing the candidates. ``None`` gives the default set (EEG
    channels; non-EEG too with ``include_non_eeg``). A duplicated header label (``T8-P8``)
    selects its first occurrence.
    """
    if names is None:
        return info.ch_names if include_non_eeg else info.default_channels
    exact = {c.name: c.name for c in info.channels}
    for c in info.channels:  # header labels as aliases (first occurrence wins)
        exact.setdefault(c.label, c.name)
    loose: dict[str, list[str]] = {}
    for alias, target in exact.items():
        hits = loose.setdefault(_key(alias), [])
        if target not in hits:
            hits.append(target)
    out: list[str] = []
    for name in names:
        hit = exact.get(name)
        if hit is None:
            candidates = loose.get(_key(name), [])
            if len(candidates) > 1:
                raise InputError(
                    f"channel {name!r} is ambiguous in {info.path.name}: it matches "
                    f"{', '.join(repr(c) for c in candidates)} (they differ only by case or a trailing dot); "
                    "give the exact name."
                )
            if not candidates:
                raise InputError(
                    f"unknown channel {name!r} in {info.path.name}." + suggest(name, info.ch_names)
                    + " Run 'eegctl info' on the recording to list its channels."
                )
            hit = candidates[0]
        if hit not in out:
            out.append(hit)
    return out
