"""Model Exchange FMUs in the master: integrated between communication points by a solver of the master's.

An FMI 2.0 or 3.0 Model Exchange FMU (ours, docs/model-exchange.md, or another tool's) is stepped like a
co-simulation FMU: the master sets its inputs at t, and its step integrates the continuous states from t to t + h
with the inputs held, leaving the FMU at t + h for the outputs to be read. Under a fixed-step solver an FMU without
event indicators is integrated by the C stepping loop itself (its INTEGRATE operation, cosim/engine/stepper.c, in
this module's arithmetic order), which hands a step back here where an event needs an iteration; any other is
integrated here, through `do_step`, a C-callable function that the loop calls as it calls fmi2DoStep or fmi3DoStep.
The solver (docs/system-files.md):

- ``rk4`` and ``euler``: fixed steps of h / n, n = round(h / step) (the step defaults to h), in the arithmetic order
  of the plant's own RK4 (plant/integrator.py), so that our plant integrated here gives what its co-simulation
  interface gives;
- ``cvode``: SUNDIALS CVode (BDF, fmpy.sundials) at the relative tolerance given.

Events, as fmpy's simulate_fmu handles them: time events (nextEventTime) end a step there; a state event (an event
indicator changing sign, or reaching zero from a non-zero value) is located by bisection on the step (fixed-step
solvers) to `tolerance` seconds, or by CVode's root finding; a step event (fmi2CompletedIntegratorStep's
enterEventMode) follows the step. Each event is an event iteration (fmi2EnterEventMode, fmi2NewDiscreteStates until
no new discrete states are needed, at most MAX_EVENT_ITERATIONS, then fmi2EnterContinuousTimeMode; in FMI 3.0
fmi3UpdateDiscreteStates for fmi2NewDiscreteStates). terminateSimulation ends the run there as fmi2Terminated does
for co-simulation (`Terminated`).
"""
from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING

import numpy as np
from fmpy.fmi2 import FMU2Model, fmi2Discard, fmi2Error, fmi2OK
from fmpy.fmi3 import FMU3Model

from qauv.cosim.engine.instance import Instance, Terminated
from qauv.cosim.engine.stepping import HANDOVER, INTEGRATOR_CALLS, STEP_EVENT, TERMINATE, Integrator
from qauv.errors import SimulationError

if TYPE_CHECKING:
    from collections.abc import Callable
    from os import PathLike

    from fmpy.model_description import ModelDescription
    from fmpy.sundials import CVodeSolver
    from numpy.typing import NDArray

    from qauv.cosim.engine.interfaces import Solver
    from qauv.cosim.engine.plan import InstancePlan

#: Times closer than this (relative to the time, at least 1 s) are the same time (s / s).
TIME_RESOLUTION = 1e-12
#: Event iterations (fmi2NewDiscreteStates calls) at one event before the run fails.
MAX_EVENT_ITERATIONS = 100
#: fmi2DoStep's and fmi3DoStep's C types, per FMI version: what the stepping loop calls.
_STEP_TYPES = {2: ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int),
               3: ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                                   *[ctypes.POINTER(ctypes.c_bool)] * 3, ctypes.POINTER(ctypes.c_double))}
#: The FMI 3.0 names of the Model Exchange calls whose name is not the FMI 2.0 one with prefix fmi3.
_FMI3_NAMES = {"fmi2GetDerivatives": "fmi3GetContinuousStateDerivatives",
               "fmi2NewDiscreteStates": "fmi3UpdateDiscreteStates"}


