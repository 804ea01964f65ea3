"""Compiled model code (fmus/packaging/compile.py) against the pure-Python route: the same numbers, bit for bit.

Each route runs in its own process: a process imports a model package once, so
an FMU without its extension modules run after one with them (same package
name) would reuse the compiled modules already imported.
"""
import json
import math
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from qauv.fmus.packaging.compile import PURE_PYTHON_VARIABLE, SUFFIX, compile_installed
from qauv.fmus.slaves.compiled import COMPILED_MODULES
from qauv.plant import PlantSimulator, Vehicle

STEPS = 60000  # the 600-s mission at 0.01 s

MISSION = """
import json, re, sys
import numpy as np
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.results import read_result
from qauv.studies.scenario import paper_system
from qauv.fmus.slaves.compiled import compilation_note
fmu_dir, out = sys.argv[1:]
notes = {}

def note(fraction):  # called while the FMUs are loaded and their files are there
    for package in [name for name in sys.modules if re.fullmatch("qauv_[0-9a-f]{16}", name)]:  # the FMUs' own
        notes.setdefault(package, compilation_note(package))

run_system(paper_system(fmu_dir=fmu_dir), out + ".csv", progress=note)
np.save(out + ".npy", read_result(out + ".csv").data)
print(json.dumps(notes))
"""

IN_PROCESS = """
import json, sys
import numpy as np
from qauv.studies.in_process import closed_loop
from qauv.studies.scenario import INITIAL_STATE
from qauv.fmus.slaves.compiled import compilation_note
from qauv.plant.analysis import derivative
from qauv.plant.linear import linearize
from qauv.controller import ControllerGains
from qauv.controller.baseline import BaselineTracker
states, commands = closed_loop(INITIAL_STATE, int(sys.argv[2]), 0.01)
observer = closed_loop(INITIAL_STATE, int(sys.argv[2]), 0.01, ControllerGains(controller_type=4),
                       current=(0.08, -0.05, 0.01))  # Type 4 in a current: the observer's code
baseline = closed_loop(INITIAL_STATE, int(sys.argv[2]), 0.01, tracker=BaselineTracker())
from qauv.sensors import named_suite
from qauv.studies.sensing.loop import sensing_loop
sensed = sensing_loop(INITIAL_STATE, int(sys.argv[2]) // 10, 0.01, ControllerGains(controller_type=4),
                      sensors=named_suite("dvl-dropout"))  # the sensors, the filter and its replays of fixes
from qauv.navigation import FLAG_INPUTS, NavigationFilter
from qauv.navigation.filter import MEASUREMENT_INPUT_NAMES
m = [0.0] * len(MEASUREMENT_INPUT_NAMES)  # a DVL standard deviation whose square glibc's pow and x * x round apart
m[MEASUREMENT_INPUT_NAMES.index("dvl_std")], m[MEASUREMENT_INPUT_NAMES.index("dvl_u")] = 0.013557615897558249, 0.5
nav = NavigationFilter()
for k in range(3):
    nav.step_slots(0.01 * k, m, [name != "usbl_new" for name in FLAG_INPUTS], 0.01)
rng = np.random.default_rng(3)
f = [derivative(rng.normal(size=12), rng.normal(scale=30, size=4)) for _ in range(100)]
A = linearize(1.2, 5.0, 0.05)[0].A
np.savez(sys.argv[1], loop=np.hstack([states, commands]), observer=np.hstack(observer), baseline=np.hstack(baseline),
         f=np.array(f), A=A, sensing=np.hstack([sensed.truth, sensed.estimate, sensed.std, sensed.commands]),
         variance=np.array(nav.outputs()))
print(json.dumps(compilation_note("qauv")))
"""


