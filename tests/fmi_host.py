"""Run extracted FMI 2.0 co-simulation FMUs in tests: in a C host with no Python, and through fmpy.

`host_binary(tmp_path_factory)` compiles tests/c_host/fmu_host.c once per
session; `run_c_host` and `run_fmpy` then run the same experiment (parameters
set once after instantiation, inputs held constant and set before every step,
outputs read after initialization and after every step) and return a `Run`.
`Slave` is an fmpy instance addressed by variable names, with its log captured.
"""
import os
import shutil
import subprocess
from ctypes import byref
from dataclasses import dataclass
from pathlib import Path

import fmpy
import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

HOST_SOURCE = Path(__file__).resolve().parent / "c_host" / "fmu_host.c"
#: The package's vendored FMI headers (fmus/native/fmi2/, fmus/native/fmi3/), the C host's includes.
NATIVE = Path(__file__).resolve().parent.parent / "fmus" / "native"


def host_binary(tmp_path_factory, fmi_version=2, program="fmu_host"):
    """Path of the compiled C host (fmi_version 3: its FMI 3.0 build), built with the system C compiler on first use
    in the session; program "loop_host": tests/c_host/loop_host.c, FMI 2.0 FMUs in a loop; "me_host":
    tests/c_host/me_host.c, a Model Exchange FMU integrated by the host's RK4."""
    binary = tmp_path_factory.getbasetemp() / "c_host" / (program if fmi_version == 2
                                                           else program.replace("_host", "3_host"))
    if not binary.exists():
        compiler = os.environ.get("CC", "cc")
        if shutil.which(compiler) is None:
            raise RuntimeError(f"C compiler {compiler!r} not found: the C host test needs one")
        binary.parent.mkdir(exist_ok=True)
        command = [compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1",
                   *(f"-I{NATIVE / v}" for v in ("fmi2", "fmi3")), *(["-DQAUV_HOST_FMI3"] if fmi_version == 3 else []),
                   str(HOST_SOURCE.with_name(f"{program}.c")), "-o", str(binary), "-ldl"]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"compiling the C host failed:\n{' '.join(command)}\n{result.stderr}")
    return binary


def python_free_environment(keep=()):
    """os.environ without the variables that could let a host find a Python (LD_*, PYTHON*, VIRTUAL_ENV) but `keep`."""
    return {k: v for k, v in os.environ.items()
            if k in keep or not (k.startswith("PYTHON") or k in ("LD_PRELOAD", "LD_LIBRARY_PATH", "VIRTUAL_ENV"))}


@dataclass
class Run:
    """Outcome of an experiment: times (n+1,) and outputs {name: (n+1,)} as far as it got."""

    returncode: int
    times: np.ndarray
    outputs: dict
    log: str


def _variables(unzipdir):
    md = read_model_description(unzipdir)
    return md, {v.name: v for v in md.modelVariables}


def _shared_library(md, unzipdir):
    platform = "x86_64-linux" if md.fmiVersion == "3.0" else "linux64"
    return Path(unzipdir) / "binaries" / platform / f"{md.coSimulation.modelIdentifier}.so"


#: fmu_host argument kind and value conversion of a parameter, by type (default Real).
_HOST_PARAMETER = {"Integer": ("intparam", int), "Int32": ("intparam", int), "Boolean": ("boolparam", int)}
_REALS = ("Real", "Float64")


def run_c_host(host, unzipdir, start_time, step_size, n_steps, inputs=None, parameters=None, outputs=(), keep=(),
               wrap=None, extra=()):
    """Run the extracted FMU in `host` (see host_binary) in a Python-free environment (but variables `keep`).

    `outputs` may name Real, Integer and Enumeration variables; inputs are Real. `wrap(command)` gives the
    command that runs the host's command line (e.g. other_hosts.without_python); `extra`: more arguments of it
    (me_host's nx:N).
    """
    md, variables = _variables(unzipdir)
    resources = (Path(unzipdir) / "resources").as_uri() if md.fmiVersion == "2.0" else f"{Path(unzipdir)}/resources/"
    args = [str(host), str(_shared_library(md, unzipdir)), md.guid, resources,
            repr(float(start_time)), repr(float(step_size)), str(int(n_steps))]
    for name, value in (parameters or {}).items():
        kind, convert = _HOST_PARAMETER.get(variables[name].type, ("param", float))
        args.append(f"{kind}:{variables[name].valueReference}={convert(value)!r}")
    args += [f"set:{variables[name].valueReference}={float(value)!r}" for name, value in (inputs or {}).items()]
    args += list(extra)
    reals = [name for name in outputs if variables[name].type in _REALS]
    integers = [name for name in outputs if variables[name].type not in _REALS]
    for kind, names in (("get", reals), ("geti", integers)):
        if names:
            args.append(f"{kind}:" + ",".join(str(variables[name].valueReference) for name in names))
    result = subprocess.run(wrap(args) if wrap else args, capture_output=True, text=True,
                            env=python_free_environment(keep), timeout=120)
    rows = np.array([[float(s) for s in line.split()] for line in result.stdout.splitlines()])
    rows = rows.reshape(-1, 1 + len(outputs))
    columns = reals + integers
    values = {name: rows[:, 1 + columns.index(name)] for name in outputs}
    return Run(result.returncode, rows[:, 0], values, result.stderr)


