"""The plant against physics and mathematics anyone can check (docs/model.md §1–4).

Expected values come from closed-form solutions and from the tables of docs/model.md,
never from the plant code under test.
"""
import math

import numpy as np
import pytest
from fmi_host import host_binary, run_c_host
from fmpy import extract

from qauv.plant import ParameterError, PlantSimulator, Vehicle, VehicleParameters, generalized_force, state_derivative
from qauv.plant.kinematics import J1, J2
from qauv.plant.linear import speed_range

P = VehicleParameters()  # Table 1
H = 0.01  # s
M = np.array([P.m - P.X_udot, P.m - P.Y_vdot, P.m - P.Z_wdot, P.Ix - P.K_pdot, P.Iy - P.M_qdot, P.Iz - P.N_rdot])
D = -np.array([P.X_u, P.Y_v, P.Z_w, P.K_p, P.M_q, P.N_r])
BGZ_W = P.BG_z * P.W  # N m
#: docs/model.md §4, thruster i -> (a_i, b_i): 1 front-starboard, 2 front-port, 3 aft-port, 4 aft-starboard.
LAYOUT = {1: (+1, +1), 2: (+1, -1), 3: (-1, -1), 4: (-1, +1)}
#: A tumbling state: every velocity non-zero, roll and pitch away from level.
TUMBLING = (1.0, -2.0, 3.0, 0.4, -0.3, 2.0, 1.2, -0.6, 0.4, 2.5, -1.2, 1.5)


def simulate(state, F, duration, params=P, n_substeps=1, h=H):
    """States (n+1, 12) at the communication points of a PlantSimulator run with constant thrust F (N)."""
    sim = PlantSimulator(Vehicle(params), state, n_substeps)
    states = [sim.state]
    for k in range(round(duration / h)):
        sim.step(F, h, k * h)
        states.append(sim.state)
    return np.array(states)


def rotations(phi, theta, psi):
    """Elementary rotations Rx(phi), Ry(theta), Rz(psi), body to NED."""
    c, s = np.cos, np.sin
    return (np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]]),
            np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]]),
            np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]]))


def euler_rates_to_body_rates(phi, theta):
    """E with (p, q, r) = E (phi', theta', psi'): each Euler rate about its own intermediate axis."""
    Rx, Ry, _ = rotations(phi, theta, 0.0)
    e1, e2, e3 = np.eye(3)
    return np.column_stack([e1, Rx.T @ e2, (Ry @ Rx).T @ e3])


def random_states(n, seed=1):
    """n states with |theta| < 80 deg and velocities of order 1."""
    rng = np.random.default_rng(seed)
    states = rng.normal(size=(n, 12))
    states[:, 3:6] = rng.uniform(-3.0, 3.0, size=(n, 3))
    states[:, 4] = rng.uniform(-1.4, 1.4, size=n)
    return states


def thruster_wrench(params, i):
    """(force, moment) in the body frame of a unit thrust of thruster i, from the layout table of docs/model.md §4."""
    a, b = LAYOUT[i]
    r = np.array([a * params.x0, b * params.y0, 0.0])  # m
    f = np.array([math.cos(params.alpha), 0.0, a * b * math.sin(params.alpha)])
    return np.concatenate([f, np.cross(r, f)])


def test_kinematics_are_the_zyx_rotation_and_the_euler_rate_map():
    for x in random_states(20):
        phi, theta, psi = x[3:6]
        Rx, Ry, Rz = rotations(phi, theta, psi)
        assert np.array(J1(phi, theta, psi)) == pytest.approx(Rz @ Ry @ Rx, abs=1e-15)
        assert np.array(J2(phi, theta)) @ euler_rates_to_body_rates(phi, theta) == pytest.approx(np.eye(3), abs=1e-12)


