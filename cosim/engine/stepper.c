/* The master's stepping loop in C: the communication steps of one chunk, as a list of operations.
 *
 * Each operation is one FMI call of the master's step t -> t + h (cosim/engine/master.py builds
 * the list once per run): a raw fmi2Get/fmi2Set<Real|Integer|Boolean> of n values between the
 * FMU and a buffer row, an fmi2DoStep, or a Python callable (the String transfers, which go
 * through fmpy). Row k of the chunk is at row0 + (k - first) * stride bytes. The loop stops at
 * the first status other than fmi2OK and hands it back, with where it happened, for the master
 * to judge (a warning is accepted and the loop resumed after that operation).
 *
 * The GIL. A call into a Python FMU (`gil` set: ours, or any that runs Python) is made with the
 * GIL held, so that it re-enters Python without waiting for it; every other FMU is called with
 * the GIL released, so that a slow FMU does not stall the process's other threads (Dask's
 * heartbeats among them). When no operation of the chunk needs the GIL, it is released once for
 * the whole chunk.
 *
 * Times are computed as the master's Python did: t = t0 + k * h, reads at t + h.
 *
 * FMI 3.0 FMUs (docs/fmi3.md §3): fmi3Get/Set of every numeric type (Float64, Float32, Int8 ... UInt64,
 * an Enumeration's Int64) take nValues after the values (TRANSFER3: the buffer row holds each type's values in
 * its own C type, so one operation kind moves them all), fmi3Boolean is one byte where a buffer row holds
 * int32 (BOOLEANS3 converts), and fmi3DoStep has four outputs (STEP3): they are kept in the operation, and a
 * step that returns ok or warning with terminateSimulation or earlyReturn set stops the loop with status STOPPED.
 *
 * Model Exchange FMUs under a fixed-step solver (INTEGRATE, docs/model-exchange.md §3): the operation's component
 * is a qauv_integrator, and the step t -> t + h is integrated here by RK4 or forward Euler through the FMU's
 * fmi2SetTime, fmi2SetContinuousStates and fmi2GetDerivatives (fmi3GetContinuousStateDerivatives), in the
 * arithmetic order of cosim/engine/model_exchange.py's solver (and so of plant/integrator.py), with
 * fmi2CompletedIntegratorStep after each solver step. What needs an event iteration is handed back to that
 * module's solver in Python with status HANDOVER: a time event within the step (before anything is done), a step
 * event or terminateSimulation at the end of a solver step. An FMU with event indicators is not given to this
 * solver (model_exchange.py keeps it).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdbool.h>
#include <stddef.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

typedef int (*transfer_function)(void *component, const unsigned int *vrs, size_t n, void *values);
typedef int (*step_function)(void *component, double t, double h, int no_set_prior_state);
typedef int (*transfer3_function)(void *instance, const unsigned int *vrs, size_t n, void *values, size_t n_values);
typedef int (*step3_function)(void *instance, double t, double h, bool no_set_prior_state, bool *event_handling_needed,
                              bool *terminate_simulation, bool *early_return, double *last_successful_time);

typedef int (*set_time_function)(void *component, double time);
typedef int (*states_function)(void *component, double *x, size_t nx);
typedef int (*completed2_function)(void *component, int no_set_prior, int *enter_event, int *terminate);
typedef int (*completed3_function)(void *instance, bool no_set_prior, bool *enter_event, bool *terminate);

enum { TRANSFER = 0, STEP = 1, PYTHON = 2, TRANSFER3 = 3, BOOLEANS3 = 4, STEP3 = 5, INTEGRATE = 6 };
/* The status with which an fmi3DoStep of status ok or warning stops the loop: the FMU asked to end the run, or
 * returned early; the status it returned is the operation's `status`. */
#define STOPPED (-2)
/* The status with which INTEGRATE hands the step, or its rest, to the Python solver; the integrator's `handover`
 * says why. */
