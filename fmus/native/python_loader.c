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
 * Errors. pythonfmu (0.7.0) reports a Python exception as fmi2Fatal after
 * releasing the slave's Python objects, which fmi2FreeInstance then releases
 * a second time: the interpreter is corrupted and the host crashes later. So
 * the QAUV slaves never raise into pythonfmu; they log the reason with status
 * error and keep their state (fmus/slaves/slave_support.py). The loader puts
 * its own logger between the wrapper and the host's, and a call during which
 * the slave logged an error returns fmi2Error (a refused doStep, which
 * pythonfmu reports as fmi2Discard, included). For that the wrapper's logging
 * stays on; the loader applies the host's loggingOn (fmi2Instantiate,
 * fmi2SetDebugLogging) itself, passing on messages of status fmi2OK only when
 * logging is on, and every other message always.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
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

/*
 * pythonfmu (0.7.0) releases its static interpreter state twice when the
 * wrapper is unloaded: once by the C++ static destructor, then again in its
 * ELF destructor finalizePythonInterpreter, which assigns to the destroyed
 * shared_ptr. The heap is corrupted and the host aborts at exit, now and then
 * ("corrupted double-linked list"). Calling finalizePythonInterpreter from an
 * atexit handler registered after the wrapper's static constructors makes it
 * run first, on a live object; the later calls then find nothing to release.
 * An atexit handler of a shared library runs when that library is unloaded,
 * and finalizing there would shut Python down under the host's other FMUs:
 * this library is pinned (RTLD_NODELETE) so that it runs at process exit only.
 */
static void finalize_first(const char *self_path)
{
    void (*finalize)(void) = (void (*)(void))dlsym(wrapper, "finalizePythonInterpreter");
    if (finalize != NULL && dlopen(self_path, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE) != NULL) {
        atexit(finalize);
    }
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
        return;
    }
    finalize_first(self.dli_fname);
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

/* One instance: the host's callbacks and those given to the wrapper, whose logger is log_proxy. */
typedef struct Instance {
    fmi2CallbackFunctions host;
    fmi2CallbackFunctions own;
    fmi2Component component;
    fmi2Boolean logging_on;
    struct Instance *next;
} Instance;

static Instance *instances = NULL;
static pthread_mutex_t instances_lock = PTHREAD_MUTEX_INITIALIZER;
/* Set when the wrapper logs an error or fatal message during the current call of this thread. */
static __thread int error_logged = 0;

static void log_proxy(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                      fmi2String category, fmi2String message, ...)
{
    const Instance *self = (const Instance *)env;
    char text[4096];
    va_list args;

    if (status == fmi2Error || status == fmi2Fatal) {
        error_logged = 1;
    }
    if (self->host.logger == NULL || (status == fmi2OK && !self->logging_on)) {
        return;
    }
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    self->host.logger(self->host.componentEnvironment, instanceName, status, category, "%s", text);
}

/* The live Instance of the wrapper's component c, removed from the list if `unlink`; NULL if unknown. */
static Instance *find_instance(fmi2Component c, int unlink)
{
    Instance **p, *found = NULL;
    pthread_mutex_lock(&instances_lock);
    for (p = &instances; *p != NULL; p = &(*p)->next) {
        if ((*p)->component == c) {
            found = *p;
            if (unlink) {
                *p = found->next;
            }
            break;
        }
    }
    pthread_mutex_unlock(&instances_lock);
    return found;
}

/* The status of a call: fmi2Error if the wrapper logged an error during it and it is not worse already. */
static fmi2Status checked(fmi2Status status)
{
    return error_logged && status < fmi2Error ? fmi2Error : status;
}

/* Define `name` as a call of the wrapper's `name`, checked; fmi2Fatal if it is missing. */
#define FORWARD(name, params, args)                                     \
    fmi2Status name params                                              \
    {                                                                   \
        static name##TYPE *f = NULL;                                    \
        if (f == NULL && (f = (name##TYPE *)target(#name)) == NULL)     \
            return fmi2Fatal;                                           \
        error_logged = 0;                                               \
        return checked(f args);                                         \
    }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmi2InstantiateTYPE *f = (fmi2InstantiateTYPE *)target("fmi2Instantiate");
    Instance *self;
    if (f == NULL) {
        if (functions != NULL && functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", "%s", load_error);
        }
        return NULL;
    }
    if (functions == NULL || (self = (Instance *)calloc(1, sizeof *self)) == NULL) {
        return NULL;
    }
    self->host = self->own = *functions;
    self->own.logger = log_proxy;
    self->own.componentEnvironment = self;
    self->own.stepFinished = NULL;
    self->logging_on = loggingOn;
    self->component = f(instanceName, fmuType, fmuGUID, fmuResourceLocation, &self->own, visible, fmi2True);
    if (self->component == NULL) {
        free(self);
        return NULL;
    }
    pthread_mutex_lock(&instances_lock);
    self->next = instances;
    instances = self;
    pthread_mutex_unlock(&instances_lock);
    return self->component;
}

void fmi2FreeInstance(fmi2Component c)
{
    fmi2FreeInstanceTYPE *f = (fmi2FreeInstanceTYPE *)target("fmi2FreeInstance");
    Instance *self = find_instance(c, 1);
    if (f != NULL) {
        f(c);
    }
    free(self);
}

/* Sets the host's choice; the wrapper's logging stays on (see Errors above), categories are not used. */
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    Instance *self = find_instance(c, 0);
    (void)n;
    (void)cat;
    if (self == NULL) {
        return fmi2Error;
    }
    self->logging_on = on;
    return fmi2OK;
}

FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef, fmi2Real t1), (c, tolDef, tol, t0, stopDef, t1))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2ExitInitializationMode, (fmi2Component c), (c))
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
FORWARD(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior), (c, t, h, noSetPrior))
FORWARD(fmi2CancelStep, (fmi2Component c), (c))
FORWARD(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))
FORWARD(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), (c, k, v))
FORWARD(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), (c, k, v))
