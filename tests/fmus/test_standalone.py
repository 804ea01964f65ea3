"""Standalone FMUs (docs/standalone.md): they carry their runtime, run where no Python is installed and in hosts
of other CPythons with the normal FMUs' results bit for bit, and never import a module of the host's environment."""
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmi_host import Slave, host_binary, python_free_environment, run_c_host, run_fmpy
from fmpy.validation import validate_fmu
from other_hosts import other_cpythons, without_python

import qauv.fmus.packaging.ctypes_host
from qauv.fmus.packaging import standalone
from qauv.fmus.packaging.build import libpython_path
from qauv.fmus.packaging.ctypes_host import model_description

H = 0.01  # s
CTYPES_HOST = Path(qauv.fmus.packaging.ctypes_host.__file__)
PLANT_INPUTS = {"F1": 3.0, "F2": -1.5, "F3": 2.0, "F4": 0.5, "current_north": 0.1, "current_down": -0.05}
PLANT_OUTPUTS = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "F1_applied")
#: The paper's start (docs/model.md §6): on the spiral at (40, 0, 0) m, heading along it.
START = {"x_init": 40.0, "psi_init": math.pi / 2}
NAMES = ("QAUVPlant", "QAUVController", "OceanCurrent")


def _io(unzipdir, causality):
    return {name: v[0] for name, v in model_description(unzipdir)[2].items() if v[2] == causality}


def controller_inputs(controller_dir):
    """Constant inputs of the controller: a vehicle near the start of the spiral, moving slowly."""
    return {name: 0.1 * (k + 1) for k, name in enumerate(sorted(_io(controller_dir, "input")))}


def closed_loop(plant_dir, controller_dir, steps):
    """ctypes_host's loop SPEC of plant and controller connected by name, all Real outputs of both recorded."""
    plant, controller = _io(plant_dir, "output"), _io(controller_dir, "output")
    plant_in, controller_in = _io(plant_dir, "input"), _io(controller_dir, "input")
    connections = [[1, vr, 0, plant_in[n]] for n, vr in controller.items() if n in plant_in]
    connections += [[0, vr, 1, controller_in[n]] for n, vr in plant.items() if n in controller_in]
    assert len(connections) >= 8, connections  # four forces one way, the vehicle's state the other
    variables = model_description(plant_dir)[2]
    return {"fmus": [str(plant_dir), str(controller_dir)], "start": 0.0, "step": H, "steps": steps,
            "parameters": [[0, variables[n][0], v] for n, v in START.items()], "connections": connections,
            "outputs": [[0, vr] for vr in plant.values()] + [[1, vr] for vr in controller.values()]}


def run_loop_host(host, spec, tmp_path, wrap=list, env=None):
    """The rows (a float array) of tests/c_host/loop_host running ctypes_host's loop `spec`, its command wrap()ped,
    in environment `env` (default: python_free_environment())."""
    lines = []
    for unzipdir in spec["fmus"]:
        guid, identifier, _ = model_description(unzipdir)
        resources = (Path(unzipdir) / "resources").as_uri()
        lines.append(f"fmu {unzipdir}/binaries/linux64/{identifier}.so {guid} {resources}")
    lines += [f"param {i} {vr} {value!r}" for i, vr, value in spec.get("parameters", [])]
    lines += [f"input {i} {vr} {value!r}" for i, vr, value in spec.get("inputs", [])]
    lines += ["connect " + " ".join(map(str, c)) for c in spec.get("connections", [])]
    lines += [f"output {i} {vr}" for i, vr in spec["outputs"]]
    lines.append(f"run {spec['start']!r} {spec['step']!r} {spec['steps']}")
    path = tmp_path / "loop.spec"
    path.write_text("\n".join(lines) + "\n")
    run = subprocess.run(wrap([host, path]), capture_output=True, text=True, timeout=300,
                         env=env or python_free_environment())
    assert run.returncode == 0, run.stderr[-3000:]
    return np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])


