"""One FMU instance as the master drives it: fmpy's FMU2Slave, raw FMI calls and its log.

The per-step calls (fmi2Get/fmi2Set of Real, Integer and Boolean, fmi2DoStep)
are the FMU's own functions with pointer arguments passed as addresses, so that
a call costs no ctypes array construction. Every status is checked by the
caller; a failure becomes a SimulationError naming the instance, the call, the
time and what the FMU logged (or, for a Python exception in the call, that
exception). A step that returns fmi2Discard with
fmi2Terminated true raises Terminated: the FMU ended the run (FMI 2.0 §4.2.3).
"""
import ctypes
import itertools
from collections import deque
from pathlib import Path

from fmpy import calloc, free
from fmpy.fmi1 import FMICallException, printLogMessage
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Discard, fmi2Error, fmi2Fatal,
                       fmi2LastSuccessfulTime, fmi2Terminated, fmi2Warning)
from fmpy.logging import addLoggerProxy

from qauv.cosim.errors import SimulationError
from qauv.fmus.build import PLATFORM, binding_name

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_LOG_LENGTH = 20
_ADDRESS = ctypes.c_void_p
_VALUES = [_ADDRESS, _ADDRESS, ctypes.c_size_t, _ADDRESS]
_RAW = {  # attribute: (FMI function, argument types)
    "get_real": ("fmi2GetReal", _VALUES), "set_real": ("fmi2SetReal", _VALUES),
    "get_integer": ("fmi2GetInteger", _VALUES), "set_integer": ("fmi2SetInteger", _VALUES),
    "get_boolean": ("fmi2GetBoolean", _VALUES), "set_boolean": ("fmi2SetBoolean", _VALUES),
    "do_step": ("fmi2DoStep", [_ADDRESS, ctypes.c_double, ctypes.c_double, ctypes.c_int]),
}


class Terminated(Exception):
    """An FMU ended the run: fmi2DoStep returned fmi2Discard and fmi2Terminated is true.

    `time`: its fmi2LastSuccessfulTime (s); `message`: what it logged last.
    """

    def __init__(self, instance, time, message):
        super().__init__(f"{instance} ended the run at t = {time:.10g} s (fmi2Terminated): {message}")
        self.instance, self.time, self.message = instance, time, message

# fmpy's logger proxy (which formats the variadic message) forwards to one Python
# function per process, so one logger serves every instance, keyed by the
# componentEnvironment each instance is given. Unknown environments are printed
# as fmpy would.
_logs = {}
_environments = itertools.count(1)


def _dispatch(environment, instance_name, status, category, message):
    log = _logs.get(environment)
    if log is None:
        printLogMessage(environment, instance_name, status, category, message)
    else:
        log.append((status, message.decode("utf-8", "replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)


class Instance:
    """An instantiated FMU under its instance name.

    Attributes `get_real`, `set_real`, `get_integer`, `set_integer`,
    `get_boolean`, `set_boolean` and `do_step` are the FMU's functions taking
    (component, address of value references, count, address of values) and
    (component, t, h, 1); `component` is the handle to pass. `runs_python`:
    whether the FMU runs Python code (ours, or any pythonfmu FMU), which the
    master's C loop calls with the GIL held.
    """

    def __init__(self, plan, unzip_dir):
        self.name = plan.name
        self.environment = next(_environments)
        self.log = deque(maxlen=_LOG_LENGTH)
        self.callbacks = _callbacks(self.environment)
        self.fatal = False
        self.runs_python = runs_python(unzip_dir, plan.model.coSimulation.modelIdentifier)
        try:
            self.slave = FMU2Slave(guid=plan.model.guid, unzipDirectory=unzip_dir, instanceName=plan.name,
                                   modelIdentifier=plan.model.coSimulation.modelIdentifier)
        except Exception as error:  # fmpy raises plain Exceptions when the binary cannot load
            raise SimulationError(f"{self.name}: cannot load {plan.fmu}: {error}") from None
        for attribute, (name, argtypes) in _RAW.items():
            function = self.slave.dll[name]  # a fresh function object: fmpy's own keeps its argtypes
            function.argtypes, function.restype = argtypes, ctypes.c_int
            setattr(self, attribute, function)
        _logs[self.environment] = self.log
        addLoggerProxy(ctypes.byref(self.callbacks))
        try:
            self.call("fmi2Instantiate", None, lambda: self.slave.instantiate(callbacks=self.callbacks,
                                                                                 loggingOn=True))
        except SimulationError:
            del _logs[self.environment]
            raise
        self.component = self.slave.component

    def call(self, what, time, function):
        """Run an fmpy call `function()`; a failing status becomes a SimulationError."""
        try:
            return function()
        except FMICallException as error:
            self.fail(what, time, error.status)
        except Exception as error:
            if type(error) is Exception:  # fmpy's own, when instantiation returns NULL: the FMU says why
                self.fail(what, time, fmi2Error, self.last_message() if self.log else str(error))
            raise SimulationError(f"{self.name}: {what}{_when(time)} raised {type(error).__name__}: {error}") from error

    def check(self, status, what, time):
        """Accept ok and warning from a raw call; raise SimulationError on anything else."""
        if status > fmi2Warning:
            self.fail(what, time, status)

    def check_step(self, status, time):
        """Accept ok and warning from fmi2DoStep at `time`; Terminated when the FMU ended the run, else fail."""
        if status <= fmi2Warning:
            return
        if status == fmi2Discard:
            terminated = self.call("fmi2GetBooleanStatus(fmi2Terminated)", time,
                                   lambda: self.slave.getBooleanStatus(fmi2Terminated))
            if terminated:
                end = self.call("fmi2GetRealStatus(fmi2LastSuccessfulTime)", time,
                                lambda: self.slave.getRealStatus(fmi2LastSuccessfulTime))
                raise Terminated(self.name, end, self.last_message())
            self.fail("fmi2DoStep", time, status, f"{self.last_message()} (fmi2Terminated is false)")
        self.fail("fmi2DoStep", time, status)

    def fail(self, what, time, status, detail=None):
        self.fatal = self.fatal or status == fmi2Fatal
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        raise SimulationError(f"{self.name}: {what}{_when(time)} returned {label}: {detail or self.last_message()}")

    def last_message(self):
        """The latest message the FMU logged with error status or worse, else its latest message."""
        errors = [m for s, m in self.log if s >= fmi2Error]
        if errors or self.log:
            return (errors or [m for _, m in self.log])[-1]
        return "the FMU logged no message"

    def free(self, terminate):
        """Terminate (if asked and possible) and free the instance; keeps quiet about failures then."""
        for step, wanted in ((self.slave.terminate, terminate), (self.slave.freeInstance, True)):
            if wanted and not self.fatal:
                try:
                    step()
                except Exception:  # the run's own outcome is what gets reported
                    pass
        _logs.pop(self.environment, None)


def _when(time):
    return "" if time is None else f" at t = {time:.10g} s"


def runs_python(unzip_dir, model_identifier):
    """Whether an extracted FMU runs Python: our binding beside its binary, or pythonfmu's slave module.

    Parameters
    ----------
    unzip_dir : str or pathlib.Path
        The folder the FMU is extracted into.
    model_identifier : str
        Its co-simulation model identifier.

    Returns
    -------
    bool
    """
    root = Path(unzip_dir)
    return ((root / "binaries" / PLATFORM / binding_name(model_identifier)).exists()
            or (root / "resources" / "slavemodule.txt").exists())


def _callbacks(environment):
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = environment
    return callbacks
