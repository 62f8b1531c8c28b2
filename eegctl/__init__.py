"""eegctl: stochastic models and closed-loop control of seizure EEG.

The public Python API. The CLI (``eegctl ...``) is a thin layer over these functions.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("eegctl")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from .errors import ConfigError, EegctlError, InputError, ModelError

__all__ = ["__version__", "EegctlError", "InputError", "ConfigError", "ModelError"]
