"""Compliance of the plant FMU: model description, C host, FMU state, bad input."""
import gc
import math
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmi_host import Slave, error_messages, host_binary, initialization_errors, run_c_host, run_fmpy
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

H = 0.01  # s, communication step
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
STATE_UNITS = ("m",) * 3 + ("rad",) * 3 + ("m/s",) * 3 + ("rad/s",) * 3
OUTPUTS = STATES + ("F1_applied", "F2_applied", "F3_applied", "F4_applied")
THRUSTS = {"F1": 12.0, "F2": -7.5, "F3": 30.0, "F4": 55.0}  # F4 beyond F_max = 40 N
#: Initial state and parameters that make every state move.
PARAMETERS = {"phi_init": 0.1, "theta_init": -0.2, "psi_init": 1.0, "u_init": 0.5, "q_init": 0.3,
              "z_init": 2.0, "m": 42.0, "n_substeps": 2}


@pytest.fixture(scope="module")
def md(plant_fmu):
    return read_model_description(plant_fmu)


def raw_description(fmu):
    with zipfile.ZipFile(fmu) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def started(plant_dir, name="plant", parameters=PARAMETERS):
    slave = Slave(plant_dir, name, parameters)
    slave.initialize()
    return slave


def steps(slave, n, inputs=THRUSTS, t0=0.0):
    """n communication steps from t0 with inputs held; the outputs after the last step."""
    slave.set(inputs)
    for k in range(n):
        slave.step(t0 + k * H, H)
    return slave.get(OUTPUTS)


# --- model description -------------------------------------------------------------------------

def test_validate_fmu_reports_nothing(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_capability_flags_say_what_is_true(plant_fmu):
    cs = raw_description(plant_fmu).find("CoSimulation").attrib
    assert (cs["needsExecutionTool"], cs["canGetAndSetFMUstate"], cs["canSerializeFMUstate"]) == \
        ("false", "true", "true")


def test_default_experiment_is_the_papers_600_s_at_10_ms(plant_fmu):
    de = raw_description(plant_fmu).find("DefaultExperiment").attrib
    assert (float(de["startTime"]), float(de["stopTime"]), float(de["stepSize"])) == (0.0, 600.0, 0.01)


#: The interface contract, name -> (causality, type, unit).
CONTRACT = {
    **{f"F{i}": ("input", "Real", "N") for i in range(1, 5)},
    **{n: ("output", "Real", u) for n, u in zip(STATES, STATE_UNITS)},
    **{f"F{i}_applied": ("output", "Real", "N") for i in range(1, 5)},
    **{f"{n}_init": ("parameter", "Real", u) for n, u in zip(STATES, STATE_UNITS)},
    "m": ("parameter", "Real", "kg"), "W": ("parameter", "Real", "N"), "BG_z": ("parameter", "Real", "m"),
    **{n: ("parameter", "Real", "kg.m2") for n in ("Ix", "Iy", "Iz", "K_pdot", "M_qdot", "N_rdot")},
    **{n: ("parameter", "Real", "kg") for n in ("X_udot", "Y_vdot", "Z_wdot")},
    **{n: ("parameter", "Real", "N.s/m") for n in ("X_u", "Y_v", "Z_w")},
    **{n: ("parameter", "Real", "N.m.s") for n in ("K_p", "M_q", "N_r")},
    "alpha": ("parameter", "Real", "rad"), "x0": ("parameter", "Real", "m"), "y0": ("parameter", "Real", "m"),
    "F_max": ("parameter", "Real", "N"), "F_min": ("parameter", "Real", "N"),
    "n_substeps": ("parameter", "Integer", None),
    **{f"current_{axis}": ("input", "Real", "m/s") for axis in ("north", "east", "down")},
    "T_thruster": ("parameter", "Real", "s"),
    **{f"F{i}_applied_init": ("parameter", "Real", "N") for i in range(1, 5)},
    # Model Exchange: the derivatives of the continuous states (docs/model-exchange.md §1)
    **{f"der({n})": ("local", "Real", {"m": "m/s", "rad": "rad/s", "m/s": "m/s2", "rad/s": "rad/s2"}[u])
       for n, u in zip(STATES, STATE_UNITS)},
}

#: SI base-unit exponents (kg, m, s, rad) of every unit the contract uses.
DIMENSIONS = {"N": (1, 1, -2, 0), "m": (0, 1, 0, 0), "s": (0, 0, 1, 0), "rad": (0, 0, 0, 1), "m/s": (0, 1, -1, 0),
              "rad/s": (0, 0, -1, 1), "kg": (1, 0, 0, 0), "kg.m2": (1, 2, 0, 0), "N.s/m": (1, 0, -1, 0),
              "N.m.s": (1, 2, -1, 0), "m/s2": (0, 1, -2, 0), "rad/s2": (0, 0, -2, 1)}


def test_interface_matches_the_documented_contract(md):
    declared = {v.name: (v.causality, v.type, v.unit) for v in md.modelVariables}
    assert declared == CONTRACT


def test_every_variable_is_described_and_every_real_has_a_declared_unit(md):
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert [v.name for v in md.modelVariables if not (v.description or "").strip()] == []
    assert [v.name for v in md.modelVariables if v.type == "Real" and v.unit not in units] == []
    for name, base in units.items():
        assert (base.kg, base.m, base.s, base.rad, base.factor, base.offset) == (*DIMENSIONS[name], 1.0, 0.0), name


# --- a host with no Python -----------------------------------------------------------------------

def test_c_host_without_python_runs_the_fmu_like_fmpy(plant_dir, tmp_path_factory):
    host = host_binary(tmp_path_factory)
    args = (plant_dir, 0.0, H, 300, THRUSTS, PARAMETERS, OUTPUTS)
    c_run, py_run = run_c_host(host, *args), run_fmpy(*args)
    assert c_run.returncode == 0, c_run.log
    assert np.array_equal(c_run.times, py_run.times)
    for name in OUTPUTS:
        assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), name
    assert all(c_run.outputs[n][-1] != c_run.outputs[n][0] for n in STATES), "every state should move"
    assert c_run.outputs["F4_applied"][-1] == 40.0


