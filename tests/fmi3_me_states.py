"""The FMI 3.0 Model Exchange calling sequence as data, for the Model Exchange calls of fmus/native/fmi3.c
(docs/model-exchange.md §2): FMI 3.0.1 §3.2.1 (the states of Model Exchange and the functions allowed in
each), as the Modelica Reference FMUs enforce it (their src/fmi3Functions.c call masks).

The Get/Set calls, common to co-simulation, are left to the co-simulation tests (tests/fmus/test_fmi3.py).
Only the states our plant reaches.
"""
INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED = (
    "Instantiated", "InitializationMode", "EventMode", "ContinuousTimeMode", "Terminated")
REACHABLE = (INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED)
_EVALUATED = {INITIALIZATION, EVENT, CONTINUOUS, TERMINATED}

#: Model Exchange function -> the states it may be called in.
ALLOWED = {
    "fmi3EnterInitializationMode": {INSTANTIATED},
    "fmi3ExitInitializationMode": {INITIALIZATION},
    "fmi3Terminate": {EVENT, CONTINUOUS},
    "fmi3EnterEventMode": {CONTINUOUS},
    "fmi3UpdateDiscreteStates": {EVENT},
    "fmi3EnterContinuousTimeMode": {EVENT},
    "fmi3CompletedIntegratorStep": {CONTINUOUS},
    "fmi3SetTime": {EVENT, CONTINUOUS},
    "fmi3SetContinuousStates": {CONTINUOUS},
    "fmi3GetEventIndicators": _EVALUATED,
    "fmi3GetContinuousStates": _EVALUATED,
    "fmi3GetContinuousStateDerivatives": _EVALUATED,
    "fmi3GetNominalsOfContinuousStates": _EVALUATED,
}

#: Where our plant refuses what the standard allows (docs/model-exchange.md §2): the derivatives in
#: Initialization Mode, where the model has not been started yet.
NOT_SUPPORTED = {("fmi3GetContinuousStateDerivatives", INITIALIZATION)}
