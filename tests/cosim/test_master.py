"""The master with the plant and controller FMUs: result file, exactness, initialization, coupling, plan."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas
import pytest
from fmpy import read_model_description

from qauv.controller import Tracker
from qauv.cosim.engine.master import CHUNK, Master, run_system
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, System
from qauv.cosim.formats.system_file import read_toml
from qauv.errors import ConfigurationError
from qauv.plant import STATE_NAMES, STATE_UNITS, PlantSimulator, Vehicle
from qauv.plant.thrusters import saturate
from qauv.studies.in_process import closed_loop
from qauv.studies.scenario import INITIAL_STATE, paper_system


@pytest.fixture(scope="module")
def fmus(plant_fmu, controller_fmu):
    """The folder holding both built FMUs."""
    assert plant_fmu.parent == controller_fmu.parent
    return plant_fmu.parent


def states(result, instance="plant"):
    return np.column_stack([result[f"{instance}.{n}"] for n in STATE_NAMES])


def commands(result):
    return np.column_stack([result[f"controller.F{i}"] for i in range(1, 5)])


def test_result_file_holds_every_output_with_units_and_the_exact_values(plant_fmu, tmp_path):
    """Plant alone, free pitch oscillation over more than one chunk of rows, against PlantSimulator."""
    h, n = 0.01, CHUNK + 234
    initial = {"theta_init": 0.1, "u_init": 0.5}
    system = System([Component("plant", plant_fmu, initial)], stop_time=n * h, step=h)
    run = run_system(system, tmp_path / "result.csv", provenance={"command": "a test"})
    assert run.rows == n + 1 and run.ended_by is None
    outputs = list(STATE_NAMES) + [f"F{i}_applied" for i in range(1, 5)]
    names = ["time"] + [f"plant.{v}" for v in outputs]
    frame = pandas.read_csv(tmp_path / "result.csv")
    assert list(frame.columns) == names
    assert all(frame[c].dtype == np.float64 for c in names), "a column pandas does not read as numbers"
    plain = np.loadtxt(tmp_path / "result.csv", skiprows=1, delimiter=",")
    assert np.array_equal(plain, frame.to_numpy())
    info = json.loads((tmp_path / "run.json").read_text())
    units = ["s"] + list(STATE_UNITS) + ["N"] * 4
    columns = [(c["name"], c["unit"], c["type"]) for c in info["columns"]]
    assert columns == [(n, u, "Real") for n, u in zip(names, units)]
    assert info["command"] == "a test" and info["ended"] == "stop time"
    assert info["instances"]["plant"]["parameters"] == initial
    assert info["instances"]["plant"]["guid"] == read_model_description(str(plant_fmu)).guid
    result = read_result(tmp_path / "result.csv")
    assert result.units == units
    assert np.array_equal(result.data, plain)
    assert np.array_equal(result.time, h * np.arange(n + 1)), "time column is not k * h"
    sim = PlantSimulator(Vehicle(), [initial.get(f"{s}_init", 0.0) for s in STATE_NAMES])
    expected = [sim.state]
    for k in range(n):
        sim.step((0.0,) * 4, h, k * h)
        expected.append(sim.state)
    assert np.array_equal(states(result), np.array(expected)), "recorded states differ from PlantSimulator"


def test_gauss_seidel_closed_loop_equals_the_in_process_loop(fmus, tmp_path):
    h, n = 0.01, 2000
    run_system(paper_system(fmu_dir=fmus, stop_time=n * h, step=h), tmp_path / "result.csv")
    result = read_result(tmp_path / "result.csv")
    X, F = closed_loop(INITIAL_STATE, n, h)
    assert np.array_equal(states(result), X), f"max state difference {np.abs(states(result) - X).max()}"
    # row 0: the command computed at initialization; row k + 1: the command held over step k
    assert np.array_equal(commands(result)[0], F[0])
    assert np.array_equal(commands(result)[1:], F[:-1]), "controller outputs differ from the in-process loop"


def test_initialization_gives_the_controller_the_plant_initial_state(fmus, tmp_path):
    """Off the path at t = 0: the controller's first outputs must come from the plant's initial state."""
    initial = {**INITIAL_STATE, "x_init": 45.0, "z_init": 2.0, "psi_init": 1.0}
    system = paper_system(fmu_dir=fmus, stop_time=0.1)
    system.components[0].parameters.update(initial)
    run_system(system, tmp_path / "result.csv")
    result = read_result(tmp_path / "result.csv")
    e = [result[f"controller.e_{a}"][0] for a in "xyz"]
    assert e == [5.0, 0.0, 2.0], f"initial position errors {e}, expected (45 - 40, 0, 2 - 0) m"
    state = [initial.get(f"{s}_init", 0.0) for s in STATE_NAMES]
    assert list(commands(result)[0]) == list(Tracker().sample(0.0, state).outputs[:4])


@pytest.mark.parametrize("coupling, lag", [("jacobi", 1), ("gauss-seidel", 0)])
def test_jacobi_applies_each_command_one_step_late(fmus, tmp_path, coupling, lag):
    system = paper_system(fmu_dir=fmus, stop_time=5.0)
    system.coupling = coupling
    run_system(system, tmp_path / "result.csv")
    result = read_result(tmp_path / "result.csv")
    v = Vehicle()
    commanded = np.array([saturate(f, v.F_min, v.F_max) for f in commands(result)])
    applied = np.column_stack([result[f"plant.F{i}_applied"] for i in range(1, 5)])[1:]
    expected = commanded[1 - lag:len(commanded) - lag]
    assert np.array_equal(applied, expected), f"{coupling}: thrust applied over step k is not command k + 1 - {lag}"


def test_recording_a_subset_keeps_the_loop_connected(fmus, tmp_path):
    full, part = paper_system(fmu_dir=fmus, stop_time=3.0), paper_system(fmu_dir=fmus, stop_time=3.0)
    part.record = ["plant.z", "controller.F3", "plant.psi"]
    run_system(full, tmp_path / "full.csv")
    run_system(part, tmp_path / "part.csv")
    a, b = read_result(tmp_path / "full.csv"), read_result(tmp_path / "part.csv")
    assert b.names == ["time"] + part.record
    assert b.units == ["s", "m", "N", "rad"]
    for name in part.record:
        assert np.array_equal(a[name], b[name]), name


def test_paper_system_connects_by_name(fmus):
    plan = make_plan(paper_system(fmu_dir=fmus))
    pairs = sorted((c.source, c.source_variable, c.target, c.target_variable) for c in plan.connections)
    expected = sorted([("controller", f"F{i}", "plant", f"F{i}") for i in range(1, 5)]
                      + [("plant", s, "controller", s) for s in STATE_NAMES])
    assert pairs == expected
    assert plan.order == ["controller", "plant"] and plan.coupling == "gauss-seidel"
    assert plan.n_steps == 60000


def test_outputs_of_one_name_in_two_instances_need_explicit_connections(fmus):
    system = paper_system(fmu_dir=fmus)
    system.components.append(Component("plant2", fmus / "QAUVPlant.fmu"))
    with pytest.raises(ConfigurationError, match=r"input controller.x matches outputs of plant, plant2"):
        make_plan(system)


def test_system_file(tmp_path, fmus):
    (tmp_path / "sub").mkdir()
    shutil.copy(fmus / "QAUVPlant.fmu", tmp_path / "sub" / "local.fmu")
    path = tmp_path / "sub" / "system.toml"
    path.write_text(f"""stop_time = 20