def run_fmpy(unzipdir, start_time, step_size, n_steps, inputs=None, parameters=None, outputs=()):
    """The experiment of run_c_host through fmpy in this process; FMICallException on a failed call."""
    slave = Slave(unzipdir, parameters=parameters)
    try:
        slave.set(inputs or {})
        slave.initialize(start_time)
        times, rows = [float(start_time)], [slave.get(outputs)]
        for k in range(int(n_steps)):
            t = start_time + k * step_size
            slave.set(inputs or {})
            slave.step(t, step_size)
            times.append(start_time + (k + 1) * step_size)
            rows.append(slave.get(outputs))
    finally:
        slave.free()
    rows = np.array(rows).reshape(-1, len(outputs))
    return Run(0, np.array(times), {name: rows[:, i] for i, name in enumerate(outputs)},
               "\n".join(message for _, message in slave.log))


#: Log of every live Slave, by instance name. fmpy's logger proxy calls only the logger registered
#: last, so one logger serves all instances and sorts the messages by the instance name they carry; the
#: messages of instances that are no live Slave (the master's, in a test that ran it after a Slave) are
#: dropped, so that their names stay free.
_LOGS = {}


@fmi2CallbackLoggerTYPE
def _logger(env, instance, status, category, message):
    log = _LOGS.get(instance.decode("utf-8"))
    if log is not None:
        log.append((status, message.decode("utf-8")))


def _logging_callbacks():
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _logger
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    addLoggerProxy(byref(callbacks))
    return callbacks


class Slave:
    """An fmpy FMU2Slave of an extracted FMU, addressed by variable names.

    self.log collects (status, message) of every log call of the FMU for this
    instance; instance names must differ among the live instances.
    """

    def __init__(self, unzipdir, name="instance", parameters=None, logging_on=True):
        if name in _LOGS:
            raise ValueError(f"instance name {name!r} is in use: expected a name unique among live instances")
        md, self.variables = _variables(unzipdir)
        self.name, self.log = name, _LOGS.setdefault(name, [])
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=_logging_callbacks(), loggingOn=logging_on)
        self.set(parameters or {})

    def _vrs(self, names):
        return [self.variables[name].valueReference for name in names]

    def set(self, values):
        """Set {name: value}; Integer and Boolean variables through their own fmi2Set call, the others as Real."""
        for name, value in values.items():
            if self.variables[name].type == "Integer":
                self.fmu.setInteger(self._vrs([name]), [int(value)])
            elif self.variables[name].type == "Boolean":
                self.fmu.setBoolean(self._vrs([name]), [bool(value)])
            else:
                self.fmu.setReal(self._vrs([name]), [float(value)])

    def get(self, names):
        """Real values of `names`, in order."""
        return self.fmu.getReal(self._vrs(names)) if names else []

    def initialize(self, start_time=0.0):
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self):
        self.fmu.freeInstance()
        _LOGS.pop(self.name, None)


def error_messages(slave):
    """The messages a Slave's FMU logged with status fmi2Error."""
    return [message for status, message in slave.log if status == 3]


def initialization_errors(unzipdir, parameters):
    """Error messages of an instance with `parameters` that fmi2ExitInitializationMode refuses with fmi2Error.

    Fails (AssertionError) when the call succeeds or returns another status.
    """
    from fmpy.fmi1 import FMICallException

    slave = Slave(unzipdir, "invalid", parameters)
    try:
        try:
            slave.initialize()
        except FMICallException as refused:
            assert (refused.function, refused.status) == ("fmi2ExitInitializationMode", 3), refused
        else:
            raise AssertionError(f"parameters {parameters} were accepted")
        return error_messages(slave)
    finally:
        slave.free()
