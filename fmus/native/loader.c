/*
 * FMI 2.0 entry points of a QAUV FMU that load in a host with no Python.
 *
 * This library is the FMU's binaries/<platform>/<modelIdentifier>.so. It has
 * no reference to CPython itself, so it loads anywhere; when it is loaded it
 * makes CPython's symbols globally visible (the host's own interpreter when
 * it has one; else the libpython recorded at build time, QAUV_LIBPYTHON; else
 * the library of the same soname, QAUV_LIBPYTHON_SONAME, wherever the dynamic
 * loader finds it), then loads the binding that lies beside it
 * (QAUV_BINDING, built from binding.c, whose CPython references resolve
 * against those global symbols) and forwards every FMI function to it.
 * Extension modules such as `math` resolve CPython's symbols from the global
 * scope, so RTLD_GLOBAL is required.
 *
 * The binding is built against one CPython's headers, QAUV_PYTHON_VERSION
 * ("3.11"): its ABI holds for that minor version with the GIL only. A host
 * whose running CPython is another version, or a free-threaded build, is
 * refused before the binding is loaded.
 *
 * A failure to load is reported through the logger of fmi2Instantiate, which
 * then returns NULL: the host process never aborts on it.
 *
 * Built with QAUV_STANDALONE defined (`qauv build --standalone`), it loads no CPython itself: the binding
 * beside it carries its own (linked against the FMU's copy of libpython) and is loaded into a new link-map
 * namespace with dlmopen, given the host's thread-key functions (standalone.h, docs/standalone.md §2). It is
 * linked with -z nodelete: a host that unloads and reloads it (fmpy does at each fmi2FreeInstance) finds it,
 * and the namespace it made, still loaded, rather than making a new namespace each time.
 *
 * Built with QAUV_FMI3 defined, it has no FMI 2.0 entry points: fmi3.c, linked
 * with it, has the FMI 3.0 ones, over the same binding (docs/fmi3.md).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "binding.h"
#ifdef QAUV_STANDALONE
#include "standalone.h"
#endif

#ifndef QAUV_STANDALONE
#ifndef QAUV_LIBPYTHON
#error "QAUV_LIBPYTHON (path of the libpython to load) must be defined"
#endif
#ifndef QAUV_LIBPYTHON_SONAME
#error "QAUV_LIBPYTHON_SONAME (soname of that libpython) must be defined"
#endif
#endif
#ifndef QAUV_BINDING
#error "QAUV_BINDING (file name of the binding library beside this one) must be defined"
#endif
#ifndef QAUV_PYTHON_VERSION
#error "QAUV_PYTHON_VERSION (major.minor of the CPython the binding is built for) must be defined"
#endif

/* Exported for a look at a built FMU (`strings`, `nm`): the CPython this FMU was built for. */
__attribute__((visibility("default"))) const char qauv_built_for_cpython[] = QAUV_PYTHON_VERSION;

const Binding *qauv_loaded_binding = NULL;
char qauv_load_error[8192] = "";

#ifndef QAUV_STANDALONE
static int load_python(void)
{
    char first[1024];

    /* A host that embeds CPython already has its symbols: use that interpreter. */
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL) {
        return 1;
    }
    if (dlopen(QAUV_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL) != NULL) {
        return 1;
    }
    snprintf(first, sizeof first, "%s", dlerror());
    if (dlopen(QAUV_LIBPYTHON_SONAME, RTLD_NOW | RTLD_GLOBAL) != NULL) {
        return 1;
    }
    snprintf(qauv_load_error, sizeof qauv_load_error,
             "cannot load the CPython library that built this FMU: %s; nor %s by its soname: %s "
             "(install that CPython, with its shared library, or rebuild the FMU with `qauv build`)",
             first, QAUV_LIBPYTHON_SONAME, dlerror());
    return 0;
}

/* 1 when the CPython whose symbols are now global is the one the binding was built for; else 0 with the
 * reason, naming both versions, in qauv_load_error. */
static int same_python(void)
{
    typedef const char *VersionFunction(void);
    VersionFunction *version = (VersionFunction *)dlsym(RTLD_DEFAULT, "Py_GetVersion");
    const char *running = version != NULL ? version() : "(unknown: no Py_GetVersion)";
    size_t n = strlen(QAUV_PYTHON_VERSION), shown = strcspn(running, "(");
    int same_minor = strncmp(running, QAUV_PYTHON_VERSION, n) == 0 && (running[n] == '.' || running[n] == ' ');

    if (same_minor && strstr(running, "free-threading") == NULL) {
        return 1;
    }
    while (shown > 0 && running[shown - 1] == ' ') {
        shown--;
    }
    snprintf(qauv_load_error, sizeof qauv_load_error,
             "this FMU's binding is built for CPython %s (with the GIL); the host runs CPython %.*s: "
             "run it in a CPython %s host or a host without Python, or rebuild it there with `qauv build`",
             QAUV_PYTHON_VERSION, (int)shown, running, QAUV_PYTHON_VERSION);
    return 0;
}

#endif

/* The binding library at `path`: standalone, in a link-map namespace of its own with the host's thread keys. */
static void *open_binding(const char *path)
{
#ifdef QAUV_STANDALONE
    static const HostThreadKeys keys = {pthread_key_create, pthread_key_delete, pthread_getspecific,
                                        pthread_setspecific};
    void *library = dlmopen(LM_ID_NEWLM, path, RTLD_NOW | RTLD_LOCAL);
    QauvUseHostThreadKeys *use;

    if (library == NULL) {
        return NULL;
    }
    use = (QauvUseHostThreadKeys *)dlsym(library, "qauv_use_host_thread_keys");
    if (use == NULL) {
        return NULL;
    }
    use(&keys);
    return library;
#else
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
#endif
}

