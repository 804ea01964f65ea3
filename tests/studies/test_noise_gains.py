"""Measurement noise to thrust commands in the linearised loop (studies/analysis/noise_gains.py,
docs/linearization.md): against the law's own derivative written out, and against the nonlinear loop driven
by the same noise.
"""
import json
import math
import random

import numpy as np
import pytest

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.plant import PlantSimulator
from qauv.plant.kinematics import J1
from qauv.studies.analysis.closed_loop_linear import at_same_point, controller_step, linearize_loop, steady_motion
from qauv.studies.analysis.noise_gains import noise_loop, rms_per_sigma

T0 = 150.0  # s: the spiral's turn has settled


@pytest.fixture(scope="module")
def turn():
    """Type 4 settled on the paper's spiral turn."""
    return steady_motion(ControllerGains(controller_type=4), ReferenceParameters(), t0=T0)


@pytest.mark.parametrize("controller_type", [3, 4])
def test_the_direct_gain_from_lateral_position_to_the_yaw_channel_is_the_laws_derivative(turn, controller_type):
    """d Fbar4 / d(lateral position) = -(m6 K1 / (kappa_r delta (1 + z1_2^2)) + delta) / beta within a step:
    the hand position's 1/delta times the yaw filter's 1/kappa_r (docs/linearization.md); Type 4's pose filter
    passes a = 1 - exp(-L_eta1 h) of it, times its lag lead g_lag."""
    gains = ControllerGains(controller_type=controller_type)
    point = at_same_point(turn, gains=gains)
    vehicle = point.plant.vehicle
    D = np.linalg.inv(np.array(vehicle.T)) @ np.asarray(controller_step(point).D)
    lateral = np.array(J1(*point.plant.state[3:6]))[:, 1]  # the body's y axis in NED
    z1_2 = point.tracker.sample(point.t0, point.plant.state).outputs[12]
    m6 = vehicle.masses[5]
    law = -(m6 * gains.K1_2 / (gains.kappa_r * gains.delta * (1 + z1_2 ** 2)) + gains.delta) / vehicle.beta
    passed = 1.0 if controller_type == 3 else (1 - math.exp(-gains.L_eta1 * point.step)) * gains.g_lag
    assert D[3, :3] @ lateral == pytest.approx(law * passed, rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize(("controller_type", "sigma"), [(3, 1e-5), (4, 0.01)])
def test_the_linear_loop_predicts_the_commands_the_nonlinear_loop_gives_under_the_same_noise(turn, controller_type,
                                                                                             sigma):
    """White noise on x and y for 20 s from the settled turn: the nonlinear loop's command deviations against the
    linear loop's response to the same draws (turned into the linearisation's axes), within 5 % RMS; and the
    sample RMS against the H2 gain within 10 %."""
    point = at_same_point(turn, gains=ControllerGains(controller_type=controller_type))
    plant, controller = linearize_loop(point)
    system = noise_loop(plant, controller)
    steps = 2000
    rng = random.Random(8)
    noise = np.array([[rng.gauss(0.0, sigma), rng.gauss(0.0, sigma)] for _ in range(steps)])

    def nonlinear(with_noise):
        sim = PlantSimulator(point.plant.vehicle, point.plant.state, point.plant.n_substeps)
        tracker = Tracker(point.tracker.gains, point.tracker.vehicle, point.reference)
        tracker.restore(json.loads(json.dumps(point.tracker.snapshot())))
        commands = []
        for k in range(steps):
            t = point.t0 + k * point.step
            y = list(sim.state)
            if with_noise:
                y[0] += noise[k, 0]
                y[1] += noise[k, 1]
            sample = tracker.sample(t, tuple(y))
            commands.append(sample.outputs[:4])
            tracker.advance(sample, point.step)
            sim.step(sample.outputs[:4], point.step, t)
        return np.array(commands)

    actual = nonlinear(True) - nonlinear(False)
    A, B, C, D = (np.asarray(m) for m in (system.A, system.B, system.C, system.D))
    x = np.zeros(A.shape[0])
    predicted = np.empty_like(actual)
    for k in range(steps):
        a = -point.yaw_rate * k * point.step  # the turning axes of the linearisation
        n = np.zeros(12)
        n[0] = math.cos(a) * noise[k, 0] - math.sin(a) * noise[k, 1]
        n[1] = math.sin(a) * noise[k, 0] + math.cos(a) * noise[k, 1]
        predicted[k] = C[:4] @ x + D[:4] @ n
        x = A @ x + B @ n
    assert np.sqrt(((actual - predicted) ** 2).mean()) < 0.05 * np.sqrt((actual ** 2).mean())
    gains = rms_per_sigma(system)[:4]
    expected = sigma * np.hypot(gains[:, 0], gains[:, 1])
    assert actual[200:].std(axis=0) == pytest.approx(expected, rel=0.1)
