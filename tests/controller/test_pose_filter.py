"""Type 4's pose filter (controller/pose_filter.py, docs/model.md §11): exact kinematics, the noise it passes,
the heading's wrap, and what the law gets from it with exact and with noisy measurements.
"""
import json
import math
import random

import numpy as np
import pytest

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.controller.pose_filter import corrected, predicted
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle
from qauv.studies.scenario import INITIAL_STATE

H = 0.01  # s


def helix(t, u=1.1, v=-0.2, w=0.05, r=0.07, start=(3.0, -2.0, 5.0, 2.9)):
    """The exact pose at t (s) of a body moving at constant (u, v, w) (m/s) and yaw rate r (rad/s), level."""
    x0, y0, z0, psi0 = start
    psi = psi0 + r * t
    x = x0 + (u * (math.sin(psi) - math.sin(psi0)) + v * (math.cos(psi) - math.cos(psi0))) / r
    y = y0 + (-u * (math.cos(psi) - math.cos(psi0)) + v * (math.sin(psi) - math.sin(psi0))) / r
    return (x, y, z0 + w * t, 0.0, 0.0, psi), (u, v, w, 0.0, 0.0, r)


def run_filter(measure, n, L):
    """Estimates of n steps: measure(k) -> (eta, nu) at step k."""
    a = (1.0 - math.exp(-L * H),) * 6
    eta, nu = measure(0)
    estimate, estimates = eta, [eta]
    for k in range(1, n):
        eta1, nu1 = measure(k)
        estimate = corrected(predicted(estimate, nu, nu1, H), eta1, a)
        estimates.append(estimate)
        nu = nu1
    return np.array(estimates)


@pytest.mark.parametrize("L", [0.05, 0.2, 5.0])
def test_with_exact_measurements_the_estimate_is_the_pose_whatever_the_corner(L):
    """A helix (turning, sideslipping, climbing) for 120 s: Heun's method leaves under 1e-6 m and rad."""
    n = 12_000
    truth = np.array([helix(k * H)[0] for k in range(n)])
    estimates = run_filter(lambda k: helix(k * H), n, L)
    assert np.abs(estimates - truth).max() < 1e-6


def test_white_noise_on_a_resting_pose_passes_as_the_first_order_low_pass_predicts():
    """At rest the filter is x_k = (1 - a) x_(k-1) + a eta_k: white noise of sigma leaves a sigma^2 / (2 - a)."""
    L, sigma, n = 5.0, 0.01, 100_000
    rng = random.Random(4)
    noise = [tuple(rng.gauss(0.0, sigma) for _ in range(6)) for _ in range(n)]
    estimates = run_filter(lambda k: (noise[k], (0.0,) * 6), n, L)
    a = 1.0 - math.exp(-L * H)
    expected = sigma * math.sqrt(a / (2.0 - a))
    assert estimates[1000:].std(axis=0) == pytest.approx([expected] * 6, rel=0.04)


def test_a_wrapping_measured_heading_leaves_the_estimate_continuous():
    """The heading measured in (-pi, pi] through +-pi: the estimate keeps turning, within 1e-6 rad of the truth."""
    n = 9_000
    wrapped = lambda k: (lambda eta, nu: (eta[:5] + (math.remainder(eta[5], 2 * math.pi),), nu))(*helix(k * H))
    estimates = run_filter(wrapped, n, 0.2)
    truth = np.array([helix(k * H)[0][5] for k in range(n)])
    assert truth[-1] - truth[0] > 2 * math.pi  # more than a turn
    assert np.abs(estimates[:, 5] - truth).max() < 1e-6


def spiral(gains, noise=None, seed=0, n=30_000):
    """Commands (n + 1, 4) of the closed loop on the paper's spiral, noise {index: sigma} added to the measurement."""
    rng = random.Random(seed)
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(INITIAL_STATE.get(f"{name}_init", 0.0)) for name in STATE_NAMES])
    tracker = Tracker(gains, vehicle, ReferenceParameters())
    commands, errors = [], []
    for k in range(n + 1):
        t = k * H
        y = list(plant.state)
        for i, s in (noise or {}).items():
            y[i] += rng.gauss(0.0, s)
        sample = tracker.sample(t, tuple(y))
        commands.append(sample.outputs[:4])
        errors.append(math.dist(plant.state[:3], tracker.trajectory.at(t)[:3]))
        tracker.advance(sample, H)
        plant.step(sample.outputs[:4], H, t)
    return np.array(commands), np.array(errors)


@pytest.mark.slow
def test_with_exact_states_type_4_commands_what_it_would_without_the_filter():
    """Default corners against a = 1 (the measured pose itself), over 300 s: the commands agree within 0.01 N
    through the start's transient (the accelerations Heun's step integrates are largest there) and within
    1e-6 N once the spiral is held (t >= 100 s)."""
    filtered, _ = spiral(ControllerGains(controller_type=4))
    unfiltered, _ = spiral(ControllerGains(controller_type=4, L_eta1=1e9, L_eta2=1e9))
    difference = np.abs(filtered - unfiltered).max(axis=1)
    assert difference.max() < 0.01
    assert 0 < difference[10_000:].max() < 1e-6  # nonzero: the filter runs


@pytest.mark.slow
def test_type_4_holds_the_spiral_under_white_pose_noise_that_type_3_cannot():
    """1.5 cm on x and y, 4 mm on z, 0.25 deg on every angle (seed and sizes of no study): Type 4 stays within
    0.11 m of the path after 100 s with its commands within the thrust limits; Type 3 saturates."""
    noise = {0: 0.015, 1: 0.015, 2: 0.004, 3: math.radians(0.25), 4: math.radians(0.25), 5: math.radians(0.25)}
    commands, errors = spiral(ControllerGains(controller_type=4), noise, seed=17)
    steady = slice(10_000, None)
    assert errors[steady].mean() < 0.11
    assert np.abs(commands[steady]).max() < Vehicle().F_max
    commands3, _ = spiral(ControllerGains(controller_type=3), noise, seed=17, n=12_000)
    assert (np.abs(commands3[2_000:]) > Vehicle().F_max).any(axis=1).mean() > 0.5


def test_the_pose_filter_state_survives_a_json_snapshot():
    """Type 4 restored from a JSON snapshot mid-run gives the same samples as the original."""
    tracker = Tracker(ControllerGains(controller_type=4), Vehicle(), ReferenceParameters())
    plant = PlantSimulator(Vehicle(), [float(INITIAL_STATE.get(f"{name}_init", 0.0)) for name in STATE_NAMES])
    for k in range(50):
        sample = tracker.sample(k * H, plant.state)
        tracker.advance(sample, H)
        plant.step(sample.outputs[:4], H, k * H)
    restored = Tracker(ControllerGains(controller_type=4), Vehicle(), ReferenceParameters())
    restored.restore(json.loads(json.dumps(tracker.snapshot())))
    assert restored.sample(0.5, plant.state) == tracker.sample(0.5, plant.state)
    assert tracker.snapshot()["pose"] is not None