static void load_binding(void)
{
    Dl_info self;
    char path[2048];
    char *slash;
    void *library;
    QauvBindingFunction *table;

    if (!dladdr((void *)&load_binding, &self) || self.dli_fname == NULL) {
        snprintf(qauv_load_error, sizeof qauv_load_error, "cannot locate the FMU binary: %s", dlerror());
        return;
    }
    snprintf(path, sizeof path, "%s", self.dli_fname);
    slash = strrchr(path, '/');
    if (slash == NULL) {
        snprintf(path, sizeof path, "./%s", QAUV_BINDING);
    } else {
        snprintf(slash + 1, sizeof path - (size_t)(slash + 1 - path), "%s", QAUV_BINDING);
    }
    library = open_binding(path);
    if (library == NULL) {
        snprintf(qauv_load_error, sizeof qauv_load_error, "cannot load the FMU's binding %s: %s", path, dlerror());
        return;
    }
    table = (QauvBindingFunction *)dlsym(library, "qauv_binding");
    if (table == NULL) {
        snprintf(qauv_load_error, sizeof qauv_load_error, "%s has no qauv_binding: %s", path, dlerror());
        return;
    }
    qauv_loaded_binding = table();
}

__attribute__((constructor)) static void on_load(void)
{
#ifdef QAUV_STANDALONE
    load_binding();
#else
    if (load_python() && same_python()) {
        load_binding();
    }
#endif
}

#ifndef QAUV_FMI3 /* an FMI 3.0 FMU's entry points are fmi3.c's */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (qauv_loaded_binding == NULL) {
        if (functions != NULL && functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal, "logStatusFatal", "%s",
                              qauv_load_error);
        }
        return NULL;
    }
    return qauv_loaded_binding->instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

/* Every other function exists only for an instantiated component, hence with a loaded binding. */
#define FORWARD(name, member, params, args) \
    fmi2Status name params { return qauv_loaded_binding->member args; }

void fmi2FreeInstance(fmi2Component c)
{
    if (qauv_loaded_binding != NULL) {
        qauv_loaded_binding->freeInstance(c);
    }
}
FORWARD(fmi2SetDebugLogging, setDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]), (c, on, n, cat))
FORWARD(fmi2SetupExperiment, setupExperiment, (fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef, fmi2Real t1), (c, tolDef, tol, t0, stopDef, t1))
FORWARD(fmi2EnterInitializationMode, enterInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2ExitInitializationMode, exitInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Terminate, terminate, (fmi2Component c), (c))
FORWARD(fmi2Reset, reset, (fmi2Component c), (c))
FORWARD(fmi2GetReal, getReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2GetInteger, getInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2GetBoolean, getBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2GetString, getString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2SetReal, setReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2SetInteger, setInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2SetBoolean, setBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2SetString, setString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2GetFMUstate, getFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SetFMUstate, setFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))
FORWARD(fmi2FreeFMUstate, freeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SerializedFMUstateSize, serializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))
FORWARD(fmi2SerializeFMUstate, serializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n))
FORWARD(fmi2DeSerializeFMUstate, deSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), (c, b, n, s))
FORWARD(fmi2GetDirectionalDerivative, getDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real df[]), (c, u, nu, z, nz, dv, df))
FORWARD(fmi2SetRealInputDerivatives, setRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]), (c, vr, n, o, v))
FORWARD(fmi2GetRealOutputDerivatives, getRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]), (c, vr, n, o, v))
FORWARD(fmi2DoStep, doStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior), (c, t, h, noSetPrior))
FORWARD(fmi2CancelStep, cancelStep, (fmi2Component c), (c))
FORWARD(fmi2GetStatus, getStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))
FORWARD(fmi2GetRealStatus, getRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))
FORWARD(fmi2GetIntegerStatus, getIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v))
FORWARD(fmi2GetBooleanStatus, getBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), (c, k, v))
FORWARD(fmi2GetStringStatus, getStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), (c, k, v))
FORWARD(fmi2EnterEventMode, enterEventMode, (fmi2Component c), (c))
FORWARD(fmi2NewDiscreteStates, newDiscreteStates, (fmi2Component c, fmi2EventInfo *info), (c, info))
FORWARD(fmi2EnterContinuousTimeMode, enterContinuousTimeMode, (fmi2Component c), (c))
FORWARD(fmi2CompletedIntegratorStep, completedIntegratorStep, (fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *event, fmi2Boolean *terminate), (c, noSetPrior, event, terminate))
FORWARD(fmi2SetTime, setTime, (fmi2Component c, fmi2Real t), (c, t))
FORWARD(fmi2SetContinuousStates, setContinuousStates, (fmi2Component c, const fmi2Real x[], size_t nx), (c, x, nx))
FORWARD(fmi2GetDerivatives, getDerivatives, (fmi2Component c, fmi2Real dx[], size_t nx), (c, dx, nx))
FORWARD(fmi2GetEventIndicators, getEventIndicators, (fmi2Component c, fmi2Real z[], size_t nz), (c, z, nz))
FORWARD(fmi2GetContinuousStates, getContinuousStates, (fmi2Component c, fmi2Real x[], size_t nx), (c, x, nx))
FORWARD(fmi2GetNominalsOfContinuousStates, getNominalsOfContinuousStates, (fmi2Component c, fmi2Real x[], size_t nx), (c, x, nx))
#endif
