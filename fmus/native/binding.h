/*
 * The table of FMI 2.0 co-simulation and Model Exchange functions that binding.c implements and
 * loader.c forwards to: the one interface between the two libraries of a QAUV FMU.
 * An FMI 3.0 FMU's loader (fmi3.c) calls the same table, through instantiateAs(3, ...):
 * the instance then checks calls and logs them under their FMI 3.0 names and states.
 */
#ifndef QAUV_BINDING_H
#define QAUV_BINDING_H

#include "fmi2Functions.h"

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetDebugLoggingTYPE *setDebugLogging;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2GetStringTYPE *getString;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *deSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *getDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2DoStepTYPE *doStep;
    fmi2CancelStepTYPE *cancelStep;
    fmi2GetStatusTYPE *getStatus;
    fmi2GetRealStatusTYPE *getRealStatus;
    fmi2GetIntegerStatusTYPE *getIntegerStatus;
    fmi2GetBooleanStatusTYPE *getBooleanStatus;
    fmi2GetStringStatusTYPE *getStringStatus;
    /* fmi2Instantiate for an importer of FMI version `fmi_version` (2 or 3): its messages name the calls
     * and states of that version. */
    fmi2Component (*instantiateAs)(int fmi_version, fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                   fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                   fmi2Boolean visible, fmi2Boolean loggingOn);
    /* Model Exchange (docs/model-exchange.md) */
    fmi2EnterEventModeTYPE *enterEventMode;
    fmi2NewDiscreteStatesTYPE *newDiscreteStates;
    fmi2EnterContinuousTimeModeTYPE *enterContinuousTimeMode;
    fmi2CompletedIntegratorStepTYPE *completedIntegratorStep;
    fmi2SetTimeTYPE *setTime;
    fmi2SetContinuousStatesTYPE *setContinuousStates;
    fmi2GetDerivativesTYPE *getDerivatives;
    fmi2GetEventIndicatorsTYPE *getEventIndicators;
    fmi2GetContinuousStatesTYPE *getContinuousStates;
    fmi2GetNominalsOfContinuousStatesTYPE *getNominalsOfContinuousStates;
} Binding;

/* The loader's (loader.c) binding table, NULL when it could not load; then qauv_load_error says why. */
extern const Binding *qauv_loaded_binding;
extern char qauv_load_error[8192];

/* Exported by the binding library: its table, valid for the life of the process. */
typedef const Binding *QauvBindingFunction(void);

#endif
