"""The control law of docs/model.md §5 against its formulas, restated here independently.

Expected values are computed here from docs/model.md (S, P, rho, the feedforward,
the decoupling matrix T) with numpy, or from finite differences; only J1, J2
and n(eta, nu) come from plant/, whose own tests check them against rotations
and Fossen's vector form.
"""
import math

import numpy as np
import pytest

from qauv.controller import OUTPUT_NAMES, ControllerGains, ReferenceParameters, Tracker, law
from qauv.controller.references import REFERENCE_CIRCLE, REFERENCE_EXTERNAL, REFERENCE_LINE
from qauv.plant import Vehicle, VehicleParameters, n
from qauv.plant.kinematics import J1, J2
from qauv.plant.parameters import ParameterError

K1 = np.array([2.0, 3.0, 1.5])  # distinct, so that a swapped axis shows
SIGNS = [(0.1, True), (-0.1, True), (-0.1, False), (0.3, False)]  # (delta, use_signum)


def sg_of(delta, use_signum):
    return math.copysign(1.0, delta) if use_signum else 1.0


def S(p, q, r):
    return np.array([[0.0, -r, q], [r, 0.0, -p], [-q, p, 0.0]])


def P(sg, delta):
    return np.diag([-sg, -delta, -sg])


def formula_drift(eta2, nu, eta1_d_dot, sg, delta):
    """(0, -sg v, delta q) + sg J1^T eta1_d_dot: the z1-rate terms besides -S z1, P (u, r, w) (docs/model.md §5.2)."""
    _, v, _, _, q, _ = nu
    return np.array([0.0, -sg * v, delta * q]) + sg * np.array(J1(*eta2)).T @ eta1_d_dot


def smooth_path(rng, scale):
    """A random smooth function of time with its analytic derivative: a linear part plus three sines.

    scale (one value per component) bounds the sines' amplitudes.
    """
    dim = len(scale)
    a0, a1 = rng.normal(size=dim), rng.normal(size=dim) * scale
    amp = rng.uniform(-1, 1, size=(3, dim)) * scale / 3
    om, ph = rng.uniform(0.3, 2.0, size=(3, dim)), rng.uniform(0, 6, size=(3, dim))
    return (lambda t: a0 + a1 * t + (amp * np.sin(om * t + ph)).sum(axis=0),
            lambda t: a1 + (amp * om * np.cos(om * t + ph)).sum(axis=0))


def outputs(sample):
    return dict(zip(OUTPUT_NAMES, sample.outputs))


