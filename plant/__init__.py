"""The QAUV plant: parameters, kinematics, dynamics, thrusters and the RK4 simulator.

Everything imported here is standard-library Python, so that the plant FMU can
carry it. The numpy analysis API lives in `plant.analysis`, the python-control
model in `plant.linear`.
"""
from .dynamics import (
    CURRENT_NAMES,
    STATE_DOC,
    STATE_NAMES,
    STATE_UNITS,
    Vehicle,
    generalized_force,
    lagged_state_derivative,
    n,
    state_derivative,
)
from .parameters import PARAMETER_DOC, PARAMETER_NAMES, ParameterError, VehicleParameters
from .simulator import THETA_LIMIT, PlantSimulator, StepError
from .thrusters import APPLIED_NAMES

__all__ = ["CURRENT_NAMES",
           "STATE_DOC", "STATE_NAMES", "STATE_UNITS", "Vehicle", "generalized_force", "lagged_state_derivative", "n",
           "state_derivative", "APPLIED_NAMES",
           "PARAMETER_DOC", "PARAMETER_NAMES", "ParameterError", "VehicleParameters",
           "PlantSimulator", "StepError", "THETA_LIMIT"]
