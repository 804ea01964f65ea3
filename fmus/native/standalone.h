/*
 * What the loader (loader.c) and the binding of a standalone FMU (standalone.c) share: the host's
 * thread-key functions, handed across the link-map namespace (docs/standalone.md §2).
 */
#ifndef QAUV_STANDALONE_H
#define QAUV_STANDALONE_H

#include <pthread.h>
#include <stddef.h>

typedef struct {
    int (*create)(pthread_key_t *, void (*)(void *));
    int (*destroy)(pthread_key_t);
    void *(*get)(pthread_key_t);
    int (*set)(pthread_key_t, const void *);
} HostThreadKeys;

/* Exported by a standalone binding: use the host's thread keys (called by the loader before fmi2Instantiate). */
typedef void QauvUseHostThreadKeys(const HostThreadKeys *keys);

/* Start the FMU's embedded interpreter isolated, from <resources>/python; 0 with the reason in `error`. */
int standalone_start_python(const char *resources, char *error, size_t size);

#endif
