"""The version of eegctl: the single source (pyproject.toml reads it; imports nothing)."""

__version__ = "0.1.0"