@pytest.mark.parametrize("delta, use_signum", SIGNS)
def test_z1_dynamics_match_a_finite_difference_along_a_random_trajectory(delta, use_signum):
    """z1_dot = -S(nu2) z1 + P (u, r, w) + (0, -sg v, delta q) + sg J1^T eta1_d_dot (docs/model.md §5.2)."""
    rng = np.random.default_rng(7)
    sg = sg_of(delta, use_signum)
    eta, eta_dot = smooth_path(rng, [1, 1, 1, 0.4, 0.4, 1])  # theta at most about 1.3 rad over 2 s
    eta_d, eta_d_dot = smooth_path(rng, [1, 1, 1])

    def z1_and_drift(t):
        e = eta(t)
        nu1 = np.array(J1(*e[3:])).T @ eta_dot(t)[:3]
        nu2 = np.linalg.solve(np.array(J2(*e[3:5])), eta_dot(t)[3:])
        z1, drift = law.hand_position_error(J1(*e[3:]), tuple(eta_d(t) - e[:3]), tuple(eta_d_dot(t)),
                                            nu1[1], nu2[1], sg, delta)
        return np.array(z1), np.array(drift), np.r_[nu1, nu2]

    dt = 1e-5
    for t in rng.uniform(0.0, 2.0, size=10):
        z1, drift, nu = z1_and_drift(t)
        z1_dot = (z1_and_drift(t + dt)[0] - z1_and_drift(t - dt)[0]) / (2 * dt)
        u, v, w, p, q, r = nu
        expected = -S(p, q, r) @ z1 + P(sg, delta) @ [u, r, w] + formula_drift(eta(t)[3:], nu, eta_d_dot(t), sg, delta)
        assert z1_dot == pytest.approx(expected, rel=1e-6, abs=1e-7)
        assert drift == pytest.approx(formula_drift(eta(t)[3:], nu, eta_d_dot(t), sg, delta), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("use_arctan", [False, True])
@pytest.mark.parametrize("delta, use_signum", SIGNS)
def test_virtual_control_makes_z1_decay_as_k_z1(delta, use_signum, use_arctan):
    """With (u, r, w) = (u_d, r_d, w_d): z1_dot + S z1 = -K1 z1, or -K1 arctan(z1) (eq. 16, Remark 3)."""
    rng = np.random.default_rng(3)
    sg = sg_of(delta, use_signum)
    for _ in range(20):
        z1, drift = rng.normal(scale=3.0, size=3), rng.normal(size=3)
        virtual = np.array(law.virtual_control(tuple(z1), tuple(drift), tuple(K1), use_arctan, sg, delta))
        k = K1 * (np.arctan(z1) if use_arctan else z1)
        assert P(sg, delta) @ virtual + drift == pytest.approx(-k, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("delta, use_signum", SIGNS)
def test_arctan_bounds_the_virtual_control_for_large_z1(delta, use_signum):
    """Type 3: |P (u_d, r_d, w_d) + drift| <= K1 pi/2 however large z1; Type 1 grows with z1."""
    sg = sg_of(delta, use_signum)
    drift = np.array([0.3, -0.2, 0.1])
    bound = K1 * math.pi / 2
    for size in (1e2, 1e4, 1e8):
        z1 = size * np.array([1.0, -1.0, 1.0])
        limited = np.array(law.virtual_control(tuple(z1), tuple(drift), tuple(K1), True, sg, delta))
        linear = np.array(law.virtual_control(tuple(z1), tuple(drift), tuple(K1), False, sg, delta))
        k_limited = np.abs(P(sg, delta) @ limited + drift)
        assert np.all(k_limited <= bound) and np.all(k_limited > 0.99 * bound)
        assert np.all(np.abs(limited) <= (bound + np.abs(drift)) / [1.0, abs(delta), 1.0])
        assert np.abs(P(sg, delta) @ linear + drift) == pytest.approx(K1 * size, rel=1e-9)


def formula_thrust(params, Fbar):
    """F = T Fbar from the closed form of docs/model.md §4.

    F_i = Fb1/(4ca) + s_i Fb2/(4sa) + a_i Fb3/(4 y0 sa) - b_i Fb4/(4 x0 sa).
    """
    ca, sa = math.cos(params.alpha), math.sin(params.alpha)
    layout = [(+1, +1), (+1, -1), (-1, -1), (-1, +1)]  # docs/model.md §4, thrusters 1..4
    return np.array([Fbar[0] / (4 * ca) + a * b * Fbar[1] / (4 * sa) + a * Fbar[2] / (4 * params.y0 * sa)
                     - b * Fbar[3] / (4 * params.x0 * sa) for a, b in layout])


def formula_masses(params):
    return np.array([params.m - params.X_udot, params.m - params.Y_vdot, params.m - params.Z_wdot,
                     params.Ix - params.K_pdot, params.Iy - params.M_qdot, params.Iz - params.N_rdot])


def formula_feedforward(params, eta2, nu, rates_f):
    """Fbar with z1 = z2 = p_e = 0: -n + M (u_f, w_f, p_f, r_f)_dot; the roll law keeps its -phi term."""
    m, nn = formula_masses(params), n(Vehicle(params), eta2[0], eta2[1], tuple(nu))
    beta = params.y0 / (params.x0 * math.tan(params.alpha))
    u_f_dot, r_f_dot, w_f_dot, p_f_dot = rates_f
    return (-nn[0] + m[0] * u_f_dot, -nn[2] + m[2] * w_f_dot, -nn[3] + m[3] * p_f_dot - eta2[0],
            (-nn[5] + m[5] * r_f_dot) / beta)


def formula_roll_rate_demand(gains, phi, theta, q, r):
    return -gains.k_phi * phi - math.sin(phi) * math.tan(theta) * q - math.cos(phi) * math.tan(theta) * r


def on_hand_position(rng, delta, use_signum):
    """A state, and the external reference that puts the hand-position point on it (z1 = 0)."""
    eta1 = rng.normal(scale=5.0, size=3)
    eta2 = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.4, 0.4), rng.uniform(-3, 3)])
    nu = rng.normal(scale=0.3, size=6)
    sg = sg_of(delta, use_signum)
    eta1_d = eta1 + sg * np.array(J1(*eta2)) @ [delta, 0.0, 0.0]
    return eta1, eta2, nu, eta1_d


