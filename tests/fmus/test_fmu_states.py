"""Our three FMUs check every FMI 2.0 co-simulation call against the standard's state machine, call by call,
against the table of tests/fmi2_states.py (written from the standard; see docs/binding.md)."""
import math

import pytest
from fmi2_states import (
    ALLOWED,
    ERROR,
    INITIALIZATION,
    INSTANTIATED,
    REACHABLE,
    TERMINATED,
    expected_status,
    settable_in,
)
from fmi_host import Slave, error_messages
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2DoStepStatus, fmi2Error, fmi2OK, fmi2Terminated

H = 0.01  # s
FMUS = ("plant_dir", "controller_dir", "ocean_dir", "standalone_plant_dir")  # docs/standalone.md §5


def status(call):
    """The status of an fmpy call: fmi2OK (or warning) when it returns, else the status it raised."""
    try:
        call()
    except FMICallException as refused:
        return refused.status
    return fmi2OK


def reach(slave, state):
    """Drive a fresh instance into `state`; error through an exitInitializationMode refused for a NaN parameter."""
    if state == ERROR:
        parameter = next(v for v in slave.variables.values() if v.causality == "parameter" and v.type == "Real")
        slave.fmu.setReal([parameter.valueReference], [math.nan])
    if state == INSTANTIATED:
        return
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    if state == INITIALIZATION:
        return
    assert status(slave.fmu.exitInitializationMode) == (fmi2Error if state == ERROR else fmi2OK)
    if state == TERMINATED:
        slave.fmu.terminate()


def first(slave, kind, causality=None):
    """Value references ([one] or []) of the first variable of `kind` (and causality)."""
    found = [v.valueReference for v in slave.variables.values()
             if v.type == kind and causality in (None, v.causality)]
    return found[:1]


def _with_state(slave, use):
    """use(the FMU state of the instance now): the state is got in the same state (allowed in every one)."""
    def call():
        state = slave.fmu.getFMUstate()
        try:
            use(state)
        finally:
            slave.fmu.freeFMUstate(state)
    return call


#: FMI function -> what calls it, valid arguments, on a Slave (set calls with no value reference: the
#: call's own state rule; the variables' rules are tested below).
CALLS = {
    "fmi2SetDebugLogging": lambda s: s.fmu.setDebugLogging(True, []),
    "fmi2SetupExperiment": lambda s: s.fmu.setupExperiment(startTime=0.0),
    "fmi2EnterInitializationMode": lambda s: s.fmu.enterInitializationMode(),
    "fmi2ExitInitializationMode": lambda s: s.fmu.exitInitializationMode(),
    "fmi2Terminate": lambda s: s.fmu.terminate(),
    "fmi2Reset": lambda s: s.fmu.reset(),
    "fmi2GetReal": lambda s: s.fmu.getReal(first(s, "Real", "output")),
    "fmi2GetInteger": lambda s: s.fmu.getInteger(first(s, "Integer")),
    "fmi2GetBoolean": lambda s: s.fmu.getBoolean(first(s, "Boolean")),
    "fmi2GetString": lambda s: s.fmu.getString([]),
    "fmi2SetReal": lambda s: s.fmu.setReal([], []),
    "fmi2SetInteger": lambda s: s.fmu.setInteger([], []),
    "fmi2SetBoolean": lambda s: s.fmu.setBoolean([], []),
    "fmi2SetString": lambda s: s.fmu.setString([], []),
    "fmi2GetFMUstate": lambda s: s.fmu.freeFMUstate(s.fmu.getFMUstate()),
    "fmi2SetFMUstate": lambda s: _with_state(s, s.fmu.setFMUstate)(),
    "fmi2FreeFMUstate": lambda s: _with_state(s, lambda state: None)(),
    "fmi2SerializedFMUstateSize": lambda s: _with_state(s, s.fmu.serializeFMUstate)(),
    "fmi2DeSerializeFMUstate": lambda s: _with_state(
        s, lambda state: s.fmu.freeFMUstate(s.fmu.deSerializeFMUstate(s.fmu.serializeFMUstate(state))))(),
    "fmi2DoStep": lambda s: s.fmu.doStep(0.0, H),
    "fmi2CancelStep": lambda s: s.fmu.cancelStep(),
    "fmi2GetStatus": lambda s: s.fmu.getStatus(fmi2DoStepStatus),
    "fmi2GetBooleanStatus": lambda s: s.fmu.getBooleanStatus(fmi2Terminated),
}


