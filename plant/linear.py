"""The plant as a python-control system: trim, linearisation and its analysis.

`vehicle_system()` is the model of docs/model.md §1–4 as a `control.nlsys` whose update
function is `plant.analysis.derivative` (the equations the FMU integrates,
thrust saturation included; optionally the thruster lag's four states and the
current's three inputs). `trim()` finds a steady cruise or turn in still water
with `control.find_operating_point`, `linearize()` returns the `StateSpace` there.
Units SI: m, rad, m/s, rad/s, N. Not imported by `plant/__init__.py`: the FMU
carries `plant/` and must not need numpy or control.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import control
import numpy as np

from .analysis import derivative, vehicle_for
from .dynamics import CURRENT_NAMES, STATE_NAMES
from .parameters import require
from .thrusters import APPLIED_NAMES

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

    from .parameters import VehicleParameters

INPUT_NAMES = ("F1", "F2", "F3", "F4")
#: Body velocities: the rows of B that thrust can reach (the others are kinematic).
NU_NAMES = ("u", "v", "w", "p", "q", "r")
#: Decoupled inputs, F = T Fbar: surge force, heave force (N), roll and pitch moment (N m).
DECOUPLED_NAMES = ("Fbar1", "Fbar2", "Fbar3", "Fbar4")
DECOUPLED_UNITS = ("N", "N", "N.m", "N.m")

#: Largest |residual| accepted at a trim: constrained derivatives (m/s, rad/s, m/s^2, rad/s^2)
#: and held states (m, rad, m/s, rad/s). With ROOT_OPTIONS the solver reaches <= 1e-11 for
#: U in [-5, 5.6] m/s, |R| <= 0.25 rad/s; with scipy's default xtol up to 1.5e-9.
TRIM_TOLERANCE = 1e-9
#: scipy.optimize.root (method hybr) options of the trim.
ROOT_OPTIONS = {"xtol": 1e-12}
#: Relative singular-value threshold of the rank decisions. The A entries carry forward-difference
#: rounding noise of ~1e-16 |f| / eps ~ 1e-9 absolute (1e-11 relative to |A| ~ 57); the weakest
#: genuine coupling, sway through yaw -m1 U r / m2, is far above it (3e-5 at U = 1e-3 m/s).
RANK_TOLERANCE = 1e-9
#: Entries below this in the unit-norm direction vectors count as zero (the FMU route leaves
#: ~1e-8 of finite-difference noise in them, the model route ~1e-16).
DIRECTION_TOLERANCE = 1e-6
#: Step of control.linearize's forward differences: error eps/2 |d2f|, 5e-7 at the default cruise
#: (from d2 xdot / d theta2 = -U; the Coriolis and Munk products are bilinear).
LINEARIZE_EPS = 1e-6

#: States a trim holds at the request: position and heading are a choice of origin, phi = 0
#: because roll is directly actuated (Fbar3) so every roll angle is an equilibrium and fixing it
#: makes the root problem regular; u = U and r = R are the request.
HELD = ("x", "y", "z", "phi", "psi", "u", "r")
#: Derivatives a trim sets to zero: level flight (z), steady attitude (phi, theta) and steady
#: velocities. x, y and psi are left out: in a turn they change at a constant rate.
STEADY = ("z", "phi", "theta", "u", "v", "w", "p", "q", "r")


class TrimError(ValueError):
    """No usable equilibrium at the requested operating point.

    Raised by `trim` (and so by `linearize`) when saturated thrust cannot hold the requested surge
    speed, when the solver drives a thrust to its limit F_min or F_max, or when the solver's point
    is not an equilibrium within TRIM_TOLERANCE. The message names the request (U in m/s, Z in m,
    R in rad/s), the cause and the figures behind it.
    """


def vehicle_system(params: VehicleParameters | None = None, T_thruster: float = 0.0,
                   current: bool = False) -> control.NonlinearIOSystem:
    """The plant as a python-control nonlinear system, named "qauv".

    Its update function is `plant.analysis.derivative`: the equations the FMU integrates, thrust
    saturation included. States and outputs are STATE_NAMES (m, rad, m/s, rad/s), the outputs
    being the states; inputs are the thrust commands F1..F4 (N).

    Parameters
    ----------
    params : VehicleParameters or None
        The vehicle; None: the default `VehicleParameters()`.
    T_thruster : float
        Thruster time constant in s. > 0 appends the lag states APPLIED_NAMES (applied thrusts, N)
        to the states and outputs; 0: ideal thrusters.
    current : bool
        True appends the inputs CURRENT_NAMES: the water's velocity (north, east, down) in m/s,
        a current held constant.

    Returns
    -------
    control.NonlinearIOSystem
        Continuous-time system with 12 or 16 states and 4 or 7 inputs.
    """
    states = STATE_NAMES + (APPLIED_NAMES if T_thruster else ())
    inputs = INPUT_NAMES + (CURRENT_NAMES if current else ())
    n = len(INPUT_NAMES)
    return control.nlsys(lambda t, x, u, _: derivative(x, u[:n], params, T_thruster, u[n:] if current else None),
                         None, name="qauv", states=list(states), inputs=list(inputs), outputs=list(states))


def speed_range(params: VehicleParameters | None = None) -> tuple[float, float]:
    """Surge speeds at full reverse and full forward thrust on all four thrusters.

    The terminal speed 4 F cos(alpha) / d1 in still water, for F = F_min and F = F_max.

    Parameters
    ----------
    params : VehicleParameters or None
        The vehicle; None: the default `VehicleParameters()`.

    Returns
    -------
    slowest, fastest : float
        The speeds in m/s at F_min (astern, negative for the default vehicle) and at F_max.

    Raises
    ------
    ParameterError
        If `params` is not a usable vehicle (see `VehicleParameters.validate`), or has no surge damping (d1 = -X_u
        = 0: an undamped vehicle, which the model runs, has no terminal speed).
    """
    v = vehicle_for(params)
    require(v.params.X_u < 0, "X_u", v.params.X_u, "< 0 (surge damping d1 = -X_u > 0) for a terminal speed")
    per_unit = 4 * math.cos(v.params.alpha) / v.dampings[0]
    return v.F_min * per_unit, v.F_max * per_unit


def requested_state(speed: float, depth: float, yaw_rate: float) -> NDArray[np.float64]:
    """The state a trim request names: u = speed, z = depth, r = yaw_rate, other entries 0.

    Parameters
    ----------
    speed : float
        Surge speed u in m/s.
    depth : float
        Depth z in m (positive down).
    yaw_rate : float
        Body yaw rate r in rad/s.

    Returns
    -------
    numpy.ndarray
        The 12 states in STATE_NAMES order.
    """
    x = np.zeros(len(STATE_NAMES))
    x[[STATE_NAMES.index(n) for n in ("u", "z", "r")]] = speed, depth, yaw_rate
    return x


def trim(speed: float = 1.0, depth: float = 10.0, yaw_rate: float = 0.0,
         params: VehicleParameters | None = None) -> control.OperatingPoint:
    """Steady straight cruise (yaw_rate = 0) or steady level turn at body yaw rate r = yaw_rate.

    Solved in still water with `control.find_operating_point` (scipy.optimize.root, method hybr,
    ROOT_OPTIONS), starting from equal thrusts d1 U / (4 cos alpha). The states HELD are fixed
    at the request (x = y = psi = 0, phi = 0, u = U, r = R, z = Z) and the derivatives STEADY are
    zero. Free: theta, v, w, p, q and the thrusts; pitch is free because the yaw moment of a turn
    comes with a pitch moment (beta) that restoring and Munk moments must balance, heave w keeps
    the depth, sway v is the unactuated sideslip.

    Parameters
    ----------
    speed : float
        Surge speed U (body u) in m/s, strictly inside `speed_range(params)`.
    depth : float
        Depth Z in m (positive down).
    yaw_rate : float
        Body yaw rate R in rad/s; 0: straight cruise.
    params : VehicleParameters or None
        The vehicle; None: the default `VehicleParameters()`.

    Returns
    -------
    control.OperatingPoint
        `states` (12, STATE_NAMES order, SI units), `inputs` (the thrusts F1..F4 in N) and
        `result` (the scipy.optimize.OptimizeResult of the root finder).

    Raises
    ------
    TrimError
        If saturated thrust cannot hold the speed, the thrusts reach F_min or F_max, or the
        solver's point is not an equilibrium (`trim_residual` above TRIM_TOLERANCE, or the solver
        reports no success).
    ParameterError
        If `params` is not a usable vehicle.
    """
    request = f"trim at U = {speed!r} m/s, Z = {depth!r} m, R = {yaw_rate!r} rad/s"
    slowest, fastest = speed_range(params)
    if not slowest < speed < fastest:
        raise TrimError(f"{request} is infeasible: saturated thrust cannot hold the surge speed; at full "
                        f"thrust the terminal speed 4 F cos(alpha) / d1 is {fastest:.3f} m/s ahead and "
                        f"{slowest:.3f} m/s astern")
    x0 = requested_state(speed, depth, yaw_rate)
    cruise_thrust = vehicle_for(params).F_max * speed / fastest  # d1 U / (4 cos alpha) each: the guess
    point = control.find_operating_point(
        # python-control infers float for initial_state from its default 0.: it takes the state vector
        vehicle_system(params), x0, np.full(4, cruise_thrust), y0=x0, return_result=True,  # pyright: ignore[reportArgumentType]
        root_kwargs={"options": ROOT_OPTIONS},
        iy=[STATE_NAMES.index(n) for n in HELD], idx=[STATE_NAMES.index(n) for n in STEADY])
    _check_trim(point, x0, params, request)
    return point


def trim_residual(point: control.OperatingPoint, x0: NDArray[np.float64],
                  params: VehicleParameters | None = None) -> float:
    """Largest |residual| of the trim equations: the STEADY derivatives and the HELD states vs x0.

    Parameters
    ----------
    point : control.OperatingPoint
        A candidate trim: 12 states, thrusts F1..F4 in N.
    x0 : numpy.ndarray
        The requested state (12 values, see `requested_state`); only its HELD entries are used.
    params : VehicleParameters or None
        The vehicle; None: the default `VehicleParameters()`.

    Returns
    -------
    float
        The largest |residual| in SI units: m/s, rad/s, m/s^2, rad/s^2 for the derivatives,
        m, rad, m/s, rad/s for the held states.
    """
    held = [STATE_NAMES.index(n) for n in HELD]
    steady = [STATE_NAMES.index(n) for n in STEADY]
    f = derivative(point.states, point.inputs, params)
    return max(np.abs(f[steady]).max(), np.abs(point.states[held] - x0[held]).max())


def _check_trim(point: control.OperatingPoint, x0: NDArray[np.float64], params: VehicleParameters | None,
                request: str) -> None:
    v = vehicle_for(params)
    F = point.inputs
    if np.any(F >= v.F_max) or np.any(F <= v.F_min):
        raise TrimError(f"{request} is infeasible: no equilibrium within the thrust limits [{v.F_min}, "
                        f"{v.F_max}] N, the solver is driven to F1..F4 = {np.round(F, 2).tolist()} N; "
                        "saturated thrust cannot hold this point")
    residual = trim_residual(point, x0, params)
    assert point.result is not None  # trim asks find_operating_point for its result (return_result=True)
    if not point.result.success or residual > TRIM_TOLERANCE:
        raise TrimError(f"{request} is not an equilibrium: residual {residual:.3g} (expected <= "
                        f"{TRIM_TOLERANCE:g}), solver: {point.result.message}")


def linearize(speed: float = 1.0, depth: float = 10.0, yaw_rate: float = 0.0, params: VehicleParameters | None = None,
              T_thruster: float = 0.0, current: bool = False) -> tuple[control.StateSpace, control.OperatingPoint]:
    """Trim (see `trim`) and linearise `vehicle_system` there.

    The Jacobians come from `control.linearize`'s forward differences with step LINEARIZE_EPS.
    Signal names are those of `vehicle_system`. In a turn the rows of x, y and psi hold at the
    instant psi = 0 only; the other rows are the same all along the turn.

    Parameters
    ----------
    speed : float
        Surge speed U in m/s.
    depth : float
        Depth Z in m (positive down).
    yaw_rate : float
        Body yaw rate R in rad/s; 0: straight cruise.
    params : VehicleParameters or None
        The vehicle; None: the default `VehicleParameters()`.
    T_thruster : float
        Thruster time constant in s; > 0: 16 states, the lag states at the trim thrusts.
    current : bool
        True: three more inputs, the current (m/s, north, east, down) about still water; a
        constant current v_c is then the input step v_c on them.

    Returns
    -------
    linear : control.StateSpace
        Continuous-time, named "qauv_linear": A 12x12 (16x16 with the lag), B 12x4 (7 columns
        with the current), C = I, D = 0.
    point : control.OperatingPoint
        The trim's (12 states, 4 thrusts in N); see `operating_state` for the lagged model's state.

    Raises
    ------
    TrimError
        If there is no usable trim at the request (see `trim`).
    """
    point = trim(speed, depth, yaw_rate, params)
    inputs = np.concatenate([point.inputs, np.zeros(len(CURRENT_NAMES) if current else 0)])
    linear = vehicle_system(params, T_thruster, current).linearize(
        operating_state(point, T_thruster), inputs, eps=LINEARIZE_EPS, copy_names=True, name="qauv_linear")
    return linear, point


def operating_state(point: control.OperatingPoint, T_thruster: float = 0.0) -> NDArray[np.float64]:
    """The state vector of a trim for the model with or without thruster lag.

    Parameters
    ----------
    point : control.OperatingPoint
        A trim (`trim`): 12 states, thrusts F1..F4 in N.
    T_thruster : float
        Thruster time constant in s; > 0: the lag states follow, at the trim thrusts.

    Returns
    -------
    numpy.ndarray
        12 or 16 values.
    """
    return np.concatenate([point.states, point.inputs]) if T_thruster else point.states


def thrust_part(linear: control.StateSpace) -> control.StateSpace:
    """The linear model with its thrust inputs only.

    Parameters
    ----------
    linear : control.StateSpace
        A linearisation of `vehicle_system` (with or without the current inputs).

    Returns
    -------
    control.StateSpace
        The same A and C, the columns of F1..F4 in B and D: the controls, the current being a disturbance.
    """
    n = len(INPUT_NAMES)
    # python-control's inferred types: ss(A, B, C, D) returns StateSpace | NonlinearIOSystem, the matrices
    # ndarray | list; they are a StateSpace and 2-D arrays
    return control.ss(linear.A, linear.B[:, :n], linear.C, linear.D[:, :n], name=linear.name,  # pyright: ignore[reportReturnType, reportCallIssue, reportArgumentType]
                      states=linear.state_labels, inputs=linear.input_labels[:n], outputs=linear.output_labels)


def modes(linear: control.StateSpace) -> list[tuple[complex, float, float]]:
    """The modes of a linear model, slowest first, from `control.damp`.

    Eigenvalues below RANK_TOLERANCE |A| (2-norm) in magnitude are the integrators of position
    and heading: reported as 0 with zeta nan.

    Parameters
    ----------
    linear : control.StateSpace
        A continuous-time linear model (e.g. from `linearize`).

    Returns
    -------
    list of (complex, float, float)
        (eigenvalue in 1/s, natural frequency wn in rad/s, damping ratio zeta) for each
        eigenvalue, by increasing wn, then imaginary part.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        wn, zeta, poles = control.damp(linear, doprint=False)
    zero = wn < RANK_TOLERANCE * np.linalg.norm(linear.A, 2)
    poles, wn, zeta = np.where(zero, 0.0, poles), np.where(zero, 0.0, wn), np.where(zero, np.nan, zeta)
    return sorted(zip(poles, wn, zeta), key=lambda m: (m[1], m[0].imag))


