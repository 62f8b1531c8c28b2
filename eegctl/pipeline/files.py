"""Locating the pipeline TOML files shipped with eegctl (``pipelines/`` in the repository)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from eegctl.errors import ConfigError, suggest

__all__ = ["pipeline_dir", "pipeline_path"]


def pipeline_dir() -> Path:
    """The folder holding the bundled pipeline files.

    An installed eegctl ships them as ``eegctl.pipelines_data``; a source checkout reads the
    top-level ``pipelines/`` folder.
    """
    source_tree = Path(__file__).resolve().parents[2] / "pipelines"
    if (source_tree / "eeg.toml").is_file():
        return source_tree
    spec = importlib.util.find_spec("eegctl.pipelines_data")  # a namespace package: no __init__
    for location in (spec.submodule_search_locations or []) if spec else []:
        if (Path(location) / "eeg.toml").is_file():
            return Path(location)
    raise ConfigError(
        f"cannot find eegctl's pipeline files (eeg.toml) in {source_tree} or the installed package; "
        "reinstall eegctl."
    )


def pipeline_path(name: str) -> Path:
    """Path of the bundled pipeline ``name`` (with or without ``.toml``)."""
    folder = pipeline_dir()
    stem = name.removesuffix(".toml")
    path = folder / f"{stem}.toml"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.toml"))
        raise ConfigError(f"no bundled pipeline {stem!r}; known: {', '.join(known)}." + suggest(stem, known))
    return path
