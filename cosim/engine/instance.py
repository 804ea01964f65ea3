"""One FMU instance as the master drives it: fmpy's FMU2Slave or FMU3Slave, raw FMI calls and its log.

The per-step calls (fmi2Get/fmi2Set of Real, Integer and Boolean, fmi2DoStep;
for an FMI 3.0 FMU fmi3Get/fmi3Set of each numeric type and Boolean, fmi3DoStep)
are the FMU's own functions with pointer arguments passed as addresses, so that
a call costs no ctypes array construction. Every status is checked by the
caller; a failure becomes a SimulationError naming the instance, the call, the
time and what the FMU logged (or, for a Python exception in the call, that
exception). A step that returns fmi2Discard with
fmi2Terminated true raises Terminated: the FMU ended the run (FMI 2.0 §4.2.3);
so does an fmi3DoStep with terminateSimulation true (FMI 3.0 §4.3.2,
docs/fmi3.md §3).
"""
from __future__ import annotations

import ctypes
import itertools
from collections import deque
from pathlib import Path
from typing import TYPE_CHECKING

from fmpy import calloc, free
from fmpy.fmi1 import FMICallException, printLogMessage
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
    fmi2Warning,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy

from qauv.cosim.engine.memory import memory_note
from qauv.cosim.engine.value_types import FMI2, FMI3
from qauv.errors import SimulationError
from qauv.fmus.layout import PLATFORMS, binding_name

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from os import PathLike
    from typing import Any, NoReturn, TypeVar

    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model
    from fmpy.model_description import ModelDescription

    from qauv.cosim.engine.exchange_layout import Transfer
    from qauv.cosim.engine.plan import InstancePlan
    from qauv.cosim.engine.stepping import Integrator

    _T = TypeVar("_T")

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_LOG_LENGTH = 20
_ADDRESS = ctypes.c_void_p
_VALUES = [_ADDRESS, _ADDRESS, ctypes.c_size_t, _ADDRESS]
_VALUES3 = _VALUES + [ctypes.c_size_t]  # FMI 3.0: (instance, vrs, nvr, values, nValues)
_STEP = {2: [_ADDRESS, ctypes.c_double, ctypes.c_double, ctypes.c_int],
         3: [_ADDRESS, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + [_ADDRESS] * 4}  # fmi3DoStep's 4 outputs
#: The type in the name of the master's call of each transfer kind, per FMI version (fmi2GetReal, fmi3GetInt64).
CALLS = {version: {t.kind: t.call for t in table.values()} for version, table in ((2, FMI2), (3, FMI3))}


class Terminated(Exception):
    """An FMU ended the run: fmi2DoStep returned fmi2Discard and fmi2Terminated is true.

    `time`: its fmi2LastSuccessfulTime (s); `message`: what it logged last.
    """

    def __init__(self, instance: str, time: float, message: str, flag: str = "fmi2Terminated") -> None:
        super().__init__(f"{instance} ended the run at t = {time:.10g} s ({flag}): {message}")
        self.instance, self.time, self.message = instance, time, message

# fmpy's logger proxy (which formats the variadic message) forwards to one Python
# function per process, so one logger serves every instance, keyed by the
# componentEnvironment each instance is given. Unknown environments are printed
# as fmpy would.
_logs: dict[int, deque[tuple[int, str]]] = {}
_environments = itertools.count(1)


def _dispatch(environment: int, instance_name: bytes, status: int, category: bytes, message: bytes) -> None:
    log = _logs.get(environment)
    if log is None:
        printLogMessage(environment, instance_name, status, category, message)  # pyright: ignore[reportArgumentType] (fmpy's annotation: ctypes passes the void* as an int)
    else:
        log.append((status, message.decode("utf-8", "replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)


class Instance:
    """An instantiated FMU under its instance name.

    `function(direction, kind)` is the FMU's raw get or set of a transfer kind
    (value_types.ValueType.kind), taking (component, address of value
    references, count, address of values[, count]); `do_step` its raw
    fmi2DoStep or fmi3DoStep; `component` is the handle to pass. `runs_python`:
    whether the FMU runs Python code (ours, or any pythonfmu FMU), which the
    master's C loop calls with the GIL held.
    """

    #: fmpy_class()'s instance: FMU2Slave or FMU3Slave here, FMU2Model or FMU3Model for Model Exchange.
    slave: FMU2Slave | FMU3Slave | FMU2Model | FMU3Model
    #: A Model Exchange FMU's state for the C loop's own solver, which then integrates it in place of do_step.
    integrator: Integrator | None = None

    def __init__(self, plan: InstancePlan, unzip_dir: str | PathLike[str]) -> None:
        self.name = plan.name
        assert plan.model.fmiVersion is not None  # read_model refused any other than 2.0 and 3.0
        self.fmi_version = 3 if plan.model.fmiVersion.startswith("3") else 2
        self.environment = next(_environments)
        self.log: deque[tuple[int, str]] = deque(maxlen=_LOG_LENGTH)
        self.callbacks = _callbacks(self.environment)
        self.fatal = False
        identifier = self.model_identifier(plan.model)
        self.runs_python = runs_python(unzip_dir, identifier, self.fmi_version)
        try:
            self.slave = self.fmpy_class()(
                guid=plan.model.guid, unzipDirectory=unzip_dir, instanceName=plan.name, modelIdentifier=identifier)
        except Exception as error:  # fmpy raises plain Exceptions when the binary cannot load
            raise SimulationError(f"{self.name}: cannot load {plan.fmu}: {error}") from None
        self._functions: dict[tuple[str, str], Callable[..., int]] = {}
        self.do_step = self.step_function()
        _logs[self.environment] = self.log
        if self.fmi_version == 3:
            instantiate = lambda: self.slave.instantiate(loggingOn=True, logMessage=self._log3)  # pyright: ignore[reportCallIssue] (FMI 3.0: FMU3Slave's or FMU3Model's)
        else:
            addLoggerProxy(ctypes.byref(self.callbacks))
            instantiate = lambda: self.slave.instantiate(callbacks=self.callbacks, loggingOn=True)  # pyright: ignore[reportCallIssue] (FMI 2.0: FMU2Slave's or FMU2Model's)
        try:
            self.call(self.instantiate_call(), None, instantiate)
        except SimulationError:
            del _logs[self.environment]
            raise
        self.component = self.slave.component

    def fmpy_class(self) -> type[FMU2Slave | FMU3Slave | FMU2Model | FMU3Model]:
        """fmpy's class of the FMU (FMU2Slave, FMU3Slave); the Model Exchange instance has its own."""
        return FMU3Slave if self.fmi_version == 3 else FMU2Slave

    def instantiate_call(self) -> str:
        """The name of the FMI call that instantiates this FMU, for messages."""
        return "fmi3InstantiateCoSimulation" if self.fmi_version == 3 else "fmi2Instantiate"

    def model_identifier(self, model: ModelDescription) -> str:
        """The model identifier of the interface this instance runs."""
        assert model.coSimulation is not None  # the interface the plan chose for this instance
        return model.coSimulation.modelIdentifier  # pyright: ignore[reportReturnType] (the schema requires it)

    def step_function(self) -> Callable[..., int]:
        """What the stepping loop calls as fmi2DoStep or fmi3DoStep: the FMU's own."""
        return self._raw(f"fmi{self.fmi_version}DoStep", _STEP[self.fmi_version])

    def _raw(self, name: str, argtypes: Sequence[type[ctypes._SimpleCData[Any]]]) -> Callable[..., int]:
        function = self.slave.dll[name]  # a fresh function object: fmpy's own keeps its argtypes
        function.argtypes, function.restype = argtypes, ctypes.c_int
        return function

    def function(self, direction: str, kind: str) -> Callable[..., int]:
        """The FMU's raw function to `direction` ('get', 'set') values of transfer kind `kind` ('real', 'int64' ...)."""
        key = direction, kind
        if key not in self._functions:
            self._functions[key] = self._raw(self.call_name(kind, direction),
                                             _VALUES3 if self.fmi_version == 3 else _VALUES)
        return self._functions[key]

    def _log3(self, environment: object, status: int, category: bytes | None, message: bytes | None) -> None:
        """fmi3LogMessageCallback: the FMU's message, kept in this instance's log."""
        self.log.append((status, (message or b"").decode("utf-8", "replace")))

    def call_name(self, kind: str, direction: str) -> str:
        """The FMI function the master calls to `direction` ('get', 'set') values of `kind` ('real', ...)."""
        return f"fmi{self.fmi_version}{direction.capitalize()}{CALLS[self.fmi_version][kind]}"

    def transfer(self, transfer: Transfer, address: int) -> int:
        """One raw get or set of a master's transfer (qauv.cosim.engine.exchange_layout.Transfer) against the values
        at `address`; its status.

        The buffer holds int32 where fmi3Boolean is one byte: FMI 3.0 Booleans are converted.
        """
        if self.fmi_version == 2:
            return transfer.function(transfer.component, transfer.vrs, transfer.n, address)
        if transfer.kind != "boolean":
            return transfer.function(transfer.component, transfer.vrs, transfer.n, address, transfer.n)
        slots = (ctypes.c_int32 * transfer.n).from_address(address)
        values = (ctypes.c_bool * transfer.n)(*(transfer.direction == "set" and [v != 0 for v in slots] or ()))
        status = transfer.function(transfer.component, transfer.vrs, transfer.n, ctypes.addressof(values), transfer.n)
        if transfer.direction == "get" and status <= fmi2Warning:
            slots[:] = [int(v) for v in values]
        return status

    def enter_initialization(self, start: float, stop: float) -> None:
        """Set up the experiment [start, stop] (s) and enter initialization mode (one call in FMI 3.0)."""
        if self.fmi_version == 3:
            self.call("fmi3EnterInitializationMode", start,
                      lambda: self.slave.enterInitializationMode(startTime=start, stopTime=stop))  # pyright: ignore[reportCallIssue] (FMI 3.0's)
            return
        self.call("fmi2SetupExperiment", start, lambda: self.slave.setupExperiment(startTime=start, stopTime=stop))  # pyright: ignore[reportAttributeAccessIssue] (FMI 2.0's)
        self.call("fmi2EnterInitializationMode", start, self.slave.enterInitializationMode)

    def exit_initialization(self, time: float) -> None:
        self.call(f"fmi{self.fmi_version}ExitInitializationMode", time, self.slave.exitInitializationMode)

    def setter(self, variable_type: str) -> Callable[[list[int], list[Any]], None]:
        """fmpy's setter of values of an FMI type of this FMU's version (an Enumeration: setInteger, setInt64)."""
        typed = (FMI3 if self.fmi_version == 3 else FMI2).get(variable_type)
        return getattr(self.slave, f"set{typed.call if typed else variable_type}")

    def call(self, what: str, time: float | None, function: Callable[[], _T]) -> _T:
        """Run an fmpy call `function()`; a failing status becomes a SimulationError."""
        try:
            return function()
        except FMICallException as error:
            self.fail(what, time, error.status)
        except Exception as error:
            if type(error) is Exception:  # fmpy's own, when instantiation returns NULL: the FMU says why
                self.fail(what, time, fmi2Error, self.last_message() if self.log else str(error))
            raise SimulationError(f"{self.name}: {what}{_when(time)} raised {type(error).__name__}: {error}") from error

    def check(self, status: int, what: str, time: float | None) -> None:
        """Accept ok and warning from a raw call; raise SimulationError on anything else."""
        if status > fmi2Warning:
            self.fail(what, time, status)

    def check_step(self, status: int, time: float, outcome: tuple[bool, bool, float] | None = None) -> None:
        """Accept ok and warning from fmi2DoStep at `time`; Terminated when the FMU ended the run, else fail.

        outcome: for an FMI 3.0 FMU, fmi3DoStep's (terminateSimulation, earlyReturn, lastSuccessfulTime).
        """
        if self.fmi_version == 3:
            assert outcome is not None  # the stepping loop gives fmi3DoStep's
            return self._check_step3(status, time, *outcome)
        if status <= fmi2Warning:
            return
        if status == fmi2Discard:
            terminated = self.call("fmi2GetBooleanStatus(fmi2Terminated)", time,
                                   lambda: self.slave.getBooleanStatus(fmi2Terminated))  # pyright: ignore[reportAttributeAccessIssue] (FMU2Slave's)
            if terminated:
                end = self.call("fmi2GetRealStatus(fmi2LastSuccessfulTime)", time,
                                lambda: self.slave.getRealStatus(fmi2LastSuccessfulTime))  # pyright: ignore[reportAttributeAccessIssue] (FMU2Slave's)
                raise Terminated(self.name, end, self.last_message())
            self.fail("fmi2DoStep", time, status, f"{self.last_message()} (fmi2Terminated is false)")
        self.fail("fmi2DoStep", time, status)

    def _check_step3(self, status: int, time: float, terminate: bool, early: bool, last_time: float) -> None:
        """fmi3DoStep: terminateSimulation ends the run at lastSuccessfulTime (with ok, warning or discard);
        an early return (never allowed by this master) or another failure is an error."""
        if terminate and status <= fmi2Discard:
            raise Terminated(self.name, last_time, self.last_message(), "terminateSimulation")
        if status <= fmi2Warning and early:
            self.fail("fmi3DoStep", time, status, f"returned early at t = {last_time:.10g} s although early "
                      "return was not allowed (earlyReturnAllowed = false)")
        if status == fmi2Discard:
            self.fail("fmi3DoStep", time, status, f"{self.last_message()} (terminateSimulation is false)")
        if status > fmi2Warning:
            self.fail("fmi3DoStep", time, status)

    def fail(self, what: str, time: float | None, status: int, detail: str | None = None) -> NoReturn:
        """Raise the SimulationError of a call that returned `status`: one line, the FMU's message (or `detail`),
        and a MemoryError named where this process reached its address-space limit (memory_note)."""
        self.fatal = self.fatal or status == fmi2Fatal
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        message = " ".join((detail or self.last_message()).split("\n"))
        note = memory_note() if "MemoryError" not in message else None
        raise SimulationError(f"{self.name}: {what}{_when(time)} returned {label}: {message}"
                              + (f"; {note}" if note else ""))

    def last_message(self) -> str:
        """The latest message the FMU logged with error status or worse, else its latest message."""
        errors = [m for s, m in self.log if s >= fmi2Error]
        if errors or self.log:
            return (errors or [m for _, m in self.log])[-1]
        return "the FMU logged no message"

    def free(self, terminate: bool) -> None:
        """Terminate (if asked and possible) and free the instance; keeps quiet about failures then."""
        for step, wanted in ((self.slave.terminate, terminate), (self.slave.freeInstance, True)):
            if wanted and not self.fatal:
                try:
                    step()
                except Exception:  # the run's own outcome is what gets reported
                    pass
        _logs.pop(self.environment, None)


def _when(time: float | None) -> str:
    return "" if time is None else f" at t = {time:.10g} s"


def runs_python(unzip_dir: str | PathLike[str], model_identifier: str, fmi_version: int = 2) -> bool:
    """Whether an extracted FMU runs Python: our binding beside its binary, or pythonfmu's slave module.

    Parameters
    ----------
    unzip_dir : str or pathlib.Path
        The folder the FMU is extracted into.
    model_identifier : str
        Its co-simulation model identifier.
    fmi_version : int
        2 or 3: which binaries folder to look in.

    Returns
    -------
    bool
    """
    root = Path(unzip_dir)
    return ((root / "binaries" / PLATFORMS[fmi_version] / binding_name(model_identifier)).exists()
            or (root / "resources" / "slavemodule.txt").exists())


def _callbacks(environment: int) -> fmi2CallbackFunctions:
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = environment
    return callbacks
