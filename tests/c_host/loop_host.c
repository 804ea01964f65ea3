/*
 * A fixed-step loop of several FMI 2.0 co-simulation FMUs in one process with no Python in it, for the tests
 * (docs/standalone.md §4): the loop of qauv.fmus.ctypes_host's `loop`, call for call, so that the two hosts
 * give the same rows.
 *
 * usage: loop_host SPEC
 *   SPEC is a text file of lines, in this order of kinds:
 *     fmu SO GUID RESOURCE_URI      an FMU (its loader library), numbered from 0 in order
 *     param I VR VALUE              set Real VR of FMU I once, after every FMU is instantiated
 *     input I VR VALUE              set Real VR of FMU I before every step
 *     connect I VR J VR2            before every step (after the inputs), set Real VR2 of FMU J to Real VR of FMU I
 *     output I VR                   a column: Real VR of FMU I, read after initialization and after every step
 *     run START STEP N              the experiment
 *
 * Instantiates every FMU, sets the parameters, initializes each (fmi2SetupExperiment at START,
 * fmi2Enter/ExitInitializationMode), then N times: inputs, connections, fmi2DoStep of each FMU in order at
 * START + k*STEP; then fmi2Terminate and fmi2FreeInstance of each. Prints one line per communication point:
 * the time, then the outputs, all as %.17g. The FMUs' log messages go to stderr.
 *
 * Exit status: 0 on success, 2 for a bad SPEC, 3 if a library or a function cannot be loaded, 4 if
 * fmi2Instantiate returns NULL, 10 + status when an FMI call returns a status other than fmi2OK (the call on
 * stderr).
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_FMUS 8
#define MAX_ITEMS 256

typedef struct {
    void *library;
    fmi2Component component;
    char so[4096], guid[256], resources[4096];
} Fmu;

typedef struct {
    int fmu, vr, to_fmu, to_vr;
    double value;
} Item;

static Fmu fmus[MAX_FMUS];
static int n_fmus = 0;
static Item params[MAX_ITEMS], inputs[MAX_ITEMS], connections[MAX_ITEMS], outputs[MAX_ITEMS];
static int n_params = 0, n_inputs = 0, n_connections = 0, n_outputs = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "log %d %s [%s]: ", (int)status, category ? category : "", name ? name : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void *symbol(Fmu *fmu, const char *name)
{
    void *f = dlsym(fmu->library, name);
    if (f == NULL) {
        fprintf(stderr, "error: %s not found in %s\n", name, fmu->so);
        exit(3);
    }
    return f;
}

#define CALL(fmu, name) ((name##TYPE *)symbol(fmu, #name))

static void check(fmi2Status status, const char *call, int fmu, double t)
{
    if (status != fmi2OK) {
        fprintf(stderr, "error: %s of FMU %d at t = %.17g returned status %d\n", call, fmu, t, (int)status);
        exit(10 + (int)status);
    }
}

static void set_real(int i, int vr, double value, double t)
{
    fmi2ValueReference ref = (fmi2ValueReference)vr;
    check(CALL(&fmus[i], fmi2SetReal)(fmus[i].component, &ref, 1, &value), "fmi2SetReal", i, t);
}

static double get_real(int i, int vr, double t)
{
    fmi2ValueReference ref = (fmi2ValueReference)vr;
    double value = 0.0;
    check(CALL(&fmus[i], fmi2GetReal)(fmus[i].component, &ref, 1, &value), "fmi2GetReal", i, t);
    return value;
}

static void row(double t)
{
    printf("%.17g", t);
    for (int k = 0; k < n_outputs; k++) {
        printf(" %.17g", get_real(outputs[k].fmu, outputs[k].vr, t));
    }
    printf("\n");
}

static int valid(const Item *item, int pair)
{
    return item->fmu >= 0 && item->fmu < n_fmus && (!pair || (item->to_fmu >= 0 && item->to_fmu < n_fmus));
}

static int read_spec(const char *path, double *start, double *step, long *n)
{
    char kind[16];
    int have_run = 0;
    FILE *spec = fopen(path, "r");

    if (spec == NULL) {
        fprintf(stderr, "error: cannot open %s\n", path);
        return 0;
    }
    while (fscanf(spec, "%15s", kind) == 1) {
        Item item = {0, 0, 0, 0, 0.0};
        int ok;
        if (strcmp(kind, "fmu") == 0 && n_fmus < MAX_FMUS) {
            Fmu *f = &fmus[n_fmus++];
            ok = fscanf(spec, "%4095s %255s %4095s", f->so, f->guid, f->resources) == 3;
        } else if (strcmp(kind, "param") == 0 && n_params < MAX_ITEMS) {
            ok = fscanf(spec, "%d %d %lf", &item.fmu, &item.vr, &item.value) == 3 && valid(&item, 0);
            params[n_params++] = item;
        } else if (strcmp(kind, "input") == 0 && n_inputs < MAX_ITEMS) {
            ok = fscanf(spec, "%d %d %lf", &item.fmu, &item.vr, &item.value) == 3 && valid(&item, 0);
            inputs[n_inputs++] = item;
        } else if (strcmp(kind, "connect") == 0 && n_connections < MAX_ITEMS) {
            ok = fscanf(spec, "%d %d %d %d", &item.fmu, &item.vr, &item.to_fmu, &item.to_vr) == 4 && valid(&item, 1);
            connections[n_connections++] = item;
        } else if (strcmp(kind, "output") == 0 && n_outputs < MAX_ITEMS) {
            ok = fscanf(spec, "%d %d", &item.fmu, &item.vr) == 2 && valid(&item, 0);
            outputs[n_outputs++] = item;
        } else if (strcmp(kind, "run") == 0) {
            ok = have_run = fscanf(spec, "%lf %lf %ld", start, step, n) == 3;
        } else {
            ok = 0;
        }
        if (!ok) {
            fprintf(stderr, "error: %s: bad or too many '%s' lines\n", path, kind);
            fclose(spec);
            return 0;
        }
    }
    fclose(spec);
    if (!have_run || n_fmus == 0) {
        fprintf(stderr, "error: %s: expected at least one 'fmu' line and a 'run' line\n", path);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    double start = 0.0, step = 0.0;
    long n = 0;

    if (argc != 2 || !read_spec(argv[1], &start, &step, &n)) {
        fprintf(stderr, "usage: loop_host SPEC\n");
        return 2;
    }
    for (int i = 0; i < n_fmus; i++) {
        char name[32];
        fmus[i].library = dlopen(fmus[i].so, RTLD_NOW | RTLD_LOCAL);
        if (fmus[i].library == NULL) {
            fprintf(stderr, "error: %s\n", dlerror());
            return 3;
        }
        snprintf(name, sizeof name, "fmu%d", i);
        fmus[i].component = CALL(&fmus[i], fmi2Instantiate)(name, fmi2CoSimulation, fmus[i].guid, fmus[i].resources,
                                                            &callbacks, fmi2False, fmi2False);
        if (fmus[i].component == NULL) {
            fprintf(stderr, "error: fmi2Instantiate of %s returned NULL\n", fmus[i].so);
            return 4;
        }
    }
    for (int k = 0; k < n_params; k++) {
        set_real(params[k].fmu, params[k].vr, params[k].value, start);
    }
    for (int i = 0; i < n_fmus; i++) {
        check(CALL(&fmus[i], fmi2SetupExperiment)(fmus[i].component, fmi2False, 0.0, start, fmi2False, 0.0),
              "fmi2SetupExperiment", i, start);
        check(CALL(&fmus[i], fmi2EnterInitializationMode)(fmus[i].component), "fmi2EnterInitializationMode", i, start);
        check(CALL(&fmus[i], fmi2ExitInitializationMode)(fmus[i].component), "fmi2ExitInitializationMode", i, start);
    }
    row(start);
    for (long k = 0; k < n; k++) {
        double t = start + (double)k * step;
        for (int j = 0; j < n_inputs; j++) {
            set_real(inputs[j].fmu, inputs[j].vr, inputs[j].value, t);
        }
        for (int j = 0; j < n_connections; j++) {
            set_real(connections[j].to_fmu, connections[j].to_vr, get_real(connections[j].fmu, connections[j].vr, t), t);
        }
        for (int i = 0; i < n_fmus; i++) {
            check(CALL(&fmus[i], fmi2DoStep)(fmus[i].component, t, step, fmi2True), "fmi2DoStep", i, t);
        }
        row(start + (double)(k + 1) * step);
    }
    for (int i = 0; i < n_fmus; i++) {
        check(CALL(&fmus[i], fmi2Terminate)(fmus[i].component), "fmi2Terminate", i, start + (double)n * step);
        CALL(&fmus[i], fmi2FreeInstance)(fmus[i].component);
    }
    return 0;
}