def test_state_derivative_is_fossens_vector_form():
    """M nu' = -C(nu) nu - D nu - g(eta) + B F with C, g in vector form (Fossen), eta' = (R nu1, E^-1 nu2)."""
    params = VehicleParameters(BG_z=0.3, alpha=0.7)
    vehicle, masses = Vehicle(params), np.array(Vehicle(params).masses)
    M1, M2 = np.diag(masses[:3]), np.diag(masses[3:])
    dampings = -np.array([params.X_u, params.Y_v, params.Z_w, params.K_p, params.M_q, params.N_r])
    r_G = np.array([0.0, 0.0, params.BG_z])  # m, centre of gravity below the centre of buoyancy (origin)
    thrusts = np.random.default_rng(3).uniform(-30.0, 30.0, size=(20, 4))
    for x, F in zip(random_states(20), thrusts):
        phi, theta, psi = x[3:6]
        nu1, nu2 = x[6:9], x[9:12]
        Rx, Ry, Rz = rotations(phi, theta, psi)
        R = Rz @ Ry @ Rx
        coriolis = np.concatenate([-np.cross(nu2, M1 @ nu1), -np.cross(nu1, M1 @ nu1) - np.cross(nu2, M2 @ nu2)])
        # weight W down and buoyancy W up in NED: the net force vanishes, the couple is r_G x R^T (0, 0, W)
        restoring = np.concatenate([np.zeros(3), np.cross(r_G, R.T @ np.array([0.0, 0.0, params.W]))])
        tau = sum(F[i - 1] * thruster_wrench(params, i) for i in LAYOUT)
        nu_dot = (coriolis - dampings * x[6:12] + restoring + tau) / masses
        eta_dot = np.concatenate([R @ nu1, np.linalg.solve(euler_rates_to_body_rates(phi, theta), nu2)])
        tau_plant = generalized_force(vehicle, tuple(F))
        assert state_derivative(vehicle, tuple(x), tau_plant) == pytest.approx(np.concatenate([eta_dot, nu_dot]),
                                                                               rel=1e-12, abs=1e-12)