def run_ctypes_host(python, spec, tmp_path, env=None):
    """Stdout (the rows, %r floats) of ctypes_host's loop of `spec` run by CPython `python`."""
    path = tmp_path / f"spec{len(list(tmp_path.glob('spec*')))}.json"
    path.write_text(json.dumps(spec))
    run = subprocess.run([python, "-I", str(CTYPES_HOST), "loop", str(path)], capture_output=True, text=True,
                         timeout=300, env=env)
    assert run.returncode == 0, (python, run.stderr[-3000:])
    assert len(run.stdout.splitlines()) == spec["steps"] + 1
    return run.stdout


def test_a_standalone_fmu_carries_libpython_its_standard_library_and_the_python_licence(standalone_plant_dir):
    root = Path(standalone_plant_dir)
    libpython = root / "binaries" / "linux64" / libpython_path().name
    assert libpython.stat().st_size > 10**6
    assert "PYTHON SOFTWARE FOUNDATION LICENSE" in (root / standalone.LICENSE).read_text()
    with zipfile.ZipFile(root / standalone.HOME / standalone.STDLIB_ZIP) as zf:
        names = set(zf.namelist())
    assert {"dataclasses.pyc", "encodings/__init__.pyc", "encodings/utf_8.pyc"} <= names
    assert any(p.name.startswith("math.") for p in (root / standalone.HOME / "lib-dynload").iterdir())


@pytest.mark.slow
def test_each_standalone_fmu_is_at_most_10_MB_and_valid(standalone_plant_dir, standalone_controller_dir,
                                                        standalone_ocean_dir, standalone_sensors_dir,
                                                        standalone_navigation_dir, standalone_fmu_dir):
    for name in (*NAMES, "QAUVSensors", "QAUVNavigation"):
        fmu = standalone_fmu_dir / f"{name}.fmu"
        assert fmu.stat().st_size <= 10 * 2**20, (name, fmu.stat().st_size)
        assert validate_fmu(str(fmu)) == [], name


def test_the_zip_holds_every_standard_library_module_a_traced_run_of_the_fmu_imports(plant_dir,
                                                                                       standalone_plant_dir):
    root = Path(standalone_plant_dir) / standalone.HOME
    with zipfile.ZipFile(root / standalone.STDLIB_ZIP) as zf:
        packed = {n.removesuffix(".pyc").removesuffix("/__init__").replace("/", ".") for n in zf.namelist()}
    packed |= {p.name.split(".")[0] for p in (root / "lib-dynload").iterdir()}
    needed = {m.name for m in standalone.stdlib_modules(standalone.traced_modules(plant_dir))}
    assert {"math", "dataclasses", "functools", "json"} <= needed  # the model code's and the slave's imports
    assert needed - packed == set()


def test_a_module_missing_from_the_zip_fails_instantiate_with_its_name_not_the_hosts_copy(
        standalone_plant_dir, tmp_path, tmp_path_factory):
    copy = tmp_path / "plant"
    shutil.copytree(standalone_plant_dir, copy)
    zip_path = copy / standalone.HOME / standalone.STDLIB_ZIP
    with zipfile.ZipFile(Path(standalone_plant_dir) / standalone.HOME / standalone.STDLIB_ZIP) as src, \
            zipfile.ZipFile(zip_path, "w") as dst:
        for item in src.infolist():
            if item.filename != "dataclasses.pyc":
                dst.writestr(item, src.read(item))
    run = run_c_host(host_binary(tmp_path_factory), copy, 0.0, H, 2, PLANT_INPUTS, {}, PLANT_OUTPUTS)
    assert run.returncode == 4, run.log
    assert "No module named 'dataclasses'" in run.log, run.log


