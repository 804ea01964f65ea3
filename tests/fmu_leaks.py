"""The leak check of one extracted FMU, run as a child process by tests/fmus/test_fmu_fuzz.py (docs/binding.md).

    python tests/fmu_leaks.py UNZIPDIR INSTANCES STATES

Runs INSTANCES fmi2Instantiate/fmi2FreeInstance cycles, then STATES fmi2GetFMUstate/fmi2SetFMUstate/
fmi2FreeFMUstate cycles on one initialized instance, each after a warm-up of a tenth of its count, and
prints the growth of the process's resident memory over each as JSON: {"instances": bytes, "states": bytes}.
"""
import gc
import json
import os
import sys

from fmi_host import _logging_callbacks
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

PAGE = os.sysconf("SC_PAGE_SIZE")


def resident():
    """The process's resident memory, bytes."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * PAGE


def growth(cycle, n):
    """Resident memory grown over n calls of cycle(), after n // 10 of warm-up (bytes)."""
    for _ in range(max(n // 10, 1)):
        cycle()
    gc.collect()
    before = resident()
    for _ in range(n):
        cycle()
    gc.collect()
    return resident() - before


def main(unzipdir, instances, states):
    md = read_model_description(unzipdir, validate=False)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="leaks")
    callbacks = _logging_callbacks()

    def instance():  # fmpy's freeInstance also unloads the library: the FMI call itself here
        fmu.instantiate(callbacks=callbacks, loggingOn=False)
        fmu.fmi2FreeInstance(fmu.component)

    fmu.instantiate(callbacks=callbacks, loggingOn=False)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.01)

    def state():
        saved = fmu.getFMUstate()
        fmu.setFMUstate(saved)
        fmu.freeFMUstate(saved)

    grown = {"states": growth(state, states)}
    fmu.fmi2FreeInstance(fmu.component)
    grown["instances"] = growth(instance, instances)
    fmu.freeLibrary()
    print(json.dumps(grown))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
