/*
 * Signals: an FMI 2.0 co-simulation FMU in C with a variable of every type,
 * a direct feedthrough, and parameters that make it end the run or refuse a
 * step, for the master's tests (tests/cosim/test_master_signals.py).
 *
 * At exitInitializationMode and at the end of every fmi2DoStep(t, h) it
 * samples its inputs as they were at the start of the step (at initialization:
 * as they are then) and holds:
 *   r_out = 2 r_in,  i_out = i_in + steps,  e_out = e_in,  b_out = not b_in,
 *   s_out = label followed by s_in,  clock = the time reached,  steps = steps taken.
 * r_direct = 3 r_in + i_in is computed whenever it is read (direct feedthrough).
 *
 * stop_at >= 0: a step that would pass stop_at goes only to stop_at, samples
 * there and returns fmi2Discard with fmi2Terminated true and
 * fmi2LastSuccessfulTime = stop_at (the FMU ended the simulation).
 * discard_at >= 0: a step that would pass discard_at returns fmi2Discard with
 * fmi2Terminated false and changes nothing.
 * warn_from >= 0: every step that ends past warn_from does its work as usual,
 * logs a warning and returns fmi2Warning, and so do fmi2GetReal and fmi2SetReal
 * once the time reached is past it.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { R_IN, R_OUT, R_DIRECT, CLOCK, STOP_AT, DISCARD_AT, WARN_FROM, N_REALS };
enum { I_IN, I_OUT, STEPS, E_IN, E_OUT, N_INTEGERS };
enum { B_IN, B_OUT, N_BOOLEANS };
enum { S_IN, S_OUT, LABEL, N_STRINGS };
#define TEXT 256

typedef struct {
    double r[N_REALS];
    fmi2Integer i[N_INTEGERS];
    fmi2Boolean b[N_BOOLEANS];
    char s[N_STRINGS][TEXT];
    double last_successful_time;
    fmi2Boolean terminated;
    fmi2CallbackFunctions callbacks;
    char *name;
} Signals;

static void log_message(Signals *m, fmi2Status status, const char *format, ...)
{
    char message[512];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    m->callbacks.logger(m->callbacks.componentEnvironment, m->name, status,
                        status == fmi2OK ? "logAll" : "logStatusDiscard", "%s", message);
}

static void sample(Signals *m, double time)
{
    m->r[R_OUT] = 2 * m->r[R_IN];
    m->r[CLOCK] = time;
    m->i[I_OUT] = m->i[I_IN] + m->i[STEPS];
    m->i[E_OUT] = m->i[E_IN];
    m->b[B_OUT] = m->b[B_IN] ? fmi2False : fmi2True;
    snprintf(m->s[S_OUT], TEXT, "%s%s", m->s[LABEL], m->s[S_IN]);
}

/* Whether the time reached is past warn_from. */
static int warning(const Signals *m) { return m->r[WARN_FROM] >= 0 && m->last_successful_time > m->r[WARN_FROM]; }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging)
{
    (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || strcmp(guid, "{8c4e2a61-signals-fmu-test-0001}") != 0) return NULL;
    Signals *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->r[STOP_AT] = m->r[DISCARD_AT] = m->r[WARN_FROM] = -1;
    m->i[E_IN] = 1;
    strcpy(m->s[LABEL], "got ");
    m->callbacks = *callbacks;
    m->name = strdup(name);
    sample(m, 0.0);
    return m;
}

void fmi2FreeInstance(fmi2Component c)
{
    Signals *m = c;
    if (m) { free(m->name); free(m); }
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[])
{
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    ((Signals *)c)->last_successful_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Signals *m = c;
    sample(m, m->last_successful_time);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior)
{
    Signals *m = c;
    const double end = t + h, eps = 1e-12 * (1 + (t < 0 ? -t : t));
    (void)no_set_prior;
    if (m->terminated) {
        log_message(m, fmi2Error, "fmi2DoStep at t = %g s after the FMU ended the simulation", t);
        return fmi2Error;
    }
    if (m->r[DISCARD_AT] >= 0 && end > m->r[DISCARD_AT] + eps) {
        log_message(m, fmi2Discard, "cannot step from t = %g s past discard_at = %g s", t, m->r[DISCARD_AT]);
        return fmi2Discard;
    }
    m->i[STEPS]++;
    if (m->r[STOP_AT] >= 0 && end > m->r[STOP_AT] + eps) {
        sample(m, m->r[STOP_AT]);
        m->last_successful_time = m->r[STOP_AT];
        m->terminated = fmi2True;
        log_message(m, fmi2Discard, "reached stop_at = %g s: simulation ended", m->r[STOP_AT]);
        return fmi2Discard;
    }
    sample(m, end);
    m->last_successful_time = end;
    if (warning(m)) {
        log_message(m, fmi2Warning, "stepped past warn_from = %g s", m->r[WARN_FROM]);
        return fmi2Warning;
    }
    return fmi2OK;
}

#define CHECK(limit) for (size_t k = 0; k < n; k++) if (vr[k] >= (limit)) return fmi2Error

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Signals *m = c;
    CHECK(N_REALS);
    m->r[R_DIRECT] = 3 * m->r[R_IN] + m->i[I_IN];
    for (size_t k = 0; k < n; k++) value[k] = m->r[vr[k]];
    return warning(m) ? fmi2Warning : fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    CHECK(N_INTEGERS);
    for (size_t k = 0; k < n; k++) value[k] = ((Signals *)c)->i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    CHECK(N_BOOLEANS);
    for (size_t k = 0; k < n; k++) value[k] = ((Signals *)c)->b[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    CHECK(N_STRINGS);
    for (size_t k = 0; k < n; k++) value[k] = ((Signals *)c)->s[vr[k]];
    return fmi2OK;
}

/* Settable: the inputs and the parameters. */
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    CHECK(N_REALS);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != R_IN && vr[k] != STOP_AT && vr[k] != DISCARD_AT && vr[k] != WARN_FROM) return fmi2Error;
        ((Signals *)c)->r[vr[k]] = value[k];
    }
    return warning(c) ? fmi2Warning : fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    Signals *m = c;
    CHECK(N_INTEGERS);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != I_IN && vr[k] != E_IN) return fmi2Error;
        if (vr[k] == E_IN && (value[k] < 1 || value[k] > 3)) {
            log_message(m, fmi2Error, "e_in = %d: expected a Level (1, 2 or 3)", (int)value[k]);
            return fmi2Error;
        }
        m->i[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    CHECK(N_BOOLEANS);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != B_IN) return fmi2Error;
        ((Signals *)c)->b[vr[k]] = value[k] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[])
{
    CHECK(N_STRINGS);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == S_OUT || strlen(value[k]) >= TEXT) return fmi2Error;
        strcpy(((Signals *)c)->s[vr[k]], value[k]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Signals *)c)->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated) return fmi2Discard;
    *value = ((Signals *)c)->terminated;
    return fmi2OK;
}

/* Not supported: FMU state, derivatives, asynchronous steps, the other status queries. */
#define UNSUPPORTED { (void)c; return fmi2Error; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) UNSUPPORTED
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) UNSUPPORTED
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) UNSUPPORTED
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) UNSUPPORTED
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) UNSUPPORTED
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) UNSUPPORTED
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[],
                                        fmi2Real dz[]) UNSUPPORTED
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) UNSUPPORTED
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) UNSUPPORTED
fmi2Status fmi2CancelStep(fmi2Component c) UNSUPPORTED
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) UNSUPPORTED
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) UNSUPPORTED
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) UNSUPPORTED
