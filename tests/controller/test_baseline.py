"""The baseline controller (docs/controllers.md §4): its allocation against the plant's own thruster matrix,
its guidance on the path, its anti-windup, and QAUVBaseline.fmu through real FMI calls against the same law
computed in-process."""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from qauv.controller import ReferenceParameters
from qauv.controller.baseline import BaselineGains, BaselineTracker, _wrap
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.system import Component
from qauv.errors import SimulationError
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle
from qauv.plant.dynamics import generalized_force
from qauv.studies.scenario import INITIAL_STATE, paper_system


def on_the_spiral(t, speed_error=0.0):
    """The plant's 12 outputs on the spiral at t: on the path, level, heading along it, surge at the path's
    speed (plus speed_error), heave at its depth rate."""
    x_d, y_d, z_d, vx, vy, vz = ReferenceParameters().trajectory()(t)
    return (x_d, y_d, z_d, 0.0, 0.0, math.atan2(vy, vx), math.hypot(vx, vy) + speed_error, 0.0, vz, 0.0, 0.0, 0.0)


def test_the_command_produces_the_forces_the_loops_ask_for():
    """B F = (X, ·, Z, K, M, N) with N = beta M: through the plant's own allocation matrix, not the baseline's."""
    tracker = BaselineTracker()
    vehicle = tracker.vehicle
    sample = tracker.sample(30.0, on_the_spiral(30.0, speed_error=-0.2))
    tau = generalized_force(vehicle, sample.outputs[:4])
    u_d = sample.outputs[5]
    m1, d1, d3 = vehicle.masses[0], vehicle.dampings[0], vehicle.dampings[2]
    g = tracker.gains
    assert tau[0] == pytest.approx(d1 * u_d + m1 * g.kp_u * 0.2, rel=1e-12)  # the surge PI, integral still 0
    assert tau[2] == pytest.approx(d3 * 0.1, rel=1e-12)  # on the path in depth: the feedforward of z_d_dot only
    assert tau[3] == pytest.approx(0.0, abs=1e-12)  # level: no roll moment
    assert tau[5] == pytest.approx(vehicle.beta * tau[4], rel=1e-12)


def test_on_the_path_the_guidance_points_along_it():
    """On the path and heading along its tangent, the line of sight is that heading and the errors vanish."""
    sample = BaselineTracker().sample(50.0, on_the_spiral(50.0))  # heading pi: where atan2 changes branch
    psi_los, u_d, e_psi, e_along, e_z = sample.outputs[4:]
    x_d, y_d, _, vx, vy, _ = ReferenceParameters().trajectory()(50.0)
    # the look-ahead point lies on the tangent: the line of sight is the tangent's heading
    assert e_psi == pytest.approx(0.0, abs=1e-12)
    assert _wrap(psi_los - math.atan2(vy, vx)) == pytest.approx(0.0, abs=1e-12)
    assert e_along == pytest.approx(0.0, abs=1e-12) and e_z == pytest.approx(0.0, abs=1e-12)
    assert u_d == pytest.approx(math.hypot(vx, vy), rel=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1.0, -3.0, math.pi, -math.pi, 3 * math.pi, 7.5, -7.5])
def test_wrap_lands_in_the_half_open_circle_and_keeps_the_direction(angle):
    w = _wrap(angle)
    assert -math.pi < w <= math.pi
    assert (math.cos(w), math.sin(w)) == pytest.approx((math.cos(angle), math.sin(angle)), abs=1e-12)


def test_the_integrals_stop_while_the_command_saturates():
    tracker = BaselineTracker()
    far = (0.0, 0.0, 30.0) + on_the_spiral(0.0)[3:]  # 40 m off and 30 m too deep: every loop asks for more than 40 N
    sample = tracker.sample(0.0, far)
    assert sample.saturated
    tracker.advance(sample, 0.01)
    assert tracker.integrals == (0.0, 0.0, 0.0)
    near = tracker.sample(0.0, on_the_spiral(0.0, speed_error=-0.1))
    assert not near.saturated
    tracker.advance(near, 0.01)
    assert tracker.integrals == pytest.approx((0.0, 0.01 * 0.1, 0.0), abs=1e-15)


@pytest.mark.parametrize("gain, value", [("look_ahead", 0.0), ("kp_psi", -1.0), ("ki_z", math.inf)])
def test_unusable_gains_are_refused_by_name(gain, value):
    with pytest.raises(ValueError, match=f"{gain}"):
        BaselineTracker(BaselineGains(**{gain: value}))


def test_validate_fmu_reports_nothing(baseline_fmu):
    assert validate_fmu(str(baseline_fmu)) == []


def baseline_system(plant_fmu, baseline_fmu, stop_time, **parameters):
    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=stop_time)
    system.components[1] = Component("controller", baseline_fmu, parameters)
    return system


def test_the_fmu_in_the_master_is_the_law_computed_in_process(plant_fmu, baseline_fmu):
    """20 s of the paper's scenario with the baseline FMU; the same sampled loop in-process (PlantSimulator and
    BaselineTracker called directly) gives the same states and commands, bit for bit."""
    result = Master(make_plan(baseline_system(plant_fmu, baseline_fmu, 20.0))).run(None).result
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES])
    tracker = BaselineTracker(vehicle=vehicle)
    states, commands = [], []
    for k in range(2001):
        sample = tracker.sample(0.01 * k, plant.state)
        states.append(plant.state)
        commands.append(sample.outputs[:4])
        tracker.advance(sample, 0.01)
        plant.step(sample.outputs[:4], 0.01, 0.01 * k)
    fmu_states = np.column_stack([result[f"plant.{n}"] for n in STATE_NAMES])
    np.testing.assert_array_equal(fmu_states, states)
    # row k + 1 holds the command sampled at t_k (row 0 the one at initialization, the same sample)
    fmu_commands = np.column_stack([result[f"controller.F{i}"] for i in range(1, 5)])
    np.testing.assert_array_equal(fmu_commands[1:], commands[:-1])
    np.testing.assert_array_equal(fmu_commands[0], commands[0])


def test_the_fmu_refuses_an_unusable_gain_with_its_name(plant_fmu, baseline_fmu):
    with pytest.raises(SimulationError, match="look_ahead"):
        Master(make_plan(baseline_system(plant_fmu, baseline_fmu, 1.0, look_ahead=-1.0))).run(None)
