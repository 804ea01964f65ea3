"""Compiled model code (fmus/packaging/compile.py) against the pure-Python route: the same numbers, bit for bit.

Each route runs in its own process: a process imports a model package once, so
an FMU without its extension modules run after one with them (same package
name) would reuse the compiled modules already imported.
"""
import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from qauv.fmus.packaging.compile import PURE_PYTHON_VARIABLE, SUFFIX, compile_installed
from qauv.fmus.slaves.compiled import COMPILED_MODULES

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
rng = np.random.default_rng(3)
f = [derivative(rng.normal(size=12), rng.normal(scale=30, size=4)) for _ in range(100)]
A = linearize(1.2, 5.0, 0.05)[0].A
np.savez(sys.argv[1], loop=np.hstack([states, commands]), observer=np.hstack(observer), baseline=np.hstack(baseline),
         f=np.array(f), A=A, sensing=np.hstack([sensed.truth, sensed.estimate, sensed.std, sensed.commands]))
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
    for key in ("loop", "observer", "baseline", "f", "A", "sensing"):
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
