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
from .io import (
    describe_recording,
    find_seizures,
    parse_chbmit_summary,
    read_info,
    read_recording,
)
from .preprocess import block_average, normalize, prepare_recording
from .simulate import PolynomialSDE, VanDerPol, euler_maruyama

__all__ = [
    "__version__",
    # errors
    "EegctlError", "InputError", "ConfigError", "ModelError",
    # loading and preprocessing
    "read_info", "read_recording", "describe_recording", "find_seizures", "parse_chbmit_summary",
    "prepare_recording", "normalize", "block_average",
    # simulation
    "euler_maruyama", "PolynomialSDE", "VanDerPol",
]