step = 0.005
coupling = "jacobi"
record = ["plant.x"]

[components.controller]
fmu = "{fmus / 'QAUVController.fmu'}"
parameters = {{ controller_type = 1, use_signum = false }}

[components.plant]
fmu = "local.fmu"

[[connections]]
from = "controller.F1"
to = "plant.F1"
""")
    plan = read_toml(path)
    assert [i.name for i in plan.instances] == ["controller", "plant"]
    assert [(v.name, value) for v, value in plan.instances[0].parameters] == \
        [("controller_type", 1), ("use_signum", False)]
    assert plan.instances[1].fmu == tmp_path / "sub" / "local.fmu", "relative FMU paths: from the file's folder"
    assert (plan.stop_time, plan.step, plan.n_steps, plan.coupling, plan.record) == \
        (20.0, 0.005, 4000, "jacobi", [("plant", "x")])
    assert [(c.source, c.source_variable, c.target, c.target_variable) for c in plan.connections] == \
        [("controller", "F1", "plant", "F1")]


def test_parameter_values_take_the_variable_type(fmus):
    system = paper_system({"controller_type": "2", "use_signum": "false", "delta": "-0.2"}, fmu_dir=fmus)
    controller = make_plan(system).instance("controller")
    values = {v.name: value for v, value in controller.parameters}
    assert values == {"controller_type": 2, "use_signum": False, "delta": -0.2}
    assert controller.parameter_value("sigma") == 0.1
    assert make_plan(system).instance("plant").parameter_value("psi_init") == math.pi / 2


def test_a_run_kept_in_memory_holds_the_rows_of_the_file_run(fmus, tmp_path, monkeypatch):
    system = paper_system(fmu_dir=fmus, stop_time=12.0)  # more than one chunk of CHUNK rows
    on_disk = run_system(system, tmp_path / "result.csv")
    written = read_result(tmp_path / "result.csv")
    (tmp_path / "empty").mkdir()
    monkeypatch.chdir(tmp_path / "empty")
    in_memory = Master(make_plan(system)).run(None)
    assert on_disk.result is None and not list(Path().iterdir()), "a run in memory writes no file"
    assert in_memory.rows == on_disk.rows == len(written.time) == 1201
    assert in_memory.result.names == written.names and in_memory.result.units == written.units
    assert np.array_equal(in_memory.result.data, written.data)  # the file's numbers round-trip exactly


def test_a_run_that_keeps_its_rows_writes_the_same_file_too(fmus, tmp_path):
    system = paper_system(fmu_dir=fmus, stop_time=12.0)
    kept = Master(make_plan(system)).run(tmp_path / "result.csv", keep=True)
    written = read_result(tmp_path / "result.csv")
    assert kept.result.names == written.names and kept.result.units == written.units
    assert np.array_equal(kept.result.data, written.data)


def test_a_timed_run_gives_the_same_rows_and_the_time_of_every_kind_of_call(fmus):
    system = paper_system(fmu_dir=fmus, stop_time=12.0)
    plain = Master(make_plan(system)).run(None)
    timed = Master(make_plan(system), timed=True).run(None)
    assert plain.timings is None
    assert np.array_equal(timed.result.data, plain.result.data)
    assert set(timed.timings) == {(i, kind) for i in ("controller", "plant") for kind in ("get", "set", "step")}
    assert all(seconds > 0 for seconds in timed.timings.values())
    assert sum(timed.timings.values()) < timed.wall_time


def test_progress_is_an_observer_of_the_rows_from_0_to_1_chunk_by_chunk(plant_fmu):
    """progress(fraction) after the initial row and after each chunk of CHUNK steps: the share of the steps done."""
    steps = 2 * CHUNK + 7
    plan = make_plan(System([Component("plant", plant_fmu)], stop_time=steps * 0.01, step=0.01))
    seen = []
    Master(plan).run(None, seen.append)
    assert seen == [0.0, CHUNK / steps, 2 * CHUNK / steps, 1.0]
