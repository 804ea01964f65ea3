"""The FMUs' own FMI binding (fmus/native): isolation of the code each FMU carries, and the failure
modes of pythonfmu 0.7.0's wrapper that it removes by construction.

Each test here fails on that wrapper: it turned a Python exception into fmi2Fatal after releasing
the slave twice, leaked a reference to every state given to fmi2SetFMUstate, put the resources
folder on sys.path once per instance, and imported the model code by a name shared by every FMU.
"""
import gc
import os
import shutil
import sys
import sysconfig
import tracemalloc
import zipfile
from functools import lru_cache
from pathlib import Path

import pytest
from fmi_host import _LOGS, Slave, error_messages, host_binary, run_c_host
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from other_hosts import free_threaded_cpythons, other_cpythons

import qauv.controller
import qauv.plant
from qauv.fmus.packaging import build
from qauv.navigation import FLAG_INPUTS, MEASUREMENT_INPUTS
from qauv.plant import PlantSimulator, Vehicle, VehicleParameters
from qauv.sensors import FLAG_NAMES, MEASUREMENT_NAMES, SensorParameters, SensorSuite

H = 0.01  # s
THRUST = {"F1": 12.0, "F2": -7.5, "F3": 30.0, "F4": 25.0}
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")


CURRENT = {"current_north": 0.1, "current_east": -0.05, "current_down": 0.02}  # m/s


def run_plant(unzipdir, name, n=50, current=None):
    """The plant's states after n steps of THRUST (in `current`, else still water) from rest, through fmpy in
    this process."""
    slave = Slave(unzipdir, name)
    try:
        slave.initialize()
        for k in range(n):
            slave.set({**THRUST, **(current or {})})
            slave.step(k * H, H)
        return slave.get(STATES)
    finally:
        slave.free()


def simulated(params, n=50, current=None):
    sim = PlantSimulator(Vehicle(params))
    for k in range(n):
        sim.step(tuple(THRUST.values()), H, k * H, tuple(current.values()) if current else None)
    return list(sim.state)


@pytest.fixture(scope="module")
def heavy_plant(tmp_path_factory):
    """A plant FMU built from a copy of the sources whose default mass m is 80 kg instead of 40 kg."""
    root = tmp_path_factory.mktemp("sources")
    shutil.copytree(Path(qauv.plant.__file__).parent, root / "plant")
    shutil.copytree(Path(qauv.controller.__file__).parent, root / "controller")
    shutil.copytree(Path(build.__file__).parent.parent / "slaves", root / "fmus" / "slaves")
    parameters = root / "plant" / "parameters.py"
    source = parameters.read_text()
    assert "    m: float = 40.0" in source
    parameters.write_text(source.replace("    m: float = 40.0", "    m: float = 80.0"))
    fmu = build.build_fmu("QAUVPlant", tmp_path_factory.mktemp("heavy"), source_root=root)
    return extract(fmu, unzipdir=tmp_path_factory.mktemp("heavy_dir"))


def test_each_fmu_runs_the_code_it_carries(plant_dir, heavy_plant):
    start = {v.name: v.start for v in read_model_description(heavy_plant).modelVariables}
    assert float(start["m"]) == 80.0
    # interleaved in one process, beside the installed qauv.plant: each gives its own result
    heavy, nominal, heavy_again = (run_plant(heavy_plant, "heavy"), run_plant(plant_dir, "nominal"),
                                   run_plant(heavy_plant, "heavy_again"))
    assert nominal == simulated(VehicleParameters())
    assert heavy == heavy_again == simulated(VehicleParameters(m=80.0))
    assert heavy != nominal


def test_model_code_lives_under_a_package_named_by_its_sources(plant_fmu, heavy_plant):
    with zipfile.ZipFile(plant_fmu) as z:
        packages = {n.split("/")[1] for n in z.namelist() if n.startswith("resources/qauv_")}
        binaries = sorted(n for n in z.namelist() if n.startswith("binaries/"))
    assert len(packages) == 1 and not (Path(heavy_plant) / "resources" / packages.pop()).exists()
    assert binaries == ["binaries/linux64/QAUVPlant.binding.so", "binaries/linux64/QAUVPlant.so"]


