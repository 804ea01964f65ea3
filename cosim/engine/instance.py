"""One FMU instance as the master drives it: fmpy's FMU2Slave, raw FMI calls and its log.

The per-step calls (fmi2GetReal, fmi2SetReal, fmi2DoStep) are the FMU's own
functions with pointer arguments passed as addresses, so that a call costs no
ctypes array construction. Every status is checked by the caller; a failure
becomes a SimulationError naming the instance, the call, the time and what the
FMU logged.
"""
import ctypes
import itertools
from collections import deque

from fmpy import calloc, free
from fmpy.fmi1 import FMICallException, printLogMessage
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Error, fmi2Fatal, fmi2Warning)
from fmpy.logging import addLoggerProxy

from qauv.cosim.errors import SimulationError

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_LOG_LENGTH = 20
_ADDRESS = ctypes.c_void_p
_RAW = {  # attribute: (FMI function, argument types)
    "get_real": ("fmi2GetReal", [_ADDRESS, _ADDRESS, ctypes.c_size_t, _ADDRESS]),
    "set_real": ("fmi2SetReal", [_ADDRESS, _ADDRESS, ctypes.c_size_t, _ADDRESS]),
    "do_step": ("fmi2DoStep", [_ADDRESS, ctypes.c_double, ctypes.c_double, ctypes.c_int]),
}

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

    Attributes `get_real`, `set_real`, `do_step` are the FMU's functions taking
    (component, address of value references, count, address of values) and
    (component, t, h, 1); `component` is the handle to pass.
    """

    def __init__(self, plan, unzip_dir):
        self.name = plan.name
        self.environment = next(_environments)
        self.log = deque(maxlen=_LOG_LENGTH)
        self.callbacks = _callbacks(self.environment)
        self.fatal = False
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
        except Exception as error:  # fmpy raises a plain Exception when instantiation returns NULL
            self.fail(what, time, fmi2Error, self.last_message() if self.log else str(error))

    def check(self, status, what, time):
        """Accept ok and warning from a raw call; raise SimulationError on anything else."""
        if status > fmi2Warning:
            self.fail(what, time, status)

    def fail(self, what, time, status, detail=None):
        self.fatal = self.fatal or status == fmi2Fatal
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        when = "" if time is None else f" at t = {time:.10g} s"
        raise SimulationError(f"{self.name}: {what}{when} returned {label}: {detail or self.last_message()}")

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


def _callbacks(environment):
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = environment
    return callbacks