def _fixture(request, name):
    return request.getfixturevalue(name)


@pytest.mark.parametrize("fmu", FMUS)
@pytest.mark.parametrize("state", REACHABLE)
def test_each_call_is_allowed_exactly_in_the_states_of_the_standard(request, fmu, state):
    slave = Slave(_fixture(request, fmu), f"calls-{fmu}-{state}")
    try:
        for call, make in CALLS.items():
            slave.fmu.reset()  # back to instantiated (fmi2Reset itself is one of the calls tested)
            reach(slave, state)
            del slave.log[:]
            got = status(lambda: make(slave))  # noqa: B023 (called at once)
            want = expected_status(call, state)
            assert got == want, f"{call} in state {state}: status {got}, expected {want}: {slave.log}"
            if want == fmi2Error:
                refusals = [m for m in error_messages(slave) if call in m and f"state {state}" in m]
                assert len(refusals) == 1, (call, state, slave.log)
    finally:
        slave.free()


@pytest.mark.parametrize("fmu", FMUS)
@pytest.mark.parametrize("state", REACHABLE)
def test_each_variable_is_settable_exactly_where_its_causality_and_variability_allow(request, fmu, state):
    setters = {"Real": ("fmi2SetReal", "setReal", float), "Integer": ("fmi2SetInteger", "setInteger", int),
               "Enumeration": ("fmi2SetInteger", "setInteger", int),
               "Boolean": ("fmi2SetBoolean", "setBoolean", lambda start: start in (True, "true", "1", 1))}
    slave = Slave(_fixture(request, fmu), f"variables-{fmu}-{state}")
    try:
        reach(slave, state)
        for variable in slave.variables.values():
            call, method, convert = setters[variable.type]
            value = convert(variable.start) if variable.start is not None else convert(0)
            del slave.log[:]
            got = status(lambda: getattr(slave.fmu, method)([variable.valueReference], [value]))  # noqa: B023
            allowed = state in ALLOWED[call] and state in settable_in(variable.causality, variable.variability,
                                                                       variable.initial)
            assert got == (fmi2OK if allowed else fmi2Error), (variable.name, variable.causality, state, slave.log)
            if not allowed:
                named = [m for m in error_messages(slave) if call in m and f"state {state}" in m]
                assert len(named) == 1, (variable.name, state, slave.log)
                assert state not in ALLOWED[call] or variable.name in named[0], named
    finally:
        slave.free()


def test_the_plant_mass_cannot_be_changed_once_initialization_is_over(plant_dir):
    """fmi2SetReal of the fixed parameter m after fmi2ExitInitializationMode is refused: the FMU reads back
    the mass it steps with, and steps as an instance never asked."""
    slave, reference = Slave(plant_dir, "heavier"), Slave(plant_dir, "reference")
    m = slave.variables["m"].valueReference
    x = slave.variables["x"].valueReference
    thrust = [slave.variables[f"F{i}"].valueReference for i in range(1, 5)]
    try:
        for s in (slave, reference):
            s.initialize()
        with pytest.raises(FMICallException) as refused:
            slave.fmu.setReal([m], [80.0])
        assert refused.value.status == fmi2Error
        assert any("m (parameter, fixed)" in msg and "state stepComplete" in msg for msg in error_messages(slave))
        assert slave.fmu.getReal([m]) == reference.fmu.getReal([m]) == [40.0]
        for k in range(20):
            for s in (slave, reference):
                s.fmu.setReal(thrust, [30.0, 25.0, 30.0, 25.0])
                s.step(k * H, H)
        assert slave.fmu.getReal([x]) == reference.fmu.getReal([x])
    finally:
        slave.free()
        reference.free()
