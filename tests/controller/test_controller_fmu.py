"""Compliance of the controller FMU: interface, equality with the controller code,
FMU state, independent instances, a host with no Python, bad input."""
import math

import numpy as np
import pytest
from fmi_host import Slave, error_messages, host_binary, initialization_errors, run_c_host, run_fmpy
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from qauv.controller import OUTPUT_NAMES, ControllerGains, ReferenceParameters, Tracker
from qauv.controller.gains import GAIN_NAMES
from qauv.controller.references import REFERENCE_NAMES
from qauv.plant import PARAMETER_NAMES, PlantSimulator, Vehicle, VehicleParameters

H = 0.01  # s
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
REFERENCE_INPUTS = ("x_d", "y_d", "z_d", "x_d_dot", "y_d_dot", "z_d_dot")
FAR = (30.0, -10.0, 5.0, 0.1, -0.1, 0.0, 0.2, 0.0, 0.1, 0.0, 0.0, 0.0)  # thrusters saturate: xi moves
#: The interface contract of the controller FMU.
OUTPUTS = (("F1", "F2", "F3", "F4", "x_ref", "y_ref", "z_ref", "psi_ref", "e_x", "e_y", "e_z")
           + tuple(f"z1_{i}" for i in (1, 2, 3)) + tuple(f"z2_{i}" for i in (1, 2, 3)) + ("p_e",)
           + tuple(f"xi_{i}" for i in (1, 2, 3, 4)) + ("u_d", "r_d", "w_d", "p_d")
           + ("equivalent_current_north_est", "equivalent_current_east_est", "equivalent_current_down_est",
              "disturbance_roll_est", "disturbance_yaw_est")
           + ("current_north_est", "current_east_est", "current_down_est", "path_offset"))
GAINS = (tuple(f"K1_{i}" for i in (1, 2, 3)) + tuple(f"K2_{i}" for i in (1, 2, 3)) + ("k_phi", "k_p")
         + tuple(f"Ks_{i}" for i in (1, 2, 3, 4)) + tuple(f"K_xi_{i}" for i in (1, 2, 3, 4))
         + ("sigma", "delta", "kappa_u", "kappa_r", "kappa_w", "kappa_p", "L_nu", "L_c", "L_d", "T_lag", "g_lag",
            "T_v4", "T_v4_sat", "T_o4", "L_eta1", "L_eta2"))
#: Parameter sets that change every part of the law: type, sign, signum, reference, vehicle.
CASES = [
    {},
    {"controller_type": 2, "delta": -0.2, "use_signum": False, "reference": 2, "ref_heading": 1.0,
     "ref_speed": 0.8, "K1_2": 3.0, "m": 42.0, "F_max": 30.0},
    {"controller_type": 1, "use_antiwindup": False, "reference": 3, "ref_radius": 20.0, "kappa_w": 0.1,
     "alpha": 0.6},
    {"reference": 4, "K_xi_3": 4.0, "sigma": 0.3},
    {"controller_type": 4, "L_nu": 3.0, "L_c": 2.0, "L_d": 0.5, "m": 38.0},
    {"controller_type": 4, "T_lag": 0.1, "reference": 3},
    {"controller_type": 4, "L_eta1": 0.5, "L_eta2": 0.1, "T_v4_sat": 0.3, "K1_2": 2.5},
    {"controller_type": 4, "T_o4": 20.0, "F_max": 25.0},
]


@pytest.fixture(scope="module")
def md(controller_fmu):
    return read_model_description(controller_fmu)


def tracker_for(parameters):
    """The controller code with the FMU parameters `parameters` (the others at their defaults)."""
    pick = lambda names: {k: v for k, v in parameters.items() if k in names}
    return Tracker(ControllerGains(**pick(GAIN_NAMES)), Vehicle(VehicleParameters(**pick(PARAMETER_NAMES))),
                   ReferenceParameters(**pick(REFERENCE_NAMES)))


def external_reference(t):
    """A reference for the inputs x_d .. z_d_dot: a slow ellipse, diving."""
    return (35.0 * math.cos(0.02 * t), 25.0 * math.sin(0.02 * t), 0.2 * t,
            -0.7 * math.sin(0.02 * t), 0.5 * math.cos(0.02 * t), 0.2)


def direct_run(parameters, n):
    """Closed loop of the controller code with the plant: measurements, references and outputs at each sample."""
    tracker, sim = tracker_for(parameters), PlantSimulator(state=FAR)
    measurements, references, outputs = [], [], []
    for k in range(n + 1):
        measurements.append(sim.state)
        references.append(external_reference(k * H))
        s = tracker.sample(k * H, sim.state, references[-1])
        outputs.append(list(s.outputs))
        sim.step(s.outputs[:4], H, k * H)
        tracker.advance(s, H)
    return measurements, references, outputs