#define HANDOVER (-3)
enum { TIME_EVENT = 0, STEP_EVENT = 1, TERMINATE = 2 };
/* The calls of INTEGRATE, as its `call` names the one that failed. */
enum { SET_TIME = 0, SET_STATES = 1, GET_STATES = 2, GET_DERIVATIVES = 3, COMPLETED = 4 };
/* Times closer than this, relative to the time (at least 1 s), are one (model_exchange.py's TIME_RESOLUTION). */
#define TIME_RESOLUTION 1e-12
/* Booleans converted per fmi3Get/SetBoolean call of BOOLEANS3 (more are passed in several calls). */
#define BOOLEAN_BLOCK 256

/* One operation; the layout is mirrored by master.py's ctypes structure _Op. */
typedef struct {
    int32_t kind;       /* TRANSFER, STEP, PYTHON, TRANSFER3, BOOLEANS3, STEP3 or INTEGRATE */
    int32_t late;       /* 1: the operation happens at t + h (reads), 0: at t */
    void *function;     /* the FMU's function (TRANSFER, STEP) */
    void *component;    /* the fmi2Component to pass; INTEGRATE: its qauv_integrator */
    const unsigned int *vrs;
    size_t n;
    intptr_t offset;    /* bytes from the start of the row (TRANSFER) */
    Py_ssize_t index;   /* position in `callables` (PYTHON) */
    int32_t gil;        /* 1: call with the GIL held (a Python FMU; PYTHON always), 0: with it released */
    int32_t terminate;  /* STEP3, written here: terminateSimulation, */
    int32_t early;      /*   earlyReturn, */
    int32_t status;     /*   the status fmi3DoStep returned, */
    double last_time;   /*   lastSuccessfulTime */
} qauv_op;

/* A Model Exchange FMU under the fixed-step solver; the layout is mirrored by stepping.py's Integrator. */
typedef struct {
    int32_t version;       /* FMI 2 or 3: the form of fmi<v>CompletedIntegratorStep */
    int32_t euler;         /* 1: forward Euler, 0: RK4 */
    double step;           /* the solver's step (s); 0: one solver step per communication step */
    double next_event;     /* the FMU's next time event (s), inf for none: set by model_exchange.py */
    void *component;
    void *set_time, *set_states, *get_states, *get_derivatives, *completed; /* the FMU's functions */
    size_t nx;
    double *work;          /* 7 * nx doubles: x, the new x, the four stages, a stage's state */
    int32_t handover;      /* written here: why HANDOVER (TIME_EVENT, STEP_EVENT, TERMINATE), */
    int32_t call;          /*   or which call failed (SET_TIME ... COMPLETED), */
    double time;           /*   and when; */
    double end;            /*   the end of the step in progress, t + h (s) */
} qauv_integrator;

/* fmi2SetTime(t) and, with states, fmi2SetContinuousStates(x): 0, else the failing status (s->call set). */
static int set_point(qauv_integrator *s, double t, double *x) {
    int status = ((set_time_function)s->set_time)(s->component, t);
    s->call = SET_TIME;
    if (status <= 1 && s->nx > 0) {
        status = ((states_function)s->set_states)(s->component, x, s->nx);
        s->call = SET_STATES;
    }
    s->time = t;
    return status <= 1 ? 0 : status;
}

/* The derivatives at (t, x) into dx: 0, else the failing status. */
static int derivatives(qauv_integrator *s, double t, double *x, double *dx) {
    int status = set_point(s, t, x);
    if (status == 0 && s->nx > 0) {
        status = ((states_function)s->get_derivatives)(s->component, dx, s->nx);
        s->call = GET_DERIVATIVES;
        status = status <= 1 ? 0 : status;
    }
    return status;
}