@pytest.mark.slow
def test_with_no_python_on_the_machine_the_standalone_plant_and_controller_give_the_normal_rows(
        plant_dir, controller_dir, standalone_plant_dir, standalone_controller_dir, tmp_path_factory):
    host = host_binary(tmp_path_factory)
    experiments = [(plant_dir, standalone_plant_dir, PLANT_INPUTS, START, PLANT_OUTPUTS),
                   (controller_dir, standalone_controller_dir, controller_inputs(controller_dir), {},
                    tuple(_io(controller_dir, "output")))]
    for normal, own, inputs, parameters, outputs in experiments:
        reference = run_c_host(host, normal, 0.0, H, 200, inputs, parameters, outputs)
        assert reference.returncode == 0, reference.log
        hidden = run_c_host(host, own, 0.0, H, 200, inputs, parameters, outputs, wrap=without_python)
        assert hidden.returncode == 0, hidden.log
        assert np.array_equal(hidden.times, reference.times)
        for name in outputs:
            assert np.array_equal(hidden.outputs[name], reference.outputs[name]), name
        assert np.ptp(reference.outputs[outputs[0]]) > 0  # the run moves: equal rows are not two zero runs
        blind = run_c_host(host, normal, 0.0, H, 2, inputs, parameters, outputs, wrap=without_python)
        assert blind.returncode == 4 and "cannot load the CPython library" in blind.log, blind.log


def test_with_no_python_on_the_machine_the_standalone_plant_runs_as_model_exchange_in_a_c_host(
        plant_dir, standalone_plant_dir, tmp_path_factory):
    """tests/c_host/me_host integrates the plant's Model Exchange interface with its own RK4 at H
    (docs/model-exchange.md §1): the standalone plant with Python hidden gives the normal plant's rows in that
    host bit for bit, and both the co-simulation plant's (RK4 at H inside fmi2DoStep) to 1e-9, but for the
    applied thrust at the start (the saturated command in Model Exchange, F1_applied_init in co-simulation)."""
    me_host, cs_host = host_binary(tmp_path_factory, program="me_host"), host_binary(tmp_path_factory)
    experiment = (0.0, H, 200, PLANT_INPUTS, START, PLANT_OUTPUTS)
    reference = run_c_host(me_host, plant_dir, *experiment, extra=["nx:12"])
    assert reference.returncode == 0, reference.log
    hidden = run_c_host(me_host, standalone_plant_dir, *experiment, wrap=without_python, extra=["nx:12"])
    assert hidden.returncode == 0, hidden.log
    co_simulation = run_c_host(cs_host, plant_dir, *experiment)
    assert co_simulation.returncode == 0, co_simulation.log
    assert np.array_equal(hidden.times, reference.times) and np.array_equal(reference.times, co_simulation.times)
    for name in PLANT_OUTPUTS:
        assert np.array_equal(hidden.outputs[name], reference.outputs[name]), name
        first = 1 if name.endswith("_applied") else 0
        ours, theirs = reference.outputs[name][first:], co_simulation.outputs[name][first:]
        assert np.max(np.abs(ours - theirs)) <= 1e-9 * max(1.0, np.max(np.abs(theirs))), name
    assert np.ptp(reference.outputs["x"]) > 0.01 and np.ptp(reference.outputs["psi"]) > 0  # it moves and turns


@pytest.mark.slow
def test_with_no_python_on_the_machine_the_standalone_closed_loop_gives_the_normal_fmus_rows(
        plant_dir, controller_dir, standalone_plant_dir, standalone_controller_dir, tmp_path, tmp_path_factory):
    host = host_binary(tmp_path_factory, program="loop_host")
    own = run_loop_host(host, closed_loop(standalone_plant_dir, standalone_controller_dir, 300), tmp_path,
                        without_python, env={"PATH": "/usr/bin:/bin"})
    normal = closed_loop(plant_dir, controller_dir, 300)
    in_c = run_loop_host(host, normal, tmp_path)
    in_python = np.array([[float(v) for v in line.split()]
                          for line in run_ctypes_host(sys.executable, normal, tmp_path).splitlines()])
    assert np.array_equal(in_c, in_python)  # the two hosts run the same loop
    assert np.array_equal(own, in_c)
    assert math.hypot(in_c[-1, 1] - 40.0, in_c[-1, 2]) > 0.01  # the vehicle moved along the spiral


