/*
 * FMI 3.0 co-simulation entry points of a QAUV FMU, over the binding of its FMI 2.0 ones.
 *
 * Linked into the loader (loader.c, built with QAUV_FMI3 defined) of an FMU built with
 * `qauv build --fmi-version 3`. Every call goes to the same binding table (binding.h) as the
 * FMI 2.0 entry points, so the state machine, the fast Float64 path and the errors are those
 * of docs/binding.md; the instance is created with instantiateAs(3, ...), so its messages name
 * the FMI 3.0 calls and states. What this file adds (docs/fmi3.md):
 *
 * - the instance handle: the binding's component, the importer's logMessage callback (the
 *   binding's variadic FMI 2.0 logger is formatted here and passed on) and the independent
 *   variable `time`, value reference QAUV_TIME_VR, which the slaves do not hold;
 * - fmi3EnterInitializationMode = fmi2SetupExperiment + fmi2EnterInitializationMode;
 * - fmi3DoStep's outputs: no event, no termination, no early return, lastSuccessfulTime;
 * - fmi3Boolean (bool) arrays converted to and from fmi2Boolean (int);
 * - everything outside fixed-step co-simulation without events (model exchange, scheduled
 *   execution, event mode, clocks, intermediate updates, configuration mode, other types,
 *   arrays) refused with one line and fmi3Error.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "binding.h"

#ifndef QAUV_TIME_VR
#error "QAUV_TIME_VR (value reference of the independent variable time) must be defined"
#endif
#ifndef QAUV_N_STATES
#error "QAUV_N_STATES (number of continuous states, 0 for co-simulation only) must be defined"
#endif

typedef struct {
    fmi2Component inner;                 /* the binding's component */
    fmi2CallbackFunctions callbacks;     /* its logger formats into logMessage */
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
    char *name;
    fmi3Float64 time;                    /* the independent variable: start time, then each step's end or
                                          * the importer's fmi3SetTime */
    int me;                              /* instantiated for Model Exchange */
} Instance;

#define BINDING qauv_loaded_binding
#define INNER(instance) ((instance) != NULL ? ((Instance *)(instance))->inner : NULL)

static void say(fmi3InstanceEnvironment environment, fmi3LogMessageCallback log_message, fmi3Status status,
                const char *text)
{
    if (log_message != NULL) {
        log_message(environment, status, status == fmi3Fatal ? "logStatusFatal" : "logStatusError", text);
    }
}

/* The binding's FMI 2.0 logger: the message formatted, given to the importer's logMessage. */
static void forward_log(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    const Instance *w = (const Instance *)environment;
    char text[8192];
    va_list args;

    (void)name;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (w->log_message != NULL) {
        w->log_message(w->environment, (fmi3Status)(status <= fmi2Fatal ? status : fmi2Error), category, text);
    }
}

/* Log "<instance>: <call> <why>" as an error; fmi3Error. */
static fmi3Status refuse(fmi3Instance instance, const char *call, const char *why)
{
    const Instance *w = (const Instance *)instance;
    char line[512];

    if (w == NULL) {
        return fmi3Error;
    }
    snprintf(line, sizeof line, "%s: %s %s", w->name, call, why);
    say(w->environment, w->log_message, fmi3Error, line);
    return fmi3Error;
}

