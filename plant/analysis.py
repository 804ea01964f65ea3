"""numpy view of the plant for analysis: state derivative f(x, F) and outputs y(x, F).

Thin wrappers over `plant.dynamics`, so that linearisation, tests and plots use
the very equations the FMU integrates. Thrusts F in N are saturated to
[F_min, F_max] as the plant does; states in SI units (STATE_NAMES order).
"""
from functools import lru_cache

import numpy as np

from .dynamics import STATE_NAMES, Vehicle, generalized_force, state_derivative
from .parameters import VehicleParameters
from .thrusters import saturate

OUTPUT_NAMES = STATE_NAMES + ("F1_applied", "F2_applied", "F3_applied", "F4_applied")


@lru_cache(maxsize=32)
def vehicle_for(params=None):
    """The Vehicle (validated, derived constants) for a VehicleParameters, cached."""
    return Vehicle(params or VehicleParameters())


def applied_thrust(F, params=None):
    """Thrusts after per-thruster saturation (N), shape (4,)."""
    v = vehicle_for(params)
    return np.array(saturate(tuple(float(f) for f in F), v.F_min, v.F_max))


def derivative(x, F, params=None):
    """dx/dt (12,) for state x (12,) and thrust commands F (4,) in N."""
    v = vehicle_for(params)
    tau = generalized_force(v, tuple(applied_thrust(F, params)))
    return np.array(state_derivative(v, tuple(float(s) for s in x), tau))


def outputs(x, F, params=None):
    """Plant outputs (16,): the 12 states and the 4 applied thrusts, as the FMU gives them."""
    return np.concatenate([np.asarray(x, dtype=float), applied_thrust(F, params)])
