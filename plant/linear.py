"""The plant as a python-control system: trim, linearisation and its analysis.

`vehicle_system()` is the model of docs/model.md §1–4 as a `control.nlsys` whose update
function is `plant.analysis.derivative` (the equations the FMU integrates,
thrust saturation included; optionally the thruster lag's four states and the
current's three inputs). `trim()` finds a steady cruise or turn in still water
with `control.find_operating_point`, `linearize()` returns the `StateSpace` there.
Units SI: m, rad, m/s, rad/s, N. Not imported by `plant/__init__.py`: the FMU
carries `plant/` and must not need numpy or control.
"""
import math

import control
import numpy as np

from .analysis import derivative, vehicle_for
from .dynamics import STATE_NAMES
from .thrusters import APPLIED_NAMES

INPUT_NAMES = ("F1", "F2", "F3", "F4")
#: The water's velocity (north, east, down) in m/s: inputs of the model when asked for (the plant FMU's names).
CURRENT_NAMES = ("current_north", "current_east", "current_down")
#: Body velocities: the rows of B that thrust can reach (the others are kinematic).
NU_NAMES = ("u", "v", "w", "p", "q", "r")
#: Decoupled inputs, F = T Fbar: surge force, heave force (N), roll and pitch moment (N m).
DECOUPLED_NAMES = ("Fbar1", "Fbar2", "Fbar3", "Fbar4")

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
    """No usable equilibrium at the requested operating point; the message names the request."""


def vehicle_system(params=None, T_thruster=0.0, current=False):
    """The plant as a control.nlsys: states and outputs STATE_NAMES, inputs F1..F4 (N).

    T_thruster > 0 (s) appends the lag states APPLIED_NAMES (N); current = True appends the inputs
    CURRENT_NAMES (m/s), a current held constant.
    """
    states = STATE_NAMES + (APPLIED_NAMES if T_thruster else ())
    inputs = INPUT_NAMES + (CURRENT_NAMES if current else ())
    n = len(INPUT_NAMES)
    return control.nlsys(lambda t, x, u, _: derivative(x, u[:n], params, T_thruster, u[n:] if current else None),
                         None, name="qauv", states=list(states), inputs=list(inputs), outputs=list(states))


def speed_range(params=None):
    """Surge speeds (m/s) at full reverse and full forward thrust on all four thrusters: 4 F cos(alpha) / d1."""
    v = vehicle_for(params)
    per_unit = 4 * math.cos(v.params.alpha) / v.dampings[0]
    return v.F_min * per_unit, v.F_max * per_unit


def requested_state(speed, depth, yaw_rate):
    """The state a trim request names (other entries 0): u = speed, z = depth, r = yaw_rate."""
    x = np.zeros(len(STATE_NAMES))
    x[[STATE_NAMES.index(n) for n in ("u", "z", "r")]] = speed, depth, yaw_rate
    return x


def trim(speed=1.0, depth=10.0, yaw_rate=0.0, params=None):
    """Steady straight cruise (yaw_rate = 0) or steady level turn at body yaw rate r = yaw_rate.

    speed U in m/s (surge u), depth Z in m, yaw_rate R in rad/s. Free: theta, v, w, p, q and
    the thrusts; pitch is free because the yaw moment of a turn comes with a pitch moment (beta)
    that restoring and Munk moments must balance, heave w keeps the depth, sway v is the
    unactuated sideslip. Returns the control.OperatingPoint (states, inputs = thrusts F1..F4 in
    N, result); raises TrimError if thrust saturates or the point is not an equilibrium.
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
        vehicle_system(params), x0, np.full(4, cruise_thrust), y0=x0, return_result=True,
        root_kwargs={"options": ROOT_OPTIONS},
        iy=[STATE_NAMES.index(n) for n in HELD], idx=[STATE_NAMES.index(n) for n in STEADY])
    _check_trim(point, x0, params, request)
    return point


def trim_residual(point, x0, params=None):
    """Largest |residual| (SI) of the trim equations: STEADY derivatives and HELD states vs x0."""
    held = [STATE_NAMES.index(n) for n in HELD]
    steady = [STATE_NAMES.index(n) for n in STEADY]
    f = derivative(point.states, point.inputs, params)
    return max(np.abs(f[steady]).max(), np.abs(point.states[held] - x0[held]).max())


def _check_trim(point, x0, params, request):
    v = vehicle_for(params)
    F = point.inputs
    if np.any(F >= v.F_max) or np.any(F <= v.F_min):
        raise TrimError(f"{request} is infeasible: no equilibrium within the thrust limits [{v.F_min}, "
                        f"{v.F_max}] N, the solver is driven to F1..F4 = {np.round(F, 2).tolist()} N; "
                        "saturated thrust cannot hold this point")
    residual = trim_residual(point, x0, params)
    if not point.result.success or residual > TRIM_TOLERANCE:
        raise TrimError(f"{request} is not an equilibrium: residual {residual:.3g} (expected <= "
                        f"{TRIM_TOLERANCE:g}), solver: {point.result.message}")


def linearize(speed=1.0, depth=10.0, yaw_rate=0.0, params=None, T_thruster=0.0, current=False):
    """Trim (see `trim`) and linearise: (StateSpace with A 12x12, B 12x4, C = I, D = 0, OperatingPoint).

    Signal names are those of `vehicle_system`. In a turn the rows of x, y and psi hold at the
    instant psi = 0 only; the other rows are the same all along the turn. T_thruster > 0 (s): 16
    states, the lag states at the trim thrusts. current = True: three more inputs, the current
    (m/s) about still water; a constant current v_c is then the input step v_c on them. The
    OperatingPoint is the trim's (12 states, 4 thrusts); see `operating_state`.
    """
    point = trim(speed, depth, yaw_rate, params)
    inputs = np.concatenate([point.inputs, np.zeros(len(CURRENT_NAMES) if current else 0)])
    linear = vehicle_system(params, T_thruster, current).linearize(
        operating_state(point, T_thruster), inputs, eps=LINEARIZE_EPS, copy_names=True, name="qauv_linear")
    return linear, point


def operating_state(point, T_thruster=0.0):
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


def thrust_part(linear):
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
    return control.ss(linear.A, linear.B[:, :n], linear.C, linear.D[:, :n], name=linear.name,
                      states=linear.state_labels, inputs=linear.input_labels[:n], outputs=linear.output_labels)


def modes(linear):
    """[(eigenvalue, natural frequency wn in rad/s, damping ratio zeta)], slowest first.

    Eigenvalues below RANK_TOLERANCE |A| in magnitude are the integrators of position and
    heading: reported as 0 with zeta nan.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        wn, zeta, poles = control.damp(linear, doprint=False)
    zero = wn < RANK_TOLERANCE * np.linalg.norm(linear.A, 2)
    poles, wn, zeta = np.where(zero, 0.0, poles), np.where(zero, 0.0, wn), np.where(zero, np.nan, zeta)
    return sorted(zip(poles, wn, zeta), key=lambda m: (m[1], m[0].imag))


