"""Type 4's observer (docs/model.md §11): its linearised error dynamics against the gains, its
convergence on a constant current through the real FMUs, and what the compensation buys.
"""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.controller.observer import estimate_rate
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.results import read_result
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle
from qauv.plant.dynamics import generalized_force, n_current
from qauv.plant.kinematics import J1
from qauv.plant.limit import trim_at
from qauv.studies.scenario import INITIAL_STATE, paper_system

H = 0.01  # s
#: A current the robustness study does not contain (speed and direction).
CURRENT = (0.1 * math.cos(2.2), 0.1 * math.sin(2.2), 0.0)  # m/s
ESTIMATES = ("equivalent_current_north_est", "equivalent_current_east_est", "equivalent_current_down_est")


def error_jacobian(gains, current=CURRENT, lam=0.7):
    """d(error rate)/d(error) at zero error, the vehicle trimmed on the spiral in `current` (10 x 10).

    Error = (nu - nu_hat on u, v, w, p, r; v_c - v_c_hat; d - d_hat), the true disturbance 0;
    central differences of the observer's own functions against the plant's acceleration.
    """
    vehicle = Vehicle()
    trim = trim_at(lam, current)
    phi, theta, psi = trim.state[3:6]
    J, nu = J1(phi, theta, psi), trim.state[6:12]
    tau = generalized_force(vehicle, trim.F)
    true = n_current(vehicle, phi, theta, J, nu, current)
    masses = vehicle.masses
    true_rate = [(true[i] + tau[i]) / masses[i] for i in (0, 1, 2, 3, 5)]

    def error_rate(error):
        estimate = (*(nu[i] - error[k] for k, i in enumerate((0, 1, 2, 3, 5))),
                    *(c - e for c, e in zip(current, error[5:8])), -error[8], -error[9])
        forces = n_current(vehicle, phi, theta, J, nu, estimate[5:8])
        rate = estimate_rate(vehicle, J, forces, tau, nu, estimate, gains)
        return np.array([*(t - r for t, r in zip(true_rate, rate[:5])), *(-r for r in rate[5:])])

    step = 1e-6
    return np.column_stack([(error_rate(step * e) - error_rate(-step * e)) / (2 * step) for e in np.eye(10)])


@pytest.mark.parametrize("gains", [(2.0, 1.0, 1.0), (3.0, 2.0, 0.5), (1.0, 0.2, 0.3), (6.0, 9.0, 4.0)])
def test_error_dynamics_have_the_poles_the_gains_place(gains):
    """Roll and yaw obey s^2 + L_nu s + L_d exactly; each current axis s^2 + L_nu s + L_c up to the
    Coriolis and frame-rotation couplings, which are of order the yaw rate (0.03 rad/s)."""
    L_nu, L_c, L_d = gains
    A = error_jacobian(gains)
    translation, rotation = [0, 1, 2, 5, 6, 7], [3, 4, 8, 9]  # (e_u, e_v, e_w, v_c errors), (e_p, e_r, d errors)
    assert np.abs(A[np.ix_(translation, rotation)]).max() < 1e-8  # block triangular: the moments do not feed back
    assert np.linalg.eigvals(A).real.max() < 0
    for block, roots, tolerance in ((rotation, np.roots([1.0, L_nu, L_d]), 1e-4),  # a double root: sqrt of 1e-9
                                    (translation, np.roots([1.0, L_nu, L_c]), 0.1 * math.sqrt(L_c))):
        eigenvalues = np.linalg.eigvals(A[np.ix_(block, block)])
        assert all(np.abs(roots - s).min() < tolerance for s in eigenvalues), (eigenvalues, roots)


