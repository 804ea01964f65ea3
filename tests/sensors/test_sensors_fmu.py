"""The QAUVSensors FMU: a valid FMI 2.0 FMU giving the numbers of the model code (qauv.sensors) through real FMI
calls, its flags as Booleans, refusing bad parameters at initialization with one line, and running alone in
fmpy's simulate_fmu under an input table."""
import numpy as np
from fmi_host import Slave, error_messages, initialization_errors
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from test_sensors import truth

from qauv.plant import STATE_NAMES
from qauv.sensors import FLAG_NAMES, MEASUREMENT_NAMES, SensorParameters, SensorSuite

H = 0.01


def test_validate_fmu_reports_nothing(sensors_fmu):
    assert validate_fmu(str(sensors_fmu)) == []


def test_interface_has_the_states_in_and_measurements_and_flags_out(sensors_fmu):
    variables = {v.name: v for v in read_model_description(sensors_fmu).modelVariables}
    assert all(variables[n].causality == "input" for n in STATE_NAMES)
    assert all(variables[n].causality == "output" and variables[n].type == "Real" for n in MEASUREMENT_NAMES)
    assert all(variables[n].causality == "output" and variables[n].type == "Boolean" for n in FLAG_NAMES)
    assert variables["accel_z"].unit == "m/s2" and variables["seed"].type == "Integer"


def test_fmu_gives_the_numbers_of_the_model_code(sensors_dir):
    slave = Slave(sensors_dir, "equal", {"seed": 4, "usbl_latency": 0.3})
    model = SensorSuite(SensorParameters(usbl_latency=0.3), 4, H)
    try:
        slave.set(dict(zip(STATE_NAMES, truth(0.0))))
        slave.initialize()
        values, flags = model.sample(0.0, truth(0.0))
        assert slave.get(MEASUREMENT_NAMES) == list(values)
        for k in range(300):
            t = k * H
            slave.set(dict(zip(STATE_NAMES, truth(t + H))))
            slave.step(t, H)
            values, flags = model.sample(t + H, truth(t + H))
            assert slave.get(MEASUREMENT_NAMES) == list(values)
            vrs = [slave.variables[n].valueReference for n in FLAG_NAMES]
            assert [bool(b) for b in slave.fmu.getBoolean(vrs)] == list(flags)
    finally:
        slave.free()


def test_a_period_not_a_multiple_of_the_step_is_refused_at_initialization(sensors_dir):
    messages = initialization_errors(sensors_dir, {"dvl_period": 0.015})
    assert any("parameter dvl_period = 0.015: expected a multiple of the communication step 0.01 s" in m
               for m in messages), messages


def test_another_step_size_is_refused(sensors_dir):
    slave = Slave(sensors_dir, "step")
    try:
        slave.initialize()
        try:
            slave.step(0.0, 0.02)
        except Exception:  # noqa: BLE001 (fmpy raises on fmi2Error)
            pass
        assert any("step size 0.02 s: expected the parameter communication_step = 0.01 s" in m
                   for m in error_messages(slave))
    finally:
        slave.free()


def test_runs_alone_in_fmpy_simulate_fmu_under_an_input_table(sensors_fmu):
    times = np.arange(0.0, 3.0 + H / 2, H)
    table = np.array([(t, *truth(t)) for t in times], dtype=[("time", float)] + [(n, float) for n in STATE_NAMES])
    result = simulate_fmu(str(sensors_fmu), stop_time=3.0, step_size=H, input=table,
                          output=["usbl_x", "usbl_new", "dvl_new", "gyro_r"])
    assert result["usbl_new"].sum() >= 2 and result["dvl_new"].sum() >= 29
    assert np.all(np.abs(result["gyro_r"] - 1 / 30) < 0.01)