def reachable_basis(A, B):
    """Orthonormal basis (columns) of span{B, AB, A^2 B, ...}, grown one Krylov block at a time.

    Orthogonalising each block against the basis (the staircase idea) avoids the powers of A,
    whose spread of magnitudes hides the rank of the plain controllability matrix.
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


def _orthonormal(M, scale):
    """Orthonormal basis of the range of M, dropping singular values below RANK_TOLERANCE * scale."""
    U, s, _ = np.linalg.svd(M, full_matrices=False)
    return U[:, s > RANK_TOLERANCE * scale]


def controllability_rank(linear):
    """Dimension of the controllable subspace of (A, B)."""
    return reachable_basis(linear.A, linear.B).shape[1]


def observability_rank(linear):
    """Dimension of the observable subspace: the controllable subspace of the dual (A^T, C^T)."""
    return reachable_basis(linear.A.T, linear.C.T).shape[1]


def uncontrollable_directions(linear):
    """Basis (n x k, reduced echelon columns) of the orthogonal complement of the controllable subspace.

    It is the left null space of the controllability matrix: w^T x(t) does not depend on the
    input for any w in it.
    """
    basis = reachable_basis(linear.A, linear.B)
    return _echelon(np.linalg.svd(basis, full_matrices=True)[0][:, basis.shape[1]:])


def unactuated_directions(linear):
    """Basis (6 x k over NU_NAMES, echelon columns) of the left null space of d nu_dot / d F.

    w^T nu_dot does not depend on thrust: sway v (no lateral force) and q - m6/(beta m5) r
    (the yaw moment is beta times the pitch moment). d nu_dot / d F: rows u..r of B, or with the
    thruster lag of A in the columns of the lag states.
    """
    rows = [STATE_NAMES.index(n) for n in NU_NAMES]
    labels = list(linear.state_labels)
    lagged = all(n in labels for n in APPLIED_NAMES)
    B = (linear.A[np.ix_(rows, [labels.index(n) for n in APPLIED_NAMES])] if lagged
         else linear.B[rows][:, :len(INPUT_NAMES)])
    U, s, _ = np.linalg.svd(B, full_matrices=True)
    return _echelon(U[:, int(np.sum(s > RANK_TOLERANCE * s[0])):])


def _echelon(N):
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


def describe_direction(vector, names):
    """A direction as text, largest component 1, e.g. 'q - 0.849 r' (below DIRECTION_TOLERANCE left out)."""
    terms = []
    for c, name in zip(vector / vector[np.argmax(np.abs(vector))], names):
        if abs(c) > DIRECTION_TOLERANCE:
            magnitude = f"{abs(c):.3g}"
            terms.append(f"{'-' if c < 0 else '+'} {'' if magnitude == '1' else magnitude + ' '}{name}")
    return " ".join(terms).removeprefix("+ ")


def decoupled(linear, params=None):
    """The linear model driven by the decoupled inputs Fbar1..Fbar4 (F = T Fbar; no current inputs)."""
    T = np.array(vehicle_for(params).T)
    thrust = thrust_part(linear)
    return control.ss(thrust.A, thrust.B @ T, thrust.C, thrust.D @ T, name="qauv_decoupled",
                      states=linear.state_labels, inputs=list(DECOUPLED_NAMES), outputs=linear.output_labels)


#: The transfer functions the analysis reports: (input, output).
TRANSFER_PAIRS = (("Fbar1", "u"), ("Fbar2", "w"), ("Fbar4", "r"))


def transfer_functions(linear, params=None):
    """{(input, output): minimal TransferFunction} for TRANSFER_PAIRS, from Fbar in N or N m."""
    system = decoupled(linear, params)
    tfs = {}
    for i, o in TRANSFER_PAIRS:
        g = control.minreal(control.ss2tf(system[o, i]), tol=1e-6, verbose=False)
        tfs[i, o] = control.tf(g.num, g.den, inputs=[i], outputs=[o], name=f"{i}_to_{o}")
    return tfs