def run_python(code, *args, pure=False):
    env = {k: v for k, v in os.environ.items() if k != PURE_PYTHON_VARIABLE}
    if pure:
        env[PURE_PYTHON_VARIABLE] = "1"
    done = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def without_extensions(fmu, dest, rename=None):
    """A copy of `fmu` at dest whose extension modules are dropped, or renamed by rename(name)."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.filename.endswith(SUFFIX):
                if rename is None:
                    continue
                dst.writestr(rename(item.filename), src.read(item))
            else:
                dst.writestr(item, src.read(item))
    return dest


def test_the_fmus_carry_every_compiled_module(plant_fmu, controller_fmu, baseline_fmu, ocean_fmu, sensors_fmu,
                                             navigation_fmu):
    for fmu, packages in ((plant_fmu, ("plant",)), (controller_fmu, ("plant", "controller")),
                          (baseline_fmu, ("plant", "controller")), (ocean_fmu, ("plant", "ocean")),
                          (sensors_fmu, ("plant", "ocean", "sensors")), (navigation_fmu, ("plant", "navigation"))):
        with zipfile.ZipFile(fmu) as z:
            compiled = {"/".join(n.split("/")[2:]).removesuffix(SUFFIX).replace("/", ".")
                        for n in z.namelist() if n.endswith(SUFFIX)}
        assert compiled == {m for m in COMPILED_MODULES if m.partition(".")[0] in packages}


@pytest.fixture(scope="module")
def compiled_mission(plant_fmu, controller_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("compiled") / "result"
    notes = run_python(MISSION, plant_fmu.parent, out)
    return np.load(f"{out}.npy"), notes


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["removed", "other CPython"])
def test_fmus_without_their_extensions_run_from_source_with_the_same_result(
        variant, compiled_mission, plant_fmu, controller_fmu, tmp_path):
    rename = None if variant == "removed" else (lambda name: name.replace(SUFFIX, ".cpython-399-x86_64-linux-gnu.so"))
    for fmu in (plant_fmu, controller_fmu):
        without_extensions(fmu, tmp_path / "fmus" / fmu.name, rename)
    notes = run_python(MISSION, tmp_path / "fmus", tmp_path / "result")
    data = np.load(tmp_path / "result.npy")
    compiled, compiled_notes = compiled_mission
    assert compiled.shape == (STEPS + 1, data.shape[1])
    assert set(compiled_notes.values()) == {None}  # both FMU packages ran compiled
    assert np.array_equal(data, compiled)  # bit for bit
    assert len(notes) == 2
    for note in notes.values():
        assert "runs from its Python source" in note and "plant/dynamics.py" in note
        assert ("cpython-399" in note) == (variant == "other CPython")


@pytest.mark.slow
def test_in_process_loop_and_linearization_run_compiled_with_the_pure_results(tmp_path):
    compile_installed()
    assert run_python(IN_PROCESS, tmp_path / "compiled.npz", STEPS) is None
    assert "controller/tracker.py" in run_python(IN_PROCESS, tmp_path / "pure.npz", STEPS, pure=True)
    compiled, pure = np.load(tmp_path / "compiled.npz"), np.load(tmp_path / "pure.npz")
    for key in ("loop", "observer", "baseline", "f", "A", "sensing", "variance"):
        assert np.array_equal(compiled[key], pure[key]), key


LOGGED = """
import contextlib, io, json, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
unzipdir = extract(sys.argv[1])
md = read_model_description(unzipdir)
log = io.StringIO()
with contextlib.redirect_stdout(log):  # fmpy's default logger prints each message
    for i in range(3):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName=f"i{i}")
        fmu.instantiate(loggingOn=False)
        fmu.freeInstance()
