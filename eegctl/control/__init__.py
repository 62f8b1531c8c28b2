"""Inverse control of stochastic plants with NG-RC / S-NGRC models (METHOD.md section 4)."""

from .closed_loop import ControlResult, run_closed_loop
from .inverse import NOISE_MODES, InverseController, check_gain
from .phases import MIN_STEPS, PhaseC, PhasePlan, plan_phases, run_phase_c
from .training import PERTURBATION_LAWS, NGRCTraining, TrainedNGRC, perturbation, train_ngrc

__all__ = [
    "MIN_STEPS", "NGRCTraining", "NOISE_MODES", "PERTURBATION_LAWS", "ControlResult", "InverseController",
    "PhaseC", "PhasePlan", "TrainedNGRC", "check_gain", "perturbation", "plan_phases", "run_closed_loop",
    "run_phase_c", "train_ngrc",
]
