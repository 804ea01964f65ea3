"""numpy view of the plant for analysis: state derivative f(x, F) and outputs y(x, F).

Thin wrappers over `plant.dynamics`, so that linearisation, tests and plots use
the very equations the FMU integrates. Thrusts F in N are saturated to
[F_min, F_max] as the plant does; states in SI units (STATE_NAMES order, then
with a thruster lag T_thruster > 0 the applied thrusts APPLIED_NAMES); a
current is the water's velocity (north, east, down) in m/s.
"""
from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from .dynamics import STATE_NAMES, Vehicle, generalized_force, lagged_state_derivative, state_derivative
from .parameters import VehicleParameters
from .thrusters import APPLIED_NAMES, saturate

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

OUTPUT_NAMES = STATE_NAMES + APPLIED_NAMES


@lru_cache(maxsize=32)
def vehicle_for(params: VehicleParameters | None = None) -> Vehicle:
    """The Vehicle (validated parameters and derived constants) for a VehicleParameters, cached.

    Parameters
    ----------
    params : VehicleParameters or None
        The vehicle (hashable: the 32 most recent are cached); None: the default `VehicleParameters()`.

    Returns
    -------
    Vehicle
        The parameters with masses m1..m6, dampings d1..d6, BG_z W, allocation B, decoupling T,
        beta and the thrust limits.

    Raises
    ------
    ParameterError
        If `params` is not a usable vehicle (see `VehicleParameters.validate`).
    """
    return Vehicle(params or VehicleParameters())


def applied_thrust(F: Sequence[float] | NDArray[np.float64],
                   params: VehicleParameters | None = None) -> NDArray[np.float64]:
    """Thrusts after per-thruster saturation to [F_min, F_max].

    Parameters
    ----------
    F : sequence of float
        The four thrust commands F1..F4 in N.
    params : VehicleParameters or None
        The vehicle whose limits apply; None: the default `VehicleParameters()`.

    Returns
    -------
    numpy.ndarray
        The applied thrusts in N, shape (4,).
    """
    v = vehicle_for(params)
    return np.array(saturate(tuple(float(f) for f in F), v.F_min, v.F_max))


def derivative(x: Sequence[float] | NDArray[np.float64], F: Sequence[float] | NDArray[np.float64],
               params: VehicleParameters | None = None, T_thruster: float = 0.0,
               current: Sequence[float] | NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """dx/dt for state x and thrust commands F: the equations the plant FMU integrates.

    The commands are saturated to [F_min, F_max] first; with the thruster lag they are the
    lag's targets, otherwise the applied thrusts.

    Parameters
    ----------
    x : sequence of float
        The state, SI units: the 12 entries of STATE_NAMES (m, rad, m/s, rad/s), followed with
        the thruster lag by the applied thrusts APPLIED_NAMES in N (16 entries).
    F : sequence of float
        The four thrust commands F1..F4 in N.
    params : VehicleParameters or None
        The vehicle; None: the default `VehicleParameters()`.
    T_thruster : float
        Thruster time constant in s; 0: ideal thrusters (x has 12 entries), > 0: first-order lag
        (x has 16).
    current : sequence of float or None
        The water's velocity (north, east, down) in m/s, 3 entries, held; None: still water.

    Returns
    -------
    numpy.ndarray
        dx/dt, as many entries as x (m/s, rad/s, m/s^2, rad/s^2, and N/s for the lag states).
    """
    v = vehicle_for(params)
    x = tuple(float(s) for s in x)
    current = None if current is None else tuple(float(c) for c in current)
    if T_thruster:
        return np.array(lagged_state_derivative(v, x, tuple(applied_thrust(F, params)), T_thruster, current))
    tau = generalized_force(v, tuple(applied_thrust(F, params)))
    return np.array(state_derivative(v, x, tau, current))


def outputs(x: Sequence[float] | NDArray[np.float64], F: Sequence[float] | NDArray[np.float64],
            params: VehicleParameters | None = None) -> NDArray[np.float64]:
    """Plant outputs as the FMU gives them (OUTPUT_NAMES): the 12 states and the 4 applied thrusts.

    Parameters
    ----------
    x : sequence of float
        The state: 12 entries (ideal thrusters: the applied thrusts are F saturated) or 16
        (thruster lag: the applied thrusts are its last four entries).
    F : sequence of float
        The four thrust commands F1..F4 in N; used only when x has 12 entries.
    params : VehicleParameters or None
        The vehicle whose thrust limits apply; None: the default `VehicleParameters()`.

    Returns
    -------
    numpy.ndarray
        The 16 outputs, SI units (states as x, thrusts in N).
    """
    x = np.asarray(x, dtype=float)
    return x if len(x) == len(OUTPUT_NAMES) else np.concatenate([x, applied_thrust(F, params)])