def alone(unzipdir, steps, inputs=None):
    """ctypes_host's loop SPEC of one FMU with its Real inputs held (`inputs` {name: value}, else 0.1, 0.2, ...),
    all its Real outputs recorded."""
    held = inputs or {name: 0.1 * (k + 1) for k, name in enumerate(sorted(_io(unzipdir, "input")))}
    variables = model_description(unzipdir)[2]
    return {"fmus": [str(unzipdir)], "start": 0.0, "step": H, "steps": steps,
            "inputs": [[0, variables[n][0], v] for n, v in held.items() if variables[n][1] == "Real"],
            "outputs": [[0, vr] for name, vr in _io(unzipdir, "output").items() if variables[name][1] == "Real"]}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["QAUVSensors", "QAUVNavigation"])
def test_with_no_python_on_the_machine_the_standalone_sensing_fmus_give_the_normal_rows(
        name, sensors_dir, navigation_dir, standalone_sensors_dir, standalone_navigation_dir, tmp_path,
        tmp_path_factory):
    """Each alone in the C loop host, its inputs held (the sensors: a vehicle at the spiral's start, moving on;
    the filter: held measurements with no sample flagged new, so that it dead-reckons): the standalone build with
    every Python hidden gives the normal build's rows bit for bit, and they change from step to step."""
    normal, own = {"QAUVSensors": (sensors_dir, standalone_sensors_dir),
                   "QAUVNavigation": (navigation_dir, standalone_navigation_dir)}[name]
    inputs = {"x": 40.0, "psi": math.pi / 2, "u": 1.2, "r": 0.03} if name == "QAUVSensors" else None
    host = host_binary(tmp_path_factory, program="loop_host")
    rows = run_loop_host(host, alone(normal, 200, inputs), tmp_path)
    assert np.array_equal(run_loop_host(host, alone(own, 200, inputs), tmp_path, without_python,
                                        env={"PATH": "/usr/bin:/bin"}), rows)
    assert np.ptp(rows[:, 1:], axis=0).max() > 0, "the outputs move"


@pytest.mark.slow
def test_hosts_of_other_cpythons_run_the_standalone_closed_loop_with_this_cpythons_rows(
        plant_dir, controller_dir, standalone_plant_dir, standalone_controller_dir, tmp_path):
    others = {v: p for v, p in other_cpythons().items() if v.startswith("3.") and int(v.split(".")[1]) >= 8}
    if not others:
        pytest.skip("no CPython 3.8 or later other than this one found (set QAUV_OTHER_PYTHONS to some)")
    reference = run_ctypes_host(sys.executable, closed_loop(plant_dir, controller_dir, 300), tmp_path)
    own = closed_loop(standalone_plant_dir, standalone_controller_dir, 300)
    assert run_ctypes_host(sys.executable, own, tmp_path) == reference  # the same CPython: isolated too
    for version, python in sorted(others.items()):
        assert run_ctypes_host(python, own, tmp_path) == reference, version
    final = [float(v) for v in reference.splitlines()[-1].split()]
    assert math.hypot(final[1] - 40.0, final[2]) > 0.01  # the vehicle moved along the spiral


