/*
 * The embedded, isolated CPython of a standalone QAUV FMU (docs/standalone.md).
 *
 * Linked into the binding (binding.c, built with QAUV_STANDALONE defined) of an FMU built with
 * `qauv build --standalone`. That binding is linked against the FMU's own copy of libpython
 * (binaries/<platform>/, found through the binding's RUNPATH $ORIGIN), and the loader (loader.c)
 * loads it with dlmopen(LM_ID_NEWLM): the FMU's interpreter, libpython and C library live in a
 * link-map namespace of their own, so a host process running another Python (or the same one)
 * is never touched, and a host with none needs none.
 *
 * - standalone_start_python(resources) starts that interpreter isolated: PyConfig_InitIsolatedConfig
 *   (no PYTHON* environment variables, no user site, safe_path), no site import, UTF-8 mode, its home
 *   <resources>/python and exactly two module search paths, the FMU's standard-library zip and its
 *   lib-dynload folder (the model code is loaded by path, binding.c's BOOTSTRAP).
 * - pthread_key_create and friends, defined here, take precedence for libpython in the namespace
 *   (the binding is the root of its lookup scope) and forward to the host's C library (given by the
 *   loader through qauv_use_host_thread_keys): a second C library would hand out thread-specific
 *   keys that the host's already uses, and both write the same thread's key slots.
 */
#define _GNU_SOURCE
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "standalone.h"

#ifndef QAUV_STDLIB_ZIP
#error "QAUV_STDLIB_ZIP (file name of the standard-library zip in <resources>/python) must be defined"
#endif

typedef int KeyCreate(pthread_key_t *, void (*)(void *));
typedef int KeyDelete(pthread_key_t);
typedef void *KeyGet(pthread_key_t);
typedef int KeySet(pthread_key_t, const void *);

static KeyCreate *key_create = NULL;
static KeyDelete *key_delete = NULL;
static KeyGet *key_get = NULL;
static KeySet *key_set = NULL;

/* The host's thread-key functions (the base namespace's C library), set by the loader before Python starts. */
__attribute__((visibility("default"))) void qauv_use_host_thread_keys(const HostThreadKeys *keys)
{
    key_create = keys->create;
    key_delete = keys->destroy;
    key_get = keys->get;
    key_set = keys->set;
}

/* Until the loader has given them (never, when the binding is loaded otherwise): this namespace's own. */
static void *next(const char *name)
{
    return dlsym(RTLD_NEXT, name);
}

__attribute__((visibility("default"))) int pthread_key_create(pthread_key_t *key, void (*destructor)(void *))
{
    KeyCreate *f = key_create != NULL ? key_create : (KeyCreate *)next("pthread_key_create");
    return f(key, destructor);
}

__attribute__((visibility("default"))) int pthread_key_delete(pthread_key_t key)
{
    KeyDelete *f = key_delete != NULL ? key_delete : (KeyDelete *)next("pthread_key_delete");
    return f(key);
}

__attribute__((visibility("default"))) void *pthread_getspecific(pthread_key_t key)
{
    KeyGet *f = key_get != NULL ? key_get : (KeyGet *)next("pthread_getspecific");
    return f(key);
}

__attribute__((visibility("default"))) int pthread_setspecific(pthread_key_t key, const void *value)
{
    KeySet *f = key_set != NULL ? key_set : (KeySet *)next("pthread_setspecific");
    return f(key, value);
}

/* Set a wide-string field of `config` from a UTF-8 path; 0 with the reason in `error` on failure. */
static int set_path(PyConfig *config, wchar_t **field, const char *path, char *error, size_t size)
{
    PyStatus status = PyConfig_SetBytesString(config, field, path);
    if (PyStatus_Exception(status)) {
        snprintf(error, size, "cannot set the embedded Python's path %s: %s", path,
                 status.err_msg != NULL ? status.err_msg : "?");
        return 0;
    }
    return 1;
}

int standalone_start_python(const char *resources, char *error, size_t size)
{
    PyPreConfig preconfig;
    PyConfig config;
    PyStatus status;
    PyWideStringList *paths;
    wchar_t *entry = NULL;
    char home[4096], zip[4096], dynload[4096];
    int ok = 0;

    if (strlen(resources) > sizeof home - 64) {
        snprintf(error, size, "the FMU's resources path is longer than %zu bytes: %.64s...", sizeof home - 64, resources);
        return 0;
    }
    snprintf(home, sizeof home, "%.4000s/python", resources);
    snprintf(zip, sizeof zip, "%.4000s/python/%.32s", resources, QAUV_STDLIB_ZIP);
    snprintf(dynload, sizeof dynload, "%.4000s/python/lib-dynload", resources);
    PyPreConfig_InitIsolatedConfig(&preconfig);
    preconfig.utf8_mode = 1;
    status = Py_PreInitialize(&preconfig);
    if (PyStatus_Exception(status)) {
        snprintf(error, size, "cannot pre-initialize the embedded Python: %s", status.err_msg ? status.err_msg : "?");
        return 0;
    }
    PyConfig_InitIsolatedConfig(&config);
    config.site_import = 0;
    config.user_site_directory = 0;
    config.use_environment = 0;
    config.safe_path = 1;
    config.write_bytecode = 0;
    config.module_search_paths_set = 1;
    paths = &config.module_search_paths;
    if (!set_path(&config, &config.home, home, error, size) ||
        !set_path(&config, &config.program_name, "qauv-fmu", error, size)) {
        goto done;
    }
    for (const char *const *p = (const char *const[]){zip, dynload, NULL}; *p != NULL; p++) {
        if (!set_path(&config, &entry, *p, error, size)) {
            goto done;
        }
        status = PyWideStringList_Append(paths, entry);
        if (PyStatus_Exception(status)) {
            snprintf(error, size, "cannot set the embedded Python's search path: %s", status.err_msg ? status.err_msg : "?");
            goto done;
        }
    }
    status = Py_InitializeFromConfig(&config);
    if (PyStatus_Exception(status)) {
        snprintf(error, size, "cannot start the FMU's embedded Python (home %s): %s", home,
                 status.err_msg != NULL ? status.err_msg : "?");
        goto done;
    }
    ok = 1;
done:
    PyMem_RawFree(entry);
    PyConfig_Clear(&config);
    return ok;
}