def initialized(controller_dir, name, parameters, measurement, reference=(0.0,) * 6):
    slave = Slave(controller_dir, name, parameters)
    slave.set(dict(zip(STATES + REFERENCE_INPUTS, tuple(measurement) + tuple(reference))))
    slave.initialize()
    return slave


def fmu_step(slave, t, measurement, reference=(0.0,) * 6):
    slave.set(dict(zip(STATES + REFERENCE_INPUTS, tuple(measurement) + tuple(reference))))
    slave.step(t, H)
    return slave.get(OUTPUTS)


# --- model description -------------------------------------------------------------------------

def test_validate_fmu_reports_nothing(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []


def test_interface_is_the_documented_one(md):
    by_causality = lambda c: [v.name for v in md.modelVariables if v.causality == c]
    assert by_causality("input") == list(STATES + REFERENCE_INPUTS)
    assert by_causality("output") == list(OUTPUTS) == list(OUTPUT_NAMES)
    types = {v.name: v.type for v in md.modelVariables if v.causality == "parameter"}
    expected = {**{n: "Real" for n in GAINS + PARAMETER_NAMES}, "controller_type": "Integer",
                "use_signum": "Boolean", "use_antiwindup": "Boolean", "reference": "Integer"}
    assert {n: types.get(n) for n in expected} == expected
    assert {v.name: v.start for v in md.modelVariables if v.name in ("controller_type", "use_signum")} == \
        {"controller_type": "3", "use_signum": "true"}


def test_connects_to_the_plant_by_name_and_unit(md, plant_fmu):
    plant = {v.name: v for v in read_model_description(plant_fmu).modelVariables}
    ours = {v.name: v for v in md.modelVariables}
    for name in STATES:
        assert (ours[name].causality, plant[name].causality, ours[name].unit) == ("input", "output", plant[name].unit)
    for name in ("F1", "F2", "F3", "F4"):
        assert (ours[name].causality, plant[name].causality, ours[name].unit) == ("output", "input", plant[name].unit)
    for name in PARAMETER_NAMES:
        assert (ours[name].unit, ours[name].description, ours[name].start) == \
            (plant[name].unit, plant[name].description, plant[name].start)


def test_every_variable_is_described_and_every_real_has_a_unit(md):
    assert [v.name for v in md.modelVariables if not (v.description or "").strip()] == []
    assert [v.name for v in md.modelVariables if v.type == "Real" and not v.unit] == []


# --- the FMU is the controller code ------------------------------------------------------------

@pytest.mark.parametrize("parameters", CASES)
def test_fmu_outputs_equal_the_controller_code_for_the_same_inputs(controller_dir, parameters):
    n = 150
    measurements, references, expected = direct_run(parameters, n)
    slave = initialized(controller_dir, "equal", parameters, measurements[0], references[0])
    try:
        got = [slave.get(OUTPUTS)]  # outputs at exitInitializationMode: the sample at the start time
        for k in range(n):
            got.append(fmu_step(slave, k * H, measurements[k], references[k]))
    finally:
        slave.free()
    assert got[0] == expected[0]
    assert got[1:] == expected[:n]  # doStep(t_k) outputs the sample at t_k, held over the step
    moving = {name for name, column in zip(OUTPUTS, np.array(expected).T) if column.min() != column.max()}
    assert {"F1", "F2", "F3", "F4", "z1_1", "z1_2", "z1_3", "p_e", "u_d", "r_d", "w_d", "p_d"} <= moving
    assert ("xi_1" in moving) == parameters.get("use_antiwindup", True)


# --- FMU state and instances -------------------------------------------------------------------

def run_steps(slave, measurements, references, k0, k1):
    return [fmu_step(slave, k * H, measurements[k], references[k]) for k in range(k0, k1)]


def test_restored_state_steps_bit_identically(controller_dir):
    measurements, references, _ = direct_run({}, 100)
    slave = initialized(controller_dir, "saved", {}, measurements[0])
    try:
        at_save = run_steps(slave, measurements, references, 0, 40)[-1]
        saved = slave.fmu.getFMUstate()
        first = run_steps(slave, measurements, references, 40, 100)
        slave.fmu.setFMUstate(saved)
        assert slave.get(OUTPUTS) == at_save
        second = run_steps(slave, measurements, references, 40, 100)
        slave.fmu.freeFMUstate(saved)
    finally:
        slave.free()
    assert first == second and first[-1] != at_save


def test_serialized_state_continues_identically_in_a_fresh_instance(controller_dir):
    parameters = CASES[1]
    measurements, references, _ = direct_run(parameters, 100)
    slave = initialized(controller_dir, "original", parameters, measurements[0])
    try:
        run_steps(slave, measurements, references, 0, 40)
        state = slave.fmu.serializeFMUstate(slave.fmu.getFMUstate())
        expected = run_steps(slave, measurements, references, 40, 100)
    finally:
        slave.free()
    fresh = initialized(controller_dir, "fresh", {}, FAR)  # default parameters: the state brings its own
    try:
        fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(state))
        assert run_steps(fresh, measurements, references, 40, 100) == expected
    finally:
        fresh.free()


