# The public names of eegctl.simulate and where each lives. __init__.py loads them lazily
# (lazy_loader.attach_stub reads this file); type checkers read it as the interface.
from .epileptor import EpileptorCycle, EpileptorPlant, seizure_events
from .oscillator import OscillatorSDE, eval_monomials, monomials_2d, simulate_many
from .plants import PlantRecording, StimulatedPlant, observe_all, record
from .sample_plant import SampleSeizurePlant, sample_recording
from .sde import SDEPaths, SDESystem, em_step, euler_maruyama
from .systems import PolynomialSDE, VanDerPol
from .vdp_plant import VdPPlant

__all__ = [
    "EpileptorCycle",
    "EpileptorPlant",
    "seizure_events",
    "PlantRecording",
    "StimulatedPlant",
    "observe_all",
    "record",
    "SampleSeizurePlant",
    "sample_recording",
    "OscillatorSDE",
    "eval_monomials",
    "monomials_2d",
    "simulate_many",
    "SDEPaths",
    "SDESystem",
    "em_step",
    "euler_maruyama",
    "PolynomialSDE",
    "VanDerPol",
    "VdPPlant",
]