class ModelExchangeInstance(Instance):
    """An FMI 2.0 or 3.0 Model Exchange FMU under its instance name, stepped by the master (see the module
    docstring)."""

    interface = "modelExchange"
    slave: FMU2Model | FMU3Model

    def __init__(self, plan: InstancePlan, unzip_dir: str | PathLike[str]) -> None:
        assert plan.solver is not None and plan.model.fmiVersion is not None  # a Model Exchange instance's plan
        self.solver: Solver = plan.solver
        version = 3 if plan.model.fmiVersion.startswith("3") else 2
        self._step = _STEP_TYPES[version](self._do_step if version == 2 else self._do_step3)
        self.raised: BaseException | None = None
        super().__init__(plan, unzip_dir)
        model = plan.model
        self.nx, self.nz = model.numberOfContinuousStates, model.numberOfEventIndicators
        self.x = np.zeros(self.nx)
        self.z, self.z_before = np.zeros(self.nz), np.zeros(self.nz)
        self.stages = [np.zeros(self.nx) for _ in range(4)]
        self._raw_calls = {name: self._raw(self.fmi(f"fmi2{name}"), args) for name, args in (
            ("SetTime", [ctypes.c_void_p, ctypes.c_double]),
            ("SetContinuousStates", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t]),
            ("GetContinuousStates", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t]),
            ("GetDerivatives", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t]),
            ("GetEventIndicators", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t]))}
        self.time = 0.0
        self.next_event = math.inf
        self.cvode: CVodeSolver | None = None
        if self.solver.name in ("rk4", "euler") and self.nz == 0:
            self.integrator = self._integrator()  # called with the GIL held when the FMU runs Python
        else:
            self.runs_python = True  # do_step is Python: the C loop keeps the GIL

    def _integrator(self) -> Integrator:
        """The C loop's solver for this FMU (cosim/engine/stepper.c's qauv_integrator), with its work space; it
        calls the FMU's functions at their addresses in its library, loaded while the instance lives."""
        self._work = np.zeros(7 * self.nx)
        address = {name: ctypes.cast(self.slave.dll[self.fmi(f"fmi2{name}")], ctypes.c_void_p).value
                   for name in ("SetTime", "SetContinuousStates", "GetContinuousStates", "GetDerivatives",
                                "CompletedIntegratorStep")}
        return Integrator(version=self.fmi_version, euler=self.solver.name == "euler", step=self.solver.step or 0.0,
                          next_event=self.next_event, component=self.component, set_time=address["SetTime"],
                          set_states=address["SetContinuousStates"], get_states=address["GetContinuousStates"],
                          get_derivatives=address["GetDerivatives"], completed=address["CompletedIntegratorStep"],
                          nx=self.nx, work=self._work.ctypes.data)

    def fmpy_class(self) -> type[FMU2Model | FMU3Model]:
        """fmpy's class of a Model Exchange FMU of this FMI version."""
        return FMU3Model if self.fmi_version == 3 else FMU2Model

    def instantiate_call(self) -> str:
        """The name of the call that instantiates the FMU for Model Exchange, for messages."""
        return "fmi3InstantiateModelExchange" if self.fmi_version == 3 else "fmi2Instantiate"

    def fmi(self, call: str) -> str:
        """The name of FMI 2.0 call `call` in this FMU's FMI version (fmi2GetDerivatives:
        fmi3GetContinuousStateDerivatives)."""
        return _FMI3_NAMES.get(call, "fmi3" + call[4:]) if self.fmi_version == 3 else call

    def model_identifier(self, model: ModelDescription) -> str:
        """The Model Exchange model identifier."""
        assert model.modelExchange is not None  # the interface the plan chose for this instance
        return model.modelExchange.modelIdentifier  # pyright: ignore[reportReturnType] (the schema requires it)

    def step_function(self) -> Callable[..., int]:
        """The C-callable stand-in for fmi2DoStep: `_do_step`."""
        return self._step

    def exit_initialization(self, time: float) -> None:
        super().exit_initialization(time)
        self.time = time
        self.call("the event iteration after fmi2ExitInitializationMode", time,
                  lambda: self._event_iteration(time, entering=False))

    # -- the step the C loop calls -----------------------------------------------------------------

    def _do_step3(self, component: int | None, t: float, h: float, no_set_prior: bool,
                  event: ctypes._Pointer[ctypes.c_bool], terminate: ctypes._Pointer[ctypes.c_bool],
                  early: ctypes._Pointer[ctypes.c_bool], last_time: ctypes._Pointer[ctypes.c_double]) -> int:
        """fmi3DoStep's place: `_do_step`, with no event, termination or early return (a Terminated is kept in
        `raised` as for FMI 2.0) and lastSuccessfulTime t + h."""
        event[0] = terminate[0] = early[0] = False
        last_time[0] = t + h
        return self._do_step(component, t, h, no_set_prior)

    def _do_step(self, component: int | None, t: float, h: float, no_set_prior: bool | int) -> int:
        """fmi2DoStep's place: integrate [t, t + h]; fmi2OK, else the exception is kept in `raised`."""
        return self._continue(t, t + h, event=False)

    def _continue(self, start: float, end: float, event: bool) -> int:
        """Integrate [start, end], after an event iteration at start if `event`; fmi2OK, else `raised` is set."""
        try:
            self.time = start
            if event:
                self._event_iteration(start)
            self._integrate(end)
            return fmi2OK
        except Terminated as ended:
            self.raised = ended
            return fmi2Discard
        except Exception as error:  # noqa: BLE001 (a ctypes callback cannot raise)
            self.raised = error
            return fmi2Error

    def check_step(self, status: int, time: float, outcome: tuple[bool, bool, float] | None = None) -> None:
        if self.integrator is not None and status != fmi2OK:
            status = self._take_over(status, time)
        if status <= fmi2OK:
            return
        raised, self.raised = self.raised, None
        if isinstance(raised, (Terminated, SimulationError)):
            raise raised
        raise SimulationError(f"{self.name}: integrating from t = {time:.10g} s raised "
                              f"{type(raised).__name__}: {raised}") from raised

    def _take_over(self, status: int, time: float) -> int:
        """The C loop's solver stopped in the step from `time`: a call failed (raised here), or it handed over
        (HANDOVER): the step, or its rest after a step event, is integrated here (the status of that)."""
        c = self.integrator
        assert c is not None  # only an integrator hands over
        if status != HANDOVER:
            self.fail(self.fmi(INTEGRATOR_CALLS[c.call]), c.time, status)
        if c.handover == TERMINATE:
            raise Terminated(self.name, c.time, self.last_message(), "terminateSimulation")
        step_event = c.handover == STEP_EVENT
        return self._continue(c.time if step_event else time, c.end, event=step_event)

    def _integrate(self, t_end: float) -> None:
        """Advance from self.time to t_end through time, state and step events; times closer than TIME_RESOLUTION
        (relative) are one (a time event at a communication point)."""
        eps = TIME_RESOLUTION * max(1.0, abs(t_end))
        while t_end - self.time > eps:
            time_event = self.next_event < t_end + eps
            stop = self.next_event if time_event and self.next_event < t_end - eps else t_end
            if self.solver.name == "cvode":
                reached, event = self._cvode_to(stop)
            else:
                reached, event = self._fixed_to(stop)
            self.time = reached
            if event or (time_event and reached >= stop):
                self._event_iteration(reached)
        self.time = t_end

    def _fixed_to(self, stop: float) -> tuple[float, bool]:
        """Fixed steps (rk4 or euler) from self.time to stop; (time reached, whether an event is due there)."""
        span = stop - self.time
        n = max(1, round(span / self.solver.step)) if self.solver.step else 1
        dt = span / n
        t = self.time
        self._get_states()
        for i in range(n):
            t_next = stop if i == n - 1 else t + dt
            x0 = self.x.copy()
            x1 = self._fixed_step(t, x0, t_next - t)
            self._set(t_next, x1)
            if self.nz:
                self.z_before[:] = self.z
                self._indicators()
                if _crossed(self.z_before, self.z):
                    t_event = self._locate(t, x0, t_next)
                    return t_event, True
            self.x[:] = x1
            if self._completed(t_next):
                return t_next, True
            t = t_next
        return stop, False

    def _fixed_step(self, t: float, x: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """One rk4 or euler step of dt seconds from (t, x); the new state (the order of plant/integrator.py)."""
        k1, k2, k3, k4 = self.stages
        self._derivatives(t, x, k1)
        if self.solver.name == "euler":
            return x + dt * k1
        half, sixth = 0.5 * dt, dt / 6.0
        self._derivatives(t + half, x + half * k1, k2)
        self._derivatives(t + half, x + half * k2, k3)
        self._derivatives(t + dt, x + dt * k3, k4)
        return x + sixth * (k1 + 2.0 * (k2 + k3) + k4)

    def _locate(self, t0: float, x0: NDArray[np.float64], t1: float) -> float:
        """Bisect [t0, t1] for the first sign change of the event indicators to `tolerance` s; the FMU is left at
        the end of the bracket (after the change), which is returned."""
        z0 = self.z_before.copy()
        low, high = t0, t1
        while high - low > self.solver.tolerance:
            mid = 0.5 * (low + high)
            self._set(mid, self._fixed_step(t0, x0, mid - t0))
            self._indicators()
            if _crossed(z0, self.z):
                high = mid
            else:
                low = mid
        self.x[:] = self._fixed_step(t0, x0, high - t0)
        self._set(high, self.x)
        self._indicators()
        return high

    def _cvode_to(self, stop: float) -> tuple[float, bool]:
        """CVode from self.time to stop (or to a root before it); (time reached, whether an event is due there)."""
        if self.cvode is None:
            self._start_cvode()
        assert self.cvode is not None  # started above
        found, _, reached = self.cvode.step(self.time, stop)
        self.call(self.fmi("fmi2SetTime"), reached, lambda: self.slave.setTime(reached))
        self._get_states()
        return reached, found or self._completed(reached)

    def _start_cvode(self) -> None:
        from fmpy.sundials import CVodeSolver  # inside: cvode only: loads SUNDIALS' libraries (3 platforms)

        slave = self.slave
        self.cvode = CVodeSolver(nx=self.nx, nz=self.nz, get_x=slave.getContinuousStates,
                                 set_x=slave.setContinuousStates,
                                 get_dx=slave.getContinuousStateDerivatives if self.fmi_version == 3  # pyright: ignore[reportAttributeAccessIssue] (FMU3Model's)
                                 else slave.getDerivatives,  # pyright: ignore[reportAttributeAccessIssue] (FMU2Model's)
                                 get_z=slave.getEventIndicators, get_nominals=slave.getNominalsOfContinuousStates,
                                 set_time=slave.setTime, input=_HeldInputs(), startTime=self.time,
                                 maxStep=self.solver.step or math.inf, relativeTolerance=self.solver.tolerance)

    # -- FMI calls -----------------------------------------------------------------------------------

    def _derivatives(self, t: float, x: NDArray[np.float64], dx: NDArray[np.float64]) -> None:
        self._set(t, x)
        self.check(self._raw_calls["GetDerivatives"](self.component, dx.ctypes.data, self.nx),
                   self.fmi("fmi2GetDerivatives"), t)

    def _set(self, t: float, x: NDArray[np.float64]) -> None:
        calls = self._raw_calls
        self.check(calls["SetTime"](self.component, t), self.fmi("fmi2SetTime"), t)
        if self.nx:
            x = np.ascontiguousarray(x)
            self.check(calls["SetContinuousStates"](self.component, x.ctypes.data, self.nx),
                       self.fmi("fmi2SetContinuousStates"), t)

    def _get_states(self) -> None:
        if self.nx:
            self.check(self._raw_calls["GetContinuousStates"](self.component, self.x.ctypes.data, self.nx),
                       self.fmi("fmi2GetContinuousStates"), self.time)

    def _indicators(self) -> None:
        self.check(self._raw_calls["GetEventIndicators"](self.component, self.z.ctypes.data, self.nz),
                   self.fmi("fmi2GetEventIndicators"), self.time)

    def _completed(self, t: float) -> bool:
        """fmi2CompletedIntegratorStep at t: whether a step event is due (terminateSimulation ends the run)."""
        event, terminate = self.call(self.fmi("fmi2CompletedIntegratorStep"), t, self.slave.completedIntegratorStep)
        if terminate:
            raise Terminated(self.name, t, self.last_message(), "terminateSimulation")
        return event

    def _event_iteration(self, t: float, entering: bool = True) -> None:
        """An event at t: event mode (entering it unless in it), new discrete states until none are needed,
        continuous-time mode."""
        slave = self.slave
        if entering:
            self.call(self.fmi("fmi2EnterEventMode"), t, slave.enterEventMode)
        update = slave.updateDiscreteStates if self.fmi_version == 3 else slave.newDiscreteStates  # pyright: ignore[reportAttributeAccessIssue] (FMU3Model's, FMU2Model's)
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, _, _, defined, next_time = self.call(self.fmi("fmi2NewDiscreteStates"), t, update)
            if terminate:
                raise Terminated(self.name, t, self.last_message(), "terminateSimulation")
            if not needed:
                break
        else:
            raise SimulationError(f"{self.name}: the event iteration at t = {t:.10g} s did not converge: "
                                  f"{self.fmi('fmi2NewDiscreteStates')} asked for new discrete states "
                                  f"{MAX_EVENT_ITERATIONS} times")
        self.next_event = next_time if defined and next_time > t else math.inf
        if self.integrator is not None:
            self.integrator.next_event = self.next_event
        self.call(self.fmi("fmi2EnterContinuousTimeMode"), t, slave.enterContinuousTimeMode)
        self.time = t
        self._get_states()
        if self.nz:
            self._indicators()
        if self.cvode is not None:
            self.cvode.reset(t)


def _crossed(before: NDArray[np.float64], after: NDArray[np.float64]) -> bool:
    """Whether an event indicator changed sign between two evaluations (or reached zero from a non-zero value)."""
    return bool(np.any((before > 0) & (after <= 0) | (before < 0) & (after >= 0)))


class _HeldInputs:
    """fmpy's CVode input: the master sets the inputs at the communication points, held in between."""

    def apply(self, time: float, *args: object, **kwargs: object) -> None:
        pass
