"""numpy view of the plant for analysis: state derivative f(x, F) and outputs y(x, F).

Thin wrappers over `plant.dynamics`, so that linearisation, tests and plots use
the very equations the FMU integrates. Thrusts F in N are saturated to
[F_min, F_max] as the plant does; states in SI units (STATE_NAMES order, then
with a thruster lag T_thruster > 0 the applied thrusts APPLIED_NAMES); a
current is the water's velocity (north, east, down) in m/s.
"""
from functools import lru_cache

import numpy as np

from .dynamics import STATE_NAMES, Vehicle, generalized_force, lagged_state_derivative, state_derivative
from .parameters import VehicleParameters
from .thrusters import APPLIED_NAMES, saturate

OUTPUT_NAMES = STATE_NAMES + APPLIED_NAMES


@lru_cache(maxsize=32)
def vehicle_for(params=None):
    """The Vehicle (validated, derived constants) for a VehicleParameters, cached."""
    return Vehicle(params or VehicleParameters())


def applied_thrust(F, params=None):
    """Thrusts after per-thruster saturation (N), shape (4,)."""
    v = vehicle_for(params)
    return np.array(saturate(tuple(float(f) for f in F), v.F_min, v.F_max))


def derivative(x, F, params=None, T_thruster=0.0, current=None):
    """dx/dt for state x and thrust commands F (4,) in N.

    T_thruster = 0 (ideal thrusters): x and dx/dt have 12 entries; T_thruster > 0
    (s): 16, the states then the lag states F1..F4 applied. current: (3,) in
    m/s, held; None: still water.
    """
    v = vehicle_for(params)
    x = tuple(float(s) for s in x)
    current = None if current is None else tuple(float(c) for c in current)
    if T_thruster:
        return np.array(lagged_state_derivative(v, x, tuple(applied_thrust(F, params)), T_thruster, current))
    tau = generalized_force(v, tuple(applied_thrust(F, params)))
    return np.array(state_derivative(v, x, tau, current))


def outputs(x, F, params=None):
    """Plant outputs (16,) as the FMU gives them: the 12 states and the 4 applied thrusts.

    x with 12 entries: ideal thrusters, the applied thrusts are F saturated; with
    16 (thruster lag): they are its last four entries.
    """
    x = np.asarray(x, dtype=float)
    return x if len(x) == len(OUTPUT_NAMES) else np.concatenate([x, applied_thrust(F, params)])
