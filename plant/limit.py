"""The thrusters' physical limit on the paper's spiral in a current: quasi-steady trims (docs/model.md §12).

At each point of one revolution the vehicle is held on the spiral: its velocity
over ground is the spiral's and its yaw rate the spiral's, its roll given, and
the pitch theta and the crab angle chi (heading minus the path's direction)
are the unknowns with the four thrusts, so that every body acceleration is zero
under the relative-velocity model of docs/model.md §9:

    0 = n_c(eta, nu, v_c) + B F     (six rows: sway and the yaw/pitch coupling fix theta and chi,
                                      surge, heave, roll and pitch then give F = T Fbar)

`peak_thrust` is the largest |F_i| over the revolution; on a circle it does not
depend on the current's direction (turning the current turns the point of the
revolution where each trim occurs). Units SI. Uses numpy and scipy: not carried
by the FMUs.
"""
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar, root

from .dynamics import Vehicle, n_current
from .kinematics import J1, matTvec

#: The paper's spiral (docs/model.md §6): radius (m), angular rate (rad/s), dive rate (m/s).
SPIRAL = (40.0, 0.01 * math.pi, 0.1)
#: Points per revolution at which the trim is solved.
POINTS = 72
#: Residual (N, N m) up to which the sway row and the yaw/pitch coupling count as met
#: (the solver reaches ~1e-12 on the paper's spiral up to 0.5 m/s).
TOLERANCE = 1e-8
#: (theta, chi) from which the first trim of a revolution starts (rad): near the still-water trim.
GUESS = (0.25, 0.0)
#: Further starts when that one fails (strong currents pitch the vehicle by up to 60 deg at 0.8 m/s).
RETRIES = ((0.5, 0.2), (0.75, 0.4), (0.0, 0.0))
#: Roll angles (rad) searched for the free-roll trim.
ROLL_BOUNDS = (-0.6, 0.6)


class LimitError(ValueError):
    """No quasi-steady trim at a point of the revolution (the message names speed, direction and point)."""


@dataclass(frozen=True)
class Trim:
    """One quasi-steady trim: the spiral's point lam (rad), roll phi, pitch theta, crab angle chi (rad),
    the thrusts F (N) and the state (STATE_NAMES) that holds it."""

    lam: float
    phi: float
    theta: float
    chi: float
    F: tuple
    state: tuple

    @property
    def peak(self) -> float:
        """max |F_i| (N)."""
        return max(abs(f) for f in self.F)


def spiral_motion(lam: float, spiral: tuple[float, ...] = SPIRAL) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """The spiral at one point: position (m), velocity over ground (m/s), path direction (rad).

    Parameters
    ----------
    lam : float
        Angle of the point (rad; 0: north of the centre).
    spiral : tuple of float
        Radius (m), angular rate (rad/s), dive rate (m/s).

    Returns
    -------
    tuple
        (position, velocity, direction): two NED 3-tuples and the direction from north, clockwise.
    """
    radius, omega, dive = spiral
    position = (radius * math.cos(lam), radius * math.sin(lam), dive * lam / omega)
    velocity = (-radius * omega * math.sin(lam), radius * omega * math.cos(lam), dive)
    return position, velocity, math.atan2(velocity[1], velocity[0])


def trim_state(lam: float, phi: float, theta: float, chi: float,
               spiral: tuple[float, ...] = SPIRAL) -> tuple[float, ...]:
    """The state on the spiral at lam with attitude (phi, theta, path direction + chi).

    nu1 = J1^T (spiral velocity); nu2 = J2^-1 (0, 0, omega): the Euler angles' only rate is psi_dot = omega.

    Parameters
    ----------
    lam : float
        Angle of the point on the spiral (rad).
    phi, theta : float
        Roll and pitch (rad).
    chi : float
        Crab angle: heading minus the path's direction (rad).
    spiral : tuple of float
        Radius (m), angular rate (rad/s), dive rate (m/s).

    Returns
    -------
    tuple of float
        The 12 states (STATE_NAMES).
    """
    position, velocity, heading = spiral_motion(lam, spiral)
    psi = heading + chi
    u, v, w = matTvec(J1(phi, theta, psi), velocity)
    omega = spiral[1]
    p, q, r = -omega * math.sin(theta), omega * math.cos(theta) * math.sin(phi), omega * math.cos(theta) * math.cos(phi)
    return (*position, phi, theta, psi, u, v, w, p, q, r)


def _forces(vehicle: Vehicle, state: tuple[float, ...], current: tuple[float, ...]) -> tuple[float, ...]:
    phi, theta, psi = state[3:6]
    return n_current(vehicle, phi, theta, J1(phi, theta, psi), state[6:12], current)


def trim_at(lam: float, current: tuple[float, ...], phi: float = 0.0, vehicle: Vehicle | None = None,
            spiral: tuple[float, ...] = SPIRAL, guess: tuple[float, ...] = GUESS) -> Trim:
    """The quasi-steady trim at the spiral's point lam (rad) in a constant current (NED, m/s), roll phi (rad).

    Parameters
    ----------
    lam : float
        Angle of the point on the spiral (rad; 0: north of the centre).
    current : tuple of float
        The water's velocity (north, east, down) in m/s.
    phi : float
        Roll angle held (rad).
    vehicle : Vehicle or None
        The plant; None: the paper's.
    spiral : tuple of float
        Radius (m), angular rate (rad/s), dive rate (m/s).
    guess : tuple of float
        Starting (theta, chi) in rad.

    Returns
    -------
    Trim
    """
    vehicle = vehicle or Vehicle()
    beta = vehicle.beta

    def residual(x: np.ndarray) -> list[float]:
        f = _forces(vehicle, trim_state(lam, phi, x[0], x[1], spiral), current)
        return [f[1], f[5] - beta * f[4]]  # tau2 = 0 and tau6 = beta tau5

    for start in (guess, *RETRIES):
        solution = root(residual, start, method="hybr", options={"xtol": 1e-13})
        if max(abs(r) for r in residual(solution.x)) < TOLERANCE:
            break
    else:
        raise LimitError(f"no quasi-steady trim at lam = {lam!r} rad, current {tuple(current)!r} m/s, "
                         f"phi = {phi!r} rad: {solution.message}")
    theta, chi = solution.x
    state = trim_state(lam, phi, theta, chi, spiral)
    f = _forces(vehicle, state, current)
    Fbar = (-f[0], -f[2], -f[3], -f[4])
    F = tuple(float(np.dot(row, Fbar)) for row in vehicle.T)
    return Trim(lam, phi, float(theta), float(chi), F, state)


