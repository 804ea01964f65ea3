/*
 * A minimal FMI 2.0 co-simulation host with no Python in it, for the tests.
 *
 * usage: fmu_host SO GUID RESOURCE_URI START STEP N_STEPS [ARG...]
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
 * A step returning fmi2Discard with fmi2Terminated true ends the run as fmusim
 * does: one more line at fmi2LastSuccessfulTime, then fmi2Terminate (exit 0).
 * The FMU's log messages go to stderr as "log <status> <category>: <message>".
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

#include "fmi2Functions.h"

#define MAX_VARS 256

typedef struct {
    const char *kind;  /* "param", "intparam", "boolparam" or "set" */
    fmi2ValueReference vr;
    double value;
} Assignment;

static const char *status_name(fmi2Status status)
{
    static const char *names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"};
    return status >= 0 && status <= fmi2Pending ? names[status] : "unknown status";
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "log %s %s [%s]: ", status_name(status), category ? category : "", instance ? instance : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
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

static void *lib = NULL;
static fmi2Component instance = NULL;

/* Unless status is fmi2OK: report it, free the instance and exit with 10 + status. */
static void check(fmi2Status status, const char *call, double time)
{
    if (status != fmi2OK) {
        fflush(stdout);
        fprintf(stderr, "error: %s at t = %.17g returned %s (%d)\n", call, time, status_name(status), (int)status);
        ((fmi2FreeInstanceTYPE *)symbol(lib, "fmi2FreeInstance"))(instance);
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

static fmi2ValueReference parse_vr(const char *text, char **end, const char *arg)
{
    unsigned long vr = strtoul(text, end, 10);
    if (*end == text) {
        fail_usage("not a value reference", arg);
    }
    return (fmi2ValueReference)vr;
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
static size_t parse_vr_list(const char *spec, fmi2ValueReference *vrs, const char *arg)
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
    fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)symbol(lib, "fmi2SetReal");
    fmi2SetIntegerTYPE *set_integer = (fmi2SetIntegerTYPE *)symbol(lib, "fmi2SetInteger");
    fmi2SetBooleanTYPE *set_boolean = (fmi2SetBooleanTYPE *)symbol(lib, "fmi2SetBoolean");
    size_t i;
    for (i = 0; i < n; i++) {
        if (strcmp(a[i].kind, kind) != 0) {
            continue;
        }
        if (strcmp(kind, "intparam") == 0) {
            fmi2Integer value = (fmi2Integer)a[i].value;
            check(set_integer(instance, &a[i].vr, 1, &value), "fmi2SetInteger", time);
        } else if (strcmp(kind, "boolparam") == 0) {
            fmi2Boolean value = a[i].value != 0.0 ? fmi2True : fmi2False;
            check(set_boolean(instance, &a[i].vr, 1, &value), "fmi2SetBoolean", time);
        } else {
            check(set_real(instance, &a[i].vr, 1, &a[i].value), "fmi2SetReal", time);
        }
    }
}

static void print_values(const fmi2ValueReference *vrs, size_t n, const fmi2ValueReference *ivrs, size_t ni,
                         double time)
{
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)symbol(lib, "fmi2GetReal");
    fmi2GetIntegerTYPE *get_integer = (fmi2GetIntegerTYPE *)symbol(lib, "fmi2GetInteger");
    fmi2Real values[MAX_VARS];
    fmi2Integer integers[MAX_VARS];
    size_t i;
    if (n > 0) {
        check(get_real(instance, vrs, n, values), "fmi2GetReal", time);
    }
    if (ni > 0) {
        check(get_integer(instance, ivrs, ni, integers), "fmi2GetInteger", time);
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

/* After fmi2DoStep returned fmi2Discard: the time the FMU ended the run at, or exit as check() does. */
static double terminated_at(double time)
{
    fmi2Boolean terminated = fmi2False;
    fmi2Real last = time;
    check(((fmi2GetBooleanStatusTYPE *)symbol(lib, "fmi2GetBooleanStatus"))(instance, fmi2Terminated, &terminated),
          "fmi2GetBooleanStatus", time);
    if (!terminated) {
        check(fmi2Discard, "fmi2DoStep", time);
    }
    check(((fmi2GetRealStatusTYPE *)symbol(lib, "fmi2GetRealStatus"))(instance, fmi2LastSuccessfulTime, &last),
          "fmi2GetRealStatus", time);
    return last;
}

int main(int argc, char **argv)
{
    static Assignment assignments[MAX_VARS];
    static fmi2ValueReference gets[MAX_VARS], igets[MAX_VARS];
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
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
        } else {
            fail_usage("unknown argument", arg);
        }
    }

    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "error: cannot load %s: %s\n", argv[1], dlerror());
        return 3;
    }
    instance = ((fmi2InstantiateTYPE *)symbol(lib, "fmi2Instantiate"))("host", fmi2CoSimulation, argv[2], argv[3],
                                                                 &callbacks, fmi2False, fmi2True);
    if (instance == NULL) {
        fprintf(stderr, "error: fmi2Instantiate returned NULL\n");
        return 4;
    }
    apply(assignments, n_assignments, "param", start);
    apply(assignments, n_assignments, "intparam", start);
    apply(assignments, n_assignments, "boolparam", start);
    apply(assignments, n_assignments, "set", start);
    check(((fmi2SetupExperimentTYPE *)symbol(lib, "fmi2SetupExperiment"))(instance, fmi2False, 0.0, start, fmi2False, 0.0),
          "fmi2SetupExperiment", start);
    check(((fmi2EnterInitializationModeTYPE *)symbol(lib, "fmi2EnterInitializationMode"))(instance),
          "fmi2EnterInitializationMode", start);
    check(((fmi2ExitInitializationModeTYPE *)symbol(lib, "fmi2ExitInitializationMode"))(instance),
          "fmi2ExitInitializationMode", start);
    print_values(gets, n_gets, igets, n_igets, start);
    for (k = 0; k < n_steps; k++) {
        fmi2Status status;
        time = start + (double)k * step;
        apply(assignments, n_assignments, "set", time);
        status = ((fmi2DoStepTYPE *)symbol(lib, "fmi2DoStep"))(instance, time, step, fmi2True);
        if (status == fmi2Discard) {
            time = terminated_at(time);
            print_values(gets, n_gets, igets, n_igets, time);
            break;
        }
        check(status, "fmi2DoStep", time);
        time = start + (double)(k + 1) * step;
        print_values(gets, n_gets, igets, n_igets, time);
    }
    check(((fmi2TerminateTYPE *)symbol(lib, "fmi2Terminate"))(instance), "fmi2Terminate", time);
    ((fmi2FreeInstanceTYPE *)symbol(lib, "fmi2FreeInstance"))(instance);
    return 0;
}