def test_instances_leave_sys_path_alone(plant_dir, controller_dir):
    path = list(sys.path)
    slaves = [Slave(d, f"path{i}{d.name}") for i in range(3) for d in (plant_dir, controller_dir)]
    for slave in slaves:
        slave.free()
    assert sys.path == path


def test_a_refused_call_is_an_error_and_the_instance_goes_on(plant_dir):
    slave, reference = Slave(plant_dir, "raising"), Slave(plant_dir, "reference")
    try:
        for s in (slave, reference):
            s.initialize()
        with pytest.raises(FMICallException) as refused:
            slave.fmu.getString([10**6])  # no variable has that value reference
        assert refused.value.status == 3, "a refused call must be fmi2Error, not fmi2Fatal"
        assert any("fmi2GetString: value reference 1000000: no variable has it" in m
                   for m in error_messages(slave)), slave.log
        for s in (slave, reference):
            s.set(THRUST)
            s.step(0.0, H)
        assert slave.get(STATES) == reference.get(STATES)
    finally:
        slave.free()
        reference.free()


def test_inputs_a_model_keeps_are_not_overwritten_by_the_next_step(plant_dir, monkeypatch):
    """fmi2DoStep refills an input tuple in place only while nobody else holds it: a model that keeps the
    tuples it is given finds in each the thrusts set for its own step, and steps as one that does not (both
    through the slave's Python step, the compiled one left out)."""
    thrusts = [{n: f * (1 + k / 10) for n, f in THRUST.items()} for k in range(20)]
    kept, keeper = [], None
    cls = plant_class(plant_dir)
    monkeypatch.setattr(cls, "step_entry", lambda self: None)
    reference = Slave(plant_dir, "reference")
    try:
        step = cls.step

        def keeping_step(self, t, h, F, current):
            kept.append(F)
            return step(self, t, h, F, current)

        monkeypatch.setattr(cls, "step", keeping_step)
        keeper = Slave(plant_dir, "keeper")
        for s in (reference, keeper):
            s.initialize()
        for k, thrust in enumerate(thrusts):
            for s in (reference, keeper):
                s.set(thrust)
                s.step(k * H, H)
            assert keeper.get(STATES) == reference.get(STATES)
    finally:
        reference.free()
        if keeper is not None:
            keeper.free()
    assert kept == [tuple(thrust.values()) for thrust in thrusts]


def counted_steps(cls, monkeypatch):
    """The calls of cls.step, the slave's Python step, as they come (a list growing by one a call)."""
    calls, step = [], cls.step

    def counting(self, *args):
        calls.append(args[:2])
        return step(self, *args)

    monkeypatch.setattr(cls, "step", counting)
    return calls


@pytest.mark.parametrize("current", [None, CURRENT], ids=["still water", "current"])
def test_the_compiled_plant_steps_in_c_with_the_bits_of_its_python_step(plant_dir, monkeypatch, current):
    """fmi2DoStep of a compiled plant runs its compiled step on the Real slots (step_entry) without calling the
    slave's Python step, and gives what that gives, bit for bit, and what PlantSimulator gives."""
    cls = plant_class(plant_dir)
    calls = counted_steps(cls, monkeypatch)
    in_c = run_plant(plant_dir, "in_c", current=current)
    assert calls == []
    monkeypatch.setattr(cls, "step_entry", lambda self: None)
    in_python = run_plant(plant_dir, "in_python", current=current)
    assert len(calls) == 50
    assert in_c == in_python == simulated(VehicleParameters(), current=current)


def test_a_slave_without_step_entry_steps_through_its_python_step(plant_dir, monkeypatch):
    """A slave of another kind, which has no step_entry at all: fmi2DoStep takes its Python step, the same bits."""
    cls = plant_class(plant_dir)
    calls = counted_steps(cls, monkeypatch)
    for owner in cls.__mro__:
        if "step_entry" in vars(owner):
            monkeypatch.delattr(owner, "step_entry")
    assert run_plant(plant_dir, "without_entry") == simulated(VehicleParameters())
    assert len(calls) == 50


def every_output(slave):
    """The Real, Integer and Boolean outputs of `slave`, read through fmi2GetReal, fmi2GetInteger and
    fmi2GetBoolean, in that order."""
    outputs = [v for v, var in slave.variables.items() if var.causality == "output"]
    kinds = {kind: slave._vrs([v for v in outputs if slave.variables[v].type == kind])
             for kind in ("Real", "Integer", "Boolean")}
    return [*slave.fmu.getReal(kinds["Real"]), *slave.fmu.getInteger(kinds["Integer"]),
            *slave.fmu.getBoolean(kinds["Boolean"])]