def test_fmpy_in_this_cpython_runs_two_standalone_fmus_in_one_process_as_the_normal_ones(
        plant_dir, controller_dir, standalone_plant_dir, standalone_controller_dir):
    args = (0.0, H, 50, PLANT_INPUTS, START, PLANT_OUTPUTS)
    reference, own = run_fmpy(plant_dir, *args), run_fmpy(standalone_plant_dir, *args)
    for name in PLANT_OUTPUTS:
        assert np.array_equal(own.outputs[name], reference.outputs[name]), name
    inputs = controller_inputs(controller_dir)
    forces = []
    for unzipdir in (controller_dir, standalone_controller_dir):
        plant, controller = Slave(standalone_plant_dir, "plant"), Slave(unzipdir, "controller")
        try:
            controller.set(inputs)
            controller.initialize()
            plant.initialize()
            controller.step(0.0, H)
            plant.set(dict(zip(("F1", "F2", "F3", "F4"), controller.get(["F1", "F2", "F3", "F4"]))))
            plant.step(0.0, H)
            forces.append(controller.get(["F1", "F2", "F3", "F4"]) + plant.get(["F1_applied"]))
        finally:
            plant.free()
            controller.free()
    assert forces[0] == forces[1] and any(forces[0])


def test_a_standalone_fmu_called_from_other_threads_logs_through_the_hosts_python(standalone_plant_dir, plant_dir):
    from concurrent.futures import ThreadPoolExecutor

    from fmpy.fmi1 import FMICallException

    def run(unzipdir, name):
        slave = Slave(unzipdir, name)
        try:
            with ThreadPoolExecutor(1) as other:
                other.submit(slave.initialize).result()
                for k in range(10):
                    slave.set(PLANT_INPUTS)
                    other.submit(slave.step, k * H, H).result()
                slave.set({"F2": math.nan})
                with pytest.raises(FMICallException):
                    other.submit(slave.step, 10 * H, H).result()  # its error is logged from that thread
            return slave.get(list(PLANT_OUTPUTS)), [m for status, m in slave.log if status == 3]
        finally:
            slave.free()

    (values, errors), (reference, reference_errors) = run(standalone_plant_dir, "own"), run(plant_dir, "normal")
    assert values == reference and any(values)
    assert len(errors) == 1 and "F2" in errors[0] and errors == [e.replace("normal", "own") for e in reference_errors]


def test_a_host_that_unloads_the_fmu_after_each_instance_gets_its_namespace_back(standalone_ocean_dir):
    for k in range(16):  # beyond the namespaces glibc can make (docs/standalone.md §3): fmpy dlcloses at each free
        slave = Slave(standalone_ocean_dir, f"reloaded{k}")
        try:
            slave.initialize()
            slave.step(0.0, H)
        finally:
            slave.free()


MARKER = """import posix
posix.close(posix.open({folder!r} + "/" + {name!r} + ".imported", posix.O_CREAT | posix.O_WRONLY))
"""


def _decoys(folder, package):
    """Modules named as ones the FMU imports (math, encodings, dataclasses, its model package) that leave a marker."""
    for name in ("math", "dataclasses", "pythonfmu"):
        (folder / f"{name}.py").write_text(MARKER.format(folder=str(folder), name=name))
    for name in ("encodings", package):
        (folder / name).mkdir()
        (folder / name / "__init__.py").write_text(MARKER.format(folder=str(folder), name=name))


def test_pythonpath_pythonhome_and_the_current_directory_never_reach_the_fmus_interpreter(
        plant_dir, standalone_plant_dir, tmp_path, tmp_path_factory, monkeypatch):
    decoys = tmp_path / "decoys"
    decoys.mkdir()
    package = next(p.name for p in (Path(standalone_plant_dir) / "resources").glob("qauv_*"))
    _decoys(decoys, package)
    host = host_binary(tmp_path_factory)
    args = (0.0, H, 20, PLANT_INPUTS, START, PLANT_OUTPUTS)
    reference = run_c_host(host, standalone_plant_dir, *args)
    monkeypatch.chdir(decoys)
    monkeypatch.setenv("PYTHONPATH", str(decoys))
    control = run_c_host(host, plant_dir, *args, keep=("PYTHONPATH",))
    assert list(decoys.glob("*.imported")), control.log  # the decoys work on a normal FMU
    for marker in decoys.glob("*.imported"):
        marker.unlink()
    monkeypatch.setenv("PYTHONHOME", str(decoys))
    for variable in ("PYTHONSTARTUP", "PYTHONUSERBASE", "PYTHONPLATLIBDIR"):
        monkeypatch.setenv(variable, str(decoys))
    run = run_c_host(host, standalone_plant_dir, *args, keep=("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP",
                                                              "PYTHONUSERBASE", "PYTHONPLATLIBDIR"))
    assert run.returncode == 0, run.log
    assert sorted(p.name for p in decoys.glob("*.imported")) == []
    for name in PLANT_OUTPUTS:
        assert np.array_equal(run.outputs[name], reference.outputs[name]), name


