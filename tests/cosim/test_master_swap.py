"""A plant FMU that pythonfmu did not make runs in place of ours: SimpleVehicle, a C FMU built here.

tests/c_fmu_sources/simple_vehicle.c is compiled with the system C compiler against
fmpy's FMI headers and zipped with tests/c_fmu_sources/simple_vehicle.xml. It also
serves where the master's exact coupling semantics and its checks of types and
start values need an FMU of our choosing.
"""
import shutil

import numpy as np
import pytest
from c_fmus import SOURCES, build_c_fmu
from fmpy.validation import validate_fmu

from qauv.cli import main
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, Connection, System
from qauv.plant import Vehicle
from qauv.studies.tracking import after_transient, tracking


def build_simple_vehicle(out_dir, model_description=None):
    """Compile and zip SimpleVehicle into out_dir/simple_vehicle.fmu (model_description: replacement XML text)."""
    return build_c_fmu("simple_vehicle", out_dir, model_description)


@pytest.fixture(scope="module")
def vehicle_fmu(tmp_path_factory):
    return build_simple_vehicle(tmp_path_factory.mktemp("simple_vehicle"))


def qauv_parameters():
    """SimpleVehicle's physical parameters from the QAUV plant model (surge, heave and yaw of Table 1)."""
    v = Vehicle()
    (m1, _, m3, _, _, m6), (d1, _, d3, _, _, d6), p = v.masses, v.dampings, v.params
    return {"mass_surge": m1, "mass_heave": m3, "inertia_yaw": m6, "damping_surge": d1, "damping_heave": d3,
            "damping_yaw": d6, "tilt": p.alpha, "arm_x": p.x0, "arm_y": p.y0, "thrust_max": p.F_max}


def test_simple_vehicle_is_a_valid_fmu(vehicle_fmu):
    assert validate_fmu(str(vehicle_fmu)) == []


def test_controller_tracks_with_the_c_vehicle_through_the_toml_mapping(vehicle_fmu, controller_fmu, tmp_path, capsys):
    for f in (SOURCES / "simple_vehicle.toml", vehicle_fmu, controller_fmu):
        shutil.copy(f, tmp_path)
    settings = [f"--set=vehicle.{k}={v!r}" for k, v in qauv_parameters().items()]
    code = main(["run", str(tmp_path / "simple_vehicle.toml"), *settings, "--out", str(tmp_path / "out")])
    assert code == 0, capsys.readouterr().err
    result = read_result(tmp_path / "out" / "result.csv")
    assert result.units[result.names.index("vehicle.north")] == "m"
    assert result.time[-1] == pytest.approx(150.0)
    measures = tracking(result)
    steady = measures.steady_error
    assert abs(steady - 0.1) < 0.01, f"steady-state error {steady} m, expected |delta| = 0.1 m"
    assert "np." not in repr(measures), f"the measures print numpy's types: {measures!r}"
    yaw = np.abs(result["vehicle.heading"] - result["controller.psi_ref"])[after_transient(result)].max()
    assert yaw < 0.05, f"max yaw error after the transient {yaw} rad, expected near 0"


@pytest.mark.parametrize("coupling, order, lag", [("jacobi", ["vehicle", "plant"], 1),
                                                   ("gauss-seidel", ["vehicle", "plant"], 0),
                                                   ("gauss-seidel", ["plant", "vehicle"], 1)])
def test_coupling_decides_which_output_an_input_sees(vehicle_fmu, plant_fmu, tmp_path, coupling, order, lag):
    """plant.F1 <- vehicle.surge_speed: the plant applies over step k the value of row k + 1 - lag."""
    system = System(components=[Component("vehicle", vehicle_fmu, {"surge0": 1.0, **qauv_parameters()}),
                                Component("plant", plant_fmu)],
                    connections=[Connection("vehicle", "surge_speed", "plant", "F1")],
                    stop_time=1.0, step=0.01, coupling=coupling, order=order)
    run_system(system, tmp_path / "result.csv")
    r = read_result(tmp_path / "result.csv")
    applied, source = r["plant.F1_applied"][1:], r["vehicle.surge_speed"]
    expected = source[1 - lag:len(source) - lag]
    assert np.array_equal(applied, expected), \
        f"{coupling} {order}: F1 applied over the steps {applied[:3]}..., expected surge speeds {expected[:3]}..."
    assert not np.array_equal(applied, source[lag:len(source) - 1 + lag]), "the test cannot tell the lags apart"


def test_mismatched_types_are_refused(vehicle_fmu, controller_fmu, tmp_path, capsys):
    toml = tmp_path / "system.toml"
    toml.write_text(f'[components.vehicle]\nfmu = "{vehicle_fmu}"\n[components.controller]\nfmu = "{controller_fmu}"\n'
                    '[[connections]]\nfrom = "vehicle.steps"\nto = "controller.x"\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "vehicle.steps -> controller.x" in err and "types differ (Integer -> Real)" in err, err
    assert not (tmp_path / "out").exists()


def test_unconnected_input_without_start_is_refused(tmp_path, capsys):
    xml = (SOURCES / "simple_vehicle.xml").read_text()
    no_start = xml.replace('<Real unit="N" start="0"/>', '<Real unit="N"/>', 1)
    assert no_start != xml
    fmu = build_simple_vehicle(tmp_path, no_start)
    toml = tmp_path / "system.toml"
    toml.write_text(f'[components.vehicle]\nfmu = "{fmu}"\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("input vehicle.thrust_fs is not connected and has no start value"), err


def test_fmu_refusing_to_initialize_reports_its_formatted_log_message(vehicle_fmu, tmp_path, capsys):
    toml = tmp_path / "system.toml"
    toml.write_text(f'stop_time = 1.0\n[components.vehicle]\nfmu = "{vehicle_fmu}"\n'
                    'parameters = { mass_surge = 0.0 }\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 2, "refused before the first step"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "vehicle: fmi2ExitInitializationMode at t = 0 s returned error" in err[0], err[0]
    assert err[0].endswith("parameter 11 = 0: expected a positive mass or inertia"), err[0]


def test_fmu_that_cannot_instantiate(tmp_path, capsys):
    xml = (SOURCES / "simple_vehicle.xml").read_text()
    fmu = build_simple_vehicle(tmp_path, xml.replace("simplevehicle1}", "othervehicle}"))  # a GUID it refuses
    toml = tmp_path / "system.toml"
    toml.write_text(f'[components.vehicle]\nfmu = "{fmu}"\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err.strip() == \
        "qauv run: vehicle: fmi2Instantiate returned error: Failed to instantiate model"


def test_two_instances_of_one_c_fmu_stay_apart(vehicle_fmu, tmp_path):
    parameters = qauv_parameters()
    system = System(components=[Component("a", vehicle_fmu, {**parameters, "surge0": 1.0}),
                                Component("b", vehicle_fmu, {**parameters, "surge0": -1.0})],
                    stop_time=2.0, connections=[])
    run_system(system, tmp_path / "result.csv")
    r = read_result(tmp_path / "result.csv")
    assert np.array_equal(r["a.north"], -r["b.north"]), "mirrored vehicles should mirror exactly"
    assert r["a.north"][-1] > 0.5