def test_at_rest_with_zero_thrust_stays_exactly_at_rest():
    rest = (5.0, -3.0, 12.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    states = simulate(rest, (0.0,) * 4, 10.0)
    assert (states == np.array(rest)).all()


def test_equal_thrust_gives_pure_surge_with_the_first_order_response():
    F = 10.0  # N on each thruster
    tau = M[0] / D[0]  # s, time constant m1/d1
    U = 4 * F * math.cos(P.alpha) / D[0]  # m/s, terminal speed
    states = simulate((0.0,) * 12, (F,) * 4, 5 * tau)
    t = np.arange(len(states)) * H
    # u(t) = U (1 - exp(-t/tau)), x(t) = U (t - tau (1 - exp(-t/tau))); RK4 at h/tau = 0.006 is exact to ~1e-12.
    assert states[:, 6] == pytest.approx(U * (1 - np.exp(-t / tau)), abs=1e-10 * U)
    assert states[:, 0] == pytest.approx(U * (t - tau * (1 - np.exp(-t / tau))), abs=1e-10 * U * t[-1])
    assert states[-1, 6] > 0.99 * U
    # the four thrusts cancel exactly in sway, heave, roll, pitch and yaw
    assert (states[:, [1, 2, 3, 4, 5, 7, 8, 9, 10, 11]] == 0.0).all()


@pytest.mark.parametrize("params", [P, VehicleParameters(alpha=0.9, x0=0.55, y0=0.15)], ids=["table1", "other"])
def test_B_T_is_the_decoupled_form(params):
    v = Vehicle(params)
    B, T = np.array(v.B), np.array(v.T)
    beta = params.y0 / (params.x0 * math.tan(params.alpha))
    for Fbar in np.random.default_rng(2).normal(scale=20.0, size=(5, 4)):
        surge, heave, roll, pitch = Fbar
        assert B @ T @ Fbar == pytest.approx([surge, 0.0, heave, roll, pitch, beta * pitch], abs=1e-12 * 20)


@pytest.mark.parametrize("params", [P, VehicleParameters(alpha=0.9, x0=0.55, y0=0.15)], ids=["table1", "other"])
@pytest.mark.parametrize("i", [1, 2, 3, 4])
def test_each_thruster_alone_gives_its_force_and_moment_r_cross_f(params, i):
    thrust = 7.0  # N
    F = [0.0] * 4
    F[i - 1] = thrust
    tau = generalized_force(Vehicle(params), tuple(F))
    assert tau == pytest.approx(thruster_wrench(params, i) * thrust, abs=1e-14 * thrust)


def test_small_roll_free_decay_is_the_damped_oscillator():
    phi0 = 1e-3  # rad: sin(phi) = phi to a relative 2e-7
    # the roll subsystem m4 p' = -d4 p - BGz W phi, phi' = p, from Table 1's parameters
    omega_n = math.sqrt(BGZ_W / M[3])
    zeta = D[3] / (2 * math.sqrt(M[3] * BGZ_W))
    assert 0 < zeta < 1, f"zeta = {zeta}: the closed form below is the underdamped one"
    omega_d = omega_n * math.sqrt(1 - zeta**2)
    states = simulate((0.0,) * 3 + (phi0,) + (0.0,) * 8, (0.0,) * 4, 4.0, n_substeps=4)
    t = np.arange(len(states)) * H
    # m4 phi'' + d4 phi' + BGz W phi = 0, phi(0) = phi0, phi'(0) = 0
    envelope = phi0 * np.exp(-zeta * omega_n * t)
    phi = envelope * (np.cos(omega_d * t) + zeta * omega_n / omega_d * np.sin(omega_d * t))
    p = -envelope * omega_n**2 / omega_d * np.sin(omega_d * t)
    assert states[:, 3] == pytest.approx(phi, abs=1e-6 * phi0)
    assert states[:, 9] == pytest.approx(p, abs=1e-6 * phi0 * omega_n)
    assert (states[:, [0, 1, 2, 4, 5, 6, 7, 8, 10, 11]] == 0.0).all()


def energy(states, params=P):
    """Kinetic energy 1/2 nu^T M nu plus restoring potential BGz W (1 - cos(phi) cos(theta)), in J.

    The potential follows from the restoring moments of docs/model.md §3,
    K = -BGz W cos(theta) sin(phi) and M = -BGz W sin(theta): with the Euler
    rates of J2, K p + M q = -d/dt [BGz W (1 - cos(phi) cos(theta))].
    """
    masses = np.array(Vehicle(params).masses)
    nu, phi, theta = states[:, 6:12], states[:, 3], states[:, 4]
    return 0.5 * (nu**2 @ masses) + params.BG_z * params.W * (1 - np.cos(phi) * np.cos(theta))


def test_energy_never_increases_with_zero_thrust():
    states = simulate(TUMBLING, (0.0,) * 4, 20.0)
    E = energy(states)
    assert np.abs(states[:, 4]).max() > 0.3 and np.abs(states[:, 9:12]).max() > 1.0  # it does tumble
    assert (np.diff(E) <= 1e-12 * E[0]).all()
    assert E[-1] < 0.01 * E[0]


def test_without_damping_the_energy_is_conserved():
    """nu^T C(nu) nu = 0 and the restoring moments derive from the potential: E stays put.

    RK4 is not symplectic, so E drifts by its truncation error: small, and
    falling about 16-fold when the substep is halved; a wrong term would not.
    """
    undamped = VehicleParameters(X_u=0.0, Y_v=0.0, Z_w=0.0, K_p=0.0, M_q=0.0, N_r=0.0)
    drifts = []
    for n_substeps in (2, 4):
        E = energy(simulate(TUMBLING, (0.0,) * 4, 10.0, undamped, n_substeps), undamped)
        drifts.append(np.abs(E - E[0]).max() / E[0])
    assert drifts[0] < 1e-6
    assert drifts[1] < drifts[0] / 10


def test_fmu_in_a_c_host_and_the_plant_code_give_identical_trajectories(plant_fmu, tmp_path_factory):
    thrusts = {"F1": 25.0, "F2": -12.0, "F3": 48.0, "F4": 3.5}  # F3 saturates at F_max = 40 N
    params = {"m": 43.0, "BG_z": 0.15, "n_substeps": 3, **{f"{n}_init": s for n, s in zip(
        ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"), TUMBLING)}}
    outputs = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
               "F1_applied", "F2_applied", "F3_applied", "F4_applied")
    unzipdir = extract(plant_fmu, unzipdir=tmp_path_factory.mktemp("plant_physics"))
    run = run_c_host(host_binary(tmp_path_factory), unzipdir, 0.0, H, 200, thrusts, params, outputs)
    assert run.returncode == 0, run.log
    states = simulate(TUMBLING, tuple(thrusts.values()), 2.0, VehicleParameters(m=43.0, BG_z=0.15), n_substeps=3)
    fmu_states = np.column_stack([run.outputs[name] for name in outputs[:12]])
    assert np.array_equal(fmu_states, states)
    assert [run.outputs[f"F{i}_applied"][-1] for i in range(1, 5)] == [25.0, -12.0, 40.0, 3.5]


def test_rk4_error_falls_at_fourth_order_in_the_substeps():
    h, duration = 0.1, 2.0  # a coarse communication step, so that the error is well above round-off
    F = (30.0, -10.0, 20.0, 5.0)
    reference = simulate(TUMBLING, F, duration, n_substeps=1024, h=h)[-1]
    errors = [np.abs(simulate(TUMBLING, F, duration, n_substeps=n, h=h)[-1] - reference).max() for n in (2, 4, 8, 16)]
    orders = [math.log2(coarse / fine) for coarse, fine in zip(errors, errors[1:])]
    assert errors[-1] > 1e3 * np.finfo(float).eps * np.abs(reference).max()
    assert orders == pytest.approx([4.0] * 3, abs=0.25)


def test_an_undamped_vehicle_has_no_terminal_speed_and_says_so():
    """d1 = -X_u = 0: the model runs (the conservation test above), but the trim speed range 4 F cos(alpha) / d1
    does not exist: one ParameterError naming X_u, not a ZeroDivisionError."""
    with pytest.raises(ParameterError, match=r"parameter X_u = 0.0: expected < 0 \(surge damping d1"):
        speed_range(VehicleParameters(X_u=0.0))
    slowest, fastest = speed_range(VehicleParameters())
    assert slowest < 0 < fastest