def test_instances_in_one_process_are_independent(controller_dir):
    runs = [direct_run(p, 60) for p in CASES[:2]]
    slaves = [initialized(controller_dir, f"instance{i}", p, runs[i][0][0]) for i, p in enumerate(CASES[:2])]
    try:
        interleaved = [[], []]
        for k in range(60):
            for i, (slave, (measurements, references, _)) in enumerate(zip(slaves, runs)):
                interleaved[i].append(fmu_step(slave, k * H, measurements[k], references[k]))
    finally:
        for slave in slaves:
            slave.free()
    assert interleaved[0] == runs[0][2][:60]
    assert interleaved[1] == runs[1][2][:60]


def test_c_host_without_python_runs_the_fmu_like_fmpy(controller_dir, tmp_path_factory):
    inputs = dict(zip(STATES, FAR))
    args = (controller_dir, 0.0, H, 200, inputs, {"controller_type": 1, "delta": -0.3, "K2_2": 7.0}, OUTPUTS)
    c_run, py_run = run_c_host(host_binary(tmp_path_factory), *args), run_fmpy(*args)
    assert c_run.returncode == 0, c_run.log
    for name in OUTPUTS:
        assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), name
    assert c_run.outputs["xi_1"][-1] != 0.0 and c_run.outputs["psi_ref"][-1] != c_run.outputs["psi_ref"][0]


# --- bad input -----------------------------------------------------------------------------------

INVALID_PARAMETERS = [
    ("delta", 0.0), ("K1_2", -1.0), ("K2_3", 0.0), ("k_phi", 0.0), ("k_p", -4.0), ("Ks_1", 0.0), ("K_xi_2", -10.0),
    ("sigma", 0.0), ("kappa_u", 0.0), ("kappa_r", -0.05), ("kappa_w", 0.0), ("kappa_p", 0.0),
    ("controller_type", 0), ("controller_type", 5), ("L_c", 0.0), ("reference", 5), ("ref_radius", 0.0),
    ("F_min", 40.0), ("F_min", 50.0), ("alpha", 2.0), ("delta", math.nan), ("ref_omega", math.inf),
]


@pytest.mark.parametrize("name, value", INVALID_PARAMETERS)
def test_invalid_parameter_is_refused_when_leaving_initialization(controller_dir, name, value):
    messages = initialization_errors(controller_dir, {name: value})
    assert any(f"parameter {name} = {value!r}: expected" in m for m in messages), messages


@pytest.mark.parametrize("name, value", [("theta", math.nan), ("u", math.inf), ("x_d_dot", -math.inf)])
def test_non_finite_input_is_refused_with_finite_outputs_and_the_state_kept(controller_dir, name, value):
    measurements, references, expected = direct_run({"reference": 4}, 40)
    slave = initialized(controller_dir, "bad", {"reference": 4}, measurements[0], references[0])
    try:
        before = run_steps(slave, measurements, references, 0, 20)[-1]
        bad = dict(zip(STATES + REFERENCE_INPUTS, tuple(measurements[20]) + tuple(references[20])))
        slave.set({**bad, name: value})
        with pytest.raises(FMICallException) as refused:
            slave.step(20 * H, H)
        assert refused.value.status == 3
        assert any(f"input {name} = {value!r} at t = {20 * H!r} s" in m for m in error_messages(slave)), slave.log
        assert slave.get(OUTPUTS) == before and all(math.isfinite(v) for v in before)
        assert run_steps(slave, measurements, references, 20, 40) == expected[20:40]
    finally:
        slave.free()


def test_non_finite_input_at_initialization_is_refused_naming_it(controller_dir):
    slave = Slave(controller_dir, "bad_start")
    slave.set({"psi": math.nan})
    try:
        with pytest.raises(FMICallException) as refused:
            slave.initialize()
        assert (refused.value.function, refused.value.status) == ("fmi2ExitInitializationMode", 3)
        assert any("input psi = nan at t = 0.0 s" in m for m in error_messages(slave)), slave.log
        assert all(math.isfinite(v) for v in slave.get(OUTPUTS))
    finally:
        slave.free()