@pytest.mark.parametrize("controller_type", [1, 3])
@pytest.mark.parametrize("delta, use_signum", SIGNS)
def test_on_the_hand_position_point_the_thrust_is_the_model_feedforward(controller_type, delta, use_signum):
    """z1 = 0, z2 = 0, p_e = 0 (filters at the vehicle's velocities).

    Then F = T (-n + M y_f_dot) with y_f_dot = (y_d - y_f) / kappa.
    """
    rng = np.random.default_rng(11)
    params = VehicleParameters()
    gains = ControllerGains(controller_type=controller_type, delta=delta, use_signum=use_signum,
                            kappa_u=0.05, kappa_r=0.07, kappa_w=0.03, kappa_p=0.04)
    sg = sg_of(delta, use_signum)
    for _ in range(5):
        eta1, eta2, nu, eta1_d = on_hand_position(rng, delta, use_signum)
        eta1_d_dot = rng.normal(size=3)
        tracker = Tracker(gains, reference=ReferenceParameters(reference=REFERENCE_EXTERNAL))
        u, v, w, p, q, r = nu
        tracker.filters = (u, r, w, p)
        s = tracker.sample(0.0, tuple(eta1) + tuple(eta2) + tuple(nu), tuple(eta1_d) + tuple(eta1_d_dot))
        u_d, r_d, w_d = np.linalg.solve(P(sg, delta), -formula_drift(eta2, nu, eta1_d_dot, sg, delta))
        p_d = formula_roll_rate_demand(gains, eta2[0], eta2[1], q, r)
        rates = ((u_d - u) / 0.05, (r_d - r) / 0.07, (w_d - w) / 0.03, (p_d - p) / 0.04)
        out = outputs(s)
        assert [out["z1_1"], out["z1_2"], out["z1_3"]] == pytest.approx([0, 0, 0], abs=1e-12)
        assert [out["z2_1"], out["z2_2"], out["z2_3"], out["p_e"]] == [0.0, 0.0, 0.0, 0.0]
        expected = formula_thrust(params, formula_feedforward(params, eta2, nu, rates))
        assert s.outputs[:4] == pytest.approx(expected, rel=1e-9, abs=1e-9)


def formula_decoupled_forces(params, gains, eta1, eta2, nu, eta1_d, eta1_d_dot, filters):
    """Fbar of eq. (12) and (19) from the formulas of docs/model.md §5, filter outputs (u_f, r_f, w_f, p_f) given."""
    sg, delta = sg_of(gains.delta, gains.use_signum), gains.delta
    u, v, w, p, q, r = nu
    z1 = sg * np.array(J1(*eta2)).T @ (eta1_d - eta1) - [delta, 0.0, 0.0]
    k = np.array(gains.K1) * (np.arctan(z1) if gains.controller_type == 3 else z1)
    virtual = np.r_[np.linalg.solve(P(sg, delta), -k - formula_drift(eta2, nu, eta1_d_dot, sg, delta)),
                    formula_roll_rate_demand(gains, eta2[0], eta2[1], q, r)]
    rates = (virtual - filters) / gains.kappa
    z2 = np.array([u, r, w]) - filters[:3]
    p_e = p - filters[3]
    m, nn, Pz1 = formula_masses(params), n(Vehicle(params), eta2[0], eta2[1], tuple(nu)), P(sg, delta) @ z1
    surge, yaw, heave = (-np.array([nn[0], nn[5], nn[2]]) + m[[0, 5, 2]] * rates[:3]
                         - np.array(gains.K2) * z2 - Pz1)
    roll = -nn[3] + m[3] * rates[3] - gains.k_p * p_e - eta2[0]
    return surge, heave, roll, yaw / (params.y0 / (params.x0 * math.tan(params.alpha)))


