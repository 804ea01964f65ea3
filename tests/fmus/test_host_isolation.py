"""Our FMUs run the pythonfmu and model code they carry, whatever the host's sys.path and sys.modules hold
(docs/fmus.md, "What they need at run time"): a host whose sys.path leads with a poisoned `pythonfmu` and a
poisoned `qauv` (both imported before the FMUs load), and a host with the real pythonfmu 0.6.3 first on its
sys.path (whose Fmi2Slave.setup_experiment takes other arguments), give the rows of a clean host bit for bit."""
import json
import os
import subprocess
import sys

import pytest

#: The environment variable naming a folder that holds pythonfmu 0.6.3 (pip install --target).
PYTHONFMU_0_6_3 = "QAUV_TEST_PYTHONFMU_0_6_3"
#: A host: imports pythonfmu and qauv where it can (so that a poisoned one is in sys.modules), then runs the
#: plant and the controller for 20 steps through fmpy and prints their rows.
HOST = """
import json, sys
seen = {}
for name in ("pythonfmu", "qauv"):
    try:
        module = __import__(name)
        seen[name] = getattr(module, "__version__", None)
    except ImportError as error:
        seen[name] = repr(error)
from fmpy import simulate_fmu
plant, controller = sys.argv[1:3]
rows = {}
for name, fmu, start in (("plant", plant, {"F1": 10.0, "F2": 12.0, "F3": 9.0, "F4": 11.0}),
                         ("controller", controller, {})):
    result = simulate_fmu(fmu, stop_time=0.2, output_interval=0.01, start_values=start)
    rows[name] = [[float(v) for v in row] for row in result.tolist()]
print(json.dumps({"seen": seen, "rows": rows}))
"""

#: A module that leaves a marker file when imported and whose Fmi2Slave cannot be used.
POISON = """
import pathlib
pathlib.Path({marker!r}).touch()
__version__ = "poisoned"
class Fmi2Slave:
    def __init__(self, *args, **kwargs):
        raise TypeError("the poisoned {name} was used")
Boolean = Integer = Real = String = DefaultExperiment = Fmi2Causality = Fmi2Variability = Fmi2Slave
"""


def run_host(plant_fmu, controller_fmu, pythonpath=None):
    import os

    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join([str(pythonpath), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    run = subprocess.run([sys.executable, "-c", HOST, str(plant_fmu), str(controller_fmu)], capture_output=True,
                         text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def clean(plant_fmu, controller_fmu):
    return run_host(plant_fmu, controller_fmu)


def test_a_poisoned_pythonfmu_and_qauv_first_on_the_hosts_path_never_reach_the_fmus(
        plant_fmu, controller_fmu, clean, tmp_path):
    poison = tmp_path / "poison"
    for name in ("pythonfmu", "qauv"):
        (poison / name).mkdir(parents=True)
        (poison / name / "__init__.py").write_text(POISON.format(marker=str(tmp_path / f"{name}.imported"),
                                                                 name=name))
        (poison / name / "enums.py").write_text("Fmi2Initial = Fmi2Status = None\n")
    host = run_host(plant_fmu, controller_fmu, poison)
    assert host["seen"] == {"pythonfmu": "poisoned", "qauv": "poisoned"}, "the host did not import the poison"
    assert len(clean["rows"]["plant"]) == 21 and len(clean["rows"]["controller"]) == 21
    assert host["rows"] == clean["rows"]
    # the host imported both itself; the FMUs never ran a line of either after that
    assert sorted(p.name for p in tmp_path.glob("*.imported")) == ["pythonfmu.imported", "qauv.imported"]


@pytest.mark.slow
def test_a_host_with_pythonfmu_0_6_3_gets_the_rows_of_a_clean_host(plant_fmu, controller_fmu, clean):
    """pythonfmu 0.6.3 first on the host's sys.path, as in a venv that pins it: a folder pip installed it into
    before the tests (PYTHONFMU_0_6_3; .ci/run does), since no test downloads anything."""
    target = os.environ.get(PYTHONFMU_0_6_3)
    if not target:
        pytest.skip(f"{PYTHONFMU_0_6_3} unset: pip install --no-deps --target DIR pythonfmu==0.6.3 and set it to DIR")
    host = run_host(plant_fmu, controller_fmu, target)
    assert host["seen"]["pythonfmu"] == "0.6.3"
    assert host["rows"] == clean["rows"]
