/*
 * SimpleVehicle: a 3-DOF (surge, heave, yaw) underwater vehicle with four
 * X-layout thrusters, as an FMI 2.0 co-simulation FMU written in C.
 *
 * A test FMU that pythonfmu did not make, with its own variable names, to run
 * in place of the QAUV plant (tests/cosim/test_master_swap.py). Roll, pitch and sway
 * are absent; thruster i sits at (a_i arm_x, b_i arm_y) and pushes along
 * (cos tilt, 0, s_i sin tilt), s_i = a_i b_i, numbered front-starboard,
 * front-port, aft-port, aft-starboard:
 *
 *   mass_surge  du/dt = -damping_surge u + cos(tilt) sum F_i
 *   mass_heave  dw/dt = -damping_heave w + sin(tilt) sum s_i F_i
 *   inertia_yaw dr/dt = -damping_yaw r   - arm_y cos(tilt) sum b_i F_i
 *   dnorth/dt = u cos(heading), deast/dt = u sin(heading), ddown/dt = w, dheading/dt = r
 *
 * with F_i the thrust commands clipped to [-thrust_max, thrust_max], held over
 * a communication step and integrated with RK4 in SUBSTEPS steps. The Integer
 * output `steps` counts the steps taken. A non-finite input makes fmi2DoStep
 * return fmi2Error with a log message. SI units.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum {
    /* inputs */
    THRUST_FS, THRUST_FP, THRUST_AP, THRUST_AS,
    /* outputs, the state */
    NORTH, EAST, DOWN, HEADING, SURGE, HEAVE, YAW_RATE,
    /* parameters */
    MASS_SURGE, MASS_HEAVE, INERTIA_YAW, DAMPING_SURGE, DAMPING_HEAVE, DAMPING_YAW,
    TILT, ARM_X, ARM_Y, THRUST_MAX, NORTH0, EAST0, DOWN0, HEADING0, SURGE0,
    N_REALS
};
#define N_STATES 7
#define SUBSTEPS 4

/* start values, as in modelDescription.xml */
static const double START[N_REALS] = {
    0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0,
    1, 1, 1, 1, 1, 1,
    0.5, 0.1, 0.1, 10, 0, 0, 0, 0, 0,
};
static const int A[4] = {+1, +1, -1, -1}, B[4] = {+1, -1, -1, +1};

typedef struct {
    double r[N_REALS];
    fmi2Integer steps; /* Integer value reference 0 */
    fmi2CallbackFunctions callbacks;
    char *name;
    fmi2Boolean initialized;
} Vehicle;

static void log_message(Vehicle *v, fmi2Status status, const char *format, ...)
{
    char message[512];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    v->callbacks.logger(v->callbacks.componentEnvironment, v->name, status,
                        status == fmi2OK ? "logAll" : "logStatusError", "%s", message);
}

static double clip(double f, double limit) { return f > limit ? limit : f < -limit ? -limit : f; }

/* dx/dt of the state x = (north, east, down, heading, u, w, r) under forces (X, Z, N) */
static void derivative(const double *p, const double *x, const double *force, double *dx)
{
    dx[0] = x[4] * cos(x[3]);
    dx[1] = x[4] * sin(x[3]);
    dx[2] = x[5];
    dx[3] = x[6];
    dx[4] = (-p[DAMPING_SURGE] * x[4] + force[0]) / p[MASS_SURGE];
    dx[5] = (-p[DAMPING_HEAVE] * x[5] + force[1]) / p[MASS_HEAVE];
    dx[6] = (-p[DAMPING_YAW] * x[6] + force[2]) / p[INERTIA_YAW];
}

static void rk4(const double *p, double *x, const double *force, double h)
{
    double k[4][N_STATES], y[N_STATES];
    static const double stage[4] = {0, 0.5, 0.5, 1};
    for (int s = 0; s < 4; s++) {
        for (int i = 0; i < N_STATES; i++) y[i] = x[i] + (s ? stage[s] * h * k[s - 1][i] : 0.0);
        derivative(p, y, force, k[s]);
    }
    for (int i = 0; i < N_STATES; i++) x[i] += h / 6 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging)
{
    (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || strcmp(guid, "{4b1e0c39-6d2a-4f58-9a27-simplevehicle1}") != 0) return NULL;
    Vehicle *v = calloc(1, sizeof *v);
    if (!v) return NULL;
    memcpy(v->r, START, sizeof START);
    v->callbacks = *callbacks;
    v->name = strdup(name);
    return v;
}

void fmi2FreeInstance(fmi2Component c)
{
    Vehicle *v = c;
    if (v) { free(v->name); free(v); }
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[])
{
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    (void)c; (void)tolerance_defined; (void)tolerance; (void)start; (void)stop_defined; (void)stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Vehicle *v = c;
    for (int i = MASS_SURGE; i <= INERTIA_YAW; i++) {
        if (!(v->r[i] > 0)) {
            log_message(v, fmi2Error, "parameter %d = %g: expected a positive mass or inertia", i, v->r[i]);
            return fmi2Error;
        }
    }
    v->r[NORTH] = v->r[NORTH0];
    v->r[EAST] = v->r[EAST0];
    v->r[DOWN] = v->r[DOWN0];
    v->r[HEADING] = v->r[HEADING0];
    v->r[SURGE] = v->r[SURGE0];
    v->r[HEAVE] = v->r[YAW_RATE] = 0.0;
    v->initialized = fmi2True;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    Vehicle *v = c;
    memcpy(v->r, START, sizeof START);
    v->steps = 0;
    v->initialized = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Vehicle *v = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) return fmi2Error;
        /* before initialization the state outputs show the initial state */
        value[i] = (!v->initialized && vr[i] >= NORTH && vr[i] <= SURGE) ? v->r[vr[i] - NORTH + NORTH0]
                                                                         : v->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    Vehicle *v = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REALS || (vr[i] >= NORTH && vr[i] <= YAW_RATE)) return fmi2Error;
        v->r[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior)
{
    static const char *names[4] = {"thrust_fs", "thrust_fp", "thrust_ap", "thrust_as"};
    Vehicle *v = c;
    double *p = v->r, F[4], force[3] = {0, 0, 0};
    (void)no_set_prior;
    for (int i = 0; i < 4; i++) {
        if (!isfinite(p[THRUST_FS + i])) {
            log_message(v, fmi2Error, "input %s = %g at t = %g s: expected a finite thrust", names[i],
                        p[THRUST_FS + i], t);
            return fmi2Error;
        }
        F[i] = clip(p[THRUST_FS + i], p[THRUST_MAX]);
        force[0] += cos(p[TILT]) * F[i];
        force[1] += A[i] * B[i] * sin(p[TILT]) * F[i];
        force[2] -= B[i] * p[ARM_Y] * cos(p[TILT]) * F[i];
    }
    for (int s = 0; s < SUBSTEPS; s++) rk4(p, &p[NORTH], force, h / SUBSTEPS);
    v->steps++;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        value[i] = ((Vehicle *)c)->steps;
    }
    return fmi2OK;
}

/* Not supported: setting Integers, Boolean and String variables, FMU state, derivatives, asynchronous steps. */
#define UNSUPPORTED { (void)c; return fmi2Error; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) UNSUPPORTED
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) UNSUPPORTED
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) UNSUPPORTED
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) UNSUPPORTED
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) UNSUPPORTED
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
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) UNSUPPORTED
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) UNSUPPORTED
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) UNSUPPORTED
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) UNSUPPORTED
