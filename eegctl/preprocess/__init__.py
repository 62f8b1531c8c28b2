"""Preprocessing: normalization, block-average downsampling, the analysis window."""

from .prepare import Prepared, prepare_recording
from .transforms import NORMALIZATIONS, block_average, normalize
from .window import MIN_SAMPLES, Window, choose_window

__all__ = ["Prepared", "prepare_recording", "NORMALIZATIONS", "block_average", "normalize",
           "MIN_SAMPLES", "Window", "choose_window"]
