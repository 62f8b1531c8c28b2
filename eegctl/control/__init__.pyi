# The public names of eegctl.control and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .calibration import PROBE_AMPLITUDE, PROBE_STEPS, Calibration, probe_input_response
from .closed_loop import ClosedLoopRun, run_closed_loop
from .device import DeviceRun, Normalizer, Policy, run_device
from .identified_plant import IdentifiedPlant
from .inverse import NOISE_MODES, InverseController, check_gain
from .oscillator import (
    OSCILLATOR_LAW,
    SampledPlant,
    TwoStepInverse,
    TwoStepRun,
    run_two_step,
    simulate_plant,
)
from .oscillator_phases import (
    OscillatorTraining,
    TrainedOscillator,
    run_oscillator_phase_c,
    train_oscillator_ngrc,
)
from .phases import (
    MIN_STEPS,
    PhaseC,
    PhasePlan,
    ScaledInput,
    delay_control,
    plan_phases,
    run_phase_c,
)
from .rates import gain_at_rate, train_at_rate
from .sngrc_policy import InversePolicy, TwoStepPolicy, lane_gains, relative_degree_one_gain
from .state_feedback import LinearizablePlant, StateFeedback, dlqr_gain
from .sweep import RateCase, RateSweep, run_sweep, settings_grid, tile_lanes
from .training import PERTURBATION_LAWS, NGRCTraining, TrainedNGRC, perturbation, train_ngrc
from .two_step import TwoStepCubic, branch_root

__all__ = [
    "DeviceRun", "Normalizer", "Policy", "run_device", "LinearizablePlant", "StateFeedback", "dlqr_gain",
    "IdentifiedPlant", "InversePolicy", "TwoStepPolicy", "lane_gains", "relative_degree_one_gain",
    "PROBE_AMPLITUDE", "PROBE_STEPS", "Calibration", "probe_input_response", "gain_at_rate", "train_at_rate",
    "RateCase", "RateSweep", "run_sweep", "settings_grid", "tile_lanes",
    "MIN_STEPS", "NGRCTraining", "NOISE_MODES", "PERTURBATION_LAWS", "ClosedLoopRun", "InverseController",
    "PhaseC", "PhasePlan", "ScaledInput", "delay_control", "TrainedNGRC", "check_gain", "perturbation", "plan_phases", "run_closed_loop",
    "run_phase_c", "train_ngrc", "OSCILLATOR_LAW", "SampledPlant", "TwoStepInverse", "TwoStepRun", "run_two_step",
    "simulate_plant", "TwoStepCubic", "branch_root", "OscillatorTraining", "TrainedOscillator", "run_oscillator_phase_c", "train_oscillator_ngrc",
]
