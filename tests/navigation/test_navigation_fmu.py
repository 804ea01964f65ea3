"""The QAUVNavigation FMU: a valid FMI 2.0 FMU giving the numbers of the model code (qauv.navigation) through real
FMI calls, Boolean flag inputs included, refusing a bad parameter at initialization with one line, and running
alone in fmpy's simulate_fmu under an input table; both new FMUs also as FMI 3.0 FMUs."""
import numpy as np
import pytest
from fmi_host import Slave, initialization_errors
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from test_navigation import samples

from qauv.fmus.packaging.build import build_fmu
from qauv.navigation import NavigationFilter, NavigationParameters
from qauv.plant import STATE_NAMES

H = 0.01
INPUTS = ("gyro_p", "gyro_q", "gyro_r", "accel_x", "accel_y", "accel_z", "ahrs_phi", "ahrs_theta", "ahrs_psi",
          "dvl_u", "dvl_v", "dvl_w", "depth", "usbl_x", "usbl_y", "usbl_z", "usbl_time", "usbl_std", "dvl_std")


def test_validate_fmu_reports_nothing(navigation_fmu):
    assert validate_fmu(str(navigation_fmu)) == []


def test_interface_outputs_the_controllers_inputs_and_the_uncertainty(navigation_fmu):
    variables = {v.name: v for v in read_model_description(navigation_fmu).modelVariables}
    assert all(variables[n].causality == "output" for n in STATE_NAMES)
    assert all(variables[f"std_{n}"].causality == "output" for n in STATE_NAMES)
    assert {variables[n].unit for n in ("P_xx", "P_xy", "P_zz")} == {"m2"} and variables["var_psi"].unit == "rad2"
    assert variables["usbl_new"].type == "Boolean" and variables["rejected_usbl"].type == "Integer"


def test_fmu_gives_the_numbers_of_the_model_code(navigation_dir):
    data = samples(T=2.0)
    parameters = {"position_init_x": 40.0, "position_init_std": 2.0}
    model = NavigationFilter(NavigationParameters(**parameters))
    slave = Slave(navigation_dir, "equal", parameters)
    outputs = [*STATE_NAMES, *(f"std_{n}" for n in STATE_NAMES), "P_xy", "nis_usbl"]
    try:
        for k, (t, m, new) in enumerate(data):
            slave.set({**{n: m[n] for n in INPUTS}, **new})
            if k == 0:
                slave.initialize()
            else:
                slave.step(t - H, H)
            model.step(t, m, new, None if k == 0 else H)  # the FMU steps by its communication step
            expected = [*model.estimate(), *model.standard_deviations(), model.position_covariance()[1],
                        model.nis["usbl"]]
            assert slave.get(outputs) == expected, t
        assert model.nis["usbl"] > 0  # a fix was taken
    finally:
        slave.free()


def test_a_bad_parameter_is_refused_at_initialization(navigation_dir):
    messages = initialization_errors(navigation_dir, {"gate_3": -1.0})
    assert any("parameter gate_3 = -1.0: expected > 0" in m for m in messages), messages


def test_it_runs_alone_in_fmpys_simulate_fmu_under_an_input_table(navigation_fmu):
    """fmpy sets the table's row at t and steps t -> t + h: the filter takes row k's samples as those of t + h.
    The model code fed the same sequence gives the same estimate at every row."""
    data = samples(T=3.0)
    flags = ("imu_new", "ahrs_new", "dvl_new", "dvl_valid", "depth_new", "usbl_new", "usbl_valid")
    dtype = [("time", float), *((n, float) for n in INPUTS), *((n, np.bool_) for n in flags)]
    table = np.array([(t, *(m[n] for n in INPUTS), *(new[n] for n in flags)) for t, m, new in data], dtype=dtype)
    parameters = {"position_init_x": 40.0, "position_init_std": 2.0}
    result = simulate_fmu(str(navigation_fmu), stop_time=3.0, step_size=H, output_interval=H, input=table,
                          start_values=parameters, output=[*STATE_NAMES, "std_x"])
    model = NavigationFilter(NavigationParameters(**parameters))
    model.step(0.0, data[0][1], data[0][2])
    expected = [(*model.estimate(), model.standard_deviations()[0])]
    for k, (_, m, new) in enumerate(data[:-1]):
        model.step((k + 1) * H, m, new, H)
        expected.append((*model.estimate(), model.standard_deviations()[0]))
    ours = np.column_stack([result[n] for n in (*STATE_NAMES, "std_x")])
    assert len(ours) == len(expected) == 301
    np.testing.assert_allclose(ours, np.array(expected), rtol=0, atol=1e-9)
    assert model.nis["usbl"] > 0  # fixes were taken


@pytest.mark.parametrize("name", ["QAUVSensors", "QAUVNavigation"])
def test_the_fmi3_builds_validate_and_run_in_fmpy(name, sensors_fmu, navigation_fmu, tmp_path):
    """Built as FMI 3.0 co-simulation FMUs (after the FMI 2.0 ones): no validation message; 1 s in simulate_fmu."""
    fmu = build_fmu(name, tmp_path, fmi_version=3)
    assert read_model_description(str(fmu)).fmiVersion == "3.0"
    assert validate_fmu(str(fmu)) == []
    assert len(simulate_fmu(str(fmu), stop_time=1.0, step_size=H, output_interval=H)) == 101