def test_c_host_gets_fmi2Error_and_the_reason_for_a_nan_input(plant_dir, tmp_path_factory):
    run = run_c_host(host_binary(tmp_path_factory), plant_dir, 0.0, H, 5, {"F3": math.nan}, {}, OUTPUTS)
    assert run.returncode == 10 + 3
    assert "fmi2DoStep at t = 0 returned fmi2Error" in run.log
    assert "input F3 = nan at t = 0.0 s" in run.log


def test_c_host_gets_fmi2Error_for_an_invalid_parameter(plant_dir, tmp_path_factory):
    run = run_c_host(host_binary(tmp_path_factory), plant_dir, 0.0, H, 5, {}, {"y0": -0.2}, OUTPUTS)
    assert run.returncode == 10 + 3
    assert "fmi2ExitInitializationMode at t = 0 returned fmi2Error" in run.log
    assert "y0 = -0.2" in run.log


# --- FMU state -----------------------------------------------------------------------------------

def test_restored_state_steps_bit_identically(plant_dir):
    slave = started(plant_dir)
    try:
        at_save = steps(slave, 40)
        saved = slave.fmu.getFMUstate()
        first = steps(slave, 60, t0=0.4)
        slave.fmu.setFMUstate(saved)
        assert slave.get(OUTPUTS) == at_save
        second = steps(slave, 60, t0=0.4)
        slave.fmu.freeFMUstate(saved)
    finally:
        slave.free()
    assert first != at_save
    assert first == second


def test_serialized_state_continues_identically_in_a_fresh_instance(plant_dir):
    slave = started(plant_dir, "original")
    try:
        steps(slave, 40)
        state = slave.fmu.serializeFMUstate(slave.fmu.getFMUstate())
        expected = steps(slave, 60, t0=0.4)
    finally:
        slave.free()
    fresh = started(plant_dir, "fresh", parameters={})  # default parameters: the state must bring its own
    try:
        fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(state))
        assert steps(fresh, 60, t0=0.4) == expected
    finally:
        fresh.free()


