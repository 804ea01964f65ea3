"""The QAUVNavigation FMU: a valid FMI 2.0 FMU giving the numbers of the model code (qauv.navigation) through real
FMI calls, Boolean flag inputs included, and refusing a bad parameter at initialization with one line."""
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmi_host import Slave, initialization_errors
from qauv.navigation import NavigationFilter, NavigationParameters
from qauv.plant import STATE_NAMES
from test_navigation import samples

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
