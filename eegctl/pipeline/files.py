"""Locating the pipeline TOML files shipped with eegctl (``pipelines/`` in the repository)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from eegctl.errors import ConfigError, suggest

__all__ = ["pipeline_dir", "pipeline_path"]


def pipeline_dir() -> Path:
    """The folder holding the bundled pipeline files.

    An installed eegctl ships them as ``eegctl.pipelines_data``; a source checkout reads the
    top-level ``pipelines/`` folder.
    """
    try:
        folder = Path(str(resources.files("eegctl.pipelines_data")))
        if folder.is_dir():
            return folder
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "pipelines"


def pipeline_path(name: str) -> Path:
    """Path of the bundled pipeline ``name`` (with or without ``.toml``)."""
    folder = pipeline_dir()
    stem = name.removesuffix(".toml")
    path = folder / f"{stem}.toml"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.toml"))
        raise ConfigError(f"no bundled pipeline {stem!r}; known: {', '.join(known)}." + suggest(stem, known))
    return path