def test_corrupt_serialized_state_is_refused_and_the_instance_carries_on(plant_dir):
    slave = started(plant_dir, "corrupt")
    try:
        steps(slave, 10)
        before = slave.get(OUTPUTS)
        with pytest.raises(FMICallException, match="status 3"):  # no state of the binding's form
            slave.fmu.deSerializeFMUstate(b"{not a serialized state")
        assert any("fmi2DeSerializeFMUstate" in message for status, message in slave.log if status == 3)
        stepping = bytes([4])  # the binding's first byte: the call state, stepComplete (docs/binding.md)
        with pytest.raises(FMICallException, match="status 3"):  # the slave's part corrupt
            slave.fmu.setFMUstate(slave.fmu.deSerializeFMUstate(stepping + b"{not a serialized state"))
        assert any("fmi2SetFMUstate" in message for status, message in slave.log if status == 3)
        assert slave.get(OUTPUTS) == before
        steps(slave, 10, t0=0.1)
    finally:
        slave.free()


def solo_run(plant_dir, parameters, inputs, n):
    slave = started(plant_dir, "solo", parameters)
    try:
        return [steps(slave, 1, inputs, k * H) for k in range(n)]
    finally:
        slave.free()


def test_instances_in_one_process_are_independent(plant_dir):
    cases = [(PARAMETERS, THRUSTS), ({"n_substeps": 1, "W": 380.0}, {"F1": 3.0, "F2": 9.0, "F3": -4.0, "F4": 1.0})]
    a, b = (started(plant_dir, f"instance{i}", p) for i, (p, _) in enumerate(cases))
    try:
        interleaved = [[], []]
        for k in range(50):
            for i, (slave, (_, inputs)) in enumerate(zip((a, b), cases)):
                interleaved[i].append(steps(slave, 1, inputs, k * H))
    finally:
        a.free()
        b.free()
    solo = [solo_run(plant_dir, p, inputs, 50) for p, inputs in cases]
    assert interleaved[0] == solo[0]
    assert interleaved[1] == solo[1]
    assert solo[0] != solo[1]


# --- bad input -----------------------------------------------------------------------------------

@pytest.mark.parametrize("name, value", [("F1", math.nan), ("F2", math.inf), ("F4", -math.inf)])
def test_non_finite_input_is_refused_and_the_state_kept(plant_dir, name, value):
    slave, reference = started(plant_dir, "bad"), started(plant_dir, "reference")
    try:
        before = steps(slave, 30)
        steps(reference, 30)
        with pytest.raises(FMICallException) as refused:
            steps(slave, 1, {**THRUSTS, name: value}, t0=0.3)
        assert refused.value.status == 3
        assert any(f"input {name} = {value!r} at t = 0.3 s" in m for m in error_messages(slave)), slave.log
        assert slave.get(OUTPUTS) == before
        assert steps(slave, 20, t0=0.3) == steps(reference, 20, t0=0.3)
    finally:
        slave.free()
        reference.free()


#: Each invalid parameter (name, value).
INVALID_PARAMETERS = [
    ("W", math.nan), ("Ix", math.inf), ("alpha", -math.inf), ("u_init", math.nan), ("r_init", math.inf),
    ("m", 0.0), ("m", -40.0),
    ("X_udot", 40.0), ("Y_vdot", 50.0), ("Z_wdot", 40.0), ("K_pdot", 1.34), ("M_qdot", 6.0), ("N_rdot", 5.31),
    ("X_u", 1.0), ("Y_v", 0.5), ("Z_w", 77.0), ("K_p", 1e-3), ("M_q", 2.0), ("N_r", 37.9),
    ("F_min", 40.0), ("F_min", 41.0),
    ("alpha", 0.0), ("alpha", math.pi / 2), ("alpha", -0.1), ("alpha", 2.0),
    ("x0", 0.0), ("x0", -0.4), ("y0", 0.0), ("y0", -0.2),
    ("n_substeps", 0), ("n_substeps", -3),
]


