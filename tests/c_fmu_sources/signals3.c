/*
 * Signals3: an FMI 3.0 co-simulation test FMU in C with inputs and outputs of the FMI 3.0 types the master
 * exchanges (Float64, Float32, Int8, Int32, Int64, UInt64, an Enumeration, Boolean, String), an
 * independent variable, and termination and early return on request.
 *
 * At each step t -> t + h the outputs are computed from the inputs at its start: r_out = 2 r_in,
 * i_out = i_in + steps, b_out = not b_in, s_out = label + s_in, i64_out = i64_in + i64_step steps,
 * u64_out = u64_in + steps (modulo 2^64), i8_out = -i8_in (wrapping: -128 stays -128),
 * f32_out = f32_in / 3 (in float32), e_out = e_in; steps counts the steps. i64_in and u64_in start
 * beyond 2^53 (2^53 + 1, 2^63 + 1), which no float64 holds. When stop_at (>= 0) lies in (t, t + h],
 * fmi3DoStep sets terminateSimulation with lastSuccessfulTime = stop_at (status ok when stop_at is the
 * step's end, discard inside the step); when early_at does, it returns ok with earlyReturn set and
 * lastSuccessfulTime = early_at, although the importer did not allow it. Every other function of
 * FMI 3.0 exists (fmpy binds them all) and returns fmi3Error.
 * Built by tests/c_fmus.py with the FMI 3.0 headers of fmus/native/fmi3/.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

enum { TIME, R_IN, R_OUT, I_IN, I_OUT, B_IN, B_OUT, S_IN, S_OUT, LABEL, STOP_AT, STEPS, I64_IN, I64_OUT, I64_STEP,
       U64_IN, U64_OUT, I8_IN, I8_OUT, F32_IN, F32_OUT, E_IN, E_OUT, EARLY_AT, N_VR };

typedef struct {
    double time, r_in, r_out, stop_at, early_at;
    int32_t i_in, i_out, steps;
    int64_t i64_in, i64_out, i64_step, e_in, e_out;
    uint64_t u64_in, u64_out;
    int8_t i8_in, i8_out;
    float f32_in, f32_out;
    bool b_in, b_out;
    char s_in[128], s_out[256], label[128];
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
} Model;

static fmi3Status fail(Model *m, const char *what)
{
    if (m != NULL && m->log != NULL) {
        m->log(m->environment, fmi3Error, "logStatusError", what);
    }
    return fmi3Error;
}

static void outputs(Model *m)
{
    m->r_out = 2.0 * m->r_in;
    m->i_out = m->i_in + m->steps;
    m->b_out = !m->b_in;
    snprintf(m->s_out, sizeof m->s_out, "%s%s", m->label, m->s_in);
    m->i64_out = m->i64_in + m->i64_step * m->steps;
    m->u64_out = m->u64_in + (uint64_t)m->steps;
    m->i8_out = (int8_t)(m->i8_in == INT8_MIN ? INT8_MIN : -m->i8_in);
    m->f32_out = m->f32_in / 3.0f;
    m->e_out = m->e_in;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update)
{
    Model *m = calloc(1, sizeof *m);
    (void)name, (void)token, (void)resources, (void)visible, (void)loggingOn, (void)eventModeUsed;
    (void)earlyReturnAllowed, (void)required, (void)nRequired, (void)update;
    if (m == NULL) {
        return NULL;
    }
    m->environment = environment;
    m->log = log;
    m->stop_at = m->early_at = -1.0;
    m->i64_in = 9007199254740993LL;
    m->i64_step = 1;
    m->u64_in = 9223372036854775809ULL;
    m->e_in = 1;
    strcpy(m->label, "got ");
    outputs(m);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    ((Model *)instance)->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    outputs((Model *)instance);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    Model *m = (Model *)instance;
    (void)noSetPrior;
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    outputs(m);
    m->steps++;
    if (m->stop_at >= 0.0 && m->stop_at > t && m->stop_at <= t + h) {
        m->time = *lastSuccessfulTime = m->stop_at;
        *terminateSimulation = fmi3True;
        m->log(m->environment, fmi3OK, "logAll", "stop_at reached");
        return m->stop_at < t + h ? fmi3Discard : fmi3OK;
    }
    if (m->early_at >= 0.0 && m->early_at > t && m->early_at <= t + h) {
        m->time = *lastSuccessfulTime = m->early_at;
        *terminateSimulation = fmi3False;
        *earlyReturn = fmi3True;
        return fmi3OK;
    }
    m->time = *lastSuccessfulTime = t + h;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

static double *float64(Model *m, fmi3ValueReference vr)
{
    switch (vr) {
    case TIME: return &m->time;
    case R_IN: return &m->r_in;
    case R_OUT: return &m->r_out;
    case STOP_AT: return &m->stop_at;
    case EARLY_AT: return &m->early_at;
    default: return NULL;
    }
}

static int32_t *int32(Model *m, fmi3ValueReference vr)
{
    return vr == I_IN ? &m->i_in : vr == I_OUT ? &m->i_out : vr == STEPS ? &m->steps : NULL;
}

static int64_t *int64(Model *m, fmi3ValueReference vr)
{
    switch (vr) {
    case I64_IN: return &m->i64_in;
    case I64_OUT: return &m->i64_out;
    case I64_STEP: return &m->i64_step;
    case E_IN: return &m->e_in;
    case E_OUT: return &m->e_out;
    default: return NULL;
    }
}

static uint64_t *uint64(Model *m, fmi3ValueReference vr) { return vr == U64_IN ? &m->u64_in : vr == U64_OUT ? &m->u64_out : NULL; }

static int8_t *int8(Model *m, fmi3ValueReference vr) { return vr == I8_IN ? &m->i8_in : vr == I8_OUT ? &m->i8_out : NULL; }

static float *float32(Model *m, fmi3ValueReference vr) { return vr == F32_IN ? &m->f32_in : vr == F32_OUT ? &m->f32_out : NULL; }

static bool *boolean(Model *m, fmi3ValueReference vr) { return vr == B_IN ? &m->b_in : vr == B_OUT ? &m->b_out : NULL; }

static char *string(Model *m, fmi3ValueReference vr)
{
    return vr == S_IN ? m->s_in : vr == S_OUT ? m->s_out : vr == LABEL ? m->label : NULL;
}

/* fmi3Get/Set<Type> of the accessor `access` (a pointer per value reference, NULL: no such variable). */
#define ACCESSORS(Type, type, access)                                                                          \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, type values[],    \
                             size_t nValues)                                                                  \
    {                                                                                                         \
        (void)nValues;                                                                                        \
        for (size_t i = 0; i < n; i++) {                                                                      \
            type *value = access((Model *)instance, vr[i]);                                                   \
            if (value == NULL) {                                                                              \
                return fail((Model *)instance, "fmi3Get" #Type ": unknown value reference");                  \
            }                                                                                                 \
            values[i] = *value;                                                                               \
        }                                                                                                     \
        return fmi3OK;                                                                                        \
    }                                                                                                         \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,                  \
                             const type values[], size_t nValues)                                             \
    {                                                                                                         \
        (void)nValues;                                                                                        \
        for (size_t i = 0; i < n; i++) {                                                                      \
            type *value = access((Model *)instance, vr[i]);                                                   \
            if (value == NULL) {                                                                              \
                return fail((Model *)instance, "fmi3Set" #Type ": unknown value reference");                  \
            }                                                                                                 \
            *value = values[i];                                                                               \
        }                                                                                                     \
        return fmi3OK;                                                                                        \
    }
ACCESSORS(Float64, fmi3Float64, float64)
ACCESSORS(Int32, fmi3Int32, int32)
ACCESSORS(Boolean, fmi3Boolean, boolean)
ACCESSORS(Int64, fmi3Int64, int64)
ACCESSORS(UInt64, fmi3UInt64, uint64)
ACCESSORS(Int8, fmi3Int8, int8)
ACCESSORS(Float32, fmi3Float32, float32)

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3String values[],
                         size_t nValues)
{
    (void)nValues;
    for (size_t i = 0; i < n; i++) {
        if ((values[i] = string((Model *)instance, vr[i])) == NULL) {
            return fail((Model *)instance, "fmi3GetString: unknown value reference");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3String values[],
                         size_t nValues)
{
    (void)nValues;
    for (size_t i = 0; i < n; i++) {
        char *held = string((Model *)instance, vr[i]);
        if (held == NULL || vr[i] == S_OUT) {
            return fail((Model *)instance, "fmi3SetString: not a settable String");
        }
        snprintf(held, 128, "%s", values[i]);
    }
    return fmi3OK;
}

/* Everything else: fmi3Error. The parameter lists are FMI 3.0's (fmi3FunctionTypes.h). */
#define NONE(name, params) \
    fmi3Status name params { return fail(NULL, #name); }
#define NO_TYPE(Type, type)                                                                                   \
    NONE(fmi3Get##Type, (fmi3Instance i, const fmi3ValueReference v[], size_t n, type x[], size_t m))          \
    NONE(fmi3Set##Type, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const type x[], size_t m))
NO_TYPE(UInt8, fmi3UInt8)
NO_TYPE(Int16, fmi3Int16)
NO_TYPE(UInt16, fmi3UInt16)
NO_TYPE(UInt32, fmi3UInt32)
NONE(fmi3GetBinary, (fmi3Instance i, const fmi3ValueReference v[], size_t n, size_t s[], fmi3Binary x[], size_t m))
NONE(fmi3SetBinary, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const size_t s[], const fmi3Binary x[],
                     size_t m))
NONE(fmi3GetClock, (fmi3Instance i, const fmi3ValueReference v[], size_t n, fmi3Clock x[]))
NONE(fmi3SetClock, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const fmi3Clock x[]))
NONE(fmi3SetDebugLogging, (fmi3Instance i, fmi3Boolean on, size_t n, const fmi3String c[]))
NONE(fmi3EnterEventMode, (fmi3Instance i))
NONE(fmi3Reset, (fmi3Instance i))
NONE(fmi3GetNumberOfVariableDependencies, (fmi3Instance i, fmi3ValueReference v, size_t *n))
NONE(fmi3GetVariableDependencies, (fmi3Instance i, fmi3ValueReference v, size_t e[], fmi3ValueReference d[],
                                   size_t k[], fmi3DependencyKind kind[], size_t n))
NONE(fmi3GetFMUState, (fmi3Instance i, fmi3FMUState *s))
NONE(fmi3SetFMUState, (fmi3Instance i, fmi3FMUState s))
NONE(fmi3FreeFMUState, (fmi3Instance i, fmi3FMUState *s))
NONE(fmi3SerializedFMUStateSize, (fmi3Instance i, fmi3FMUState s, size_t *n))
NONE(fmi3SerializeFMUState, (fmi3Instance i, fmi3FMUState s, fmi3Byte b[], size_t n))
NONE(fmi3DeserializeFMUState, (fmi3Instance i, const fmi3Byte b[], size_t n, fmi3FMUState *s))
NONE(fmi3GetDirectionalDerivative, (fmi3Instance i, const fmi3ValueReference u[], size_t nu,
                                    const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns,
                                    fmi3Float64 r[], size_t nr))
NONE(fmi3GetAdjointDerivative, (fmi3Instance i, const fmi3ValueReference u[], size_t nu,
                                const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns,
                                fmi3Float64 r[], size_t nr))
NONE(fmi3EnterConfigurationMode, (fmi3Instance i))
NONE(fmi3ExitConfigurationMode, (fmi3Instance i))
NONE(fmi3GetIntervalDecimal, (fmi3Instance i, const fmi3ValueReference v[], size_t n, fmi3Float64 x[],
                              fmi3IntervalQualifier q[]))
NONE(fmi3GetIntervalFraction, (fmi3Instance i, const fmi3ValueReference v[], size_t n, fmi3UInt64 c[],
                               fmi3UInt64 r[], fmi3IntervalQualifier q[]))
NONE(fmi3GetShiftDecimal, (fmi3Instance i, const fmi3ValueReference v[], size_t n, fmi3Float64 x[]))
NONE(fmi3GetShiftFraction, (fmi3Instance i, const fmi3ValueReference v[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[]))
NONE(fmi3SetIntervalDecimal, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const fmi3Float64 x[]))
NONE(fmi3SetIntervalFraction, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const fmi3UInt64 c[],
                               const fmi3UInt64 r[]))
NONE(fmi3SetShiftDecimal, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const fmi3Float64 x[]))
NONE(fmi3SetShiftFraction, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const fmi3UInt64 c[],
                            const fmi3UInt64 r[]))
NONE(fmi3EvaluateDiscreteStates, (fmi3Instance i))
NONE(fmi3UpdateDiscreteStates, (fmi3Instance i, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *c, fmi3Boolean *d,
                                fmi3Boolean *e, fmi3Float64 *f))
NONE(fmi3EnterContinuousTimeMode, (fmi3Instance i))
NONE(fmi3CompletedIntegratorStep, (fmi3Instance i, fmi3Boolean a, fmi3Boolean *b, fmi3Boolean *c))
NONE(fmi3SetTime, (fmi3Instance i, fmi3Float64 t))
NONE(fmi3SetContinuousStates, (fmi3Instance i, const fmi3Float64 x[], size_t n))
NONE(fmi3GetContinuousStateDerivatives, (fmi3Instance i, fmi3Float64 x[], size_t n))
NONE(fmi3GetEventIndicators, (fmi3Instance i, fmi3Float64 x[], size_t n))
NONE(fmi3GetContinuousStates, (fmi3Instance i, fmi3Float64 x[], size_t n))
NONE(fmi3GetNominalsOfContinuousStates, (fmi3Instance i, fmi3Float64 x[], size_t n))
NONE(fmi3GetNumberOfEventIndicators, (fmi3Instance i, size_t *n))
NONE(fmi3GetNumberOfContinuousStates, (fmi3Instance i, size_t *n))
NONE(fmi3EnterStepMode, (fmi3Instance i))
NONE(fmi3GetOutputDerivatives, (fmi3Instance i, const fmi3ValueReference v[], size_t n, const fmi3Int32 o[],
                                fmi3Float64 x[], size_t m))
NONE(fmi3ActivateModelPartition, (fmi3Instance i, fmi3ValueReference c, fmi3Float64 t))

fmi3Instance fmi3InstantiateModelExchange(fmi3String a, fmi3String b, fmi3String c, fmi3Boolean d, fmi3Boolean e,
                                          fmi3InstanceEnvironment f, fmi3LogMessageCallback g)
{
    (void)a, (void)b, (void)c, (void)d, (void)e, (void)f, (void)g;
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String a, fmi3String b, fmi3String c, fmi3Boolean d,
                                               fmi3Boolean e, fmi3InstanceEnvironment f, fmi3LogMessageCallback g,
                                               fmi3ClockUpdateCallback h, fmi3LockPreemptionCallback k,
                                               fmi3UnlockPreemptionCallback l)
{
    (void)a, (void)b, (void)c, (void)d, (void)e, (void)f, (void)g, (void)h, (void)k, (void)l;
    return NULL;
}