def _tool(variable, names):
    """The executable of a tool: $variable, else the first of `names` on PATH; None when neither is there."""
    path = os.environ.get(variable) or next(filter(None, map(shutil.which, names)), None)
    return path if path and os.access(path, os.X_OK) else None


@pytest.mark.slow
def test_the_fmi_compliance_checker_passes_the_standalone_fmus_with_no_python(
        standalone_plant_dir, standalone_controller_dir, standalone_ocean_dir, standalone_fmu_dir, tmp_path):
    checker = _tool("QAUV_FMUCHECK", ("fmuCheck.linux64", "fmuCheck"))
    if checker is None:
        pytest.skip("the FMI Compliance Checker is not installed (set QAUV_FMUCHECK or put fmuCheck.linux64 on PATH)")
    for name in NAMES:
        out = tmp_path / f"{name}.csv"
        run = subprocess.run(without_python([checker, "-h", "0.01", "-s", "1", "-o", out,
                                             standalone_fmu_dir / f"{name}.fmu"]),
                             capture_output=True, text=True, timeout=300, env={"PATH": "/usr/bin:/bin"})
        assert run.returncode == 0, (name, run.stderr[-3000:])
        assert "[FATAL]" not in run.stderr and "[ERROR]" not in run.stderr, (name, run.stderr[-3000:])
        assert len(out.read_text().splitlines()) > 100, name


@pytest.mark.slow
def test_fmusim_gives_the_normal_plants_rows_for_the_standalone_plant_with_no_python(
        plant_fmu, standalone_plant_dir, standalone_fmu_dir, tmp_path):
    fmusim = _tool("QAUV_FMUSIM", ("fmusim",))
    if fmusim is None:
        pytest.skip("fmusim is not installed (set QAUV_FMUSIM or put fmusim on PATH)")
    outputs = {}
    for label, fmu, wrap in (("normal", plant_fmu, list), ("standalone", standalone_fmu_dir / "QAUVPlant.fmu",
                                                           without_python)):
        out = tmp_path / f"{label}.csv"
        run = subprocess.run(wrap([fmusim, "--interface-type", "cs", "--output-interval", "0.01", "--stop-time", "1",
                                   "--output-file", out, fmu]),
                             capture_output=True, text=True, timeout=300, env={"PATH": "/usr/bin:/bin"})
        assert run.returncode == 0, (label, run.stderr[-3000:])
        outputs[label] = out.read_text()
    assert outputs["standalone"] == outputs["normal"] and len(outputs["normal"].splitlines()) > 100


@pytest.mark.slow
def test_qauv_build_standalone_writes_a_standalone_fmu_into_out(tmp_path, capsys):
    from qauv.cli import main

    assert main(["build", "--standalone", "--out", str(tmp_path), "OceanCurrent"]) == 0
    assert f"wrote {tmp_path / 'OceanCurrent.fmu'}" in capsys.readouterr().out
    with zipfile.ZipFile(tmp_path / "OceanCurrent.fmu") as zf:
        names = set(zf.namelist())
    assert {f"binaries/linux64/{libpython_path().name}", standalone.LICENSE,
            f"{standalone.HOME}/{standalone.STDLIB_ZIP}"} <= names
    assert validate_fmu(str(tmp_path / "OceanCurrent.fmu")) == []
