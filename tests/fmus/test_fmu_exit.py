"""A process that has used the FMUs exits cleanly (pythonfmu 0.7.0 frees its interpreter state twice otherwise).

The double release corrupts the heap only now and then ("corrupted double-linked
list" at exit); valgrind sees every occurrence, so the check runs under it.
"""
import re
import shutil
import subprocess
import sys

import pytest

PROBE = """
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
for unzipdir in sys.argv[1:]:
    md = read_model_description(unzipdir, validate=False)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="exit")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.01)
    fmu.terminate()
    fmu.freeInstance()
"""


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_no_invalid_memory_access_from_the_fmu_binaries_at_exit(plant_dir, controller_dir, standalone_plant_dir,
                                                                 tmp_path):
    dirs = [str(plant_dir), str(controller_dir), str(standalone_plant_dir)]  # docs/standalone.md §5
    probe = tmp_path / "probe.py"
    probe.write_text(PROBE)
    run = subprocess.run(["valgrind", "--num-callers=30", sys.executable, str(probe), *dirs],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    ours = [e for e in valgrind_errors(run.stderr) if "binaries/linux64" in e]
    assert not ours, "invalid memory use in the FMU binaries:\n" + "\n\n".join(ours)[:3000]


def valgrind_errors(log):
    """The error reports of a valgrind log (blocks between '==PID== ' blank lines), each as one text."""
    blocks = re.split(r"^==\d+== *$", log, flags=re.M)
    return [b.strip() for b in blocks if re.search(r"== (Invalid|Mismatched|Conditional jump)", b)]