@pytest.mark.parametrize("name, value", INVALID_PARAMETERS)
def test_invalid_parameter_is_refused_when_leaving_initialization(plant_dir, name, value):
    messages = initialization_errors(plant_dir, {name: value})
    assert any(f"{name} = {value!r}" in m for m in messages), messages


def test_refused_initializations_leave_the_process_sound(plant_dir):
    """pythonfmu frees a slave twice after a Python exception; a refusal must not go that way."""
    for i in range(5):
        slave = Slave(plant_dir, f"refused{i}", {"m": -1.0})
        with pytest.raises(FMICallException):
            slave.initialize()
        slave.free()
        gc.collect()
    slave = started(plant_dir, "after")
    try:
        before = slave.get(OUTPUTS)
        assert steps(slave, 10) != before
    finally:
        slave.free()


def test_errors_are_reported_with_logging_off(plant_dir):
    slave = Slave(plant_dir, "quiet", {"x0": 0.0}, logging_on=False)
    try:
        with pytest.raises(FMICallException) as refused:
            slave.initialize()
        assert refused.value.status == 3
        assert any("x0 = 0.0" in m for m in error_messages(slave)), slave.log
    finally:
        slave.free()


@pytest.mark.parametrize("call, name, vr, found", [
    ("getReal", "n_substeps", None, "it is n_substeps, parameter of type Integer"),
    ("getInteger", "m", None, "it is m, parameter of type Real"),
    ("getBoolean", "n_substeps", None, "it is n_substeps, parameter of type Integer"),
    ("setInteger", "n_substeps", None, "n_substeps (parameter, fixed), value reference {vr}, cannot be set in state "
                                       "stepComplete"),
    ("setReal", "x", None, "x (output, continuous), value reference {vr}, cannot be set in state stepComplete"),
    ("setReal", None, 10**6, "no variable has it"),
])
def test_a_mistyped_value_reference_is_refused_and_the_instance_goes_on(plant_dir, call, name, vr, found):
    slave, reference = started(plant_dir, "mistyped"), started(plant_dir, "reference")
    try:
        expected = steps(reference, 20)
        steps(slave, 10)
        vr = slave.variables[name].valueReference if name else vr
        with pytest.raises(FMICallException) as refused:
            getattr(slave.fmu, call)(*([[vr]] if call.startswith("get") else [[vr], [1 if "Integer" in call else 1.0]]))
        assert refused.value.status == 3
        found = found.format(vr=vr) if "{vr}" in found else f"value reference {vr}: {found}"
        assert any(found in m for m in error_messages(slave)), slave.log
        assert steps(slave, 10, t0=0.1) == expected
    finally:
        slave.free()
        reference.free()


def test_valid_extremes_are_accepted(plant_dir):
    """The bounds are strict where docs/fmus.md says so: zero damping and F_min just below F_max pass."""
    slave = started(plant_dir, "extremes", {"X_u": 0.0, "K_p": 0.0, "F_min": 39.0, "alpha": 1.5, "n_substeps": 1})
    try:
        assert steps(slave, 1)[-4:] == [39.0, 39.0, 39.0, 40.0]
    finally:
        slave.free()


def test_pitch_reaching_89_degrees_is_refused_with_that_message(plant_dir):
    # theta = 88 deg rising at 1.5 rad/s (86 deg/s, slowed by the restoring moment): step 2 crosses 89 deg.
    slave = started(plant_dir, "pitch", {"theta_init": math.radians(88.0), "q_init": 1.5})
    try:
        after_first = steps(slave, 1, {})
        assert math.degrees(after_first[4]) < 89.0
        with pytest.raises(FMICallException) as refused:
            steps(slave, 1, {}, t0=H)
        assert refused.value.status == 3
        message = " ".join(error_messages(slave))
        assert "89 deg" in message and "singularity" in message and "t = 0.02 s" in message, slave.log
        assert slave.get(OUTPUTS) == after_first
    finally:
        slave.free()