/* An instance of interface `type` over a binding component instantiated for an FMI 3.0 importer. */
static fmi3Instance instantiate(fmi3String instanceName, fmi2Type type, fmi3String instantiationToken,
                                fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    Instance *w;

    if ((w = (Instance *)calloc(1, sizeof *w)) == NULL
        || (w->name = strdup(instanceName != NULL ? instanceName : "")) == NULL) {
        free(w);
        return NULL;
    }
    w->environment = instanceEnvironment;
    w->log_message = logMessage;
    w->me = type == fmi2ModelExchange;
    w->callbacks.logger = forward_log;
    w->callbacks.allocateMemory = calloc;
    w->callbacks.freeMemory = free;
    w->callbacks.componentEnvironment = w;
    w->inner = BINDING->instantiateAs(3, instanceName, type, instantiationToken, resourcePath, &w->callbacks,
                                      visible, loggingOn);
    if (w->inner == NULL) {
        free(w->name);
        free(w);
        return NULL;
    }
    return w;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    char line[512];

    (void)earlyReturnAllowed, (void)requiredIntermediateVariables, (void)intermediateUpdate;
    if (BINDING == NULL) {
        say(instanceEnvironment, logMessage, fmi3Fatal, qauv_load_error);
        return NULL;
    }
    if (eventModeUsed || nRequiredIntermediateVariables > 0) {
        snprintf(line, sizeof line, "%s: fmi3InstantiateCoSimulation: %s: this FMU has no event mode and no "
                 "intermediate update (hasEventMode and providesIntermediateUpdate are false); expected %s",
                 instanceName != NULL ? instanceName : "", eventModeUsed ? "eventModeUsed = true"
                 : "required intermediate variables given", eventModeUsed ? "eventModeUsed = false" : "none");
        say(instanceEnvironment, logMessage, fmi3Error, line);
        return NULL;
    }
    return instantiate(instanceName, fmi2CoSimulation, instantiationToken, resourcePath, visible, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
#if QAUV_N_STATES > 0
    return instantiate(instanceName, fmi2ModelExchange, instantiationToken, resourcePath, visible, loggingOn,
                       instanceEnvironment, logMessage);
#else
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    say(instanceEnvironment, logMessage, fmi3Error,
        "fmi3InstantiateModelExchange: this FMU supports co-simulation only (it has no continuous states)");
    return NULL;
#endif
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    say(instanceEnvironment, logMessage, fmi3Error,
        "fmi3InstantiateScheduledExecution: this FMU supports co-simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *w = (Instance *)instance;

    if (w == NULL) {
        return;
    }
    BINDING->freeInstance(w->inner);
    free(w->name);
    free(w);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return (fmi3Status)BINDING->setDebugLogging(INNER(instance), loggingOn, nCategories, categories);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmi2Status status = BINDING->setupExperiment(INNER(instance), toleranceDefined, tolerance, startTime,
                                                 stopTimeDefined, stopTime);
    if (status > fmi2Warning) {
        return (fmi3Status)status;
    }
    ((Instance *)instance)->time = startTime;
    return (fmi3Status)BINDING->enterInitializationMode(INNER(instance));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return (fmi3Status)BINDING->exitInitializationMode(INNER(instance));
}

fmi3Status fmi3Terminate(fmi3Instance instance) { return (fmi3Status)BINDING->terminate(INNER(instance)); }

fmi3Status fmi3Reset(fmi3Instance instance)
{
    fmi2Status status = BINDING->reset(INNER(instance));
    if (status <= fmi2Warning) {
        ((Instance *)instance)->time = 0.0;
    }
    return (fmi3Status)status;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    Instance *w = (Instance *)instance;
    fmi2Status status;

    if (w == NULL) {
        return fmi3Error;
    }
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL
        || lastSuccessfulTime == NULL) {
        return refuse(instance, "fmi3DoStep:", "an output argument is NULL (eventHandlingNeeded, "
                      "terminateSimulation, earlyReturn, lastSuccessfulTime): expected four addresses");
    }
    status = BINDING->doStep(w->inner, currentCommunicationPoint, communicationStepSize,
                             noSetFMUStatePriorToCurrentPoint);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    if (status <= fmi2Warning) {
        w->time = currentCommunicationPoint + communicationStepSize;
    }
    *lastSuccessfulTime = w->time;
    return (fmi3Status)status;
}

/* ---- values ---------------------------------------------------------------------------------------- */

/* Arrays: every variable of these FMUs is a scalar, so nValues must equal nValueReferences. */
static int scalars(fmi3Instance instance, const char *call, size_t n_vr, size_t n_values)
{
    char why[160];

    if (n_vr == n_values) {
        return 1;
    }
    snprintf(why, sizeof why, "nValues = %zu for %zu value references: expected one value per value reference "
             "(this FMU has no arrays)", n_values, n_vr);
    refuse(instance, call, why);
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 values[],
                          size_t nValues)
{
    size_t i;
    fmi2Status status = fmi2OK;

    if (instance == NULL || !scalars(instance, "fmi3GetFloat64:", n, nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < n && vr[i] != QAUV_TIME_VR; i++) {
    }
    if (i == n) {
        return (fmi3Status)BINDING->getReal(INNER(instance), vr, n, values);
    }
    for (i = 0; i < n && status <= fmi2Warning; i++) { /* time among them: one at a time */
        if (vr[i] == QAUV_TIME_VR) {
            values[i] = ((Instance *)instance)->time;
        } else {
            status = BINDING->getReal(INNER(instance), &vr[i], 1, &values[i]);
        }
    }
    return (fmi3Status)status;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 values[],
                          size_t nValues)
{
    if (!scalars(instance, "fmi3SetFloat64:", n, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)BINDING->setReal(INNER(instance), vr, n, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Int32 values[],
                        size_t nValues)
{
    if (!scalars(instance, "fmi3GetInt32:", n, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)BINDING->getInteger(INNER(instance), vr, n, values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Int32 values[],
                        size_t nValues)
{
    if (!scalars(instance, "fmi3SetInt32:", n, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)BINDING->setInteger(INNER(instance), vr, n, values);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Boolean values[],
                          size_t nValues)
{
    fmi2Boolean *held;
    fmi2Status status;
    size_t i;

    if (!scalars(instance, "fmi3GetBoolean:", n, nValues)) {
        return fmi3Error;
    }
    if ((held = (fmi2Boolean *)calloc(n ? n : 1, sizeof *held)) == NULL) {
        return refuse(instance, "fmi3GetBoolean:", "out of memory");
    }
    status = BINDING->getBoolean(INNER(instance), vr, n, held);
    for (i = 0; status <= fmi2Warning && i < n; i++) {
        values[i] = held[i] != fmi2False;
    }
    free(held);
    return (fmi3Status)status;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Boolean values[],
                          size_t nValues)
{
    fmi2Boolean *held;
    fmi2Status status;
    size_t i;

    if (!scalars(instance, "fmi3SetBoolean:", n, nValues)) {
        return fmi3Error;
    }
    if ((held = (fmi2Boolean *)calloc(n ? n : 1, sizeof *held)) == NULL) {
        return refuse(instance, "fmi3SetBoolean:", "out of memory");
    }
    for (i = 0; i < n; i++) {
        held[i] = values[i] ? fmi2True : fmi2False;
    }
    status = BINDING->setBoolean(INNER(instance), vr, n, held);
    free(held);
    return (fmi3Status)status;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3String values[],
                         size_t nValues)
{
    if (!scalars(instance, "fmi3GetString:", n, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)BINDING->getString(INNER(instance), vr, n, values);
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3String values[],
                         size_t nValues)
{
    if (!scalars(instance, "fmi3SetString:", n, nValues)) {
        return fmi3Error;
    }
    return (fmi3Status)BINDING->setString(INNER(instance), vr, n, values);
}

/* The types these FMUs have no variable of. */
#define NO_VARIABLES(type, direction, constness)                                                              \
    fmi3Status fmi3##direction##type(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,              \
                                     constness fmi3##type values[], size_t nValues)                             \
    {                                                                                                           \
        (void)vr, (void)n, (void)values, (void)nValues;                                                         \
        return refuse(instance, "fmi3" #direction #type, "refused: this FMU has no " #type " variables");       \
    }
#define NO_VARIABLES_OF(type) NO_VARIABLES(type, Get, ) NO_VARIABLES(type, Set, const)
NO_VARIABLES_OF(Float32)
NO_VARIABLES_OF(Int8)
NO_VARIABLES_OF(UInt8)
NO_VARIABLES_OF(Int16)
NO_VARIABLES_OF(UInt16)
NO_VARIABLES_OF(UInt32)
NO_VARIABLES_OF(Int64)
NO_VARIABLES_OF(UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr, (void)n, (void)valueSizes, (void)values, (void)nValues;
    return refuse(instance, "fmi3GetBinary", "refused: this FMU has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr, (void)n, (void)valueSizes, (void)values, (void)nValues;
    return refuse(instance, "fmi3SetBinary", "refused: this FMU has no Binary variables");
}

/* ---- FMU state --------------------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    return (fmi3Status)BINDING->getFMUstate(INNER(instance), (fmi2FMUstate *)state);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    return (fmi3Status)BINDING->setFMUstate(INNER(instance), (fmi2FMUstate)state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    return (fmi3Status)BINDING->freeFMUstate(INNER(instance), (fmi2FMUstate *)state);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{
    return (fmi3Status)BINDING->serializedFMUstateSize(INNER(instance), (fmi2FMUstate)state, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte serializedState[], size_t size)
{
    return (fmi3Status)BINDING->serializeFMUstate(INNER(instance), (fmi2FMUstate)state, (fmi2Byte *)serializedState,
                                                  size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *state)
{
    return (fmi3Status)BINDING->deSerializeFMUstate(INNER(instance), (const fmi2Byte *)serializedState, size,
                                                    (fmi2FMUstate *)state);
}

/* ---- outside fixed-step co-simulation without events: refused ----------------------------------------- */

#define REFUSED(name, why, params) \
    fmi3Status name params { return refuse(instance, #name, "refused: " why); }
#define NO_EVENTS "this FMU has no event mode (hasEventMode=\"false\")"
#define NO_CLOCKS "this FMU has no clocks"

REFUSED(fmi3EnterStepMode, NO_EVENTS, (fmi3Instance instance))
REFUSED(fmi3EvaluateDiscreteStates, NO_EVENTS, (fmi3Instance instance))
REFUSED(fmi3EnterConfigurationMode, "this FMU has no structural parameters", (fmi3Instance instance))
REFUSED(fmi3ExitConfigurationMode, "this FMU has no structural parameters", (fmi3Instance instance))
REFUSED(fmi3GetClock, NO_CLOCKS, (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Clock v[]))
REFUSED(fmi3SetClock, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Clock v[]))
REFUSED(fmi3GetIntervalDecimal, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 i[],
         fmi3IntervalQualifier q[]))
REFUSED(fmi3GetIntervalFraction, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[],
         fmi3IntervalQualifier q[]))
REFUSED(fmi3GetShiftDecimal, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]))
REFUSED(fmi3GetShiftFraction, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[]))
REFUSED(fmi3SetIntervalDecimal, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 i[]))
REFUSED(fmi3SetIntervalFraction, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[],
         const fmi3UInt64 r[]))
REFUSED(fmi3SetShiftDecimal, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[]))
REFUSED(fmi3SetShiftFraction, NO_CLOCKS,
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[],
         const fmi3UInt64 r[]))
REFUSED(fmi3ActivateModelPartition, NO_CLOCKS,
        (fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime))
REFUSED(fmi3GetNumberOfVariableDependencies, "this FMU gives its dependencies in its model description only",
        (fmi3Instance instance, fmi3ValueReference vr, size_t *n))
REFUSED(fmi3GetVariableDependencies, "this FMU gives its dependencies in its model description only",
        (fmi3Instance instance, fmi3ValueReference dependent, size_t e[], fmi3ValueReference i[], size_t d[],
         fmi3DependencyKind k[], size_t n))
REFUSED(fmi3GetDirectionalDerivative, "this FMU provides no directional derivatives",
        (fmi3Instance instance, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,
         const fmi3Float64 seed[], size_t ns, fmi3Float64 sensitivity[], size_t nsens))
REFUSED(fmi3GetAdjointDerivative, "this FMU provides no adjoint derivatives",
        (fmi3Instance instance, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,
         const fmi3Float64 seed[], size_t ns, fmi3Float64 sensitivity[], size_t nsens))
REFUSED(fmi3GetOutputDerivatives, "this FMU provides no output derivatives (maxOutputDerivativeOrder 0)",
        (fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Int32 o[], fmi3Float64 v[],
         size_t nv))

/* ---- Model Exchange (docs/model-exchange.md §1): the binding's FMI 2.0 Model Exchange functions -------- */

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    if (instance != NULL && !((Instance *)instance)->me) {
        return refuse(instance, "fmi3EnterEventMode", "refused: " NO_EVENTS);
    }
    return (fmi3Status)BINDING->enterEventMode(INNER(instance));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    fmi2EventInfo info;
    fmi2Status status;

    if (instance != NULL && !((Instance *)instance)->me) {
        return refuse(instance, "fmi3UpdateDiscreteStates", "refused: " NO_EVENTS);
    }
    if (instance != NULL && (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL
                             || nominalsOfContinuousStatesChanged == NULL || valuesOfContinuousStatesChanged == NULL
                             || nextEventTimeDefined == NULL || nextEventTime == NULL)) {
        return refuse(instance, "fmi3UpdateDiscreteStates:", "an output argument is NULL: expected six addresses");
    }
    status = BINDING->newDiscreteStates(INNER(instance), &info);
    if (status <= fmi2Warning) {
        *discreteStatesNeedUpdate = info.newDiscreteStatesNeeded != fmi2False;
        *terminateSimulation = info.terminateSimulation != fmi2False;
        *nominalsOfContinuousStatesChanged = info.nominalsOfContinuousStatesChanged != fmi2False;
        *valuesOfContinuousStatesChanged = info.valuesOfContinuousStatesChanged != fmi2False;
        *nextEventTimeDefined = info.nextEventTimeDefined != fmi2False;
        *nextEventTime = info.nextEventTime;
    }
    return (fmi3Status)status;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return (fmi3Status)BINDING->enterContinuousTimeMode(INNER(instance));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    fmi2Boolean enter = fmi2False, terminate = fmi2False;
    fmi2Status status;

    if (instance != NULL && (enterEventMode == NULL || terminateSimulation == NULL)) {
        return refuse(instance, "fmi3CompletedIntegratorStep:", "an output argument is NULL: expected two addresses");
    }
    status = BINDING->completedIntegratorStep(INNER(instance), noSetFMUStatePriorToCurrentPoint, &enter, &terminate);
    if (status <= fmi2Warning) {
        *enterEventMode = enter != fmi2False;
        *terminateSimulation = terminate != fmi2False;
    }
    return (fmi3Status)status;
}

/* The independent variable follows the importer's time (fmi3GetFloat64 of `time`). */
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    fmi2Status status = BINDING->setTime(INNER(instance), time);

    if (status <= fmi2Warning) {
        ((Instance *)instance)->time = time;
    }
    return (fmi3Status)status;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t n)
{
    return (fmi3Status)BINDING->setContinuousStates(INNER(instance), x, n);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t n)
{
    return (fmi3Status)BINDING->getDerivatives(INNER(instance), derivatives, n);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 indicators[], size_t n)
{
    return (fmi3Status)BINDING->getEventIndicators(INNER(instance), indicators, n);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n)
{
    return (fmi3Status)BINDING->getContinuousStates(INNER(instance), x, n);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t n)
{
    return (fmi3Status)BINDING->getNominalsOfContinuousStates(INNER(instance), nominals, n);
}

/* No event indicators: the plant has no discontinuity (docs/model-exchange.md §1). */
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n)
{
    if (instance == NULL || n == NULL) {
        return instance == NULL ? fmi3Error
                                : refuse(instance, "fmi3GetNumberOfEventIndicators:", "nEventIndicators is NULL");
    }
    *n = 0;
    return fmi3OK;
}

/* QAUV_N_STATES: the ContinuousStateDerivative elements of the model description (0 for co-simulation only). */
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n)
{
    if (instance == NULL || n == NULL) {
        return instance == NULL ? fmi3Error
                                : refuse(instance, "fmi3GetNumberOfContinuousStates:", "nContinuousStates is NULL");
    }
    *n = QAUV_N_STATES;
    return fmi3OK;
}
