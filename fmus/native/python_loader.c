/*
 * FMI 2.0 entry points of a pythonfmu FMU that load in a host with no Python.
 *
 * pythonfmu's wrapper library leaves the CPython C-API symbols undefined and
 * expects the host to provide them. This library is the FMU's
 * binaries/<platform>/<modelIdentifier>.so instead: when it is loaded it
 * makes CPython's symbols globally visible (the host's own interpreter when
 * it has one, else the libpython named at build time, PYTHONFMU_LIBPYTHON),
 * loads the wrapper that lies beside it (PYTHONFMU_WRAPPER) and forwards every
 * FMI function to it. Extension modules such as `math` resolve CPython's
 * symbols from the global scope, so RTLD_GLOBAL is required.
 *
 * A failure to load is reported through the logger of fmi2Instantiate, which
 * then returns NULL: the host process never aborts on it.
 *
 * Status mapping. pythonfmu reports a doStep that the slave refused (do_step
 * returned False) as fmi2Discard and an exception in exitInitializationMode
 * as fmi2Fatal. The QAUV slaves refuse only on an error they have logged,
 * with their state intact (fmus/slaves/slave_support.py), which FMI 2.0 calls
 * fmi2Error: the loader reports both as fmi2Error.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef PYTHONFMU_LIBPYTHON
#error "PYTHONFMU_LIBPYTHON (path of the libpython to load) must be defined"
#endif
#ifndef PYTHONFMU_WRAPPER
#error "PYTHONFMU_WRAPPER (file name of pythonfmu's wrapper library) must be defined"
#endif

static void *wrapper = NULL;
static char load_error[2048] = "";

static void remember_error(const char *what, const char *detail)
{
    snprintf(load_error, sizeof load_error, "%s: %s", what, detail ? detail : "unknown error");
}

static int load_python(void)
{
    /* A host that embeds CPython already has its symbols: use that interpreter. */
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL) {
        return 1;
    }
    if (dlopen(PYTHONFMU_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL) == NULL) {
        remember_error("cannot load the CPython library " PYTHONFMU_LIBPYTHON, dlerror());
        return 0;
    }
    return 1;
}

static void load_wrapper(void)
{
    Dl_info self;
    char path[4096];
    char *slash;

    if (!dladdr((void *)&load_wrapper, &self) || self.dli_fname == NULL) {
        remember_error("cannot locate the FMU binary", dlerror());
        return;
    }
    snprintf(path, sizeof path, "%s", self.dli_fname);
    slash = strrchr(path, '/');
    if (slash == NULL) {
        snprintf(path, sizeof path, "./%s", PYTHONFMU_WRAPPER);
    } else {
        snprintf(slash + 1, sizeof path - (size_t)(slash + 1 - path), "%s", PYTHONFMU_WRAPPER);
    }
    wrapper = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (wrapper == NULL) {
        remember_error("cannot load the pythonfmu wrapper", dlerror());
    }
}

__attribute__((constructor)) static void on_load(void)
{
    if (load_python()) {
        load_wrapper();
    }
}

/* The wrapper's implementation of `name`, or NULL (with load_error set). */
static void *target(const char *name)
{
    void *f;
    if (wrapper == NULL) {
        return NULL;
    }
    f = dlsym(wrapper, name);
    if (f == NULL) {
        remember_error(name, dlerror());
    }
    return f;
}

/* Define `local` as a call of the wrapper's `name`; fmi2Fatal if it is missing. */
#define FORWARD_AS(local, name, params, args)                           \
    fmi2Status local params                                             \
    {                                                                   \
        static name##TYPE *f = NULL;                                    \
        if (f == NULL && (f = (name##TYPE *)target(#name)) == NULL)     \
            return fmi2Fatal;                                           \
        return f args;                                                  \
    }
#define FORWARD(name, params, args) FORWARD_AS(name, name, params, args)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmi2InstantiateTYPE *f = (fmi2InstantiateTYPE *)target("fmi2Instantiate");
    if (f == NULL) {
        if (functions != NULL && functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", "%s", load_error);
        }
        return NULL;
    }
    return f(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

void fmi2FreeInstance(fmi2Component c)
{
    fmi2FreeInstanceTYPE *f = (fmi2FreeInstanceTYPE *)target("fmi2FreeInstance");
    if (f != NULL) {
        f(c);
    }
}

FORWARD(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]), (c, on, n, cat))
FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef, fmi2Real t1), (c, tolDef, tol, t0, stopDef, t1))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (c))
FORWARD_AS(exit_initialization_mode, fmi2ExitInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Terminate, (fmi2Component c), (c))
FORWARD(fmi2Reset, (fmi2Component c), (c))
FORWARD(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))
FORWARD(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))
FORWARD(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n))
FORWARD(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), (c, b, n, s))
FORWARD(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real df[]), (c, u, nu, z, nz, dv, df))
FORWARD(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]), (c, vr, n, o, v))
FORWARD(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]), (c, vr, n, o, v))
FORWARD_AS(do_step, fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior), (c, t, h, noSetPrior))

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    fmi2Status status = exit_initialization_mode(c);
    return status == fmi2Fatal && wrapper != NULL ? fmi2Error : status;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    fmi2Status status = do_step(c, t, h, noSetPrior);
    return status == fmi2Discard ? fmi2Error : status;
}
FORWARD(fmi2CancelStep, (fmi2Component c), (c))
FORWARD(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))
FORWARD(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), (c, k, v))
FORWARD(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), (c, k, v))
