"""The model-level linearisation against closed-form entries of docs/model.md §3–4.

Expected values come from Table 1 and the equations of docs/model.md, never from the
code under test. Tolerances: control.linearize's forward differences (eps =
1e-6) are exact up to rounding (~1e-10) for entries of terms linear in the
perturbed variable, which all the closed-form entries below are.
"""
import math

import numpy as np
import pytest

from qauv.plant import STATE_NAMES, VehicleParameters
from qauv.plant import linear as lin
from qauv.plant.analysis import derivative

P = VehicleParameters()  # Table 1
m1, m2, m3, m4, m5, m6 = (P.m - P.X_udot, P.m - P.Y_vdot, P.m - P.Z_wdot,
                          P.Ix - P.K_pdot, P.Iy - P.M_qdot, P.Iz - P.N_rdot)
d1, d2, d3, d4, d5, d6 = -P.X_u, -P.Y_v, -P.Z_w, -P.K_p, -P.M_q, -P.N_r
BETA = P.y0 / (P.x0 * math.tan(P.alpha))  # docs/model.md §4
I = {n: i for i, n in enumerate(STATE_NAMES)}
CRUISE = dict(speed=1.0, depth=10.0, yaw_rate=0.0)
TURN = dict(speed=1.0, depth=10.0, yaw_rate=0.1)
ROUNDING = 1e-8  # forward-difference rounding bound of the entries tested, see the module docstring


def linearized(point, params=None):
    return lin.linearize(**point, params=params)


def span_contains(basis, vector, tol=1e-9):
    """True if vector lies in the column span of basis (relative residual below tol)."""
    coefficients = np.linalg.lstsq(basis, vector, rcond=None)[0]
    return np.linalg.norm(basis @ coefficients - vector) <= tol * np.linalg.norm(vector)


@pytest.mark.parametrize("point", [CRUISE, TURN], ids=["cruise", "turn"])
def test_surge_damping_entry_is_minus_d1_over_m1(point):
    A = linearized(point)[0].A
    assert A[I["u"], I["u"]] == pytest.approx(-d1 / m1, abs=ROUNDING), \
        f"du_dot/du = {A[I['u'], I['u']]!r}, expected -d1/m1 = {-d1 / m1!r} 1/s"


@pytest.mark.parametrize("point", [CRUISE, TURN], ids=["cruise", "turn"])
def test_roll_restoring_entry(point):
    linear, op = linearized(point)
    theta = op.states[I["theta"]]
    expected = -P.BG_z * P.W * math.cos(theta) / m4  # phi = 0 at every trim
    got = linear.A[I["p"], I["phi"]]
    assert got == pytest.approx(expected, abs=ROUNDING), \
        f"dp_dot/dphi = {got!r} at theta = {theta!r} rad, expected -BG_z W cos(theta) / m4 = {expected!r}"
    if point is CRUISE:
        assert got == pytest.approx(-P.BG_z * P.W / m4, abs=ROUNDING)


def test_beta_couples_yaw_to_pitch_in_the_input_matrix():
    B = linearized(CRUISE)[0].B
    q_row, r_row = B[I["q"]], B[I["r"]]
    assert np.abs(q_row).min() > 1e-3, f"q_dot row of B = {q_row}: expected every thruster to pitch"
    np.testing.assert_allclose(r_row, BETA * m5 / m6 * q_row, rtol=0, atol=ROUNDING,
                               err_msg=f"r_dot row of B should be beta m5/m6 = {BETA * m5 / m6} times the q_dot row")
    assert np.all(B[I["v"]] == 0.0), f"v_dot row of B = {B[I['v']]}: expected exactly 0 (no lateral thrust)"


def test_unactuated_directions_are_sway_and_the_beta_combination():
    directions = lin.unactuated_directions(linearized(CRUISE)[0])
    nu = {n: i for i, n in enumerate(lin.NU_NAMES)}
    sway = np.eye(6)[nu["v"]]
    pitch_yaw = np.eye(6)[nu["q"]] - m6 / (BETA * m5) * np.eye(6)[nu["r"]]  # w^T B = 0 for this w
    assert directions.shape == (6, 2), f"left null space of B over nu has dimension {directions.shape[1]}, expected 2"
    for name, w in (("v", sway), ("q - m6/(beta m5) r", pitch_yaw)):
        assert span_contains(directions, w), f"{name} not in the unactuated directions {directions.T}"


@pytest.mark.parametrize("point", [CRUISE, TURN, dict(speed=0.0, depth=5.0, yaw_rate=0.0)],
                         ids=["cruise", "turn", "hover"])
def test_trim_is_an_equilibrium(point):
    _, op = linearized(point)
    x0 = lin.requested_state(**point)
    f = derivative(op.states, op.inputs)
    for name in lin.STEADY:
        assert abs(f[I[name]]) <= lin.TRIM_TOLERANCE, \
            f"d{name}/dt = {f[I[name]]!r} at the trim {point}, expected 0 (within {lin.TRIM_TOLERANCE})"
    for name in lin.HELD:
        assert op.states[I[name]] == pytest.approx(x0[I[name]], abs=lin.TRIM_TOLERANCE), name


