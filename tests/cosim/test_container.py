"""The closed loop as one container FMU: valid, its interface, in a C host with no Python, vs two FMUs."""
import math
import zipfile

import numpy as np
import pytest
from fmi_host import host_binary, run_c_host, run_fmpy
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.formats.container import write_container
from qauv.studies.scenario import paper_system

STOP, H = 60.0, 0.01  # s
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
OUTPUTS = tuple(f"plant.{s}" for s in STATES) + tuple(f"controller.F{i}" for i in range(1, 5))
#: The container updates its connections before its FMUs leave initialization mode, when the
#: controller's outputs are still 0, so its plant steps [0, h) with no thrust where the master's
#: plant gets F_c(0); the rest is the same Jacobi coupling. That one step's effect peaks in the
#: first 5 s (about 6e-4 m in y) and then decays; it stays below
BOUND = 1e-3  # m and rad


@pytest.fixture(scope="module")
def system(plant_fmu, controller_fmu):
    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=STOP)
    system.coupling = "jacobi"
    return system


@pytest.fixture(scope="module")
def container(system, tmp_path_factory):
    return write_container(make_plan(system), tmp_path_factory.mktemp("container") / "QAUVClosedLoop.fmu")


@pytest.fixture(scope="module")
def md(container):
    return read_model_description(str(container))


def test_validate_fmu_reports_nothing(container):
    assert validate_fmu(str(container)) == []


def test_interface_plant_states_controller_outputs_parameters_and_free_inputs(md, plant_fmu, controller_fmu):
    variables = {v.name: v for v in md.modelVariables}
    by_causality = lambda c: {n for n, v in variables.items() if v.causality == c}  # noqa: E731
    assert set(OUTPUTS) <= by_causality("output")
    nested = {i: read_model_description(str(f)).modelVariables for i, f in (("plant", plant_fmu),
                                                                            ("controller", controller_fmu))}
    assert by_causality("output") == {f"{i}.{v.name}" for i, vs in nested.items() for v in vs
                                      if v.causality == "output"}
    assert by_causality("parameter") == {f"{i}.{v.name}" for i, vs in nested.items() for v in vs
                                         if v.causality == "parameter"}
    assert by_causality("input") == ({f"controller.{n}" for n in ("x_d", "y_d", "z_d", "x_d_dot", "y_d_dot", "z_d_dot")}
                                     | {f"plant.current_{axis}" for axis in ("north", "east", "down")})
    assert (variables["plant.x_init"].start, variables["plant.psi_init"].start) == ("40.0", repr(math.pi / 2))
    assert variables["controller.controller_type"].start == "3" and variables["controller.use_signum"].start == "true"
    assert (variables["plant.x"].unit, variables["controller.F1"].unit) == ("m", "N")
    assert (md.defaultExperiment.startTime, md.defaultExperiment.stopTime, md.defaultExperiment.stepSize) == \
        ("0.0", repr(STOP), repr(H))


def test_archive_holds_the_fmus_and_only_the_linux_container_binary(container):
    with zipfile.ZipFile(container) as z:
        names = z.namelist()
    assert [n for n in names if n.startswith("binaries/")] == ["binaries/linux64/container_fmu.so"]
    assert {"resources/container.json", "resources/QAUVPlant/modelDescription.xml",
            "resources/QAUVController/binaries/linux64/QAUVController.so"} <= set(names)
    assert not [n for n in names if n.endswith(".zip")]


def test_agrees_with_the_two_fmu_run_in_jacobi_coupling(system, container, tmp_path):
    run_system(system, tmp_path / "result.csv")
    two = read_result(tmp_path / "result.csv")
    one = simulate_fmu(str(container), stop_time=STOP, step_size=H, output_interval=H, output=list(OUTPUTS))
    assert np.allclose(one["time"], two.time, rtol=0, atol=1e-9)
    difference = {s: np.max(np.abs(one[f"plant.{s}"] - two[f"plant.{s}"])) for s in STATES[:6]}
    largest = max(difference, key=difference.get)
    print(f"container vs two FMUs (Jacobi), {STOP:g} s: largest difference {difference[largest]:.2e} in {largest}")
    assert difference[largest] < BOUND, difference
    assert np.ptp(one["plant.y"]) > 30.0, "the vehicle should travel along the spiral"


def test_c_host_without_python_runs_the_container_like_fmpy(container, tmp_path, tmp_path_factory):
    unzipdir = tmp_path / "container"
    with zipfile.ZipFile(container) as z:
        z.extractall(unzipdir)
    args = (unzipdir, 0.0, H, 500, {}, {}, OUTPUTS)
    c_run, py_run = run_c_host(host_binary(tmp_path_factory), *args), run_fmpy(*args)
    assert c_run.returncode == 0, c_run.log[-2000:]
    assert np.array_equal(c_run.times, py_run.times)
    for name in OUTPUTS:
        assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), name
    assert c_run.outputs["plant.y"][-1] > 1.0 and c_run.outputs["controller.F1"][-1] != 0.0


def test_qauv_run_runs_the_container_alone_as_fmpy_does(container, tmp_path, capsys):
    """A single FMU is a system: instance QAUVClosedLoop, its free inputs at their start values."""
    from qauv.cli import main

    assert main(["run", str(container), "--stop-time", "5", "--out", str(tmp_path)]) == 0
    assert "figures skipped" in capsys.readouterr().err
    ours = read_result(tmp_path / "result.csv")
    theirs = simulate_fmu(str(container), stop_time=5.0, step_size=H, output_interval=H, output=list(OUTPUTS))
    assert len(ours.time) == len(theirs) == 501
    for name in OUTPUTS:
        assert np.abs(ours[f"QAUVClosedLoop.{name}"] - theirs[name]).max() <= 1e-12, name