/* One RK4 or Euler step of dt from (t, x) into x1: 0, else the failing status. */
static int solver_step(qauv_integrator *s, double t, double dt, double *x, double *x1) {
    size_t nx = s->nx, i;
    double *k1 = s->work + 2 * nx, *k2 = k1 + nx, *k3 = k2 + nx, *k4 = k3 + nx, *xs = k4 + nx;
    double half = 0.5 * dt, sixth = dt / 6.0;
    int status = derivatives(s, t, x, k1);
    if (status == 0 && s->euler) {
        for (i = 0; i < nx; i++)
            x1[i] = x[i] + dt * k1[i];
        return 0;
    }
    for (i = 0; status == 0 && i < nx; i++)
        xs[i] = x[i] + half * k1[i];
    status = status ? status : derivatives(s, t + half, xs, k2);
    for (i = 0; status == 0 && i < nx; i++)
        xs[i] = x[i] + half * k2[i];
    status = status ? status : derivatives(s, t + half, xs, k3);
    for (i = 0; status == 0 && i < nx; i++)
        xs[i] = x[i] + dt * k3[i];
    status = status ? status : derivatives(s, t + dt, xs, k4);
    for (i = 0; status == 0 && i < nx; i++)
        x1[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    return status;
}

/* fmi2CompletedIntegratorStep at t: 0, HANDOVER for a step event or terminateSimulation, else the failing status. */
static int completed(qauv_integrator *s, double t) {
    int status, event, terminate;
    if (s->version == 3) {
        bool event3 = false, terminate3 = false;
        status = ((completed3_function)s->completed)(s->component, true, &event3, &terminate3);
        event = event3, terminate = terminate3;
    } else {
        event = terminate = 0;
        status = ((completed2_function)s->completed)(s->component, 1, &event, &terminate);
    }
    s->call = COMPLETED;
    s->time = t;
    if (status > 1)
        return status;
    if (terminate || event) {
        s->handover = terminate ? TERMINATE : STEP_EVENT;
        return HANDOVER;
    }
    return 0;
}

/* The communication step t -> t + h (model_exchange.py's _integrate and _fixed_to for an FMU without event
 * indicators): 0, HANDOVER, or the status of the call that failed. */
static int integrate(qauv_integrator *s, double t, double h) {
    double t_end = t + h, span = t_end - t;
    double eps = TIME_RESOLUTION * fmax(1.0, fabs(t_end));
    double *x = s->work, *x1 = s->work + s->nx;
    s->end = t_end;
    if (!(span > eps))
        return 0;
    if (s->next_event < t_end + eps) {
        s->handover = TIME_EVENT;
        return HANDOVER;
    }
    long long n = s->step > 0 ? (long long)nearbyint(span / s->step) : 1;
    n = n < 1 ? 1 : n;
    double dt = span / (double)n;
    if (s->nx > 0) {
        int status = ((states_function)s->get_states)(s->component, x, s->nx);
        s->call = GET_STATES;
        s->time = t;
        if (status > 1)
            return status;
    }
    for (long long i = 0; i < n; i++) {
        double t_next = i == n - 1 ? t_end : t + dt;
        int status = solver_step(s, t, t_next - t, x, x1);
        status = status ? status : set_point(s, t_next, x1);
        if (status)
            return status;
        memcpy(x, x1, s->nx * sizeof *x);
        status = completed(s, t_next);
        if (status)
            return status;
        t = t_next;
    }
    return 0;
}

/* fmi3Get/SetBoolean of op's n values between the row's int32 slots and fmi3Booleans; `late`: a get. */
static int transfer_booleans(const qauv_op *op, char *row) {
    int32_t *slots = (int32_t *)(row + op->offset);
    bool values[BOOLEAN_BLOCK];
    int status = 0;
    for (size_t first = 0; first < op->n && status <= 1; first += BOOLEAN_BLOCK) {
        size_t n = op->n - first < BOOLEAN_BLOCK ? op->n - first : BOOLEAN_BLOCK;
        for (size_t i = 0; !op->late && i < n; i++)
            values[i] = slots[first + i] != 0;
        status = ((transfer3_function)op->function)(op->component, op->vrs + first, n, values, n);
        for (size_t i = 0; op->late && status <= 1 && i < n; i++)
            slots[first + i] = values[i];
    }
    return status;
}

static int step3(qauv_op *op, double t, double h) {
    bool event = false, terminate = false, early = false;
    double last = t + h;
    int status = ((step3_function)op->function)(op->component, t, h, true, &event, &terminate, &early, &last);
    op->terminate = terminate;
    op->early = early;
    op->status = status;
    op->last_time = last;
    return status <= 1 && (terminate || early) ? STOPPED : status;
}

/* One FMI call of operation `op` at row `row`, time t: its status. */
static int call_fmu(qauv_op *op, char *row, double t, double h) {
    switch (op->kind) {
    case TRANSFER:
        return ((transfer_function)op->function)(op->component, op->vrs, op->n, row + op->offset);
    case TRANSFER3:
        return ((transfer3_function)op->function)(op->component, op->vrs, op->n, row + op->offset, op->n);
    case BOOLEANS3:
        return transfer_booleans(op, row);
    case STEP3:
        return step3(op, t, h);
    case INTEGRATE:
        return integrate((qauv_integrator *)op->component, t, h);
    default:
        return ((step_function)op->function)(op->component, t, h, 1);
    }
}

/* The exception a PYTHON operation raised (pending), with its traceback: (k, j, -1, exception). */
static PyObject *raised(long long k, Py_ssize_t j) {
    PyObject *type, *value, *traceback;
    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    if (traceback != NULL)
        PyException_SetTraceback(value, traceback);
    Py_XDECREF(type);
    Py_XDECREF(traceback);
    return Py_BuildValue("LniN", k, j, -1, value);
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

PyDoc_STRVAR(run_doc,
"run(ops, n_ops, t0, h, first, start, stop, start_op, row0, stride, callables, timings)\n"
"--\n\n"
"Run steps start .. stop-1 of a chunk that begins at step `first`, through the n_ops operations\n"
"at address `ops`, from operation `start_op` of step `start`. row0: address of step first's\n"
"buffer row; stride: bytes per row; callables: tuple of the PYTHON operations'\n"
"f(row index in the chunk, t) -> status or None; timings: address of n_ops doubles to add each\n"
"operation's seconds to, or 0. Returns (step, operation, status, exception):\n"
"(stop, 0, 0, None) when all ran, else where the first status other than fmi2OK came, or the\n"
"exception a callable raised or a TypeError for a result that is no int or None (status -1).");

static PyObject *run(PyObject *module, PyObject *args) {
    unsigned long long ops_address, row0, timings_address;
    Py_ssize_t n_ops, start_op, stride;
    long long first, start, stop;
    double t0, h;
    PyObject *callables;
    if (!PyArg_ParseTuple(args, "KnddLLLnKnO!K", &ops_address, &n_ops, &t0, &h, &first, &start, &stop, &start_op,
                          &row0, &stride, &PyTuple_Type, &callables, &timings_address))
        return NULL;
    qauv_op *ops = (qauv_op *)(uintptr_t)ops_address;
    double *timings = (double *)(uintptr_t)timings_address;
    int released = 1; /* no operation needs the GIL: release it for the whole chunk */
    for (Py_ssize_t i = 0; i < n_ops; i++)
        released = released && ops[i].kind != PYTHON && !ops[i].gil;
    PyThreadState *thread = released ? PyEval_SaveThread() : NULL;
    Py_ssize_t j = start_op;
    long long k;
    int status = 0;
    for (k = start; k < stop; k++, j = 0) {
        double t = t0 + (double)k * h;
        char *row = (char *)(uintptr_t)row0 + (k - first) * stride;
        for (; j < n_ops; j++) {
            qauv_op *op = &ops[j];
            double started = timings ? now() : 0.0;
            if (released || op->gil) {
                status = call_fmu(op, row, t, h);
            } else if (op->kind != PYTHON) {
                Py_BEGIN_ALLOW_THREADS
                status = call_fmu(op, row, t, h);
                Py_END_ALLOW_THREADS
            } else {
                PyObject *f = PyTuple_GET_ITEM(callables, op->index);
                PyObject *result = PyObject_CallFunction(f, "Ld", k - first + 1, op->late ? t + h : t);
                if (result != NULL && result != Py_None && !PyLong_Check(result)) {
                    PyErr_Format(PyExc_TypeError, "operation %zd returned %R: expected an FMI status (int) or None",
                                 j, result);
                    Py_CLEAR(result);
                }
                status = result == NULL || result == Py_None ? 0 : (int)PyLong_AsLong(result);
                Py_XDECREF(result);
                if (result == NULL || PyErr_Occurred())
                    return raised(k, j);
            }
            if (timings)
                timings[j] += now() - started;
            if (status != 0)
                goto stopped;
        }
    }
stopped:
    if (thread != NULL)
        PyEval_RestoreThread(thread);
    if (k < stop)
        return Py_BuildValue("LniO", k, j, status, Py_None);
    return Py_BuildValue("LniO", stop, (Py_ssize_t)0, 0, Py_None);
}

static PyMethodDef methods[] = {
    {"run", run, METH_VARARGS, run_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_stepper",
    "The master's stepping loop in C (cosim/engine/stepper.c); see cosim/engine/master.py.", -1, methods,
};

/* OP_LAYOUT: sizeof(qauv_op) and the offset of each field; OP_KINDS: the numbers of the kinds of operation,
   STOPPED and HANDOVER; INTEGRATOR_LAYOUT: sizeof(qauv_integrator) and its fields' offsets, then the numbers of
   its reasons for HANDOVER and of its calls. cosim/engine/stepping.py checks them against its copies before it
   runs a program, so that an extension built from another stepper.c is refused, not called. */
PyMODINIT_FUNC PyInit__stepper(void) {
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    PyObject *layout = Py_BuildValue(
        "(nnnnnnnnnnnnnn)", (Py_ssize_t)sizeof(qauv_op), (Py_ssize_t)offsetof(qauv_op, kind),
        (Py_ssize_t)offsetof(qauv_op, late), (Py_ssize_t)offsetof(qauv_op, function),
        (Py_ssize_t)offsetof(qauv_op, component), (Py_ssize_t)offsetof(qauv_op, vrs), (Py_ssize_t)offsetof(qauv_op, n),
        (Py_ssize_t)offsetof(qauv_op, offset), (Py_ssize_t)offsetof(qauv_op, index), (Py_ssize_t)offsetof(qauv_op, gil),
        (Py_ssize_t)offsetof(qauv_op, terminate), (Py_ssize_t)offsetof(qauv_op, early),
        (Py_ssize_t)offsetof(qauv_op, status), (Py_ssize_t)offsetof(qauv_op, last_time));
    if (layout == NULL || PyModule_AddObject(m, "OP_LAYOUT", layout) < 0) {
        Py_XDECREF(layout);
        Py_DECREF(m);
        return NULL;
    }
    PyObject *kinds = Py_BuildValue("(iiiiiiiii)", TRANSFER, STEP, PYTHON, TRANSFER3, BOOLEANS3, STEP3, INTEGRATE,
                                    STOPPED, HANDOVER);
    if (kinds == NULL || PyModule_AddObject(m, "OP_KINDS", kinds) < 0) {
        Py_XDECREF(kinds);
        Py_DECREF(m);
        return NULL;
    }
    PyObject *integrator = Py_BuildValue(
        "(nnnnnnnnnnnnnnnnn)(iiiiiiii)", (Py_ssize_t)sizeof(qauv_integrator),
        (Py_ssize_t)offsetof(qauv_integrator, version), (Py_ssize_t)offsetof(qauv_integrator, euler),
        (Py_ssize_t)offsetof(qauv_integrator, step), (Py_ssize_t)offsetof(qauv_integrator, next_event),
        (Py_ssize_t)offsetof(qauv_integrator, component), (Py_ssize_t)offsetof(qauv_integrator, set_time),
        (Py_ssize_t)offsetof(qauv_integrator, set_states), (Py_ssize_t)offsetof(qauv_integrator, get_states),
        (Py_ssize_t)offsetof(qauv_integrator, get_derivatives), (Py_ssize_t)offsetof(qauv_integrator, completed),
        (Py_ssize_t)offsetof(qauv_integrator, nx), (Py_ssize_t)offsetof(qauv_integrator, work),
        (Py_ssize_t)offsetof(qauv_integrator, handover), (Py_ssize_t)offsetof(qauv_integrator, call),
        (Py_ssize_t)offsetof(qauv_integrator, time), (Py_ssize_t)offsetof(qauv_integrator, end), TIME_EVENT, STEP_EVENT, TERMINATE, SET_TIME, SET_STATES,
        GET_STATES, GET_DERIVATIVES, COMPLETED);
    if (integrator == NULL || PyModule_AddObject(m, "INTEGRATOR_LAYOUT", integrator) < 0) {
        Py_XDECREF(integrator);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