def outputs_with_a_state(unzipdir, name, parameters, inputs=None, n=50):
    """Every output of the FMU over n steps (inputs(k) set before step k, where given), and an FMU state taken at
    step n // 2 and set again at the end (its outputs read back)."""
    slave = Slave(unzipdir, name, parameters)
    rows = []
    try:
        slave.initialize()
        for k in range(n):
            if inputs is not None:
                slave.set(inputs(k))
            slave.step(k * H, H)
            rows.append(every_output(slave))
            if k == n // 2:
                state = slave.fmu.getFMUstate()
        slave.fmu.setFMUstate(state)
        rows.append(every_output(slave))
        slave.fmu.freeFMUstate(state)
        return rows
    finally:
        slave.free()


def along_a_line(k):
    """The controller's measurement at step k: the vehicle moving along a line."""
    return {"x": 0.02 * k, "y": 0.5 - 0.01 * k, "z": 0.1, "psi": 0.3, "u": 0.4, "r": 0.05}


def turning(k):
    """The plant's true state at step k: the vehicle turning as it moves on, for the sensors."""
    t = k * H
    return {"x": 0.3 * t, "y": 0.01 * t * t, "z": 1.0 + 0.05 * t, "psi": 0.03 * t, "u": 0.3, "v": 0.02 * t,
            "w": 0.05, "r": 0.03}


@lru_cache(maxsize=1)
def sensed():
    """The sensors' outputs after each of 51 steps along `turning` (acoustic fixes at 10 Hz, 0.05 s late, DVL
    dropouts): the navigation filter's inputs, {name: value} per step."""
    suite = SensorSuite(SensorParameters(usbl_period=0.1, usbl_latency=0.05, dvl_dropout=0.3), 3, H)
    names = {n for n, _ in MEASUREMENT_INPUTS} | set(FLAG_INPUTS)
    rows = []
    for k in range(51):
        state = turning(k + 1)
        values, flags = suite.sample((k + 1) * H, tuple(state.get(n, 0.0) for n in STATES))
        both = {**dict(zip(MEASUREMENT_NAMES, values)), **dict(zip(FLAG_NAMES, flags))}
        rows.append({n: v for n, v in both.items() if n in names})
    return rows


#: A Gauss-Markov current whose speed and direction vary, the speed clipped at V_c_max.
VARYING_CURRENT = {"V_c_mean": 0.3, "V_c_std": 0.2, "V_c_tau": 0.5, "V_c_max": 0.35, "beta_c_std": 0.4,
                   "beta_c_tau": 2.0, "alpha_c": 0.1, "seed": 7}


@pytest.mark.parametrize(("fmu", "module", "name", "parameters", "inputs"), [
    ("controller_dir", "qauv_controller", "QAUVController", {"controller_type": 3}, along_a_line),
    ("controller_dir", "qauv_controller", "QAUVController", {"controller_type": 4}, along_a_line),
    ("ocean_dir", "ocean_current", "OceanCurrent", VARYING_CURRENT, None),
    ("sensors_dir", "qauv_sensors", "QAUVSensors", {"seed": 3, "dvl_dropout": 0.3}, turning),
    ("navigation_dir", "qauv_navigation", "QAUVNavigation", {}, lambda k: sensed()[k])],
    ids=["controller type 3", "controller type 4", "Gauss-Markov current", "sensors", "navigation"])
def test_a_compiled_step_in_c_gives_the_bits_of_the_python_step(request, monkeypatch, fmu, module, name,
                                                                 parameters, inputs):
    """fmi2DoStep of the compiled controller (its sample and advance), OceanCurrent, the sensors (their
    measurements in the Real slots, their flags in the Boolean ones) and the navigation filter (the flags in,
    the gates' counts out through the Integer and Boolean slots) runs their compiled step on the binding's
    slots (step_entry) without calling the slave's Python step, and gives its outputs bit for bit, an FMU
    state's among them."""
    unzipdir = request.getfixturevalue(fmu)
    cls = slave_class(unzipdir, module, name)
    calls = counted_steps(cls, monkeypatch)
    in_c = outputs_with_a_state(unzipdir, "in_c", parameters, inputs)
    assert calls == []
    monkeypatch.setattr(cls, "step_entry", lambda self: None)
    in_python = outputs_with_a_state(unzipdir, "in_python", parameters, inputs)
    assert len(calls) == 50
    assert in_c == in_python
    assert in_c[-1] == in_c[25]  # the state of step 25, outputs and all
    assert len({tuple(row) for row in in_c[:-1]}) == 50  # the outputs move from step to step


