/*
 * A minimal FMI 2.0 co-simulation host with no Python in it, for the tests; compiled with
 * QAUV_HOST_FMI3 defined, the same host for FMI 3.0 co-simulation FMUs (fmu3_host): the FMI
 * calls are those of the adapter below, everything else is shared.
 *
 * usage: fmu_host SO GUID RESOURCE_URI START STEP N_STEPS [ARG...]
 *        fmu3_host SO INSTANTIATION_TOKEN RESOURCE_PATH START STEP N_STEPS [ARG...]
 *   param:VR=VALUE     set Real VR once, after fmi2Instantiate
 *   intparam:VR=VALUE  set Integer VR once, after fmi2Instantiate
 *   boolparam:VR=0|1   set Boolean VR once, after fmi2Instantiate
 *   set:VR=VALUE       set Real VR before every fmi2DoStep
 *   get:VR,VR,...      Real VRs to read after initialization and after every step
 *   geti:VR,VR,...     Integer VRs to read then too (printed after the Real ones)
 *
 * Runs fmi2Instantiate, fmi2SetupExperiment, fmi2EnterInitializationMode,
 * fmi2ExitInitializationMode, N_STEPS fmi2DoStep (time START + k*STEP),
 * fmi2Terminate and fmi2FreeInstance. Prints one line per communication point
 * to stdout: the time, then the values of the get: and geti: lists, all as %.17g.
 * A step returning fmi2Discard with fmi2Terminated true (FMI 3.0: fmi3DoStep with
 * terminateSimulation true) ends the run as fmusim does: one more line at the last
 * successful time, then fmi2Terminate (exit 0). FMI 3.0: fmi3EnterInitializationMode
 * stands for fmi2SetupExperiment and fmi2EnterInitializationMode.
 * The FMU's log messages go to stderr as "log <status> <category>: <message>".
 *
 * Compiled with QAUV_HOST_ME defined (me_host.c; with QAUV_HOST_FMI3 too: me3_host), the host runs the
 * FMU's Model Exchange interface instead (docs/model-exchange.md): fmi2Instantiate with fmi2ModelExchange
 * (fmi3InstantiateModelExchange); after fmi2ExitInitializationMode, fmi2NewDiscreteStates
 * (fmi3UpdateDiscreteStates) until none are needed and fmi2EnterContinuousTimeMode; each "step" one RK4 step
 * of the host over the communication step, in the arithmetic order of plant/integrator.py (fmi2SetTime,
 * fmi2SetContinuousStates, fmi2GetDerivatives or fmi3GetContinuousStateDerivatives at each stage), then
 * fmi2CompletedIntegratorStep. The argument nx:N gives the number of continuous states (at most MAX_VARS).
 *
 * Exit status: 0 on success, 2 for bad arguments, 3 if the library or a
 * function cannot be loaded, 4 if fmi2Instantiate returns NULL, and 10 + status
 * when an FMI call returns a status other than fmi2OK; the failing call, its
 * status and the time are written to stderr as "error: fmi2DoStep at t = ...".
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_VARS 256

/* ---- the FMI calls of the host, per FMI version ---------------------------------------------------------- */

static void *lib = NULL;
static void *symbol(void *library, const char *name);

#ifdef QAUV_HOST_FMI3
#include "fmi3Functions.h"
typedef fmi3Status Status;
typedef fmi3ValueReference ValueReference;
typedef fmi3Int32 Integer;
#define FMI(name) "fmi3" name
#define CALL(name) ((name##TYPE *)symbol(lib, #name))
static const char *const STATUS_NAMES[] = {"fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal"};
static const char *const SET_REAL = "fmi3SetFloat64", *const SET_INTEGER = "fmi3SetInt32",
                         *const GET_REAL = "fmi3GetFloat64", *const GET_INTEGER = "fmi3GetInt32";
static fmi3Instance instance = NULL;

static const char *status_name(Status status);

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    fprintf(stderr, "log %s %s [host]: %s\n", status_name(status), category ? category : "", message);
}