def test_cruise_thrusts_are_equal_and_balance_surge_damping():
    _, op = linearized(CRUISE)
    expected = d1 * CRUISE["speed"] / (4 * math.cos(P.alpha))  # tau1 = 4 F cos(alpha) = d1 U
    np.testing.assert_allclose(op.inputs, expected, rtol=1e-9,
                               err_msg=f"trim thrusts should each be d1 U / (4 cos alpha) = {expected} N")


def test_turn_holds_attitude_with_its_kinematics():
    _, op = linearized(TURN)
    theta, p, q, r = (op.states[I[n]] for n in ("theta", "p", "q", "r"))
    # phi = 0: theta_dot = q = 0 and phi_dot = p + tan(theta) r = 0 (docs/model.md §2, J2)
    assert abs(q) < 1e-9 and p == pytest.approx(-math.tan(theta) * r, abs=1e-9), (theta, p, q, r)
    assert theta > 0.01, f"theta = {theta!r} rad: a turn needs pitch to balance the pitch moment of its yaw moment"


def test_speed_beyond_terminal_speed_is_infeasible():
    terminal = 4 * P.F_max * math.cos(P.alpha) / d1  # 5.694 m/s
    assert lin.trim(0.98 * terminal).inputs.max() < P.F_max
    with pytest.raises(lin.TrimError, match="infeasible") as error:
        lin.trim(1.02 * terminal)
    message = str(error.value)
    assert f"{terminal:.3f} m/s" in message and f"U = {1.02 * terminal!r} m/s" in message, message


def test_turn_beyond_thrust_limits_is_infeasible():
    # The yaw moment of r = 0.3 rad/s comes with a pitch moment that needs pitch ~0.35 rad and
    # more than F_max on one thruster (~47 N with unlimited thrust).
    with pytest.raises(lin.TrimError, match=r"R = 0.3 rad/s is infeasible: no equilibrium within the thrust limits"):
        lin.trim(1.0, 10.0, 0.3)


def test_a_point_the_solver_does_not_reach_is_refused(monkeypatch):
    monkeypatch.setattr(lin, "ROOT_OPTIONS", {"maxfev": 3})  # stop the solver before it converges
    with pytest.raises(lin.TrimError, match=r"R = 0.1 rad/s is not an equilibrium: residual .* maxfev"):
        lin.trim(**TURN)


def test_roll_mode_is_the_damped_oscillator():
    modes = lin.modes(linearized(CRUISE)[0])
    wn = math.sqrt(P.BG_z * P.W / m4)  # m4 phi'' + d4 phi' + BG_z W phi = 0, decoupled at cruise
    zeta = d4 / (2 * math.sqrt(P.BG_z * P.W * m4))
    assert any(abs(w - wn) < 1e-8 and abs(z - zeta) < 1e-8 for _, w, z in modes), \
        f"no mode with wn = {wn} rad/s, zeta = {zeta} in {modes}"
    assert sum(1 for value, _, _ in modes if value == 0) == 4, "x, y, z, psi: four integrators expected"


def test_surge_transfer_function_is_first_order():
    g = lin.transfer_functions(linearized(CRUISE)[0])["Fbar1", "u"]  # m1 u_dot = -d1 u + Fbar1
    np.testing.assert_allclose(g.poles(), [-d1 / m1], rtol=0, atol=ROUNDING)
    # rel 1e-8: the B entry 1/m1 = 0.0245 carries the ~1e-10 rounding of the forward difference
    assert g.dcgain() == pytest.approx(1 / d1, rel=1e-8), f"Fbar1 -> u dc gain {g.dcgain()}, expected 1/d1"


def test_cruise_is_controllable_and_observable():
    linear = linearized(CRUISE)[0]
    assert (lin.controllability_rank(linear), lin.observability_rank(linear)) == (12, 12)
    assert lin.uncontrollable_directions(linear).shape == (12, 0)


def test_sway_is_uncontrollable_at_hover():
    # U = 0: v_dot = -d2/m2 v and y_dot = v, with no thrust and no coupling (-m1 U r vanishes)
    linear = linearized(dict(speed=0.0, depth=10.0, yaw_rate=0.0))[0]
    directions = lin.uncontrollable_directions(linear)
    assert lin.controllability_rank(linear) == 10 and directions.shape == (12, 2), directions.T
    for name in ("y", "v"):
        assert span_contains(directions, np.eye(12)[I[name]]), f"{name} not uncontrollable: {directions.T}"


def test_pitch_and_yaw_cannot_be_set_apart_without_restoring_moment():
    # BG_z = 0, hover: theta and psi are both integrators driven by the same pitch moment Fbar4
    # (yaw moment beta Fbar4). w^T [A, B] = 0 at eigenvalue 0 for
    # w = theta + (m5/d5) q - d6/(beta d5) psi - m6/(beta d5) r.
    linear = linearized(dict(speed=0.0, depth=10.0, yaw_rate=0.0), VehicleParameters(BG_z=0.0))[0]
    w = np.zeros(12)
    w[[I["theta"], I["q"], I["psi"], I["r"]]] = 1, m5 / d5, -d6 / (BETA * d5), -m6 / (BETA * d5)
    directions = lin.uncontrollable_directions(linear)
    assert lin.controllability_rank(linear) == 9, directions.T
    assert span_contains(directions, w), f"pitch-yaw direction {w} not in {directions.T}"
