"""The ocean current around the QAUV: a uniform water velocity whose speed and direction are
first-order Gauss-Markov processes, sampled exactly at the communication step.

Standard library only: the OceanCurrent FMU carries this package.
"""
from .current import GaussMarkovCurrent, current_velocity, gauss_markov_step
from .parameters import CURRENT_PARAMETER_DOC, CURRENT_PARAMETER_NAMES, CurrentParameters

__all__ = ["GaussMarkovCurrent", "current_velocity", "gauss_markov_step", "CURRENT_PARAMETER_DOC",
           "CURRENT_PARAMETER_NAMES", "CurrentParameters"]
