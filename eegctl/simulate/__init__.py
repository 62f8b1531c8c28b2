"""Stochastic systems and their integrators (a bottom layer: imports nothing of eegctl's)."""

from .sde import SDEPaths, SDESystem, em_step, euler_maruyama
from .systems import PolynomialSDE, VanDerPol

__all__ = ["SDEPaths", "SDESystem", "em_step", "euler_maruyama", "PolynomialSDE", "VanDerPol"]
