# The public API of eegctl and where each name lives. eegctl/__init__.py loads these lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the package's interface.
from ._version import __version__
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
    "EegctlError", "InputError", "ConfigError", "ModelError",
    "read_info", "read_recording", "describe_recording", "find_seizures", "parse_chbmit_summary",
    "prepare_recording", "normalize", "block_average", "write_sample_recording",
    "euler_maruyama", "PolynomialSDE", "VanDerPol",
    "KramersMoyal", "identify_series", "diagnose",
    "NGRC", "InverseController", "run_closed_loop",
    "rmse", "causal_floor", "wasserstein_1", "kde_overlap",
    "load_eeg_config", "run_identify", "run_control", "render_result",
]
