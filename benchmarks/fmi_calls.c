/*
 * Cost of single FMI calls into an FMU, timed in a C host (no Python, no ctypes in the way).
 *
 * usage: fmi_calls SO GUID RESOURCE_URI N SET_VRS GET_VRS
 *   SET_VRS, GET_VRS: comma-separated Real value references
 * Instantiates and initializes the FMU, then times N calls each of
 * fmi2SetReal(SET_VRS), fmi2GetReal(GET_VRS) and fmi2DoStep(t, 0.01) and
 * prints "set NS", "get NS", "step NS": nanoseconds per call. Each step follows
 * an fmi2SetReal(SET_VRS) whose first value changed, as in a co-simulation (the
 * binding passes unchanged inputs on without new objects); "step" is less the
 * time of that set.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define MAX_VARS 64

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env, (void)instance, (void)category;
    fprintf(stderr, "log %d: ", (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static size_t parse_vrs(const char *text, fmi2ValueReference *vrs)
{
    size_t n = 0;
    char *copy = strdup(text), *token = strtok(copy, ",");
    while (token != NULL && n < MAX_VARS) {
        vrs[n++] = (fmi2ValueReference)strtoul(token, NULL, 10);
        token = strtok(NULL, ",");
    }
    free(copy);
    return n;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(so, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 3; }
#define CHECK(call) do { fmi2Status s_ = (call); if (s_ != fmi2OK) { fprintf(stderr, "%s returned %d\n", #call, (int)s_); return 10 + s_; } } while (0)

int main(int argc, char **argv)
{
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference set_vrs[MAX_VARS], get_vrs[MAX_VARS];
    fmi2Real values[MAX_VARS] = {0};
    size_t n_set, n_get;
    long i, n;
    double t0, set_ns;
    void *so;
    fmi2Component c;

    if (argc != 7) {
        fprintf(stderr, "usage: fmi_calls SO GUID RESOURCE_URI N SET_VRS GET_VRS\n");
        return 2;
    }
    if ((so = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL)) == NULL) {
        fprintf(stderr, "%s\n", dlerror());
        return 3;
    }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep) LOAD(fmi2FreeInstance)
    n = atol(argv[4]);
    n_set = parse_vrs(argv[5], set_vrs);
    n_get = parse_vrs(argv[6], get_vrs);
    if ((c = fmi2Instantiate("bench", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2False)) == NULL) {
        return 4;
    }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    CHECK(fmi2GetReal(c, set_vrs, n_set, values)); /* start from the inputs' own values */
    t0 = now();
    for (i = 0; i < n; i++) {
        CHECK(fmi2SetReal(c, set_vrs, n_set, values));
    }
    set_ns = 1e9 * (now() - t0) / n;
    printf("set %.1f\n", set_ns);
    t0 = now();
    for (i = 0; i < n; i++) {
        CHECK(fmi2GetReal(c, get_vrs, n_get, values + n_set));
    }
    printf("get %.1f\n", 1e9 * (now() - t0) / n);
    t0 = now();
    for (i = 0; i < n; i++) {
        values[0] += 1e-6;
        CHECK(fmi2SetReal(c, set_vrs, n_set, values));
        CHECK(fmi2DoStep(c, 0.01 * i, 0.01, fmi2True));
    }
    printf("step %.1f\n", 1e9 * (now() - t0) / n - set_ns);
    fmi2FreeInstance(c);
    return 0;
}
