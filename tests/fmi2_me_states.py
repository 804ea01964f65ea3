"""The FMI 2.0 Model Exchange state machine as data, written from the standard (FMI 2.0.4, §3.2.3: the
calling sequence of a Model Exchange FMU and its table of the functions allowed in each state), for the tests
of the Model Exchange interface of fmus/native/binding.c (docs/model-exchange.md).

Only the states our plant reaches: fatal is never reported; error through a refused
fmi2ExitInitializationMode (tests/fmus/test_fmu_states.py drives the co-simulation table).
"""
INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED = (
    "instantiated", "initializationMode", "eventMode", "continuousTimeMode", "terminated")
REACHABLE = (INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED)

#: Model Exchange function -> the states it may be called in (the table of §3.2.3).
ALLOWED = {
    "fmi2SetupExperiment": {INSTANTIATED},
    "fmi2EnterInitializationMode": {INSTANTIATED},
    "fmi2ExitInitializationMode": {INITIALIZATION},
    "fmi2Terminate": {EVENT, CONTINUOUS},
    "fmi2GetReal": {INITIALIZATION, EVENT, CONTINUOUS, TERMINATED},
    "fmi2SetReal (an input)": {INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS},
    "fmi2SetReal (a fixed parameter)": {INSTANTIATED, INITIALIZATION},
    "fmi2EnterEventMode": {EVENT, CONTINUOUS},
    "fmi2NewDiscreteStates": {EVENT},
    "fmi2EnterContinuousTimeMode": {EVENT},
    "fmi2CompletedIntegratorStep": {CONTINUOUS},
    "fmi2SetTime": {EVENT, CONTINUOUS},
    "fmi2SetContinuousStates": {CONTINUOUS},
    "fmi2GetEventIndicators": {INITIALIZATION, EVENT, CONTINUOUS, TERMINATED},
    "fmi2GetContinuousStates": {INITIALIZATION, EVENT, CONTINUOUS, TERMINATED},
    "fmi2GetDerivatives": {EVENT, CONTINUOUS, TERMINATED},
    "fmi2GetNominalsOfContinuousStates": {INSTANTIATED, EVENT, CONTINUOUS, TERMINATED},
}

#: Model Exchange function -> the state after it succeeded (absent: unchanged).
NEXT = {
    "fmi2EnterInitializationMode": INITIALIZATION,
    "fmi2ExitInitializationMode": EVENT,
    "fmi2Terminate": TERMINATED,
    "fmi2EnterEventMode": EVENT,
    "fmi2EnterContinuousTimeMode": CONTINUOUS,
}