@pytest.mark.parametrize("controller_type", [1, 3])
@pytest.mark.parametrize("delta, use_signum", SIGNS)
def test_thrust_command_is_the_written_law_at_any_state(controller_type, delta, use_signum):
    """F_c = T Fbar + Ks xi with Fbar of eq. (12), (19): every term, at random states, filters and xi."""
    rng = np.random.default_rng(13)
    params = VehicleParameters(alpha=0.6, x0=0.5, y0=0.25)
    gains = ControllerGains(controller_type=controller_type, delta=delta, use_signum=use_signum,
                            K1_1=2.0, K1_2=3.0, K1_3=1.5, K2_1=5.0, K2_2=6.0, K2_3=7.0, k_phi=3.0, k_p=4.5,
                            Ks_1=1.0, Ks_2=2.0, Ks_3=3.0, Ks_4=4.0,
                            kappa_u=0.05, kappa_r=0.07, kappa_w=0.03, kappa_p=0.04)
    for _ in range(5):
        eta1, eta2, nu, _ = on_hand_position(rng, delta, use_signum)
        eta1_d, eta1_d_dot = eta1 + rng.normal(size=3), rng.normal(size=3)
        filters, xi = rng.normal(scale=0.3, size=4), rng.normal(scale=0.1, size=4)
        tracker = Tracker(gains, Vehicle(params), ReferenceParameters(reference=REFERENCE_EXTERNAL))
        tracker.filters, tracker.xi = tuple(filters), tuple(xi)
        s = tracker.sample(0.0, tuple(eta1) + tuple(eta2) + tuple(nu), tuple(eta1_d) + tuple(eta1_d_dot))
        Fbar = formula_decoupled_forces(params, gains, eta1, eta2, nu, eta1_d, eta1_d_dot, filters)
        expected = formula_thrust(params, Fbar) + np.array(gains.Ks) * xi
        assert s.outputs[:4] == pytest.approx(expected, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("derivative", [1, 2])
@pytest.mark.parametrize("delta, use_signum", SIGNS)
def test_type2_feedforward_uses_the_chosen_derivative_of_the_virtual_control(delta, use_signum, derivative):
    """Type 2, vehicle moving at its virtual control: F = T (-n + M y_d_dot) with y_d_dot the backward
    difference (y_d - y_d_previous) / h, or the dirty derivative (y_d - s) / kappa_d of the state s."""
    rng = np.random.default_rng(5)
    params = VehicleParameters()
    kappa_d = 0.07
    gains = ControllerGains(controller_type=2, delta=delta, use_signum=use_signum, type2_derivative=derivative,
                            kappa_d=kappa_d)
    sg = sg_of(delta, use_signum)
    eta1, eta2, nu, eta1_d = on_hand_position(rng, delta, use_signum)
    u, v, w, p, q, r = nu
    nu[3] = p = formula_roll_rate_demand(gains, eta2[0], eta2[1], q, r)  # p = p_d: p_e = 0
    # the reference velocity for which the virtual control is the vehicle's own (u, r, w): z2 = 0
    eta1_d_dot = sg * np.array(J1(*eta2)) @ (-P(sg, delta) @ [u, r, w] - [0.0, -sg * v, delta * q])
    tracker = Tracker(gains, reference=ReferenceParameters(reference=REFERENCE_EXTERNAL))
    previous, h = (u - 0.01, r + 0.002, w + 0.003, p - 0.004), 0.02
    if derivative == 1:
        tracker.previous = (previous, h)
    else:
        tracker.filters = previous  # the dirty derivative's state s
    s = tracker.sample(1.0, tuple(eta1) + tuple(eta2) + tuple(nu), tuple(eta1_d) + tuple(eta1_d_dot))
    out = outputs(s)
    assert [out["z2_1"], out["z2_2"], out["z2_3"], out["p_e"]] == pytest.approx([0, 0, 0, 0], abs=1e-12)
    rates = [(now - before) / (h if derivative == 1 else kappa_d) for now, before in zip((u, r, w, p), previous)]
    expected = formula_thrust(params, formula_feedforward(params, eta2, nu, rates))
    assert s.outputs[:4] == pytest.approx(expected, rel=1e-8, abs=1e-8)


@pytest.mark.parametrize("name, value", [
    ("delta", 0.0), ("K1_2", -1.0), ("K2_1", 0.0), ("k_phi", -4.0), ("k_p", 0.0), ("Ks_3", -1.0),
    ("K_xi_4", 0.0), ("sigma", 0.0), ("kappa_u", 0.0), ("kappa_p", -0.05), ("K1_1", math.nan),
    ("delta", math.inf), ("controller_type", 5), ("controller_type", 0), ("use_signum", 1),
    ("type2_derivative", 3), ("kappa_d", 0.0), ("L_nu", 0.0), ("L_c", -1.0), ("L_d", math.nan),
    ("L_nu", math.inf), ("T_lag", -0.1), ("T_lag", math.nan)])
def test_unusable_gain_is_refused_naming_it(name, value):
    with pytest.raises(ParameterError, match=rf"parameter {name} = {value!r}: expected"):
        Tracker(ControllerGains(**{name: value}))


@pytest.mark.parametrize("name, value", [("reference", 5), ("ref_radius", 0.0), ("ref_omega", math.nan)])
def test_unusable_reference_parameter_is_refused_naming_it(name, value):
    with pytest.raises(ParameterError, match=rf"parameter {name} = {value!r}: expected"):
        Tracker(reference=ReferenceParameters(**{name: value}))


def test_default_reference_is_the_papers_spiral():
    """Eq. (52): x_d = 40 cos(0.01 pi t), y_d = 40 sin(0.01 pi t), z_d = 0.1 t."""
    trajectory = ReferenceParameters().trajectory()
    for t in (0.0, 17.3, 600.0):
        w = 0.01 * math.pi
        assert trajectory(t) == pytest.approx([40 * math.cos(w * t), 40 * math.sin(w * t), 0.1 * t,
                                               -40 * w * math.sin(w * t), 40 * w * math.cos(w * t), 0.1], rel=1e-14,
                                              abs=1e-14)


@pytest.mark.parametrize("reference", [1, REFERENCE_LINE, REFERENCE_CIRCLE])
def test_reference_velocity_is_the_derivative_of_its_position(reference):
    params = ReferenceParameters(reference=reference, ref_radius=7.0, ref_omega=-0.3, ref_z_rate=0.2,
                                 ref_speed=1.5, ref_heading=2.0, ref_x0=1.0, ref_y0=-2.0, ref_z0=3.0)
    trajectory, dt = params.trajectory(), 1e-4
    for t in (0.0, 3.7, 41.0):
        rate = (np.array(trajectory(t + dt)[:3]) - trajectory(t - dt)[:3]) / (2 * dt)
        assert trajectory(t)[3:] == pytest.approx(rate, rel=1e-7, abs=1e-9)
    x, y, z = trajectory(5.0)[:3]
    if reference == REFERENCE_LINE:
        assert (x - 1.0, y + 2.0, z - 3.0) == pytest.approx((7.5 * math.cos(2.0), 7.5 * math.sin(2.0), 1.0))
    else:
        assert math.hypot(x - 1.0, y + 2.0) == pytest.approx(7.0)
        assert z == pytest.approx(3.0 + (1.0 if reference == 1 else 0.0))


def test_a_saturating_sample_holds_dF_and_the_coupling_c_of_eq_20():
    """dF = sat(F_c) - F_c and c = |z_xi^T B_xi dF| + dF^T dF / 2.

    z_xi = (u_e, w_e, p_e, r_e), B_xi = rows 1, 3, 4, 6 of B.
    """
    params = VehicleParameters(alpha=0.6, x0=0.5, y0=0.25)
    ca, sa = math.cos(params.alpha), math.sin(params.alpha)
    B = np.column_stack([[ca, 0, a * b * sa, a * params.y0 * sa, -b * params.x0 * sa, -b * params.y0 * ca]
                         for a, b in [(+1, +1), (+1, -1), (-1, -1), (-1, +1)]])  # docs/model.md §4
    rng = np.random.default_rng(2)
    for _ in range(5):
        eta1, eta2, nu, _ = on_hand_position(rng, 0.1, True)
        tracker = Tracker(vehicle=Vehicle(params), reference=ReferenceParameters(reference=REFERENCE_EXTERNAL))
        tracker.filters = tuple(rng.normal(size=4))
        s = tracker.sample(0.0, tuple(eta1) + tuple(eta2) + tuple(nu),
                           tuple(eta1 + rng.normal(scale=20.0, size=3)) + tuple(rng.normal(size=3)))
        F_c, out = np.array(s.outputs[:4]), outputs(s)
        dF = np.clip(F_c, params.F_min, params.F_max) - F_c
        assert np.any(dF != 0.0)
        z_xi = np.array([out["z2_1"], out["z2_3"], out["p_e"], out["z2_2"]])
        assert s.dF == pytest.approx(dF, rel=1e-15)
        assert s.c == pytest.approx(abs(z_xi @ B[[0, 2, 3, 5]] @ dF) + 0.5 * dF @ dF, rel=1e-12)
