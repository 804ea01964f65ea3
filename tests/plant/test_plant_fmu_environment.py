"""The plant FMU in a current and with lagging thrusters: the same numbers as the plant code, the lag
states in the FMU state, a host with no Python, and bad input refused with the state kept."""
import math

import numpy as np
import pytest
from fmi_host import Slave, error_messages, host_binary, initialization_errors, run_c_host, run_fmpy
from fmpy.fmi1 import FMICallException

from qauv.plant import PlantSimulator, StepError

H = 0.01  # s
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
APPLIED = ("F1_applied", "F2_applied", "F3_applied", "F4_applied")
OUTPUTS = STATES + APPLIED
THRUSTS = {"F1": 12.0, "F2": -7.5, "F3": 30.0, "F4": 55.0}
CURRENT = {"current_north": 0.3, "current_east": -0.4, "current_down": 0.1}
LAG = {"T_thruster": 0.2, "F1_applied_init": 3.0, "F4_applied_init": -2.0, "psi_init": 0.5, "u_init": 0.4}


def started(plant_dir, name, parameters=LAG):
    slave = Slave(plant_dir, name, parameters)
    slave.initialize()
    return slave


def steps(slave, n, inputs, t0=0.0):
    slave.set(inputs)
    for k in range(n):
        slave.step(t0 + k * H, H)
    return slave.get(OUTPUTS)


def test_fmu_in_a_current_with_lag_steps_as_the_plant_code(plant_dir):
    sim = PlantSimulator(state=[0.5 if n == "psi" else 0.4 if n == "u" else 0.0 for n in STATES],
                         T_thruster=0.2, F_applied=(3.0, 0.0, 0.0, -2.0))
    slave = started(plant_dir, "equal")
    try:
        assert slave.get(APPLIED) == [3.0, 0.0, 0.0, -2.0]
        for k in range(100):
            fmu = steps(slave, 1, {**THRUSTS, **CURRENT}, k * H)
            sim.step(tuple(THRUSTS.values()), H, k * H, tuple(CURRENT.values()))
            assert fmu == list(sim.state + sim.F_applied), k
    finally:
        slave.free()
    assert 0 < fmu[-1] < 40.0  # F4 on its way to F_max


def test_get_and_set_fmu_state_carry_the_lag_states(plant_dir):
    slave = started(plant_dir, "saved")
    try:
        steps(slave, 20, {**THRUSTS, **CURRENT})
        saved = slave.fmu.serializeFMUstate(slave.fmu.getFMUstate())
        expected = steps(slave, 30, {**THRUSTS, **CURRENT}, t0=0.2)
    finally:
        slave.free()
    fresh = started(plant_dir, "fresh", {})  # ideal thrusters, zero start: the state must bring its own
    try:
        fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(saved))
        assert steps(fresh, 30, {**THRUSTS, **CURRENT}, t0=0.2) == expected
    finally:
        fresh.free()


def test_c_host_without_python_runs_the_current_and_the_lag_like_fmpy(plant_dir, tmp_path_factory):
    args = (plant_dir, 0.0, H, 200, {**THRUSTS, **CURRENT}, LAG, OUTPUTS)
    c_run, py_run = run_c_host(host_binary(tmp_path_factory), *args), run_fmpy(*args)
    assert c_run.returncode == 0, c_run.log
    for name in OUTPUTS:
        assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), name


@pytest.mark.parametrize("name, value", [("current_north", math.nan), ("current_east", math.inf),
                                         ("current_down", -math.inf)])
def test_non_finite_current_is_refused_and_the_state_kept(plant_dir, name, value):
    slave = started(plant_dir, "bad current")
    try:
        before = steps(slave, 10, {**THRUSTS, **CURRENT})
        with pytest.raises(FMICallException) as refused:
            steps(slave, 1, {name: value}, t0=0.1)
        assert refused.value.status == 3
        assert any(f"input {name} = {value!r} at t = 0.1 s: expected a finite number" in m
                   for m in error_messages(slave)), slave.log
        assert slave.get(OUTPUTS) == before
        steps(slave, 1, CURRENT, t0=0.1)
    finally:
        slave.free()


@pytest.mark.parametrize("value", [-0.1, -1e-9])
def test_negative_thruster_time_constant_is_refused(plant_dir, value):
    messages = initialization_errors(plant_dir, {"T_thruster": value})
    assert any(f"parameter T_thruster = {value!r}: expected a time constant >= 0 s" in m for m in messages), messages


def test_a_time_constant_too_short_for_the_step_is_refused_with_the_state_kept(plant_dir):
    slave = started(plant_dir, "short lag", {"T_thruster": 0.003})
    try:
        before = slave.get(OUTPUTS)
        with pytest.raises(FMICallException) as refused:
            steps(slave, 1, THRUSTS)
        assert refused.value.status == 3
        assert any("T_thruster = 0.003 s is too short" in m for m in error_messages(slave)), slave.log
        assert slave.get(OUTPUTS) == before
    finally:
        slave.free()
    with pytest.raises(StepError):  # the same refusal as the plant code's
        PlantSimulator(T_thruster=0.003).step(tuple(THRUSTS.values()), H)