def test_a_step_the_compiled_plant_refuses_is_logged_and_changes_nothing(plant_dir, monkeypatch):
    """A thruster lag too short for RK4 at this step: the compiled step raises the StepError the Python step
    raises, logged as the refusal; fmi2Error, the states as they were, and the instance steps on once given a
    step it takes."""
    calls = counted_steps(plant_class(plant_dir), monkeypatch)
    slave = Slave(plant_dir, "lagged", parameters={"T_thruster": 0.002})  # RK4 needs >= 0.0036 s at 0.01 s
    try:
        slave.initialize()
        slave.set(THRUST)
        before = slave.get(STATES)
        with pytest.raises(FMICallException) as refused:
            slave.step(0.0, H)
        assert refused.value.status == 3
        assert any("T_thruster = 0.002 s is too short for RK4 steps of 0.01 s" in m
                   for m in error_messages(slave)), slave.log
        assert slave.get(STATES) == before
        slave.step(0.0, H / 4)  # steps of 0.0025 s are stable on the lag
        assert slave.get(STATES) != before
        assert calls == []  # neither step went through the Python step
    finally:
        slave.free()


def test_fmu_states_set_and_freed_are_released(plant_dir):
    slave = Slave(plant_dir, "states")
    try:
        slave.initialize()
        size = len(slave.fmu.serializeFMUstate(slave.fmu.getFMUstate()))

        def cycle(n):
            for _ in range(n):
                state = slave.fmu.getFMUstate()
                slave.fmu.setFMUstate(state)
                slave.fmu.freeFMUstate(state)

        cycle(50)  # warm-up: caches, interned strings
        tracemalloc.start()
        gc.collect()  # the model's objects form reference cycles: count what outlives a collection
        before = tracemalloc.get_traced_memory()[0]
        cycle(2000)
        gc.collect()
        grown = tracemalloc.get_traced_memory()[0] - before
        tracemalloc.stop()
        # one leaked state per cycle would keep about 2000 * size bytes (its JSON is smaller than the dict)
        assert grown < 2000 * size / 20, f"{grown} bytes kept after 2000 state cycles of {size} serialized bytes"
    finally:
        slave.free()


def plant_built_with(tmp_path, monkeypatch, path, soname):
    """An extracted plant FMU whose loader looks for libpython at `path`, then by `soname`."""
    monkeypatch.setattr(build, "libpython_path", lambda: path)
    monkeypatch.setattr(build, "libpython_soname", lambda: soname)
    fmu = build.build_fmu("QAUVPlant", tmp_path / "fmu")
    return extract(fmu, unzipdir=tmp_path / "unzipped")


def test_libpython_is_found_by_its_soname_when_the_recorded_path_is_gone(tmp_path, tmp_path_factory, monkeypatch):
    """The same CPython installed elsewhere: the dynamic loader finds its library by soname (here with
    LD_LIBRARY_PATH pointing at this CPython's library folder)."""
    moved = tmp_path / "elsewhere" / sysconfig.get_config_var("INSTSONAME")
    unzipdir = plant_built_with(tmp_path, monkeypatch, moved, sysconfig.get_config_var("INSTSONAME"))
    monkeypatch.setenv("LD_LIBRARY_PATH", sysconfig.get_config_var("LIBDIR"))
    found = run_c_host(host_binary(tmp_path_factory), unzipdir, 0.0, H, 5, inputs=THRUST, outputs=("x",),
                       keep=("LD_LIBRARY_PATH",))
    assert found.returncode == 0, found.log
    assert found.outputs["x"][-1] == simulated(VehicleParameters(), 5)[0]


