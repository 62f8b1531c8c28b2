"""Pipeline configuration: TOML files validated against frozen dataclasses that hold the defaults.

Precedence: dataclass defaults < TOML file (and the files it ``extends``) < ``--set KEY=VALUE``
overrides (dotted keys for nested sections, values parsed as TOML literals, falling back to a
plain string). Unknown keys raise :class:`eegctl.errors.ConfigError` with a "did you mean"
suggestion; values are type-checked and coerced (int -> float, list -> tuple of the element
type) and every numeric value is checked against its range in :data:`eegctl.options.RANGES`
(:func:`check_range`; NaN is never a valid number). Generic: any frozen dataclass tree works (the VdP validation and the EEG pipeline).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, Literal, get_args, get_origin, get_type_hints

from eegctl.errors import ConfigError, suggest
from eegctl.options import RANGES

__all__ = [
    "build",
    "load_toml",
    "parse_override",
    "apply_overrides",
    "load_config",
    "config_to_dict",
    "check_range",
]


def check_range(key: str, value: Any) -> Any:
    """Check a numeric setting (or each element of a list setting) against its range in
    :data:`eegctl.options.RANGES`; raise :class:`ConfigError` naming ``key`` (the CLI names the
    flag instead when the value came from one). Returns ``value``; a key without a range, or a
    value that is not a number (``None``), passes."""
    rng = RANGES.get(key)
    if rng is None:
        return value
    for v in value if isinstance(value, tuple | list) else (value,):
        if isinstance(v, int | float) and not isinstance(v, bool) and v not in rng:
            raise ConfigError(f"{key} must be in {rng}, got {v!r}{' (' + rng.note + ')' if rng.note else ''}.", key=key)
    return value


def _type_name(tp) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _coerce(value: Any, tp, where: str) -> Any:
    """Check/coerce ``value`` to annotation ``tp``; raise ConfigError naming ``where``."""
    origin = get_origin(tp)
    if tp is Any:
        return value
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} must be a table (section) of settings, got {value!r}.", key=where)
        return build(tp, value, where=where)
    if origin in (typing.Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"{where}: invalid value {value!r}.", key=where)
    if origin is Literal:
        allowed = get_args(tp)
        if value not in allowed:
            raise ConfigError(
                f"{where} must be one of {', '.join(map(repr, allowed))}, got {value!r}."
                + suggest(str(value), [str(a) for a in allowed]),
                key=where,
            )
        return value
    if origin in (tuple, list):
        if isinstance(value, str) or not isinstance(value, Iterable):
            raise ConfigError(f"{where} must be a list, got {value!r} (e.g. [1.0, 2.0]).", key=where)
        args = get_args(tp)
        elem = args[0] if args else Any
        return tuple(_coerce(v, elem, f"{where}[{k}]") for k, v in enumerate(value))
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where} must be true or false, got {value!r}.", key=where)
    if tp is int:
        if isinstance(value, bool) or not (
            isinstance(value, int) or (isinstance(value, float) and value.is_integer())
        ):
            raise ConfigError(f"{where} must be an integer, got {value!r}.", key=where)
        return int(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} must be a number, got {value!r}.", key=where)
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}.", key=where)
        return value
    if isinstance(tp, type) and isinstance(value, tp):
        return value
    raise ConfigError(f"{where} must be of type {_type_name(tp)}, got {value!r}.", key=where)


def build(cls, data: Mapping[str, Any] | None = None, *, where: str = ""):
    """Build dataclass ``cls`` from a (nested) mapping; missing keys take the defaults."""
    data = dict(data or {})
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        k = unknown[0]
        full = f"{where}.{k}" if where else k
        raise ConfigError(
            f"unknown setting {full!r}; expected one of {', '.join(sorted(fields))}."
            + suggest(k, fields),
            key=full,
        )
    kwargs = {}
    for name, value in data.items():
        full = f"{where}.{name}" if where else name
        kwargs[name] = check_range(full, _coerce(value, hints[name], full))
    try:
        obj = cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"invalid settings in {where or cls.__name__}: {exc}") from None
    return obj


def _merge(base: dict, top: Mapping) -> dict:
    out = dict(base)
    for k, v in top.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


def load_toml(path: str | Path, *, _seen: tuple = ()) -> dict:
    """Read a TOML file; a top-level ``extends = "other.toml"`` (relative to the file) is
    loaded first and this file's tables are merged over it."""
    path = Path(path)
    if path.resolve() in _seen:
        raise ConfigError(f"pipeline file {path} extends itself (cycle {list(_seen)}).")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"pipeline file not found: {path}; check the path.") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"pipeline file {path} is not valid TOML: {exc}.") from None
    parent = data.pop("extends", None)
    if parent is not None:
        base = load_toml(path.parent / parent, _seen=(*_seen, path.resolve()))
        data = _merge(base, data)
    return data


def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``KEY=VALUE`` (dotted key; VALUE a TOML literal, else a plain string)."""
    if "=" not in text:
        raise ConfigError(f"override must look like KEY=VALUE (e.g. control.gain=0.5), got {text!r}.")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise ConfigError(f"override key must be dotted names (e.g. control.gain), got {key!r}.")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key.split("."), value


def apply_overrides(data: Mapping, overrides: Iterable[str]) -> dict:
    """Return ``data`` with each ``KEY=VALUE`` override set (nested tables created)."""
    out = _merge({}, data)
    for text in overrides:
        parts, value = parse_override(text)
        node = out
        for p in parts[:-1]:
            nxt = node.get(p)
            if not isinstance(nxt, dict):
                nxt = {} if nxt is None else nxt
                if not isinstance(nxt, dict):
                    raise ConfigError(f"override {text!r}: {p!r} is a value, not a section.")
                node[p] = nxt
            node = nxt
        node[parts[-1]] = value
    return out


def load_config(cls, path: str | Path | None = None, overrides: Iterable[str] = (), *, data=None):
    """Defaults (``cls``) < ``data`` < file at ``path`` < ``overrides``; returns a ``cls``."""
    merged = _merge({}, data or {})
    if path is not None:
        merged = _merge(merged, load_toml(path))
    merged = apply_overrides(merged, overrides)
    return build(cls, merged)


def config_to_dict(cfg) -> dict:
    """Resolved configuration as plain JSON-able data (tuples -> lists, inf -> "inf")."""

    def conv(v):
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [conv(x) for x in v]
        if isinstance(v, float) and math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v

    return conv(dataclasses.asdict(cfg))