static void *instantiate(const char *token, const char *resources)
{
#ifdef QAUV_HOST_ME
    return CALL(fmi3InstantiateModelExchange)("host", token, resources, fmi3False, fmi3True, NULL, logger);
#else
    return CALL(fmi3InstantiateCoSimulation)(
        "host", token, resources, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
#endif
}
static void free_instance(void) { CALL(fmi3FreeInstance)(instance); }
static Status set_reals(const ValueReference *vr, size_t n, const double *v)
{
    return CALL(fmi3SetFloat64)(instance, vr, n, v, n);
}
static Status set_integers(const ValueReference *vr, size_t n, const Integer *v)
{
    return CALL(fmi3SetInt32)(instance, vr, n, v, n);
}
static Status set_boolean(const ValueReference *vr, int on)
{
    fmi3Boolean value = on != 0;
    return CALL(fmi3SetBoolean)(instance, vr, 1, &value, 1);
}
static Status get_reals(const ValueReference *vr, size_t n, double *v)
{
    return CALL(fmi3GetFloat64)(instance, vr, n, v, n);
}
static Status get_integers(const ValueReference *vr, size_t n, Integer *v)
{
    return CALL(fmi3GetInt32)(instance, vr, n, v, n);
}
static Status enter_initialization(double start)
{
    return CALL(fmi3EnterInitializationMode)(instance, fmi3False, 0.0, start, fmi3False,
                                                                           0.0);
}
static Status terminate(void) { return CALL(fmi3Terminate)(instance); }
#ifdef QAUV_HOST_ME
/* The Model Exchange calls of the host's RK4 (shared below). */
static Status enter_continuous_time(void)
{
    fmi3Boolean needed = fmi3True, stop = fmi3False, nominals, values, defined;
    fmi3Float64 next;
    Status status = CALL(fmi3ExitInitializationMode)(instance);
    while (status == fmi3OK && needed && !stop) {
        status = CALL(fmi3UpdateDiscreteStates)(instance, &needed, &stop, &nominals, &values, &defined, &next);
    }
    return status == fmi3OK ? CALL(fmi3EnterContinuousTimeMode)(instance) : status;
}
static Status set_time(double t) { return CALL(fmi3SetTime)(instance, t); }
static Status set_states(const double *x, size_t n) { return CALL(fmi3SetContinuousStates)(instance, x, n); }
static Status get_states(double *x, size_t n) { return CALL(fmi3GetContinuousStates)(instance, x, n); }
static Status get_derivatives(double *dx, size_t n)
{
    return CALL(fmi3GetContinuousStateDerivatives)(instance, dx, n);
}
static Status completed_step(int *stop)
{
    fmi3Boolean event = fmi3False, terminate_simulation = fmi3False;
    Status status = CALL(fmi3CompletedIntegratorStep)(instance, fmi3True, &event, &terminate_simulation);
    *stop = terminate_simulation;
    return status;
}
#else
static Status exit_initialization(void) { return CALL(fmi3ExitInitializationMode)(instance); }
/* One step; *ended: the FMU ended the run at *last. */
static Status do_step(double t, double h, int *ended, double *last)
{
    fmi3Boolean event = fmi3False, stop = fmi3False, early = fmi3False;
    Status status = CALL(fmi3DoStep)(instance, t, h, fmi3True, &event, &stop, &early, last);
    *ended = stop;
    return status;
}
#endif
#else
#include "fmi2Functions.h"
typedef fmi2Status Status;
typedef fmi2ValueReference ValueReference;
typedef fmi2Integer Integer;
#define FMI(name) "fmi2" name
#define CALL(name) ((name##TYPE *)symbol(lib, #name))
static const char *const STATUS_NAMES[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal",
                                           "fmi2Pending"};
static const char *const SET_REAL = "fmi2SetReal", *const SET_INTEGER = "fmi2SetInteger",
                         *const GET_REAL = "fmi2GetReal", *const GET_INTEGER = "fmi2GetInteger";
static fmi2Component instance = NULL;

static const char *status_name(Status status);

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "log %s %s [%s]: ", status_name(status), category ? category : "", name ? name : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

#ifdef QAUV_HOST_ME
#define INTERFACE fmi2ModelExchange
#else
#define INTERFACE fmi2CoSimulation
#endif

static void *instantiate(const char *guid, const char *resources)
{
    return CALL(fmi2Instantiate)("host", INTERFACE, guid, resources, &callbacks, fmi2False, fmi2True);
}
static void free_instance(void) { CALL(fmi2FreeInstance)(instance); }
static Status set_reals(const ValueReference *vr, size_t n, const double *v)
{
    return CALL(fmi2SetReal)(instance, vr, n, v);
}
static Status set_integers(const ValueReference *vr, size_t n, const Integer *v)
{
    return CALL(fmi2SetInteger)(instance, vr, n, v);
}
static Status set_boolean(const ValueReference *vr, int on)
{
    fmi2Boolean value = on ? fmi2True : fmi2False;
    return CALL(fmi2SetBoolean)(instance, vr, 1, &value);
}
static Status get_reals(const ValueReference *vr, size_t n, double *v)
{
    return CALL(fmi2GetReal)(instance, vr, n, v);
}
static Status get_integers(const ValueReference *vr, size_t n, Integer *v)
{
    return CALL(fmi2GetInteger)(instance, vr, n, v);
}
static Status enter_initialization(double start)
{
    Status status = CALL(fmi2SetupExperiment)(instance, fmi2False, 0.0, start, fmi2False, 0.0);
    return status != fmi2OK ? status : CALL(fmi2EnterInitializationMode)(instance);
}
static Status terminate(void) { return CALL(fmi2Terminate)(instance); }
#ifdef QAUV_HOST_ME
/* The Model Exchange calls of the host's RK4 (shared below). */
static Status enter_continuous_time(void)
{
    fmi2EventInfo info = {fmi2True, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    Status status = CALL(fmi2ExitInitializationMode)(instance);
    while (status == fmi2OK && info.newDiscreteStatesNeeded && !info.terminateSimulation) {
        status = CALL(fmi2NewDiscreteStates)(instance, &info);
    }
    return status == fmi2OK ? CALL(fmi2EnterContinuousTimeMode)(instance) : status;
}
static Status set_time(double t) { return CALL(fmi2SetTime)(instance, t); }
static Status set_states(const double *x, size_t n) { return CALL(fmi2SetContinuousStates)(instance, x, n); }
static Status get_states(double *x, size_t n) { return CALL(fmi2GetContinuousStates)(instance, x, n); }
static Status get_derivatives(double *dx, size_t n) { return CALL(fmi2GetDerivatives)(instance, dx, n); }
static Status completed_step(int *stop)
{
    fmi2Boolean event = fmi2False, terminate_simulation = fmi2False;
    Status status = CALL(fmi2CompletedIntegratorStep)(instance, fmi2True, &event, &terminate_simulation);
    *stop = terminate_simulation != fmi2False;
    return status;
}
#else
static Status exit_initialization(void) { return CALL(fmi2ExitInitializationMode)(instance); }
/* One step; *ended: the FMU ended the run (fmi2Discard with fmi2Terminated true) at *last. */
static Status do_step(double t, double h, int *ended, double *last)
{
    Status status = CALL(fmi2DoStep)(instance, t, h, fmi2True);
    fmi2Boolean terminated = fmi2False;
    *ended = 0;
    *last = t + h;
    if (status == fmi2Discard
        && CALL(fmi2GetBooleanStatus)(instance, fmi2Terminated, &terminated) == fmi2OK
        && terminated
        && CALL(fmi2GetRealStatus)(instance, fmi2LastSuccessfulTime, last) == fmi2OK) {
        *ended = 1;
        return fmi2OK;
    }
    return status;
}
#endif
#endif

#ifdef QAUV_HOST_ME
/* ---- Model Exchange: the host's RK4 ----------------------------------------------------------------------- */

static size_t nx = 0;          /* nx:N */
static double x[MAX_VARS];     /* the continuous states, the host's between steps */

/* Exit initialization mode, iterate the event, enter continuous-time mode, read the initial states. */
static Status exit_initialization(void)
{
    Status status = enter_continuous_time();
    return status == 0 ? get_states(x, nx) : status;
}

/* The derivatives at (t, y) into dx. */
static Status derivatives(double t, const double *y, double *dx)
{
    Status status = set_time(t);
    if (status == 0) {
        status = set_states(y, nx);
    }
    return status == 0 ? get_derivatives(dx, nx) : status;
}

/* One RK4 step of h from (t, x), as plant/integrator.py orders it; the FMU is left at t + h. */
static Status do_step(double t, double h, int *ended, double *last)
{
    double k1[MAX_VARS], k2[MAX_VARS], k3[MAX_VARS], k4[MAX_VARS], y[MAX_VARS];
    double half = 0.5 * h, sixth = h / 6.0;
    Status status;
    size_t i;

    *ended = 0;
    *last = t + h;
    if ((status = derivatives(t, x, k1)) != 0) {
        return status;
    }
    for (i = 0; i < nx; i++) {
        y[i] = x[i] + half * k1[i];
    }
    if ((status = derivatives(t + half, y, k2)) != 0) {
        return status;
    }
    for (i = 0; i < nx; i++) {
        y[i] = x[i] + half * k2[i];
    }
    if ((status = derivatives(t + half, y, k3)) != 0) {
        return status;
    }
    for (i = 0; i < nx; i++) {
        y[i] = x[i] + h * k3[i];
    }
    if ((status = derivatives(t + h, y, k4)) != 0) {
        return status;
    }
    for (i = 0; i < nx; i++) {
        x[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    status = set_time(t + h);
    if (status == 0) {
        status = set_states(x, nx);
    }
    return status == 0 ? completed_step(ended) : status;
}
#endif

/* ---- shared --------------------------------------------------------------------------------------------- */

#define OK 0 /* fmi2OK, fmi3OK */

typedef struct {
    const char *kind;  /* "param", "intparam", "boolparam" or "set" */
    ValueReference vr;
    double value;
} Assignment;

static const char *status_name(Status status)
{
    int n = (int)(sizeof STATUS_NAMES / sizeof STATUS_NAMES[0]);
    return (int)status >= 0 && (int)status < n ? STATUS_NAMES[status] : "unknown status";
}

static void fail_usage(const char *message, const char *arg)
{
    fprintf(stderr, "error: %s: %s\n", message, arg);
    exit(2);
}

static void *symbol(void *library, const char *name)
{
    void *f = dlsym(library, name);
    if (f == NULL) {
        fprintf(stderr, "error: cannot find %s: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

/* Unless status is OK: report it, free the instance and exit with 10 + status. */
static void check(Status status, const char *call, double time)
{
    if ((int)status != OK) {
        fflush(stdout);
        fprintf(stderr, "error: %s at t = %.17g returned %s (%d)\n", call, time, status_name(status), (int)status);
        free_instance();
        exit(10 + (int)status);
    }
}

static double parse_double(const char *text, const char *arg)
{
    char *end;
    double value = strtod(text, &end);
    if (end == text || *end != '\0') {
        fail_usage("not a number", arg);
    }
    return value;
}

static ValueReference parse_vr(const char *text, char **end, const char *arg)
{
    unsigned long vr = strtoul(text, end, 10);
    if (*end == text) {
        fail_usage("not a value reference", arg);
    }
    return (ValueReference)vr;
}

/* Parse "kind:VR=VALUE" (the part after the colon is `spec`). */
static Assignment parse_assignment(const char *kind, const char *spec, const char *arg)
{
    Assignment a;
    char *end;
    a.kind = kind;
    a.vr = parse_vr(spec, &end, arg);
    if (*end != '=') {
        fail_usage("expected VR=VALUE", arg);
    }
    a.value = parse_double(end + 1, arg);
    return a;
}

/* Parse "VR,VR,..." into vrs; return the count. */
static size_t parse_vr_list(const char *spec, ValueReference *vrs, const char *arg)
{
    size_t n = 0;
    char *end;
    const char *p = spec;
    while (*p != '\0') {
        if (n == MAX_VARS) {
            fail_usage("too many value references", arg);
        }
        vrs[n++] = parse_vr(p, &end, arg);
        if (*end == ',') {
            end++;
        } else if (*end != '\0') {
            fail_usage("expected VR,VR,...", arg);
        }
        p = end;
    }
    return n;
}

/* Apply every assignment of `kind`. */
static void apply(const Assignment *a, size_t n, const char *kind, double time)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (strcmp(a[i].kind, kind) != 0) {
            continue;
        }
        if (strcmp(kind, "intparam") == 0) {
            Integer value = (Integer)a[i].value;
            check(set_integers(&a[i].vr, 1, &value), SET_INTEGER, time);
        } else if (strcmp(kind, "boolparam") == 0) {
            check(set_boolean(&a[i].vr, a[i].value != 0.0), FMI("SetBoolean"), time);
        } else {
            check(set_reals(&a[i].vr, 1, &a[i].value), SET_REAL, time);
        }
    }
}

static void print_values(const ValueReference *vrs, size_t n, const ValueReference *ivrs, size_t ni, double time)
{
    double values[MAX_VARS];
    Integer integers[MAX_VARS];
    size_t i;
    if (n > 0) {
        check(get_reals(vrs, n, values), GET_REAL, time);
    }
    if (ni > 0) {
        check(get_integers(ivrs, ni, integers), GET_INTEGER, time);
    }
    printf("%.17g", time);
    for (i = 0; i < n; i++) {
        printf(" %.17g", values[i]);
    }
    for (i = 0; i < ni; i++) {
        printf(" %d", (int)integers[i]);
    }
    putchar('\n');
}

int main(int argc, char **argv)
{
    static Assignment assignments[MAX_VARS];
    static ValueReference gets[MAX_VARS], igets[MAX_VARS];
    size_t n_assignments = 0, n_gets = 0, n_igets = 0;
    double start, step, time = 0.0;
    long n_steps, k;
    char *end;
    int i;

    if (argc < 7) {
        fprintf(stderr, "usage: %s SO GUID RESOURCE_URI START STEP N_STEPS [param:VR=V] [intparam:VR=V] "
                        "[boolparam:VR=0|1] [set:VR=V] [get:VR,...] [geti:VR,...]\n", argv[0]);
        return 2;
    }
    start = parse_double(argv[4], argv[4]);
    step = parse_double(argv[5], argv[5]);
    n_steps = strtol(argv[6], &end, 10);
    if (end == argv[6] || *end != '\0' || n_steps < 0) {
        fail_usage("not a number of steps", argv[6]);
    }
    for (i = 7; i < argc; i++) {
        const char *arg = argv[i];
        if (n_assignments == MAX_VARS) {
            fail_usage("too many assignments", arg);
        }
        if (strncmp(arg, "param:", 6) == 0) {
            assignments[n_assignments++] = parse_assignment("param", arg + 6, arg);
        } else if (strncmp(arg, "intparam:", 9) == 0) {
            assignments[n_assignments++] = parse_assignment("intparam", arg + 9, arg);
        } else if (strncmp(arg, "boolparam:", 10) == 0) {
            assignments[n_assignments++] = parse_assignment("boolparam", arg + 10, arg);
        } else if (strncmp(arg, "set:", 4) == 0) {
            assignments[n_assignments++] = parse_assignment("set", arg + 4, arg);
        } else if (strncmp(arg, "get:", 4) == 0) {
            n_gets = parse_vr_list(arg + 4, gets, arg);
        } else if (strncmp(arg, "geti:", 5) == 0) {
            n_igets = parse_vr_list(arg + 5, igets, arg);
#ifdef QAUV_HOST_ME
        } else if (strncmp(arg, "nx:", 3) == 0) {
            long n = strtol(arg + 3, &end, 10);
            if (end == arg + 3 || *end != '\0' || n < 0 || n > MAX_VARS) {
                fail_usage("not a number of states (0 .. 256)", arg);
            }
            nx = (size_t)n;
#endif
        } else {
            fail_usage("unknown argument", arg);
        }
    }

    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "error: cannot load %s: %s\n", argv[1], dlerror());
        return 3;
    }
    instance = instantiate(argv[2], argv[3]);
    if (instance == NULL) {
        fprintf(stderr, "error: %s returned NULL\n", FMI("Instantiate"));
        return 4;
    }
    apply(assignments, n_assignments, "param", start);
    apply(assignments, n_assignments, "intparam", start);
    apply(assignments, n_assignments, "boolparam", start);
    apply(assignments, n_assignments, "set", start);
    check(enter_initialization(start), FMI("EnterInitializationMode"), start);
    check(exit_initialization(), FMI("ExitInitializationMode"), start);
    print_values(gets, n_gets, igets, n_igets, start);
    for (k = 0; k < n_steps; k++) {
        int ended = 0;
        double last = 0.0;
        Status status;
        time = start + (double)k * step;
        apply(assignments, n_assignments, "set", time);
        status = do_step(time, step, &ended, &last);
        check(status, FMI("DoStep"), time);
        if (ended) {
            time = last;
            print_values(gets, n_gets, igets, n_igets, time);
            break;
        }
        time = start + (double)(k + 1) * step;
        print_values(gets, n_gets, igets, n_igets, time);
    }
    check(terminate(), FMI("Terminate"), time);
    free_instance();
    return 0;
}
