# The public names of eegctl.preprocess and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .prepare import Prepared, prepare_recording
from .sampling import SamplingCheck, check_sampling
from .transforms import NORMALIZATIONS, block_average, normalize
from .window import MIN_SAMPLES, Window, choose_window

__all__ = ["Prepared", "prepare_recording", "NORMALIZATIONS", "block_average", "normalize",
           "MIN_SAMPLES", "Window", "choose_window", "SamplingCheck", "check_sampling"]
