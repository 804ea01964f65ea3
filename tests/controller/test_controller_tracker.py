"""The discrete-time controller in closed loop with the plant, and its anti-windup.

Closed loops run in process: Tracker.sample, then the plant (PlantSimulator)
steps with the held thrust command, then Tracker.advance, as a Gauss-Seidel
master with the controller first does.
"""
import json
import math

import numpy as np
import pytest

from qauv.controller import OUTPUT_NAMES, ControllerGains, Sample, Tracker
from qauv.plant import PlantSimulator, Vehicle, VehicleParameters
from qauv.plant.kinematics import J1, matvec

START = (40.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # docs/model.md §6
FAR = (30.0, -10.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # 14 m off, heading away
H = 0.01  # s
SIGMA = ControllerGains().sigma


def closed_loop(duration, h=H, state=START, params=VehicleParameters(), **gains):
    """(states (n, 12) after each step, samples (n,)) of the in-process closed loop on the default spiral."""
    vehicle = Vehicle(params)
    sim, tracker = PlantSimulator(vehicle, state), Tracker(ControllerGains(**gains), vehicle)
    states, samples = [], []
    for k in range(round(duration / h)):
        s = tracker.sample(k * h, sim.state)
        sim.step(s.outputs[:4], h, k * h)
        tracker.advance(s, h)
        states.append(sim.state)
        samples.append(s)
    return np.array(states), samples


def column(samples, name):
    i = OUTPUT_NAMES.index(name)
    return np.array([s.outputs[i] for s in samples])


def xi_of(samples):
    return np.column_stack([column(samples, f"xi_{i}") for i in (1, 2, 3, 4)])


def saturating(samples, params):
    """Per sample: does any thrust command leave [F_min, F_max]?"""
    F = np.column_stack([column(samples, f"F{i}") for i in (1, 2, 3, 4)])
    return np.any((F < params.F_min) | (F > params.F_max), axis=1)


def test_spiral_tracking_settles_at_the_hand_position_distance_and_along_the_path():
    """Remark 6: |eta1 - eta1_d| -> |delta|, and the vehicle moves along the path (course -> psi_d)."""
    states, samples = closed_loop(100.0)
    e = np.column_stack([column(samples, n) for n in ("e_x", "e_y", "e_z")])
    late = slice(-1000, None)  # the last 10 s
    assert np.linalg.norm(e[late], axis=1) == pytest.approx(ControllerGains().delta, abs=1e-3)
    # the vehicle is |delta| behind the reference point on a circle of radius R: its course lags by about |delta|/R
    psi_ref = column(samples, "psi_ref")
    velocity = np.array([matvec(J1(*x[3:6]), x[6:9]) for x in states[late]])  # NED
    course = np.arctan2(velocity[:, 1], velocity[:, 0])
    course_error = np.remainder(course - psi_ref[late] + math.pi, 2 * math.pi) - math.pi
    assert np.abs(course_error).max() < 2 * ControllerGains().delta / 40.0
    # the heading differs from the course by the sideslip an underactuated vehicle cannot avoid
    assert np.abs(states[late, 5] - psi_ref[late]).max() < 0.05


def test_xi_stays_zero_until_a_thruster_saturates_and_then_leaves_zero():
    """The start-up on the spiral briefly asks for more than F_max = 40 N."""
    params = VehicleParameters()
    _, samples = closed_loop(3.0, params=params)
    sat, xi = saturating(samples, params), xi_of(samples)
    first = int(np.argmax(sat))
    assert sat[first] and first >= 3  # some unsaturated samples come first
    assert np.all(xi[:first + 1] == 0.0)  # xi(t) is used at t; the first saturated sample moves it
    # from xi = 0 with dF = sat(F_c) - F_c held: xi = dF / K_xi (1 - exp(-K_xi h)), put on |xi| = sigma if beyond
    F_c = np.array(samples[first].outputs[:4])
    K_xi = np.array(ControllerGains().K_xi)
    expected = (np.clip(F_c, params.F_min, params.F_max) - F_c) / K_xi * (1 - np.exp(-K_xi * H))
    expected *= min(1.0, SIGMA / np.linalg.norm(expected))
    assert np.linalg.norm(expected) > 0.0
    assert xi[first + 1] == pytest.approx(expected, rel=1e-12)
    assert np.all(xi_of(closed_loop(3.0, params=params, use_antiwindup=False)[1]) == 0.0)


def test_xi_stays_in_the_dead_zone_ball_under_hard_saturation_and_decays_after():
    """Far start, commands of hundreds of N: |xi| slides on sigma (K_xi > 1/2), then decays once saturation ends."""
    _, samples = closed_loop(60.0, state=FAR)
    norm = np.linalg.norm(xi_of(samples), axis=1)
    sat = saturating(samples, VehicleParameters())
    assert sat.sum() > 100
    assert norm.max() <= SIGMA * (1 + 1e-9)
    assert np.any(norm[:-1][sat[:-1]] > 0.999 * SIGMA)
    last = len(sat) - 1 - int(np.argmax(sat[::-1]))
    quiet = norm[last + 2:]
    assert len(quiet) > 100 and np.all(np.diff(quiet) <= 0.0) and quiet[-1] < 1e-3 * SIGMA


def held_sample(dF, c):
    return Sample(outputs=(0.0,) * len(OUTPUT_NAMES), virtual=(0.0,) * 4, filters=(0.0,) * 4, dF=dF, c=c)


def test_xi_inside_the_dead_zone_follows_the_exact_solution_with_dF_held():
    """xi_dot = -K_xi xi + dF (the dead-zone law, docs/model.md §8) against a fine RK4 solution."""
    gains = ControllerGains(K_xi_1=10.0, K_xi_2=5.0, K_xi_3=2.0, K_xi_4=20.0, sigma=10.0)
    tracker, dF, h = Tracker(gains), np.array([0.3, -0.2, 0.1, 0.4]), 0.05
    tracker.xi = (0.01, 0.02, -0.03, 0.0)
    K = np.array(gains.K_xi)
    xi = np.array(tracker.xi)
    f = lambda x: -K * x + dF
    dt = h / 1000
    for _ in range(1000):
        k1 = f(xi)
        k2 = f(xi + dt / 2 * k1)
        k3 = f(xi + dt / 2 * k2)
        k4 = f(xi + dt * k3)
        xi = xi + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    tracker.advance(held_sample(tuple(dF), 0.0), h)
    assert tracker.xi == pytest.approx(xi, rel=1e-10, abs=1e-14)


def test_xi_held_against_a_saturation_settles_on_the_sphere_along_dF():
    """On |xi| = sigma the sliding motion is the tangential part of -K_xi xi + dF: equilibrium sigma dF/|dF|."""
    tracker, dF = Tracker(), (5.0, -3.0, 0.0, 1.0)
    c = 0.5 * sum(d * d for d in dF)  # z_xi = 0
    for _ in range(300):
        tracker.advance(held_sample(dF, c), H)
    assert np.linalg.norm(tracker.xi) == pytest.approx(SIGMA, rel=1e-9)
    assert tracker.xi == pytest.approx(SIGMA * np.array(dF) / np.linalg.norm(dF), rel=1e-6, abs=1e-12)


def test_type1_approaches_type2_as_the_filter_time_constants_shrink():
    """kappa -> 0: the DSC filter output tends to the virtual control, its rate to the virtual control's rate.

    h = 1 ms so that h << kappa; the difference falls about in proportion to kappa, to the O(h) floor
    of the two derivative estimates (filter rate and backward difference).
    """
    h, duration = 0.001, 3.0
    reference, _ = closed_loop(duration, h, controller_type=2)
    differences = []
    for kappa in (0.04, 0.02, 0.01):
        states, _ = closed_loop(duration, h, controller_type=1, kappa_u=kappa, kappa_r=kappa, kappa_w=kappa,
                                kappa_p=kappa)
        differences.append(np.abs(states - reference).max())
    assert differences[0] > differences[1] > differences[2]
    assert differences[2] < 0.5 * differences[0]


def test_type2_dirty_derivative_approaches_the_backward_difference_as_kappa_d_shrinks():
    """kappa_d -> 0: (y_d - s) / kappa_d tends to the rate of y_d, which the backward difference also estimates.

    The closed loops differ about in proportion to kappa_d, down to the O(h) floor at h = 1 ms.
    """
    h, duration = 0.001, 3.0
    reference, _ = closed_loop(duration, h, controller_type=2)
    differences = [np.abs(closed_loop(duration, h, controller_type=2, type2_derivative=2, kappa_d=kappa_d)[0]
                          - reference).max() for kappa_d in (0.04, 0.02, 0.01)]
    assert differences[0] > differences[1] > differences[2]
    assert differences[2] < 0.5 * differences[0]


def test_type2_dirty_derivative_state_follows_the_exact_solution_with_kappa_d():
    """Type 2, type2_derivative = 2: s advances by kappa_d s_dot + s = y_d with y_d held, like a DSC filter."""
    kappa_d, h = 0.07, 0.03
    tracker, y_d = Tracker(ControllerGains(controller_type=2, type2_derivative=2, kappa_d=kappa_d)), np.array(
        [1.0, -2.0, 3.0, 0.5])
    tracker.advance(Sample((0.0,) * len(OUTPUT_NAMES), tuple(y_d), (0.0,) * 4, (0.0,) * 4, 0.0), h)
    assert tracker.filters == pytest.approx(y_d * (1 - math.exp(-h / kappa_d)), rel=1e-14)
    assert tracker.previous is None


def test_sample_changes_no_state_and_advance_refuses_a_non_positive_step():
    tracker = Tracker()
    first = tracker.sample(0.0, START)
    before = json.dumps(tracker.snapshot())
    assert tracker.sample(0.0, START) == first and json.dumps(tracker.snapshot()) == before
    for h in (0.0, -0.01, math.nan):
        with pytest.raises(ValueError, match=rf"step size h = {h!r} s: expected h > 0"):
            tracker.advance(first, h)
    assert json.dumps(tracker.snapshot()) == before


def test_pitch_at_the_euler_singularity_is_refused():
    state = list(START)
    state[4] = math.radians(89.5)
    with pytest.raises(ValueError, match="input theta = "):
        Tracker().sample(0.0, state)


@pytest.mark.parametrize("controller_type, derivative", [(1, 1), (2, 1), (2, 2), (3, 1), (4, 1)])
def test_a_tracker_restored_from_a_json_snapshot_continues_identically(controller_type, derivative):
    gains = ControllerGains(controller_type=controller_type, type2_derivative=derivative)
    states, _ = closed_loop(2.0, state=FAR, controller_type=controller_type,
                            type2_derivative=derivative)  # saturates: xi moves
    measurements = [FAR] + [tuple(x) for x in states]
    original = Tracker(gains)
    for k in range(100):
        original.advance(original.sample(k * H, measurements[k]), H)
    restored = Tracker(gains)
    restored.restore(json.loads(json.dumps(original.snapshot())))
    assert original.xi != (0.0,) * 4
    assert (original.offset != 0.0) == (controller_type == 4)  # Type 4's path offset has moved too
    for k in range(100, 200):
        a, b = original.sample(k * H, measurements[k]), restored.sample(k * H, measurements[k])
        assert a == b
        original.advance(a, H)
        restored.advance(b, H)


def test_filters_follow_the_exact_solution_of_kappa_y_dot_plus_y_equals_y_d_held():
    gains = ControllerGains(kappa_u=0.05, kappa_r=0.02, kappa_w=0.1, kappa_p=0.5)
    tracker, y_d, h = Tracker(gains), np.array([1.0, -2.0, 3.0, 0.5]), 0.03
    tracker.advance(Sample((0.0,) * len(OUTPUT_NAMES), tuple(y_d), (0.0,) * 4, (0.0,) * 4, 0.0), h)
    assert tracker.filters == pytest.approx(y_d * (1 - np.exp(-h / np.array(gains.kappa))), rel=1e-14)


def test_xi_outside_the_dead_zone_follows_the_outer_law():
    """xi_dot = -K_xi xi - (c / |xi|^2) xi + dF, reached when K_xi < 1/2 lets the outer field point out."""
    gains = ControllerGains(K_xi_1=0.1, K_xi_2=0.2, K_xi_3=0.3, K_xi_4=0.4, sigma=0.1)
    tracker, dF, c, h = Tracker(gains), np.array([0.3, -0.2, 0.1, 0.4]), 0.5, 1e-3
    tracker.xi = (0.6, -0.5, 0.4, 0.3)
    K, xi = np.array(gains.K_xi), np.array(tracker.xi)
    f = lambda x: -K * x - c / (x @ x) * x + dF
    dt = h / 100
    for _ in range(100):
        k1 = f(xi)
        k2 = f(xi + dt / 2 * k1)
        k3 = f(xi + dt / 2 * k2)
        k4 = f(xi + dt * k3)
        xi = xi + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    tracker.advance(held_sample(tuple(dF), c), h)
    # exponential Euler with the gain frozen: local error about h^2 |d(c/|xi|^2)/dt| |xi| / 2, below 1e-6 here
    assert tracker.xi == pytest.approx(xi, abs=1e-6)
    assert np.linalg.norm(tracker.xi - np.array((0.6, -0.5, 0.4, 0.3))) > 1e-4  # it moved