def test_a_host_without_python_starts_the_cpython_that_built_the_fmu_whatever_python3_is_on_path(
        plant_dir, tmp_path, tmp_path_factory, monkeypatch):
    """A `python3` first on the host's PATH whose prefix has an empty standard library (as another CPython's
    would be the wrong one) must not become the FMU's interpreter (docs/binding.md §2): before, CPython took
    its prefix from it and the FMU failed to import `math` or aborted the host."""
    decoy = tmp_path / "decoy"
    (decoy / "bin").mkdir(parents=True)
    (decoy / "bin" / "python3").write_text("#!/bin/sh\nexit 1\n")
    (decoy / "bin" / "python3").chmod(0o755)
    stdlib = decoy / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    (stdlib / "lib-dynload").mkdir(parents=True)
    (stdlib / "os.py").write_text("")  # the landmark by which CPython takes a folder for its prefix
    monkeypatch.setenv("PATH", f"{decoy / 'bin'}:{os.environ['PATH']}")
    run = run_c_host(host_binary(tmp_path_factory), plant_dir, 0.0, H, 5, inputs=THRUST, outputs=("x",))
    assert run.returncode == 0, run.log
    assert run.outputs["x"][-1] == simulated(VehicleParameters(), 5)[0]


def test_no_libpython_is_a_clear_instantiate_error_naming_both_places(tmp_path, tmp_path_factory, monkeypatch):
    moved = tmp_path / "elsewhere" / sysconfig.get_config_var("INSTSONAME")
    unzipdir = plant_built_with(tmp_path, monkeypatch, moved, "libpython-none.so.1.0")
    lost = run_c_host(host_binary(tmp_path_factory), unzipdir, 0.0, H, 5, inputs=THRUST, outputs=("x",))
    assert lost.returncode != 0
    assert "fmi2Instantiate" in lost.log or "instantiate" in lost.log.lower(), lost.log
    assert str(moved) in lost.log and "libpython-none.so.1.0" in lost.log, lost.log


def _spare(*args):
    """A module function handed to the binding by a malformed slave."""


def slave_class(unzipdir, module, name):
    """The slave class `name` of fmus/slaves/<module>.py in the code of the FMU extracted into `unzipdir`, imported
    (into sys.modules) by a first instance."""
    Slave(unzipdir, "importer").free()
    package = next(p.name for p in (Path(unzipdir) / "resources").iterdir() if p.name.startswith("qauv_"))
    return getattr(sys.modules[f"{package}.fmus.slaves.{module}"], name)


def plant_class(plant_dir):
    """The slave class of the plant FMU's code, imported by a first instance."""
    return slave_class(plant_dir, "qauv_plant", "QAUVPlant")


def test_a_malformed_binding_step_fails_instantiation_and_keeps_reference_counts(plant_dir, monkeypatch):
    """binding_step's objects are taken (their references counted) only once all of it is read: a spec
    whose input groups are no sequence fails fmi2Instantiate and leaves every count as it was."""
    cls = plant_class(plant_dir)
    monkeypatch.setattr(cls, "binding_step", lambda self: (_spare, _spare, _spare, 4, 0, 5))
    count = sys.getrefcount(_spare)
    for i in range(5):
        with pytest.raises(Exception, match="Failed to instantiate"):
            Slave(plant_dir, f"malformed{i}")
        gc.collect()
    assert sys.getrefcount(_spare) == count
    assert any("binding_step" in m for _, m in _LOGS.pop("malformed0")), "the reason must be logged"


#: Every FMI call of a component, as an fmpy call (valid arguments): after a failed fmi2Reset each is refused.
AFTER_RESET = {
    "fmi2SetDebugLogging": lambda f: f.setDebugLogging(True, []),
    "fmi2SetupExperiment": lambda f: f.setupExperiment(startTime=0.0),
    "fmi2EnterInitializationMode": lambda f: f.enterInitializationMode(),
    "fmi2ExitInitializationMode": lambda f: f.exitInitializationMode(),
    "fmi2DoStep": lambda f: f.doStep(0.0, H),
    "fmi2Terminate": lambda f: f.terminate(),
    "fmi2GetReal": lambda f: f.getReal([0]),
    "fmi2SetReal": lambda f: f.setReal([0], [1.0]),
    "fmi2GetInteger": lambda f: f.getInteger([]),
    "fmi2SetBoolean": lambda f: f.setBoolean([], []),
    "fmi2GetFMUstate": lambda f: f.getFMUstate(),
    "fmi2GetBooleanStatus": lambda f: f.getBooleanStatus(2),
    "fmi2Reset": lambda f: f.reset(),
}


