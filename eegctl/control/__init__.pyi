# The public names of eegctl.control and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .closed_loop import ControlResult, run_closed_loop
from .inverse import NOISE_MODES, InverseController, check_gain

__all__ = ["ControlResult", "InverseController", "NOISE_MODES", "check_gain", "run_closed_loop"]
