"""Equations of motion, Appendix A eq. (A1) (docs/model.md §3).

State x = (x, y, z, phi, theta, psi, u, v, w, p, q, r) in m, rad, m/s, rad/s.
Standard library only: this module runs inside the plant FMU.
"""
import math

from .kinematics import euler_rate_map, matTvec, rotation
from .parameters import VehicleParameters
from .thrusters import allocation_matrix, coupling_beta, decoupling_matrix, dot4, lag_rate

STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
STATE_UNITS = ("m",) * 3 + ("rad",) * 3 + ("m/s",) * 3 + ("rad/s",) * 3
STATE_DOC = ("north position", "east position", "depth (down)", "roll angle", "pitch angle",
             "yaw angle", "surge velocity", "sway velocity", "heave velocity", "roll rate",
             "pitch rate", "yaw rate")
#: The water's velocity (north, east, down) in m/s: the plant's current inputs, the ocean's outputs.
CURRENT_NAMES = ("current_north", "current_east", "current_down")


class Vehicle:
    """Validated parameters with the derived constants the equations use.

    masses m1..m6, dampings d1..d6, BGzW = BG_z W (N m), B (6x4), T (4x4), beta.
    """

    def __init__(self, params: VehicleParameters | None = None) -> None:
        self.params = (params or VehicleParameters()).validate()
        p = self.params
        self.masses = p.masses
        self.dampings = p.dampings
        self.BGzW = p.BG_z * p.W
        self.B = allocation_matrix(p.alpha, p.x0, p.y0)
        self.T = decoupling_matrix(p.alpha, p.x0, p.y0)
        self.beta = coupling_beta(p.alpha, p.x0, p.y0)
        self.F_min, self.F_max = p.F_min, p.F_max


def n(vehicle: Vehicle, phi: float, theta: float, nu: tuple[float, ...]) -> tuple[float, ...]:
    """n(eta, nu) = (n1..n6): eq. (A1) without tau, in N and N m.

    Coriolis-centripetal (with added mass), linear damping and restoring terms.
    """
    u, v, w, p, q, r = nu
    return _n(vehicle, math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), u, v, w, p, q, r)


def _n(vehicle: Vehicle, cf: float, sf: float, ct: float, st: float, u: float, v: float, w: float, p: float,
       q: float, r: float) -> tuple[float, ...]:
    """n of eq. (A1) from the cosines and sines of phi and theta and the six velocities."""
    m1, m2, m3, m4, m5, m6 = vehicle.masses
    d1, d2, d3, d4, d5, d6 = vehicle.dampings
    g = vehicle.BGzW
    return (m2 * v * r - m3 * w * q - d1 * u,
            m3 * w * p - m1 * u * r - d2 * v,
            m1 * u * q - m2 * v * p - d3 * w,
            (m2 - m3) * v * w + (m5 - m6) * q * r - d4 * p - g * ct * sf,
            (m3 - m1) * u * w + (m6 - m4) * p * r - d5 * q - g * st,
            (m1 - m2) * u * v + (m4 - m5) * p * q - d6 * r)


def n_current(vehicle: Vehicle, phi: float, theta: float, J: tuple[tuple[float, ...], ...], nu: tuple[float, ...],
              current: tuple[float, ...]) -> tuple[float, ...]:
    """n_c(eta, nu, v_c) (N, N m): n of the vehicle moving at nu (over ground) in a constant current v_c (NED, m/s).

    n(eta, nu_r) with nu_r = nu - (J1^T v_c, 0), less m_i (omega x J1^T v_c)_i in
    rows 1-3, the frame-rotation term of a constant NED current (docs/model.md §9),
    so that M nu_dot = n_c + tau; J = J1(eta2). v_c = 0 gives n(eta, nu).
    """
    u, v, w, p, q, r = nu
    uc, vc, wc = matTvec(J, current)
    n1, n2, n3, n4, n5, n6 = n(vehicle, phi, theta, (u - uc, v - vc, w - wc, p, q, r))
    m1, m2, m3, _, _, _ = vehicle.masses
    return (n1 - m1 * (q * wc - r * vc), n2 - m2 * (r * uc - p * wc), n3 - m3 * (p * vc - q * uc), n4, n5, n6)


def generalized_force(vehicle: Vehicle, F: tuple[float, ...]) -> tuple[float, ...]:
    """tau = B F (6 values, N and N m) for thrusts F1..F4 in N."""
    row1, row2, row3, row4, row5, row6 = vehicle.B
    return dot4(row1, F), dot4(row2, F), dot4(row3, F), dot4(row4, F), dot4(row5, F), dot4(row6, F)


def state_derivative(vehicle: Vehicle, x: tuple[float, ...], tau: tuple[float, ...],
                     current: tuple[float, ...] | None = None) -> tuple[float, ...]:
    """dx/dt (12 values) for state x (12 values) under generalised force tau (6 values).

    current: the water's velocity (north, east, down) in m/s, or None; see `write_state_derivative`.
    """
    state = list(x)
    dx = [0.0] * 12  # state and dx: C arrays in the compiled build
    write_state_derivative(vehicle, state, tau, current, dx)
    return tuple(dx)