def test_after_a_failed_reset_every_call_is_refused_and_the_instance_still_frees(plant_dir, monkeypatch):
    cls = plant_class(plant_dir)
    slave = Slave(plant_dir, "reset_fails")
    slave.initialize()
    monkeypatch.setattr(cls, "binding_table", lambda self: 1 / 0)  # a new slave cannot be made
    with pytest.raises(FMICallException) as refused:
        slave.fmu.reset()
    assert refused.value.status == 3 and any("ZeroDivisionError" in m for m in error_messages(slave)), slave.log
    for call, make in AFTER_RESET.items():
        del slave.log[:]
        with pytest.raises(FMICallException) as refused:
            make(slave.fmu)
        assert refused.value.status == 3, call
        assert any(call in m and "fmi2Reset failed" in m for m in error_messages(slave)) or call == "fmi2Reset", (
            call, slave.log)
    slave.free()


#: Run by another CPython: load the plant FMU's binary, instantiate it, print what came back (JSON).
OTHER_HOST = """
import ctypes, json, sys
so, resources = sys.argv[1], sys.argv[2]
messages = []
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                          ctypes.c_char_p)
def log(env, name, status, category, fmt, text):
    messages.append([status, (text or fmt).decode()])
class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                ("stepFinished", ctypes.c_void_p), ("environment", ctypes.c_void_p)]
callbacks = Callbacks(LOGGER(log), None, None, None, None)
fmu = ctypes.CDLL(so)
fmu.fmi2Instantiate.restype = ctypes.c_void_p
component = fmu.fmi2Instantiate(b"other", 1, b"", resources.encode(), ctypes.byref(callbacks), 0, 0)
print(json.dumps({"null": component is None, "messages": messages}))
"""


def test_a_host_running_another_cpython_gets_null_and_one_line_naming_both_versions(plant_dir, tmp_path):
    import json
    import subprocess

    others = other_cpythons()
    if not others:
        pytest.skip("no CPython other than this one found (set QAUV_OTHER_PYTHONS to some)")
    built = f"{sys.version_info.major}.{sys.version_info.minor}"
    host = tmp_path / "other_host.py"
    host.write_text(OTHER_HOST)
    so = Path(plant_dir) / "binaries" / "linux64" / "QAUVPlant.so"
    for version, executable in others.items():
        run = subprocess.run([executable, str(host), str(so), (Path(plant_dir) / "resources").as_uri()],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, (version, run.stderr[-2000:])
        outcome = json.loads(run.stdout)
        assert outcome["null"], (version, outcome)
        assert len(outcome["messages"]) == 1, (version, outcome)
        status, message = outcome["messages"][0]
        assert status == 4 and f"built for CPython {built}" in message and f"runs CPython {version}." in message, (
            version, message)


def test_a_free_threaded_host_of_the_fmu_s_own_version_gets_null_and_one_line_naming_both(
        tmp_path, monkeypatch):
    """The loader's check of a free-threaded host (docs/binding.md §2): the FMU is recorded as built for the
    host's major.minor, so that only the free-threading is left to refuse, before the binding is loaded."""
    import json
    import subprocess

    hosts = free_threaded_cpythons()
    if not hosts:
        pytest.skip("no free-threaded CPython found (set QAUV_FREE_THREADED_PYTHON to one, e.g. a 3.13t)")
    host = tmp_path / "free_threaded_host.py"
    host.write_text(OTHER_HOST)
    for version, executable in hosts.items():
        monkeypatch.setattr(build, "python_version", lambda version=version: version)
        unzipdir = extract(build.build_fmu("QAUVPlant", tmp_path / version / "fmu"), unzipdir=tmp_path / version / "x")
        so = Path(unzipdir) / "binaries" / "linux64" / "QAUVPlant.so"
        run = subprocess.run([executable, str(host), str(so), (Path(unzipdir) / "resources").as_uri()],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, (version, run.stderr[-2000:])
        outcome = json.loads(run.stdout)
        assert outcome["null"] and len(outcome["messages"]) == 1, (version, outcome)
        status, message = outcome["messages"][0]
        assert status == 4 and f"built for CPython {version} (with the GIL)" in message, (version, message)
        assert f"the host runs CPython {version}." in message and "free-threading build:" in message, message