print(json.dumps(log.getvalue().splitlines()))
"""


@pytest.mark.parametrize("compiled", [True, False])
def test_an_fmu_running_from_source_says_so_once_in_its_log(compiled, plant_fmu, tmp_path):
    fmu = plant_fmu if compiled else without_extensions(plant_fmu, tmp_path / "QAUVPlant.fmu")
    notes = [line for line in run_python(LOGGED, fmu) if "runs from its Python source" in line]
    assert len(notes) == (0 if compiled else 1), notes  # once, whatever the number of instances
    assert all("warning" in line.lower() for line in notes), notes


ME_DERIVATIVES = """
import contextlib, ctypes, io, json, sys
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
unzipdir = extract(sys.argv[1])
md = read_model_description(unzipdir)
vr = {v.name: v.valueReference for v in md.modelVariables}
nx, pointer = md.numberOfContinuousStates, ctypes.POINTER(ctypes.c_double)
fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                instanceName="plant")
fmu.instantiate(loggingOn=True)
slaves = next(m for n, m in sys.modules.items() if n.endswith(".fmus.slaves.qauv_plant"))  # the FMU's own
asked, python_function = [], slaves.QAUVPlant.derivative_function
slaves.QAUVPlant.derivative_function = lambda self: asked.append(1) or python_function(self)
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
fmu.enterContinuousTimeMode()
answers = []
for states, inputs in json.loads(sys.argv[2]):
    fmu.setReal([vr[n] for n in inputs], list(inputs.values()))
    x, dx, log = np.array(states), np.zeros(nx), io.StringIO()
    fmu.setContinuousStates(x.ctypes.data_as(pointer), nx)
    with contextlib.redirect_stdout(log):  # fmpy's default logger prints each message
        try:
            fmu.getDerivatives(dx.ctypes.data_as(pointer), nx)
        except FMICallException:
            dx = None
    answers.append([None if dx is None else dx.tolist(), log.getvalue(), len(asked)])
fmu.freeInstance()
print(json.dumps(answers))
"""


@pytest.mark.parametrize("fmu_name", ["plant_fmu", "lag_plant_fmu"])
def test_model_exchange_derivatives_run_compiled_in_c_and_from_source_alike(fmu_name, request, tmp_path):
    """fmi2GetDerivatives of the compiled plant calls its C right-hand side (the Python derivative_function is
    never asked while the states and inputs are good), from source the Python one; both give PlantSimulator.rate
    bit for bit, in still water and in a current, and refuse a bad state or input with the same message."""
    fmu = request.getfixturevalue(fmu_name)
    T = 0.1 if fmu_name == "lag_plant_fmu" else 0.0
    state = [1.0, -2.0, 3.0, 0.1, -0.2, 0.3, 0.5, -0.1, 0.2, 0.05, -0.03, 0.02] + ([30.0, -4.0, 2.5, 9.0] if T else [])
    still = {"F1": 200.0, "F2": -15.0, "F3": 10.0, "F4": 5.0}  # F1 above F_max: saturated
    current = {**still, "current_north": 0.1, "current_east": -0.05, "current_down": 0.02}
    calm = {"current_north": 0.0, "current_east": 0.0, "current_down": 0.0}
    pitched = [*state[:4], math.radians(89.5), *state[5:]]
    cases = [(state, still), (state, current), ([x * 0.5 for x in state], {**still, **calm}),
             (pitched, still), ([*state[:6], math.nan, *state[7:]], still), (state, {**still, "F2": math.nan})]
    answers = {variant: run_python(ME_DERIVATIVES, path, json.dumps(cases))
               for variant, path in (("compiled", fmu), ("source", without_extensions(fmu, tmp_path / fmu.name)))}

    simulator = PlantSimulator(Vehicle(), T_thruster=T)
    for (states, inputs), answer in zip(cases[:3], answers["compiled"][:3], strict=True):
        u = {**calm, **inputs}
        expected = simulator.rate(0.0, tuple(states), tuple(u[f"F{i}"] for i in range(1, 5)),
                                  (u["current_north"], u["current_east"], u["current_down"]))
        assert tuple(answer[0]) == expected
    assert [asked for _, _, asked in answers["compiled"][:3]] == [0, 0, 0]  # the C entry answered
    assert answers["source"][0][2] > 0  # the Python function answered
    for variant, refused in answers.items():
        (pitch, pitch_log, _), (nan_state, nan_state_log, _), (nan_input, nan_input_log, _) = refused[3:]
        assert pitch is nan_state is nan_input is None, variant
        assert "pitch theta = 89.500 deg" in pitch_log and "non-finite u = nan" in nan_state_log, variant
        assert "input F2 = nan" in nan_input_log, variant
    assert [a[:2] for a in answers["compiled"]] == [a[:2] for a in answers["source"]]
