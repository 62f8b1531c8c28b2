"""eegctl: stochastic models and closed-loop control of seizure EEG.

The public Python API. The CLI (``eegctl ...``) is a thin layer over these functions.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("eegctl")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from .control import InverseController, run_closed_loop
from .errors import ConfigError, EegctlError, InputError, ModelError
from .evaluate import causal_floor, kde_overlap, rmse, wasserstein_1
from .identify import KramersMoyal, diagnose, identify_series
from .io import (
    describe_recording,
    find_seizures,
    parse_chbmit_summary,
    read_info,
    read_recording,
)
from .io.sample import write_sample_recording
from .model import NGRC
from .pipeline.control import run_control
from .pipeline.identify import load_eeg_config, run_identify
from .preprocess import block_average, normalize, prepare_recording
from .report.render import render_result
from .simulate import PolynomialSDE, VanDerPol, euler_maruyama

__all__ = [
    "__version__",
    # errors
    "EegctlError", "InputError", "ConfigError", "ModelError",
    # loading and preprocessing
    "read_info", "read_recording", "describe_recording", "find_seizures", "parse_chbmit_summary",
    "prepare_recording", "normalize", "block_average", "write_sample_recording",
    # simulation
    "euler_maruyama", "PolynomialSDE", "VanDerPol",
    # identification
    "KramersMoyal", "identify_series", "diagnose",
    # model and control
    "NGRC", "InverseController", "run_closed_loop",
    "rmse", "causal_floor", "wasserstein_1", "kde_overlap",
    # pipelines and reports
    "load_eeg_config", "run_identify", "run_control", "render_result",
]