def write_state_derivative(vehicle: Vehicle, x: list[float], tau: tuple[float, ...], current: tuple[float, ...] | None,
                           dx: list[float]) -> None:
    """dx/dt of the state x under the generalised force tau, written into dx[0:12].

    With a current v_c the hydrodynamics act on the relative velocity
    nu_r = nu - (J1^T v_c, 0, 0, 0): M nu_r_dot = n(eta, nu_r) + tau and
    nu1_dot = nu_r1_dot - omega x J1^T v_c, while the state keeps the absolute
    velocities (docs/model.md §9). The inner loop of every plant
    step: each trigonometric function is evaluated once and shared by J1, J2
    and n; the products are written out.

    Parameters
    ----------
    vehicle : Vehicle
    x : sequence of float
        The 12 states (STATE_NAMES) first; later entries are not read.
    tau : sequence of float
        tau1..tau6 in N and N m.
    current : tuple of float or None
        The water's velocity v_c = (north, east, down) in m/s, held over the
        step, or None for still water.
    dx : list of float
        At least 12 entries; the first 12 are set.
    """
    phi, theta, psi, u, v, w, p, q, r = x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    # one row at a time: Cython 3.3 cannot compile a nested unpacking of C tuples
    row1, row2, row3 = rotation(cf, sf, ct, st, cp, sp)
    a11, a12, a13 = row1
    a21, a22, a23 = row2
    a31, a32, a33 = row3
    # the first column of J2 is (1, 0, 0)
    row1, row2, row3 = euler_rate_map(cf, sf, ct, st / ct)
    _, b12, b13 = row1
    _, b22, b23 = row2
    _, b32, b33 = row3
    m1, m2, m3, m4, m5, m6 = vehicle.masses
    if current is None:
        n1, n2, n3, n4, n5, n6 = _n(vehicle, cf, sf, ct, st, u, v, w, p, q, r)
        t1, t2, t3, t4, t5, t6 = tau
    else:
        c_north, c_east, c_down = current
        uc = a11 * c_north + a21 * c_east + a31 * c_down  # nu_c = J1^T v_c
        vc = a12 * c_north + a22 * c_east + a32 * c_down
        wc = a13 * c_north + a23 * c_east + a33 * c_down
        n1, n2, n3, n4, n5, n6 = _n(vehicle, cf, sf, ct, st, u - uc, v - vc, w - wc, p, q, r)
        t1, t2, t3, t4, t5, t6 = tau
        # nu1_dot = nu_r1_dot - omega x nu_c, written as the generalised force m_i (omega x nu_c)_i
        t1 -= m1 * (q * wc - r * vc)
        t2 -= m2 * (r * uc - p * wc)
        t3 -= m3 * (p * vc - q * uc)
    dx[0], dx[1], dx[2] = a11 * u + a12 * v + a13 * w, a21 * u + a22 * v + a23 * w, a31 * u + a32 * v + a33 * w
    dx[3], dx[4], dx[5] = p + b12 * q + b13 * r, b22 * q + b23 * r, b32 * q + b33 * r
    dx[6], dx[7], dx[8] = (n1 + t1) / m1, (n2 + t2) / m2, (n3 + t3) / m3
    dx[9], dx[10], dx[11] = (n4 + t4) / m4, (n5 + t5) / m5, (n6 + t6) / m6


def lagged_state_derivative(vehicle: Vehicle, x: tuple[float, ...], F_target: tuple[float, ...], T: float,
                            current: tuple[float, ...] | None = None) -> tuple[float, ...]:
    """d/dt of (state, F1..F4): the body under tau = B F and the thruster lag (docs/model.md §10).

    Parameters
    ----------
    vehicle : Vehicle
    x : sequence of float
        The 12 states (STATE_NAMES) then the applied thrusts F1..F4 in N.
    F_target : sequence of float
        The saturated commands in N.
    T : float
        Thruster time constant in s (> 0).
    current : tuple of float or None
        As in `state_derivative`.

    Returns
    -------
    tuple of float
        16 derivatives.
    """
    state = list(x)
    dx = [0.0] * 16  # state and dx: C arrays in the compiled build
    write_derivative(vehicle, state, F_target, T, current, dx)
    return tuple(dx)


def write_derivative(vehicle: Vehicle, x: list[float], F: tuple[float, ...], T: float,
                     current: tuple[float, ...] | None, dx: list[float]) -> None:
    """The plant's dx/dt, written into dx: what `integrator.rk4` integrates.

    Parameters
    ----------
    vehicle : Vehicle
    x : sequence of float
        The 12 states (STATE_NAMES), then with T > 0 the applied thrusts F1..F4 in N.
    F : sequence of float
        The four saturated commands in N, held: the applied thrusts (T = 0) or the lag's targets.
    T : float
        Thruster time constant in s; 0: ideal thrusters.
    current : tuple of float or None
        As in `write_state_derivative`.
    dx : list of float
        At least as many entries as x is read: 12 (T = 0) or 16 derivatives are set.
    """
    if T:
        dx[12], dx[13] = lag_rate(F[0], x[12], T), lag_rate(F[1], x[13], T)
        dx[14], dx[15] = lag_rate(F[2], x[14], T), lag_rate(F[3], x[15], T)
        F = (x[12], x[13], x[14], x[15])  # the body feels the applied thrusts
    write_state_derivative(vehicle, x, generalized_force(vehicle, F), current, dx)
