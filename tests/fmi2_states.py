"""The FMI 2.0 co-simulation state machine as data, written from the standard (FMI 2.0.4, §4.2.4: the
state machine of the co-simulation calling sequence and its table of the functions allowed in each state,
with the notes on fmi2SetXXX; the causality/variability/initial rules of §2.2.7), for the tests of
fmus/native/binding.c (docs/binding.md).

States the FMUs built here cannot reach are listed, so that the table stays the standard's:
stepInProgress and stepCanceled need an asynchronous fmi2DoStep (never offered), fatal is never reported,
stepFailed needs a fmi2DoStep that returns fmi2Discard (never returned: a refused step is fmi2Error with
the state kept).
"""
from fmpy.fmi2 import fmi2Error, fmi2OK

INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_IN_PROGRESS, STEP_FAILED, STEP_CANCELED, TERMINATED, ERROR = (
    "instantiated", "initializationMode", "stepComplete", "stepInProgress", "stepFailed", "stepCanceled",
    "terminated", "error")
#: The states our FMUs can be in (see the module docstring).
REACHABLE = (INSTANTIATED, INITIALIZATION, STEP_COMPLETE, TERMINATED, ERROR)

_EVERY_STATE_BUT_ASYNC_AND_FATAL = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, STEP_CANCELED,
                                    TERMINATED, ERROR}
_GET = {INITIALIZATION, STEP_COMPLETE, STEP_FAILED, STEP_CANCELED, TERMINATED, ERROR}
_SET = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE}
_STATUS = {STEP_COMPLETE, STEP_IN_PROGRESS, STEP_FAILED, TERMINATED}

#: FMI function -> the states it may be called in (the table of §4.2.4, co-simulation columns).
ALLOWED = {
    "fmi2SetDebugLogging": _EVERY_STATE_BUT_ASYNC_AND_FATAL | {STEP_IN_PROGRESS},
    "fmi2SetupExperiment": {INSTANTIATED},
    "fmi2EnterInitializationMode": {INSTANTIATED},
    "fmi2ExitInitializationMode": {INITIALIZATION},
    "fmi2Terminate": {STEP_COMPLETE, STEP_FAILED},
    "fmi2Reset": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
    "fmi2GetReal": _GET, "fmi2GetInteger": _GET, "fmi2GetBoolean": _GET, "fmi2GetString": _GET,
    "fmi2SetReal": _SET, "fmi2SetInteger": _SET, "fmi2SetBoolean": _SET, "fmi2SetString": _SET,
    "fmi2GetFMUstate": _EVERY_STATE_BUT_ASYNC_AND_FATAL, "fmi2SetFMUstate": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
    "fmi2FreeFMUstate": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
    "fmi2SerializedFMUstateSize": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
    "fmi2SerializeFMUstate": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
    "fmi2DeSerializeFMUstate": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
    "fmi2DoStep": {STEP_COMPLETE},
    "fmi2CancelStep": {STEP_IN_PROGRESS},
    "fmi2GetStatus": _STATUS, "fmi2GetBooleanStatus": _STATUS,
    "fmi2FreeInstance": _EVERY_STATE_BUT_ASYNC_AND_FATAL,
}

#: FMI function -> the state after it succeeded (absent: unchanged; None: the state of the FMU state set).
NEXT = {
    "fmi2EnterInitializationMode": INITIALIZATION,
    "fmi2ExitInitializationMode": STEP_COMPLETE,
    "fmi2Terminate": TERMINATED,
    "fmi2Reset": INSTANTIATED,
    "fmi2SetFMUstate": None,
}


def default_initial(causality, variability):
    """The `initial` a variable has when its description gives none (§2.2.7, the table of initial)."""
    if causality == "parameter":
        return "exact"
    if causality in ("input", "independent"):
        return None  # initial is not allowed for them
    if causality == "calculatedParameter":
        return "calculated"
    return "exact" if variability == "constant" else "calculated"


def settable_in(causality, variability, initial):
    """The states in which fmi2SetXXX may write a variable: the notes of §4.2.4 on fmi2SetXXX.

    Instantiated: variability not constant and initial exact or approx (an input too, whose start is
    required); initializationMode: variability not constant and initial exact, or causality input;
    stepComplete: a tunable parameter, or an input. A calculated parameter, an output computed by the FMU
    (initial calculated) or a constant: never.
    """
    if variability == "constant" or causality == "calculatedParameter":
        return set()
    initial = initial or default_initial(causality, variability)
    states = set()
    if causality == "input" or initial in ("exact", "approx"):
        states.add(INSTANTIATED)
    if causality == "input" or initial == "exact":
        states.add(INITIALIZATION)
    if causality == "input" or (causality == "parameter" and variability == "tunable"):
        states.add(STEP_COMPLETE)
    return states


def expected_status(call, state):
    """fmi2OK for a call allowed in `state` with valid arguments, else fmi2Error."""
    return fmi2OK if state in ALLOWED[call] else fmi2Error