def free_roll_trim(lam: float, current: tuple[float, ...], vehicle: Vehicle | None = None,
                   spiral: tuple[float, ...] = SPIRAL, guess: tuple[float, ...] = GUESS) -> Trim:
    """The trim at lam whose roll (within ROLL_BOUNDS) minimises max |F_i|.

    Parameters
    ----------
    lam, current, vehicle, spiral, guess :
        As in `trim_at`.

    Returns
    -------
    Trim
    """
    best = minimize_scalar(lambda phi: trim_at(lam, current, phi, vehicle, spiral, guess).peak,
                           bounds=ROLL_BOUNDS, method="bounded", options={"xatol": 1e-6})
    return trim_at(lam, current, float(best.x), vehicle, spiral, guess)


def revolution(speed: float, direction: float = 0.0, free_roll: bool = False, vehicle: Vehicle | None = None,
               spiral: tuple[float, ...] = SPIRAL, points: int = POINTS) -> list[Trim]:
    """The trims at `points` equally spaced points of one revolution in a horizontal current.

    Parameters
    ----------
    speed : float
        Current speed (m/s, >= 0).
    direction : float
        Direction the water flows toward, from north, clockwise (rad).
    free_roll : bool
        False: roll held at zero; True: the roll that minimises max |F_i| at each point.
    vehicle, spiral :
        As in `trim_at`.
    points : int
        Points per revolution.

    Returns
    -------
    list of Trim
    """
    current = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
    solve = free_roll_trim if free_roll else trim_at
    trims, guess = [], GUESS
    for k in range(points):
        trim = solve(2 * math.pi * k / points, current, vehicle=vehicle, spiral=spiral, guess=guess)
        trims.append(trim)
        guess = (trim.theta, trim.chi)
    return trims


def peak_thrust(speed: float, free_roll: bool = False, vehicle: Vehicle | None = None,
                spiral: tuple[float, ...] = SPIRAL, points: int = POINTS) -> float:
    """The largest |F_i| (N) over one revolution of quasi-steady trims in a horizontal current.

    Parameters
    ----------
    speed : float
        Current speed (m/s); its direction does not matter on a circle.
    free_roll, vehicle, spiral, points :
        As in `revolution`.

    Returns
    -------
    float
    """
    return max(trim.peak for trim in revolution(speed, 0.0, free_roll, vehicle, spiral, points))


def limit_speed(free_roll: bool = False, vehicle: Vehicle | None = None, spiral: tuple[float, ...] = SPIRAL,
                points: int = POINTS, upper: float = 0.5) -> float | None:
    """V*: the smallest current speed at which the trim needs more than F_max on some thruster.

    Parameters
    ----------
    free_roll, vehicle, spiral, points :
        As in `revolution`.
    upper : float
        The largest speed searched (m/s).

    Returns
    -------
    float or None
        V* in m/s (to 1e-5), or None when even `upper` does not need more, or still water already does.
    """
    vehicle = vehicle or Vehicle()
    excess = lambda speed: peak_thrust(speed, free_roll, vehicle, spiral, points) - vehicle.F_max
    if excess(0.0) > 0 or excess(upper) <= 0:
        return None
    # without full_output brentq returns the root alone; scipy's annotation also covers (root, RootResults)
    return brentq(excess, 0.0, upper, xtol=1e-5)  # pyright: ignore[reportReturnType]


def largest_circle(free_roll: bool = False, vehicle: Vehicle | None = None, spiral: tuple[float, ...] = SPIRAL,
                   points: int = POINTS, smallest: float = 0.5) -> float | None:
    """The largest radius (m), up to the spiral's, of a helix at the spiral's angular rate and dive whose
    still-water trims need no more than F_max on any thruster.

    A vehicle that cannot follow the spiral can still orbit in phase with its reference on this helix, on the
    same axis and at the same depth, and stay (the spiral's radius - this radius) from it all along: what a
    thrust-limited plant allows a controller that gives up radius instead of falling behind along the track
    (docs/robustness.md).

    Parameters
    ----------
    free_roll, vehicle, spiral, points :
        As in `revolution`.
    smallest : float
        The smallest radius searched, as a fraction of the spiral's.

    Returns
    -------
    float or None
        The radius in m (to 1e-4): the spiral's own when its trims fit, None when not even `smallest` of it does.
    """
    vehicle = vehicle or Vehicle()
    radius, omega, dive = spiral
    excess = lambda r: peak_thrust(0.0, free_roll, vehicle, (r, omega, dive), points) - vehicle.F_max
    if excess(radius) <= 0:
        return radius
    if excess(smallest * radius) > 0:
        return None
    return brentq(excess, smallest * radius, radius, xtol=1e-4)  # pyright: ignore[reportReturnType] (the root alone)