def reachable_basis(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """Orthonormal basis of the reachable subspace span{B, AB, A^2 B, ...}, one Krylov block at a time.

    Orthogonalising each block against the basis (the staircase idea) avoids the powers of A,
    whose spread of magnitudes hides the rank of the plain controllability matrix. A is scaled
    to unit 2-norm; singular values below RANK_TOLERANCE times the 2-norm of B (first block)
    or of the scaled A (later blocks) count as zero.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, n x n.
    B : numpy.ndarray
        Input matrix, n x m.

    Returns
    -------
    numpy.ndarray
        n x k with orthonormal columns, k the dimension of the reachable subspace.
    """
    A = A / max(np.linalg.norm(A, 2), 1e-300)
    basis = _orthonormal(B, np.linalg.norm(B, 2))
    while basis.shape[1] < A.shape[0]:
        block = A @ basis
        new = _orthonormal(block - basis @ (basis.T @ block), 1.0)
        if not new.shape[1]:
            break
        basis = np.hstack([basis, new])
    return basis


def _orthonormal(M: NDArray[np.float64], scale: float | np.floating) -> NDArray[np.float64]:
    """Orthonormal basis of the range of M, dropping singular values below RANK_TOLERANCE * scale."""
    U, s, _ = np.linalg.svd(M, full_matrices=False)
    return U[:, s > RANK_TOLERANCE * scale]


def controllability_rank(linear: control.StateSpace) -> int:
    """Dimension of the controllable subspace of (A, B), from `reachable_basis`.

    Parameters
    ----------
    linear : control.StateSpace
        A linear model; all its inputs count.

    Returns
    -------
    int
        Between 0 and the number of states.
    """
    # python-control infers ndarray | list for the matrices: they are 2-D arrays
    return reachable_basis(linear.A, linear.B).shape[1]  # pyright: ignore[reportArgumentType]


def observability_rank(linear: control.StateSpace) -> int:
    """Dimension of the observable subspace: the controllable subspace of the dual (A^T, C^T).

    Parameters
    ----------
    linear : control.StateSpace
        A linear model; all its outputs count.

    Returns
    -------
    int
        Between 0 and the number of states.
    """
    # python-control infers ndarray | list for the matrices: they are 2-D arrays
    return reachable_basis(linear.A.T, linear.C.T).shape[1]  # pyright: ignore[reportAttributeAccessIssue]


def uncontrollable_directions(linear: control.StateSpace) -> NDArray[np.float64]:
    """Basis of the orthogonal complement of the controllable subspace.

    It is the left null space of the controllability matrix: w^T x(t) does not depend on the
    input for any w in it.

    Parameters
    ----------
    linear : control.StateSpace
        A linear model; all its inputs count.

    Returns
    -------
    numpy.ndarray
        n x k, n the number of states, k = n - `controllability_rank(linear)`; reduced echelon
        columns (one pivot entry 1 each), entries below DIRECTION_TOLERANCE set to 0.
    """
    # python-control infers ndarray | list for the matrices: they are 2-D arrays
    basis = reachable_basis(linear.A, linear.B)  # pyright: ignore[reportArgumentType]
    return _echelon(np.linalg.svd(basis, full_matrices=True)[0][:, basis.shape[1]:])


def unactuated_directions(linear: control.StateSpace) -> NDArray[np.float64]:
    """Basis of the left null space of d nu_dot / d F: the body-velocity directions thrust cannot reach.

    w^T nu_dot does not depend on thrust: sway v (no lateral force) and q - m6/(beta m5) r
    (the yaw moment is beta times the pitch moment). d nu_dot / d F: rows u..r of B, or with the
    thruster lag of A in the columns of the lag states.

    Parameters
    ----------
    linear : control.StateSpace
        A linearisation of `vehicle_system`, with or without the thruster lag (recognised by the
        state labels APPLIED_NAMES) and the current inputs (not counted).

    Returns
    -------
    numpy.ndarray
        6 x k over NU_NAMES (u, v, w, p, q, r); reduced echelon columns, entries below
        DIRECTION_TOLERANCE set to 0.
    """
    rows = [STATE_NAMES.index(n) for n in NU_NAMES]
    labels = list(linear.state_labels)
    lagged = all(n in labels for n in APPLIED_NAMES)
    # python-control infers ndarray | list for the matrices: they are 2-D arrays
    B = (linear.A[np.ix_(rows, [labels.index(n) for n in APPLIED_NAMES])] if lagged  # pyright: ignore[reportCallIssue, reportArgumentType]
         else linear.B[rows][:, :len(INPUT_NAMES)])  # pyright: ignore[reportCallIssue, reportArgumentType]
    U, s, _ = np.linalg.svd(B, full_matrices=True)
    return _echelon(U[:, int(np.sum(s > RANK_TOLERANCE * s[0])):])


def _echelon(N: NDArray[np.float64]) -> NDArray[np.float64]:
    """The span of the columns of N as reduced-row-echelon columns: one pivot entry 1 each, in order."""
    rows = N.T.copy()
    pivot_row = 0
    for col in range(rows.shape[1]):
        if pivot_row == len(rows):
            break
        best = pivot_row + np.argmax(np.abs(rows[pivot_row:, col]))
        if abs(rows[best, col]) < DIRECTION_TOLERANCE:
            continue
        rows[[pivot_row, best]] = rows[[best, pivot_row]]
        rows[pivot_row] /= rows[pivot_row, col]
        others = np.arange(len(rows)) != pivot_row
        rows[others] -= np.outer(rows[others, col], rows[pivot_row])
        pivot_row += 1
    rows[np.abs(rows) < DIRECTION_TOLERANCE] = 0.0
    return rows.T


def describe_direction(vector: NDArray[np.float64], names: Sequence[str]) -> str:
    """A direction as text, scaled so that its largest component is 1, e.g. 'q - 0.849 r'.

    Parameters
    ----------
    vector : numpy.ndarray
        The direction's components, not all zero.
    names : sequence of str
        The name of each component (e.g. NU_NAMES or STATE_NAMES).

    Returns
    -------
    str
        Signed terms with three significant digits, coefficient 1 not written; components of
        magnitude up to DIRECTION_TOLERANCE (after scaling) left out.
    """
    terms = []
    for c, name in zip(vector / vector[np.argmax(np.abs(vector))], names):
        if abs(c) > DIRECTION_TOLERANCE:
            magnitude = f"{abs(c):.3g}"
            terms.append(f"{'-' if c < 0 else '+'} {'' if magnitude == '1' else magnitude + ' '}{name}")
    return " ".join(terms).removeprefix("+ ")


def decoupled(linear: control.StateSpace, params: VehicleParameters | None = None) -> control.StateSpace:
    """The linear model driven by the decoupled inputs Fbar1..Fbar4 instead of the thrusts (F = T Fbar).

    Parameters
    ----------
    linear : control.StateSpace
        A linearisation of `vehicle_system`; its current inputs, if any, are dropped.
    params : VehicleParameters or None
        The vehicle whose decoupling matrix T is used; None: the default `VehicleParameters()`.

    Returns
    -------
    control.StateSpace
        Named "qauv_decoupled": the same A and C, B T and D T; inputs DECOUPLED_NAMES (surge force,
        heave force in N, roll and pitch moment in N m).
    """
    T = np.array(vehicle_for(params).T)
    thrust = thrust_part(linear)
    # python-control infers StateSpace | NonlinearIOSystem for ss(A, B, C, D): it is a StateSpace
    return control.ss(thrust.A, thrust.B @ T, thrust.C, thrust.D @ T, name="qauv_decoupled",  # pyright: ignore[reportReturnType]
                      states=linear.state_labels, inputs=list(DECOUPLED_NAMES), outputs=linear.output_labels)


#: The transfer functions the analysis reports: (input, output).
TRANSFER_PAIRS = (("Fbar1", "u"), ("Fbar2", "w"), ("Fbar4", "r"))


def transfer_functions(linear: control.StateSpace,
                       params: VehicleParameters | None = None) -> dict[tuple[str, str], control.TransferFunction]:
    """The transfer functions TRANSFER_PAIRS of the decoupled model (see `decoupled`), minimal.

    Each is `control.minreal` (tolerance 1e-6) of the single-input single-output part.

    Parameters
    ----------
    linear : control.StateSpace
        A linearisation of `vehicle_system`.
    params : VehicleParameters or None
        The vehicle whose decoupling matrix T is used; None: the default `VehicleParameters()`.

    Returns
    -------
    dict of (str, str) to control.TransferFunction
        {(input, output): transfer function named "<input>_to_<output>"}, from Fbar in N or N m
        to u, w in m/s or r in rad/s.
    """
    system = decoupled(linear, params)
    tfs = {}
    for i, o in TRANSFER_PAIRS:
        g = control.minreal(control.ss2tf(system[o, i]), tol=1e-6, verbose=False)
        tfs[i, o] = control.tf(g.num, g.den, inputs=[i], outputs=[o], name=f"{i}_to_{o}")
    return tfs
