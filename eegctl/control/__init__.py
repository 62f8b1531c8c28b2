"""Inverse control of stochastic plants with NG-RC / S-NGRC models (METHOD.md section 4)."""

from .closed_loop import ControlResult, run_closed_loop
from .inverse import NOISE_MODES, InverseController, check_gain
from .training import PERTURBATION_LAWS, NGRCTraining, TrainedNGRC, perturbation, train_ngrc

__all__ = [
    "ControlResult", "InverseController", "NOISE_MODES", "check_gain", "run_closed_loop",
    "PERTURBATION_LAWS", "NGRCTraining", "TrainedNGRC", "perturbation", "train_ngrc",
]
