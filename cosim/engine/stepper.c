/* The master's stepping loop in C: the communication steps of one chunk, as a list of operations.
 *
 * Each operation is one FMI call of the master's step t -> t + h (cosim/engine/master.py builds
 * the list once per run): a raw fmi2Get/fmi2Set<Real|Integer|Boolean> of n values between the
 * FMU and a buffer row, an fmi2DoStep, or a Python callable (the String transfers, which go
 * through fmpy). Row k of the chunk is at row0 + (k - first) * stride bytes. The loop stops at
 * the first status other than fmi2OK and hands it back, with where it happened, for the master
 * to judge (a warning is accepted and the loop resumed after that operation). It runs with the
 * GIL held: an FMU of ours then re-enters Python without waiting for the GIL, and any other FMU
 * is called as a plain C function.
 *
 * Times are computed as the master's Python did: t = t0 + k * h, reads at t + h.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <time.h>

typedef int (*transfer_function)(void *component, const unsigned int *vrs, size_t n, void *values);
typedef int (*step_function)(void *component, double t, double h, int no_set_prior_state);

enum { TRANSFER = 0, STEP = 1, PYTHON = 2 };

/* One operation; the layout is mirrored by master.py's ctypes structure _Op. */
typedef struct {
    int32_t kind;       /* TRANSFER, STEP or PYTHON */
    int32_t late;       /* 1: the operation happens at t + h (reads), 0: at t */
    void *function;     /* the FMU's function (TRANSFER, STEP) */
    void *component;    /* the fmi2Component to pass */
    const unsigned int *vrs;
    size_t n;
    intptr_t offset;    /* bytes from the start of the row (TRANSFER) */
    Py_ssize_t index;   /* position in `callables` (PYTHON) */
} qauv_op;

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
"exception a callable raised (status -1).");

static PyObject *run(PyObject *module, PyObject *args) {
    unsigned long long ops_address, row0, timings_address;
    Py_ssize_t n_ops, start_op, stride;
    long long first, start, stop;
    double t0, h;
    PyObject *callables;
    if (!PyArg_ParseTuple(args, "KnddLLLnKnO!K", &ops_address, &n_ops, &t0, &h, &first, &start, &stop, &start_op,
                          &row0, &stride, &PyTuple_Type, &callables, &timings_address))
        return NULL;
    const qauv_op *ops = (const qauv_op *)(uintptr_t)ops_address;
    double *timings = (double *)(uintptr_t)timings_address;
    Py_ssize_t j = start_op;
    for (long long k = start; k < stop; k++, j = 0) {
        double t = t0 + (double)k * h;
        char *row = (char *)(uintptr_t)row0 + (k - first) * stride;
        for (; j < n_ops; j++) {
            const qauv_op *op = &ops[j];
            double started = timings ? now() : 0.0;
            int status;
            if (op->kind == TRANSFER) {
                status = ((transfer_function)op->function)(op->component, op->vrs, op->n, row + op->offset);
            } else if (op->kind == STEP) {
                status = ((step_function)op->function)(op->component, t, h, 1);
            } else {
                PyObject *f = PyTuple_GET_ITEM(callables, op->index);
                PyObject *result = PyObject_CallFunction(f, "Ld", k - first + 1, op->late ? t + h : t);
                if (result == NULL) {
                    PyObject *type, *value, *traceback;
                    PyErr_Fetch(&type, &value, &traceback);
                    PyErr_NormalizeException(&type, &value, &traceback);
                    if (traceback != NULL)
                        PyException_SetTraceback(value, traceback);
                    Py_XDECREF(type);
                    Py_XDECREF(traceback);
                    return Py_BuildValue("LniN", k, j, -1, value);
                }
                status = result == Py_None ? 0 : (int)PyLong_AsLong(result);
                Py_DECREF(result);
            }
            if (timings)
                timings[j] += now() - started;
            if (status != 0)
                return Py_BuildValue("LniO", k, j, status, Py_None);
        }
    }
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

PyMODINIT_FUNC PyInit__stepper(void) { return PyModule_Create(&module); }