def test_estimate_converges_to_the_current_of_the_ocean_fmu(plant_fmu, controller_fmu, ocean_fmu, tmp_path):
    """Through the real FMUs, the thrust known to the observer (T_lag = 0, ideal thrusters). Tolerance from
    the linearised error dynamics A: the decay of the error at 10 s over the 50 s to 60 s,
    |exp(50 A)| |error(10)|, plus the steady error |A^-1| b that the sampled prediction's acceleration
    error leaves, b <= h max|nu_ddot| (the prediction holds the acceleration of the step's start over
    the step)."""
    speed, direction = 0.1, 2.2
    system = paper_system(controller={"controller_type": 4, "T_lag": 0.0}, fmu_dir=plant_fmu.parent, stop_time=80.0,
                          ocean={"V_c_mean": speed, "beta_c_mean": direction})
    run_system(system, tmp_path / "result.csv")
    result = read_result(tmp_path / "result.csv")
    t = result["time"]
    truth = np.column_stack([result[f"ocean.current_{a}"] for a in ("north", "east", "down")])
    estimate = np.column_stack([result[f"controller.{name}"] for name in ESTIMATES])
    error = np.abs(estimate - truth).max(axis=1)
    A = error_jacobian(ControllerGains().observer_gains)
    jerk = max(np.abs(np.diff(result[f"plant.{s}"][t >= 10.0], 2)).max() / H**2 for s in ("u", "v", "w"))
    bias = np.linalg.norm(np.linalg.inv(A)[5:8, 0:3], 2) * H * jerk
    tolerance = error[np.searchsorted(t, 10.0)] * np.linalg.norm(expm(A * 50.0), 2) + bias
    assert truth[0] == pytest.approx((speed * math.cos(direction), speed * math.sin(direction), 0.0))
    assert error[t >= 60.0].max() <= tolerance
    assert tolerance < 0.01  # m/s: within 0.01 m/s of the current from t = 60 s
    assert error[0] == np.abs(truth[0]).max()  # it starts from still water


def closed_loop(controller_type, current, duration=600.0, T_thruster=0.0, **gains):
    """Steady error (mean |e| after 100 s, m) and saturation fraction of the in-process loop."""
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES],
                           T_thruster=T_thruster)
    tracker = Tracker(ControllerGains(controller_type=controller_type, **gains), vehicle, ReferenceParameters())
    errors, saturated = [], 0
    steps = int(round(duration / H))
    for k in range(steps + 1):
        sample = tracker.sample(k * H, plant.state)
        F = sample.outputs[:4]
        saturated += any(abs(f) > vehicle.F_max for f in F)
        if k * H >= 100.0:
            errors.append(math.hypot(*sample.outputs[8:11]))
        tracker.advance(sample, H)
        plant.step(F, H, k * H, current)
    return sum(errors) / len(errors), saturated / (steps + 1)


@pytest.mark.slow
def test_compensation_holds_the_spiral_where_type_3_cannot():
    type3, type4 = closed_loop(3, CURRENT), closed_loop(4, CURRENT)
    assert type4[0] < type3[0] and type4[1] < type3[1]
    assert type4[0] <= 0.12 and type4[1] <= 0.05  # m; the share of saturated points


@pytest.mark.slow
def test_the_yaw_filter_removes_the_lags_limit_cycle_with_or_without_the_lag_model():
    """Thrusters with a 0.15-s lag (a time constant no study contains). Type 4 as first built (the sway
    velocity unfiltered, T_v4 and T_v4_sat -> 0) cycles, with or without its lag model; the default holds the hand
    offset."""
    for gains in ({"T_lag": 0.0, "T_v4": 1e-6, "T_v4_sat": 1e-6}, {"T_lag": 0.15, "T_v4": 1e-6, "T_v4_sat": 1e-6}):
        assert closed_loop(4, None, T_thruster=0.15, **gains)[0] > 0.12, gains
    for gains in ({}, {"T_lag": 0.0}, {"T_lag": 0.15}):
        steady, saturated = closed_loop(4, None, T_thruster=0.15, **gains)
        assert steady == pytest.approx(0.1, abs=0.002) and saturated < 0.01, gains


@pytest.mark.parametrize("derivative, index", [("X_u", 1), ("Y_v", 2), ("Z_w", 3)])
def test_type_4_refuses_a_vehicle_without_the_damping_its_observer_divides_by(derivative, index):
    from qauv.plant import VehicleParameters
    from qauv.plant.parameters import ParameterError

    undamped = Vehicle(VehicleParameters(**{derivative: 0.0}))
    Tracker(ControllerGains(controller_type=3), undamped)  # the law itself needs no damping
    with pytest.raises(ParameterError, match=rf"parameter {derivative} = 0\.0: expected < 0 for Type 4's observer, "
                                             rf"which divides by d{index} = -{derivative}$"):
        Tracker(ControllerGains(controller_type=4), undamped)


def test_the_controller_fmu_refuses_it_at_initialization_in_one_line(workdir, capsys):
    from qauv.cli import main

    assert main(["run", "--type", "4", "--set", "controller.Y_v=0", "--stop-time", "0.1", "--out", "out"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "parameter Y_v = 0.0: expected < 0 for Type 4's observer, which divides by d2" in err[0], \
        err
