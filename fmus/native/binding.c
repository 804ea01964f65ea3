/*
 * The FMI 2.0 co-simulation functions of a QAUV FMU, calling its Python slave directly.
 *
 * One slave object (a qauv.fmus.slaves.slave_support.QAUVSlave subclass, the
 * pythonfmu Fmi2Slave API) per fmi2Component. This library is loaded by the
 * FMU's loader (loader.c), which has made CPython's symbols global; it
 * exports one symbol, qauv_binding(), the table of the FMI functions.
 *
 * Fast path. The slave keeps every Real variable in one array('d') whose
 * memory this library holds (a buffer export, so it cannot move) with the
 * slot of each value reference resolved once at instantiation:
 * fmi2SetReal and fmi2GetReal copy doubles and call no Python, and need no
 * GIL (FMI forbids concurrent calls on one instance; Python code touches the
 * array only inside this library's calls, under the GIL). fmi2DoStep is one
 * vectorcall of the slave's bound do_step. Before the first step the outputs
 * may depend on Real parameters set through the fast path: such a set marks
 * the outputs stale and the next fmi2GetReal has the slave refresh them.
 * While the slave steps (exitInitializationMode done) with finite inputs,
 * fmi2DoStep reads the inputs and writes the outputs itself around one call of
 * the slave's step(t, h, inputs) (QAUVSlave.binding_step); otherwise, and for
 * anything out of the ordinary (outputs not a tuple of floats, an exception),
 * the slave's Python methods decide, as its do_step would.
 *
 * The Integer and Boolean variables live likewise in one array('q') (a
 * Boolean as 0 or 1): fmi2Get/fmi2SetInteger and fmi2Get/fmi2SetBoolean of
 * known value references of their kind copy its values and call no Python.
 * Everything else (an unknown or mistyped value reference, String, modes,
 * FMU state) calls the slave's Python methods under the GIL.
 *
 * Call states. Every call is checked against the FMI 2.0 co-simulation state machine
 * (docs/binding.md): the component's state is one of the bits below, each FMI function has the
 * mask of the states it is allowed in, and each variable the mask of the states in which fmi2Set
 * may write it (from its causality and variability, given by the slave's binding_table). A call
 * not allowed returns fmi2Error, logs one line naming the call, the variable and the state, and
 * changes nothing. A failed fmi2ExitInitializationMode, fmi2Terminate or fmi2SetFMUstate, or an
 * exception escaping the slave in fmi2DoStep, puts the component in state error; a failed
 * fmi2Reset leaves it without a slave, in state error, where every call but fmi2FreeInstance and
 * fmi2Reset is refused. A step refused by the model (a non-finite input, a ValueError) changes
 * nothing and keeps the state stepComplete.
 *
 * Errors. No Python exception leaves this library: one raised by the slave is
 * logged with status fmi2Error (its type and message) and the call returns
 * fmi2Error. The slave logs refusals through Fmi2Slave.log; after each call
 * the messages are passed to the host's logger (status OK only with logging
 * on) and a call during which one of status error or fatal was logged returns
 * that status.
 *
 * The model code is imported from the FMU's resources under the package name
 * of this build, QAUV_PACKAGE, without touching sys.path; the package carries
 * its own pythonfmu (QAUV_PACKAGE.pythonfmu), so nothing the host has on
 * sys.path or in sys.modules (another pythonfmu, another qauv) reaches the
 * slave (docs/fmus.md, "What they need at run time").
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <ctype.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "binding.h"

#ifndef QAUV_PACKAGE
#error "QAUV_PACKAGE (the package name of this build's model code) must be defined"
#endif
#ifndef QAUV_MODULE
#error "QAUV_MODULE (the slave module inside QAUV_PACKAGE) must be defined"
#endif
#ifndef QAUV_CLASS
#error "QAUV_CLASS (the slave class name, the model identifier) must be defined"
#endif
#if !defined(QAUV_STANDALONE) && !defined(QAUV_PYTHON_EXECUTABLE)
#error "QAUV_PYTHON_EXECUTABLE (the executable of the CPython that built the FMU) must be defined"
#endif

/* Python run once per process by this library: imports the slave class without changing sys.path. */
static const char BOOTSTRAP[] =
    "import importlib, importlib.util, sys\n"
    "def _load(name, folder):\n"
    "    spec = importlib.util.spec_from_file_location(name, folder + '/__init__.py',\n"
    "                                                  submodule_search_locations=[folder])\n"
    "    module = importlib.util.module_from_spec(spec)\n"
    "    sys.modules[name] = module\n"
    "    try:\n"
    "        spec.loader.exec_module(module)\n"
    "    except BaseException:\n"
    "        del sys.modules[name]\n"
    "        raise\n"
    "def slave_class(resources, package, module, name):\n"
    "    if package not in sys.modules:\n"
    "        _load(package, resources + '/' + package)\n"
    "    return getattr(importlib.import_module(package + '.' + module), name)\n";

/* The states of the FMI 2.0 co-simulation state machine, one bit each; their values are
 * slave_support.STATES. A component is never in stepInProgress (no asynchronous step; stepCanceled
 * neither) nor fatal (never reported): the bit names the state where fmi2CancelStep is allowed. */
enum {
    INSTANTIATED = 1 << 0,
    INITIALIZATION_MODE = 1 << 1,
    STEP_COMPLETE = 1 << 2,
    STEP_FAILED = 1 << 3,
    TERMINATED = 1 << 4,
    ERROR_STATE = 1 << 5,
    STEP_IN_PROGRESS = 1 << 6,
    EVENT_MODE = 1 << 7,           /* Model Exchange (FMI 2.0.4 §3.2.3) */
    CONTINUOUS_TIME_MODE = 1 << 8,
};
#define N_STATES 9
/* The names of the states, per FMI version of the importer (FMI 3.0.1 §4.2.5 names them as modes: stepComplete
 * is StepMode; FMI 3.0 has no stepFailed, which these FMUs never reach either). */
static const char *const STATE_NAMES[2][N_STATES] = {
    {"instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error", "stepInProgress",
     "eventMode", "continuousTimeMode"},
    {"Instantiated", "InitializationMode", "StepMode", "StepDiscarded", "Terminated", "error", "stepInProgress",
     "EventMode", "ContinuousTimeMode"},
};

/* The states each call is allowed in (FMI 2.0.4 §4.2.4, the co-simulation table, and §3.2.3, the Model Exchange
 * one: a component is of one interface and never reaches the other's states). */
#define ME_STATES (EVENT_MODE | CONTINUOUS_TIME_MODE)
#define CS_ONLY_STATES (STEP_COMPLETE | STEP_FAILED | STEP_IN_PROGRESS)
#define ALL_STATES (INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE \
                    | ME_STATES)
#define MODE_SETUP INSTANTIATED                     /* fmi2SetupExperiment, fmi2EnterInitializationMode */
#define MODE_EXIT INITIALIZATION_MODE               /* fmi2ExitInitializationMode */
#define MODE_TERMINATE (STEP_COMPLETE | STEP_FAILED | ME_STATES) /* fmi2Terminate */
#define MODE_GET (INITIALIZATION_MODE | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE | ME_STATES)
#define MODE_SET (INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE | ME_STATES)
/* Model Exchange only (§3.2.3) */
#define MODE_ENTER_EVENT ME_STATES                  /* fmi2EnterEventMode */
#define MODE_EVENT EVENT_MODE                       /* fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode */
#define MODE_CONTINUOUS CONTINUOUS_TIME_MODE        /* fmi2CompletedIntegratorStep, fmi2SetContinuousStates */
#define MODE_SET_TIME ME_STATES                     /* fmi2SetTime */
#define MODE_GET_STATES (INITIALIZATION_MODE | ME_STATES | TERMINATED | ERROR_STATE) /* states, event indicators */
#define MODE_DERIVATIVES (ME_STATES | TERMINATED | ERROR_STATE) /* fmi2GetDerivatives */
#define MODE_NOMINALS (INSTANTIATED | ME_STATES | TERMINATED | ERROR_STATE) /* fmi2GetNominalsOfContinuousStates */
/* FMI 3.0 (§3.2.1, as the Modelica Reference FMUs enforce it) differs in two: fmi3EnterEventMode is left to
 * Continuous-Time Mode (Event Mode is entered once), fmi3GetNominalsOfContinuousStates is allowed from
 * Initialization Mode on, not in Instantiated. */
#define MODE3_ENTER_EVENT CONTINUOUS_TIME_MODE
#define MODE3_NOMINALS (INITIALIZATION_MODE | ME_STATES | TERMINATED | ERROR_STATE)
#define MODE_STEP STEP_COMPLETE                     /* fmi2DoStep */
#define MODE_STATUS (STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | TERMINATED) /* fmi2Get*Status */

/* A compiled Model Exchange right-hand side (fmus/slaves/compiled.py, c_entry): dx/dt at `time` (s) of the
 * states under the inputs (the Real slots of both), written into dx; 0 done, 1 refused (the checked route says
 * why), -1 an exception set. As Cython names its C type in the capsule, the model's struct between the two: */
typedef int (*rate_entry)(PyObject *model, double time, double *states, double *inputs, double *dx);
/* A compiled co-simulation step (the same, step_entry): the step from t over h (s) on the inputs (the Real input
 * slots, then the Integer and Boolean input slots), the outputs written into the Real and the Integer and
 * Boolean output slots; 0 done, -1 an exception set (a refused step's). */
typedef int (*step_entry)(PyObject *model, double t, double h, double *inputs, double *outputs,
                          long long *integer_inputs, long long *integer_outputs);
static const char ENTRY_TYPE_PREFIX[] = "int (struct __pyx_obj_";
static const char RATE_TYPE_SUFFIX[] = " *, double, double *, double *, double *)";
static const char STEP_TYPE_SUFFIX[] = " *, double, double, double *, double *, PY_LONG_LONG *, PY_LONG_LONG *)";
/* (Cython names long long by CPython's macro for it, PY_LONG_LONG) */

typedef struct {
    fmi2CallbackFunctions host;
    char *name;
    char *resources;
    fmi2Boolean visible;
    fmi2Boolean logging_on;
    PyObject *slave;
    PyObject *log_queue;  /* the slave's list of pythonfmu LogMsg, drained after every call */
    PyObject *do_step;    /* bound method */
    Py_buffer reals;      /* export of the slave's array('d') of Real values */
    Py_buffer integers;   /* export of its array('q') of Integer and Boolean values (a Boolean 0 or 1) */
    int state;            /* one of the state bits */
    size_t n_vr;          /* value references 0 .. n_vr - 1 are known */
    Py_ssize_t *slot;     /* slot of each value reference in reals (a Real) or integers (Integer, Boolean), else -1 */
    char *kind;           /* 'R', 'I', 'B', 'S' of each value reference, 0 for none */
    unsigned short *settable; /* the states in which fmi2Set may write it */
    char **label;         /* "name (causality, variability)" of each value reference, NULL for none */
    int stepping;         /* exitInitializationMode succeeded: outputs are published by the slave */
    PyObject *step;       /* fmi2DoStep's fast path (QAUVSlave.binding_step): bound step(t, h, *inputs), */
    PyObject *publish;    /*   publish_outputs(outputs) for outputs not a tuple of floats, */
    PyObject *refused;    /*   step_refused(error) for an exception; NULL: no fast path */
    Py_ssize_t n_outputs; /* Real outputs: slots 0 .. n_outputs - 1; the inputs follow */
    Py_ssize_t n_integer_outputs; /* Integer and Boolean outputs: their slots 0 .. n_integer_outputs - 1;
                                   * the inputs follow */
    Py_ssize_t n_groups;  /* groups of inputs passed to step, each a tuple of floats */
    Py_ssize_t *group;    /* the size of each group */
    PyObject **inputs;    /* the tuple of each group passed last (NULL before), passed again while its values stay */
    PyObject *times[2];   /* the floats t and h passed last to do_step or step (NULL before) */
    step_entry c_step;    /* the slave's step_entry(): its compiled step, called on the Real slots with its */
    PyObject *step_model; /*   model; Py_None: none; NULL until asked for while stepping, again after a restart */
    int stale;            /* a Real was set since the outputs were last published */
    int fmi3;             /* instantiated for an FMI 3.0 importer: messages name FMI 3.0 calls and states */
    int me;               /* instantiated for Model Exchange (docs/model-exchange.md) */
    Py_ssize_t n_states;  /* the continuous states (Model Exchange), Real slots 0 .. n_states - 1 */
    Py_ssize_t der_slot;  /*   the Real slot of the first der(<state>), -1 for none */
    PyObject *derivatives; /*  bound binding_derivatives(t): their derivatives, a tuple of floats, or None */
    rate_entry rate;      /*   the slave's derivative_entry(): its compiled right-hand side, called on the Real */
    PyObject *rate_model; /*   slots with its model; Py_None: none; NULL until asked for while stepping, again
                           *   after a restart */
    double time;          /*   the time of fmi2SetupExperiment, then of fmi2SetTime (s) */
    PyObject *time_value; /*   the float passed to derivatives last (NULL before) */
} Component;

/* The most groups of inputs that fmi2DoStep's fast path passes to the slave's step. */
#define MAX_INPUT_GROUPS 8

static pthread_once_t python_once = PTHREAD_ONCE_INIT;
static PyObject *slave_class_loader = NULL; /* BOOTSTRAP's slave_class, created under the GIL */

static char python_start_error[4096] = "CPython did not start"; /* why start_python could not, if it could not */
#ifdef QAUV_STANDALONE /* the FMU's own interpreter, isolated (standalone.c, docs/standalone.md) */
#include "standalone.h"
static const char *standalone_resources = NULL; /* the first instance's resources: the interpreter's home */
#endif

/* A host without a running interpreter gets one, its GIL released for PyGILState_Ensure. A standalone FMU
 * starts its own, isolated (standalone.c). Otherwise it is started as the CPython that built the FMU,
 * QAUV_PYTHON_EXECUTABLE, so that its standard library is that CPython's: left to itself, CPython would take
 * the first `python3` on the host's PATH for its prefix, another CPython's (docs/binding.md §2). Where that
 * file is gone, the libpython loaded falls back on its own prefix. */
static void start_python(void)
{
#ifdef QAUV_STANDALONE
    if (standalone_start_python(standalone_resources, python_start_error, sizeof python_start_error)) {
        PyEval_SaveThread();
    }
#else
    PyConfig config;
    PyStatus status;

    if (Py_IsInitialized()) {
        return;
    }
    PyConfig_InitPythonConfig(&config);
    config.install_signal_handlers = 0;
    config.parse_argv = 0;
    config.configure_c_stdio = 0;
    status = PyConfig_SetBytesString(&config, &config.program_name, QAUV_PYTHON_EXECUTABLE);
    if (!PyStatus_Exception(status)) {
        status = Py_InitializeFromConfig(&config);
    }
    PyConfig_Clear(&config);
    if (PyStatus_Exception(status)) {
        snprintf(python_start_error, sizeof python_start_error, "starting CPython (as %s) failed: %s%s%s",
                 QAUV_PYTHON_EXECUTABLE, status.func != NULL ? status.func : "", status.func != NULL ? ": " : "",
                 status.err_msg != NULL ? status.err_msg : "(no message)");
        return;
    }
    PyEval_SaveThread();
#endif
}

static fmi2Status evaluate_derivatives(Component *c, fmi2Real dx[], const char *call);

/* ---- logging ------------------------------------------------------------------------------- */

/* The FMI 3.0 names of the FMI 2.0 calls whose name is not the FMI 2.0 one with prefix fmi3; the FMI version
 * named in messages is translated as well. */
static const char *const FMI3_NAMES[][2] = {
    {"fmi2Instantiate", "fmi3InstantiateCoSimulation"}, {"fmi2SetupExperiment", "fmi3EnterInitializationMode"},
    {"fmi2GetReal", "fmi3GetFloat64"}, {"fmi2SetReal", "fmi3SetFloat64"},
    {"fmi2GetInteger", "fmi3GetInt32"}, {"fmi2SetInteger", "fmi3SetInt32"},
    {"fmi2GetFMUstate", "fmi3GetFMUState"}, {"fmi2SetFMUstate", "fmi3SetFMUState"},
    {"fmi2FreeFMUstate", "fmi3FreeFMUState"}, {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
    {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"}, {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
    {"fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"}, {"fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"},
    {"FMI 2.0", "FMI 3.0"},
};

/* `message` with every FMI 2.0 call name (fmi2 followed by letters) and "FMI 2.0" in their FMI 3.0 form. */
static const char *as_fmi3(const char *message, char *text, size_t size)
{
    size_t used = 0, n_names = sizeof FMI3_NAMES / sizeof FMI3_NAMES[0];
    const char *p = message;

    while (*p && used + 1 < size) {
        int call = strncmp(p, "fmi2", 4) == 0;
        size_t k, length = call ? 4 : strncmp(p, "FMI 2.0", 7) == 0 ? 7 : 0;
        if (length == 0) {
            text[used++] = *p++;
            continue;
        }
        while (call && isalpha((unsigned char)p[length])) {
            length++;
        }
        for (k = 0; k < n_names; k++) {
            if (strlen(FMI3_NAMES[k][0]) == length && strncmp(p, FMI3_NAMES[k][0], length) == 0) {
                break;
            }
        }
        if (k < n_names) {
            used += (size_t)snprintf(text + used, size - used, "%s", FMI3_NAMES[k][1]);
        } else {
            used += (size_t)snprintf(text + used, size - used, "fmi3%.*s", (int)(length - 4), p + 4);
        }
        p += length;
    }
    text[used < size ? used : size - 1] = '\0';
    return text;
}

static void host_log(Component *c, fmi2Status status, const char *category, const char *message)
{
    char text[4096];

    if (c->host.logger != NULL && (status != fmi2OK || c->logging_on)) {
        c->host.logger(c->host.componentEnvironment, c->name, status, category, "%s",
                       c->fmi3 ? as_fmi3(message, text, sizeof text) : message);
    }
}

static const char *category_of(fmi2Status status)
{
    static const char *names[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                  "logStatusFatal", "logAll"};
    return names[status <= fmi2Pending ? status : fmi2Pending];
}

/* Log the pending Python exception as an error of `call` and clear it; returns fmi2Error. */
static fmi2Status report_exception(Component *c, const char *call)
{
    PyObject *type, *value, *traceback, *text = NULL;
    const char *message = "unknown error";
    char line[2048];

    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    if (value != NULL && (text = PyObject_Str(value)) != NULL) {
        message = PyUnicode_AsUTF8(text);
    }
    snprintf(line, sizeof line, "%s: %s: internal error %s: %s", c->name, call,
             type != NULL ? ((PyTypeObject *)type)->tp_name : "?", message != NULL ? message : "?");
    PyErr_Clear();
    Py_XDECREF(text);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    host_log(c, fmi2Error, "logStatusError", line);
    return fmi2Error;
}

/* Pass the slave's queued messages to the host; the worst status logged (OK, or error or fatal). */
static fmi2Status drain_log(Component *c)
{
    fmi2Status worst = fmi2OK;
    Py_ssize_t i, n = PyList_GET_SIZE(c->log_queue);

    for (i = 0; i < n; i++) {
        PyObject *item = PyList_GET_ITEM(c->log_queue, i);
        PyObject *status = PyObject_GetAttrString(item, "status");
        PyObject *category = PyObject_GetAttrString(item, "category");
        PyObject *message = PyObject_GetAttrString(item, "msg");
        long code = status != NULL ? PyLong_AsLong(status) : fmi2Error;
        const char *cat = category != NULL && PyUnicode_Check(category) ? PyUnicode_AsUTF8(category) : NULL;
        const char *text = message != NULL && PyUnicode_Check(message) ? PyUnicode_AsUTF8(message) : NULL;
        fmi2Status s = code >= fmi2OK && code <= fmi2Fatal ? (fmi2Status)code : fmi2Error;

        PyErr_Clear();
        host_log(c, s, cat != NULL ? cat : category_of(s), text != NULL ? text : "(unreadable log message)");
        if (s >= fmi2Error && s > worst) {
            worst = s;
        }
        Py_XDECREF(status);
        Py_XDECREF(category);
        Py_XDECREF(message);
    }
    if (n > 0) {
        PyList_SetSlice(c->log_queue, 0, n, NULL);
    }
    return worst;
}

/* The status of a call that ended with `status`: the worse of it and what the slave logged. */
static fmi2Status finish(Component *c, fmi2Status status)
{
    fmi2Status logged = drain_log(c);
    return logged > status ? logged : status;
}

/* ---- call states -------------------------------------------------------------------------- */

static const char *state_name(const Component *c, int state)
{
    int i;
    for (i = 0; i < N_STATES; i++) {
        if (state == 1 << i) {
            return STATE_NAMES[c->fmi3][i];
        }
    }
    return "?";
}

/* The names of the states in `states`, comma-separated, into text (size bytes); "none" for none. */
static const char *state_list(const Component *c, int states, char *text, size_t size)
{
    size_t used = 0;
    int i;
    text[0] = '\0';
    for (i = 0; i < N_STATES; i++) {
        if (states & (1 << i)) {
            used += (size_t)snprintf(text + used, used < size ? size - used : 0, "%s%s", used ? ", " : "",
                                     STATE_NAMES[c->fmi3][i]);
        }
    }
    return used ? text : "none";
}

/* Whether `call` may run now: the component has its slave and is in one of `states`; else fmi2Error is
 * logged as one line naming the call and the state, and 0 returned. */
static int may(Component *c, const char *call, int states)
{
    char line[512], allowed[128];

    if (c == NULL) {
        return 0;
    }
    if (c->slave == NULL) {
        snprintf(line, sizeof line, "%s: %s refused in state error: the instance has no model since fmi2Reset "
                 "failed; expected fmi2FreeInstance or fmi2Reset", c->name, call);
    } else if (c->state & states) {
        return 1;
    } else {
        snprintf(line, sizeof line, "%s: %s is not allowed in state %s (FMI 2.0 %s: allowed in %s)",
                 c->name, call, state_name(c, c->state), c->me ? "Model Exchange" : "co-simulation",
                 state_list(c, states & ~(c->me ? CS_ONLY_STATES : ME_STATES), allowed, sizeof allowed));
    }
    host_log(c, fmi2Error, "logStatusError", line);
    return 0;
}

/* Whether fmi2Set<kind> (`call`) may write value reference vr (known, of that kind) in the current state;
 * else one line naming the call, the variable and the state is logged and 0 returned. */
static int may_set(Component *c, const char *call, fmi2ValueReference vr)
{
    char line[640], allowed[128];

    if (c->settable[vr] & c->state) {
        return 1;
    }
    snprintf(line, sizeof line, "%s: %s: %s, value reference %u, cannot be set in state %s (settable in: %s)",
             c->name, call, c->label[vr], vr, state_name(c, c->state),
             state_list(c, c->settable[vr] & ~(c->me ? CS_ONLY_STATES : ME_STATES), allowed, sizeof allowed));
    host_log(c, fmi2Error, "logStatusError", line);
    return 0;
}

/* The state after a call that ended with `status`: `next` if it succeeded, else `failed`. */
static void move(Component *c, fmi2Status status, int next, int failed)
{
    c->state = status <= fmi2Warning ? next : failed;
}

/* Call slave.<method>(*args) (args a new tuple, stolen); its result (new reference) or NULL after logging. */
static PyObject *call_method(Component *c, const char *method, PyObject *args, const char *call)
{
    PyObject *function, *result = NULL;

    if (args == NULL) {
        report_exception(c, call);
        return NULL;
    }
    function = PyObject_GetAttrString(c->slave, method);
    if (function != NULL) {
        result = PyObject_Call(function, args, NULL);
        Py_DECREF(function);
    }
    Py_DECREF(args);
    if (result == NULL) {
        report_exception(c, call);
    }
    return result;
}

/* slave.<method>(*args) for its effect: the call's status. Holds the GIL itself. */
static fmi2Status run_method(Component *c, const char *method, PyObject *(*make_args)(void *), void *data,
                             const char *call)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *result = call_method(c, method, make_args ? make_args(data) : PyTuple_New(0), call);
    fmi2Status status = result != NULL ? fmi2OK : fmi2Error;

    Py_XDECREF(result);
    status = finish(c, status);
    PyGILState_Release(gil);
    return status;
}

/* ---- the slave and its tables ------------------------------------------------------------- */

/* The resources folder of a file: URI (file:///p, file:/p, file://localhost/p, %XX escapes) or a plain path. */
static char *resources_path(const char *location)
{
    const char *p = location;
    char *out, *q;

    if (location == NULL) {
        return NULL;
    }
    if (strncmp(p, "file://localhost/", 17) == 0) {
        p += 16;
    } else if (strncmp(p, "file:///", 8) == 0) {
        p += 7;
    } else if (strncmp(p, "file:/", 6) == 0) {
        p += 5;
    }
    out = q = (char *)malloc(strlen(p) + 1);
    if (out == NULL) {
        return NULL;
    }
    while (*p) {
        unsigned int byte;
        if (p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%2x", &byte) == 1) {
            *q++ = (char)byte;
            p += 3;
        } else {
            *q++ = *p++;
        }
    }
    while (q > out + 1 && q[-1] == '/') {
        q--;
    }
    *q = '\0';
    return out;
}

static PyObject *get_slave_class(Component *c)
{
    if (slave_class_loader == NULL) {
        PyObject *globals = PyDict_New();
        PyObject *done;
        if (globals == NULL || PyDict_SetItemString(globals, "__builtins__", PyEval_GetBuiltins()) < 0) {
            Py_XDECREF(globals);
            return NULL;
        }
        done = PyRun_String(BOOTSTRAP, Py_file_input, globals, globals);
        if (done != NULL) {
            slave_class_loader = PyDict_GetItemString(globals, "slave_class");
            Py_XINCREF(slave_class_loader);
        }
        Py_XDECREF(done);
        Py_DECREF(globals);
        if (slave_class_loader == NULL) {
            return NULL;
        }
    }
    return PyObject_CallFunction(slave_class_loader, "ssss", c->resources, QAUV_PACKAGE, QAUV_MODULE, QAUV_CLASS);
}

/* Resolve the slave's binding_step() for fmi2DoStep's fast path (none when it has no such method); 0 with
 * the reason logged on failure. */
static int fast_step_table(Component *c)
{
    PyObject *spec, *step, *publish, *refused, *groups = NULL;
    Py_ssize_t i, n_inputs = 0;

    if (!PyObject_HasAttrString(c->slave, "binding_step")) {
        return 1;
    }
    spec = PyObject_CallMethod(c->slave, "binding_step", NULL);
    /* borrowed references until the whole spec is read: release_slave clears what is stored here */
    if (spec != NULL && PyArg_ParseTuple(spec, "OOOnnO", &step, &publish, &refused, &c->n_outputs,
                                         &c->n_integer_outputs, &groups)
        && (groups = PySequence_Fast(groups, "input groups")) != NULL) {
        c->step = Py_NewRef(step);
        c->publish = Py_NewRef(publish);
        c->refused = Py_NewRef(refused);
        c->n_groups = PySequence_Fast_GET_SIZE(groups);
        c->group = (Py_ssize_t *)malloc((c->n_groups ? c->n_groups : 1) * sizeof *c->group);
        c->inputs = (PyObject **)calloc(c->n_groups ? c->n_groups : 1, sizeof *c->inputs);
        if (c->group == NULL || c->inputs == NULL) {
            PyErr_NoMemory();
        }
        for (i = 0; c->group != NULL && i < c->n_groups && !PyErr_Occurred(); i++) {
            c->group[i] = PyLong_AsSsize_t(PySequence_Fast_GET_ITEM(groups, i));
            n_inputs += c->group[i];
            if (c->group[i] < 0 && !PyErr_Occurred()) {
                PyErr_SetString(PyExc_ValueError, "an input group of negative size");
            }
        }
        if (!PyErr_Occurred() && c->n_groups > MAX_INPUT_GROUPS) {
            PyErr_Format(PyExc_ValueError, "%zd input groups: at most %d", c->n_groups, MAX_INPUT_GROUPS);
        }
        if (!PyErr_Occurred() && (c->n_outputs < 0 ||
                                  c->n_outputs + n_inputs > c->reals.len / (Py_ssize_t)sizeof(double))) {
            PyErr_SetString(PyExc_IndexError, "the outputs and inputs of binding_step are outside the Real array");
        }
        if (!PyErr_Occurred() && (c->n_integer_outputs < 0 ||
                                  c->n_integer_outputs > c->integers.len / (Py_ssize_t)sizeof(long long))) {
            PyErr_SetString(PyExc_IndexError, "the Integer outputs of binding_step are outside the Integer array");
        }
        Py_DECREF(groups);
    }
    Py_XDECREF(spec);
    if (PyErr_Occurred()) {
        report_exception(c, "fmi2Instantiate: the slave's binding_step");
        return 0;
    }
    return 1;
}

/* Resolve the slave's derivative_table() (its continuous states, der(<state>) variables and derivatives) and,
 * for a Model Exchange instance, have it enter Model Exchange; 0 with the reason logged on failure (a slave that
 * has no Model Exchange interface among them). */
static int derivative_table(Component *c)
{
    PyObject *table, *derivatives = NULL, *entered;
    Py_ssize_t n_reals = c->reals.len / (Py_ssize_t)sizeof(double);

    if (!PyObject_HasAttrString(c->slave, "derivative_table")) {
        c->der_slot = -1;
        table = NULL;
    } else if ((table = PyObject_CallMethod(c->slave, "derivative_table", NULL)) != NULL
               && PyArg_ParseTuple(table, "nnO", &c->n_states, &c->der_slot, &derivatives)) {
        if (c->n_states < 0 || c->n_states > n_reals || (c->n_states > 0 && (c->der_slot < 0 || c->der_slot
                                                                              + c->n_states > n_reals))) {
            PyErr_SetString(PyExc_IndexError, "the continuous states or their derivatives are outside the Real array");
        } else if (c->n_states > 0) {
            c->derivatives = Py_NewRef(derivatives);
        }
    }
    Py_XDECREF(table);
    if (!PyErr_Occurred() && c->me) {
        entered = PyObject_CallMethod(c->slave, "enter_model_exchange", NULL);
        Py_XDECREF(entered);
    }
    if (PyErr_Occurred()) {
        report_exception(c, "fmi2Instantiate: the slave's Model Exchange table");
        return 0;
    }
    return 1;
}

/* Create the Python slave and resolve its tables; 0 with the reason logged on failure. */
static int create_slave(Component *c)
{
    PyObject *cls = get_slave_class(c), *kwargs = NULL, *empty = NULL, *table = NULL;
    PyObject *reals, *integers, *entries;
    Py_ssize_t i, n;
    size_t max_vr = 0;
    int ok = 0;

    if (cls == NULL) {
        report_exception(c, "fmi2Instantiate: loading the model code");
        return 0;
    }
    kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", c->name, "resources", c->resources, "visible",
                           c->visible ? Py_True : Py_False);
    empty = PyTuple_New(0);
    if (kwargs != NULL && empty != NULL) {
        c->slave = PyObject_Call(cls, empty, kwargs);
    }
    Py_DECREF(cls);
    Py_XDECREF(kwargs);
    Py_XDECREF(empty);
    if (c->slave == NULL) {
        report_exception(c, "fmi2Instantiate: creating the slave");
        return 0;
    }
    c->log_queue = PyObject_GetAttrString(c->slave, "log_queue");
    c->do_step = PyObject_GetAttrString(c->slave, "do_step");
    table = PyObject_CallMethod(c->slave, "binding_table", NULL);
    if (c->log_queue == NULL || !PyList_Check(c->log_queue) || c->do_step == NULL || table == NULL) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_TypeError, "the slave's log_queue is not a list");
        }
        report_exception(c, "fmi2Instantiate: the slave's binding table");
        goto done;
    }
    /* table = (array('d') of Real values, array('q') of Integer and Boolean values,
     *          [(value reference, kind, slot, states settable, label), ...]) */
    if (!PyArg_ParseTuple(table, "OOO", &reals, &integers, &entries)
        || PyObject_GetBuffer(reals, &c->reals, PyBUF_WRITABLE) < 0
        || PyObject_GetBuffer(integers, &c->integers, PyBUF_WRITABLE | PyBUF_FORMAT) < 0) {
        report_exception(c, "fmi2Instantiate: the slave's binding table");
        goto done;
    }
    if (c->reals.itemsize != sizeof(double) || c->integers.itemsize != sizeof(long long)
        || strcmp(c->integers.format, "q") != 0 || (entries = PySequence_Fast(entries, "entries")) == NULL) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_TypeError, "the values are not an array of doubles and one of 64-bit integers");
        }
        report_exception(c, "fmi2Instantiate: the slave's binding table");
        goto done;
    }
    n = PySequence_Fast_GET_SIZE(entries);
    for (i = 0; i < n; i++) {
        unsigned long vr = 0;
        Py_ssize_t slot = 0;
        int kind = 0, states = 0;
        const char *label = NULL;
        if (!PyArg_ParseTuple(PySequence_Fast_GET_ITEM(entries, i), "kCnis", &vr, &kind, &slot, &states, &label)) {
            break;
        }
        if (vr + 1 > max_vr) {
            max_vr = vr + 1;
        }
    }
    if (!PyErr_Occurred()) {
        c->n_vr = max_vr;
        c->slot = (Py_ssize_t *)malloc((max_vr ? max_vr : 1) * sizeof *c->slot);
        c->kind = (char *)calloc(max_vr ? max_vr : 1, 1);
        c->settable = (unsigned short *)calloc(max_vr ? max_vr : 1, sizeof *c->settable);
        c->label = (char **)calloc(max_vr ? max_vr : 1, sizeof *c->label);
        if (c->slot == NULL || c->kind == NULL || c->settable == NULL || c->label == NULL) {
            PyErr_NoMemory();
        }
    }
    if (!PyErr_Occurred()) {
        size_t k;
        for (k = 0; k < max_vr; k++) {
            c->slot[k] = -1;
        }
        for (i = 0; i < n && !PyErr_Occurred(); i++) {
            unsigned long vr;
            Py_ssize_t slot;
            int kind, states;
            const char *label;
            PyArg_ParseTuple(PySequence_Fast_GET_ITEM(entries, i), "kCnis", &vr, &kind, &slot, &states, &label);
            if (kind == 'R' && (slot < 0 || slot >= c->reals.len / (Py_ssize_t)sizeof(double))) {
                PyErr_Format(PyExc_IndexError, "slot %zd of value reference %lu is outside the Real array", slot, vr);
                break;
            }
            if ((kind == 'I' || kind == 'B') && (slot < 0 || slot >= c->integers.len / (Py_ssize_t)sizeof(long long))) {
                PyErr_Format(PyExc_IndexError, "slot %zd of value reference %lu is outside the Integer array", slot, vr);
                break;
            }
            c->slot[vr] = kind == 'R' || kind == 'I' || kind == 'B' ? slot : -1;
            c->kind[vr] = (char)kind;
            c->settable[vr] = (unsigned short)states;
            free(c->label[vr]);
            if ((c->label[vr] = strdup(label)) == NULL) {
                PyErr_NoMemory();
            }
        }
    }
    Py_DECREF(entries);
    if (PyErr_Occurred()) {
        report_exception(c, "fmi2Instantiate: the slave's binding table");
        goto done;
    }
    ok = fast_step_table(c) && derivative_table(c);
done:
    Py_XDECREF(table);
    return ok;
}

static void release_slave(Component *c)
{
    if (c->reals.obj != NULL) {
        PyBuffer_Release(&c->reals);
        c->reals.obj = NULL;
    }
    if (c->integers.obj != NULL) {
        PyBuffer_Release(&c->integers);
        c->integers.obj = NULL;
    }
    Py_CLEAR(c->do_step);
    Py_CLEAR(c->derivatives);
    Py_CLEAR(c->rate_model);
    Py_CLEAR(c->step_model);
    Py_CLEAR(c->time_value);
    c->n_states = 0;
    Py_CLEAR(c->step);
    Py_CLEAR(c->publish);
    Py_CLEAR(c->refused);
    for (Py_ssize_t g = 0; c->inputs != NULL && g < c->n_groups; g++) {
        Py_CLEAR(c->inputs[g]);
    }
    Py_CLEAR(c->times[0]);
    Py_CLEAR(c->times[1]);
    free(c->inputs);
    free(c->group);
    c->inputs = NULL;
    c->group = NULL;
    c->n_groups = 0;
    Py_CLEAR(c->log_queue);
    Py_CLEAR(c->slave);
    for (size_t k = 0; c->label != NULL && k < c->n_vr; k++) {
        free(c->label[k]);
    }
    free(c->slot);
    free(c->kind);
    free(c->settable);
    free(c->label);
    c->slot = NULL;
    c->kind = NULL;
    c->settable = NULL;
    c->label = NULL;
    c->n_vr = 0;
    c->stepping = 0;
    c->stale = 1;
}

static void free_component(Component *c)
{
    free(c->name);
    free(c->resources);
    free(c);
}

static fmi2Component instantiate_as(int fmi_version, fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                    fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                    fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Component *c;
    PyGILState_STATE gil;
    fmi2Status logged;
    int ok;

    (void)fmuGUID;
    if (functions == NULL || (c = (Component *)calloc(1, sizeof *c)) == NULL) {
        return NULL;
    }
    c->host = *functions;
    c->name = strdup(instanceName != NULL ? instanceName : "");
    c->resources = resources_path(fmuResourceLocation);
    c->visible = visible;
    c->logging_on = loggingOn;
    c->state = INSTANTIATED;
    c->stale = 1;
    c->fmi3 = fmi_version == 3;
    c->me = fmuType == fmi2ModelExchange;
    if ((fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) || c->resources == NULL || c->name == NULL) {
        host_log(c, fmi2Error, "logStatusError",
                 c->resources != NULL && c->name != NULL ? "fmi2Instantiate: fmuType is neither fmi2CoSimulation nor "
                                                           "fmi2ModelExchange"
                                                         : "fmi2Instantiate: no resource location (fmuResourceLocation) given");
        free_component(c);
        return NULL;
    }
#ifdef QAUV_STANDALONE
    standalone_resources = c->resources;
#endif
    pthread_once(&python_once, start_python);
    if (!Py_IsInitialized()) {
        host_log(c, fmi2Fatal, "logStatusFatal", python_start_error);
        free_component(c);
        return NULL;
    }
    gil = PyGILState_Ensure();
    ok = create_slave(c);
    logged = c->log_queue != NULL ? drain_log(c) : fmi2OK;
    if (!ok || logged >= fmi2Error) {
        release_slave(c);
        PyGILState_Release(gil);
        free_component(c);
        return NULL;
    }
    PyGILState_Release(gil);
    return c;
}

static fmi2Component instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                 fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                 fmi2Boolean visible, fmi2Boolean loggingOn)
{
    return instantiate_as(2, instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

static void free_instance(fmi2Component component)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;

    if (c == NULL) {
        return;
    }
    gil = PyGILState_Ensure();
    release_slave(c);
    PyGILState_Release(gil);
    free_component(c);
}

static fmi2Status set_debug_logging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[])
{
    (void)n;
    (void)categories;
    if (!may((Component *)c, "fmi2SetDebugLogging", ALL_STATES)) {
        return fmi2Error;
    }
    ((Component *)c)->logging_on = on;
    return fmi2OK;
}

/* ---- modes --------------------------------------------------------------------------------- */

typedef struct {
    fmi2Real t0, tolerance, stop;
    fmi2Boolean tolerance_defined, stop_defined;
} Experiment;

static PyObject *experiment_args(void *data)
{
    const Experiment *e = (const Experiment *)data;
    PyObject *stop = e->stop_defined ? PyFloat_FromDouble(e->stop) : Py_NewRef(Py_None);
    PyObject *tolerance = e->tolerance_defined ? PyFloat_FromDouble(e->tolerance) : Py_NewRef(Py_None);
    return Py_BuildValue("(dNN)", e->t0, stop, tolerance);
}

static fmi2Status setup_experiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                                   fmi2Real t0, fmi2Boolean stop_defined, fmi2Real stop)
{
    Experiment e = {t0, tolerance, stop, tolerance_defined, stop_defined};
    if (!may((Component *)c, "fmi2SetupExperiment", MODE_SETUP)) {
        return fmi2Error;
    }
    ((Component *)c)->time = t0;
    return run_method((Component *)c, "setup_experiment", experiment_args, &e, "fmi2SetupExperiment");
}

static fmi2Status enter_initialization_mode(fmi2Component component)
{
    Component *c = (Component *)component;
    fmi2Status status;

    if (!may(c, "fmi2EnterInitializationMode", MODE_SETUP)) {
        return fmi2Error;
    }
    status = run_method(c, "enter_initialization_mode", NULL, NULL, "fmi2EnterInitializationMode");
    move(c, status, INITIALIZATION_MODE, c->state);
    return status;
}

/* True when the slave reports started (its attribute `started`); the GIL is held by the caller. */
static int slave_started(Component *c)
{
    PyObject *started = PyObject_GetAttrString(c->slave, "started");
    int on = started != NULL && PyObject_IsTrue(started) == 1;
    Py_XDECREF(started);
    PyErr_Clear();
    return on;
}

static fmi2Status exit_initialization_mode(fmi2Component component)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *result;
    fmi2Status status;

    if (!may(c, "fmi2ExitInitializationMode", MODE_EXIT)) {
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    result = call_method(c, "exit_initialization_mode", PyTuple_New(0), "fmi2ExitInitializationMode");
    status = finish(c, result != NULL ? fmi2OK : fmi2Error);
    Py_XDECREF(result);
    c->stepping = status <= fmi2Warning && slave_started(c);
    c->stale = !c->stepping;
    Py_CLEAR(c->rate_model); /* the model the slave started anew */
    Py_CLEAR(c->step_model);
    move(c, c->stepping ? fmi2OK : fmi2Error, c->me ? EVENT_MODE : STEP_COMPLETE, ERROR_STATE);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status terminate(fmi2Component component)
{
    Component *c = (Component *)component;
    fmi2Status status;

    if (!may(c, "fmi2Terminate", MODE_TERMINATE)) {
        return fmi2Error;
    }
    status = run_method(c, "terminate", NULL, NULL, "fmi2Terminate");
    move(c, status, TERMINATED, ERROR_STATE);
    return status;
}

/* FMI 2.0 reset: back to the state after fmi2Instantiate, i.e. a new slave. A failure leaves the component
 * without a slave, in state error: every later call but fmi2FreeInstance and fmi2Reset is refused. */
static fmi2Status reset(fmi2Component component)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    fmi2Status status;

    if (c == NULL) {
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    release_slave(c);
    status = create_slave(c) ? fmi2OK : fmi2Error;
    if (c->log_queue != NULL) {
        status = finish(c, status);
    }
    if (status > fmi2Warning) {
        release_slave(c);
    }
    move(c, status, INSTANTIATED, ERROR_STATE);
    PyGILState_Release(gil);
    return status;
}

/* Whether `group` (a tuple of floats) holds the doubles values[0 .. n - 1], bit for bit. */
static int holds(PyObject *group, const double *values, Py_ssize_t n)
{
    Py_ssize_t i;
    for (i = 0; i < n; i++) {
        double held = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(group, i));
        if (memcmp(&held, &values[i], sizeof held) != 0) {
            return 0;
        }
    }
    return 1;
}

/* Make *held (a float or NULL) a float of value v: refilled in place when nobody else holds it (no one can
 * tell it from a new float then), else a new one; 0 on failure (an exception set). */
static int refill(PyObject **held, double v)
{
    PyObject *value;

    if (*held != NULL && Py_REFCNT(*held) == 1) {
        ((PyFloatObject *)*held)->ob_fval = v;
        return 1;
    }
    if ((value = PyFloat_FromDouble(v)) == NULL) {
        return 0;
    }
    Py_XSETREF(*held, value);
    return 1;
}

/* Update c->inputs to the input groups as step() takes them, each a tuple of floats: a group whose values
 * are those of the last step keeps its tuple; a tuple nobody else holds is refilled in place (as zip()
 * reuses its result tuple). 1, or 0 (nothing passed) when an input is NaN or infinite, -1 on failure (an
 * exception set). */
static int read_inputs(Component *c)
{
    const double *reals = (const double *)c->reals.buf;
    Py_ssize_t g, i, slot = c->n_outputs;

    for (g = 0; g < c->n_groups; slot += c->group[g], g++) {
        PyObject **items;
        if (c->inputs[g] != NULL && holds(c->inputs[g], reals + slot, c->group[g])) {
            continue; /* finite: they were when the tuple was made */
        }
        for (i = 0; i < c->group[g]; i++) {
            if (!isfinite(reals[slot + i])) {
                return 0;
            }
        }
        if (c->inputs[g] == NULL || Py_REFCNT(c->inputs[g]) != 1) {
            PyObject *group = PyTuple_New(c->group[g]);
            if (group == NULL) {
                return -1;
            }
            Py_XSETREF(c->inputs[g], group);
        }
        items = PySequence_Fast_ITEMS(c->inputs[g]);
        for (i = 0; i < c->group[g]; i++) {
            if (!refill(&items[i], reals[slot + i])) {
                Py_CLEAR(c->inputs[g]); /* not passed with an item missing */
                return -1;
            }
        }
    }
    return 1;
}

/* Copy `values` into out if it is a tuple of n floats; 0 if not (out may be partly written then). */
static int floats_into(PyObject *values, Py_ssize_t n, double out[])
{
    Py_ssize_t i;

    if (!PyTuple_CheckExact(values) || PyTuple_GET_SIZE(values) != n) {
        return 0;
    }
    for (i = 0; i < n; i++) {
        PyObject *value = PyTuple_GET_ITEM(values, i);
        if (!PyFloat_CheckExact(value)) {
            return 0;
        }
        out[i] = PyFloat_AS_DOUBLE(value);
    }
    return 1;
}

/* Write `outputs` into the output slots if it is a tuple of n_outputs floats; 0 if not (then some slots
 * may be written: the caller has the slave write them all). */
static int write_outputs(Component *c, PyObject *outputs)
{
    return floats_into(outputs, c->n_outputs, (double *)c->reals.buf);
}

/* Have the slave log the pending exception as the reason of a refused step (step_refused); NULL if that
 * fails or the exception is no Exception (do_step lets those through), else Py_False. */
static PyObject *refuse_step(Component *c)
{
    PyObject *type, *value, *traceback, *logged;

    if (!PyErr_ExceptionMatches(PyExc_Exception)) {
        return NULL;
    }
    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    logged = PyObject_CallOneArg(c->refused, value);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    if (logged == NULL) {
        return NULL;
    }
    Py_DECREF(logged);
    Py_RETURN_FALSE;
}

/* Ask the slave's `method` (derivative_entry, step_entry) for a compiled entry: its function into *function and
 * the model to pass it into *model, Py_None where it has none or its capsule names another C type than the one
 * `suffix` ends (the Python routes answer then); 0 with an exception set on failure. */
static int ask_entry(Component *c, const char *method, const char *suffix, void **function, PyObject **model)
{
    PyObject *entry, *capsule;
    const char *type;
    size_t n, prefix = sizeof ENTRY_TYPE_PREFIX - 1, ending = strlen(suffix);

    *function = NULL;
    Py_XSETREF(*model, Py_NewRef(Py_None));
    if (!PyObject_HasAttrString(c->slave, method)) { /* a slave of another kind: its Python methods answer */
        return 1;
    }
    if ((entry = PyObject_CallMethod(c->slave, method, NULL)) == NULL) {
        return 0;
    }
    if (PyTuple_CheckExact(entry) && PyTuple_GET_SIZE(entry) == 2
        && PyCapsule_CheckExact(capsule = PyTuple_GET_ITEM(entry, 0))
        && (type = PyCapsule_GetName(capsule)) != NULL && (n = strlen(type)) > prefix + ending
        && strncmp(type, ENTRY_TYPE_PREFIX, prefix) == 0 && strcmp(type + n - ending, suffix) == 0
        && (*function = PyCapsule_GetPointer(capsule, type)) != NULL) {
        Py_SETREF(*model, Py_NewRef(PyTuple_GET_ITEM(entry, 1)));
    }
    Py_DECREF(entry);
    return !PyErr_Occurred();
}

/* Whether the Real input slots hold finite values only (the compiled entries take no other). */
static int finite_inputs(Component *c)
{
    const double *reals = (const double *)c->reals.buf;
    Py_ssize_t g, i, slot = c->n_outputs;

    for (g = 0; g < c->n_groups; slot += c->group[g], g++) {
        for (i = 0; i < c->group[g]; i++) {
            if (!isfinite(reals[slot + i])) {
                return 0;
            }
        }
    }
    return 1;
}

/* Whether the compiled entry that the slave's `method` names (ask_entry, once while stepping) may be called now:
 * 1 yes, 0 for the Python route (not stepping, no entry, an input not finite), -1 for a failure of the asking
 * (an exception set). */
static int entry_ready(Component *c, const char *method, const char *suffix, void **function, PyObject **model)
{
    if (c->step == NULL || !c->stepping) {
        return 0;
    }
    if (*model == NULL && !ask_entry(c, method, suffix, function, model)) {
        return -1;
    }
    return *function != NULL && finite_inputs(c);
}

/* The compiled step from t over h (s) while the slave steps and its inputs are finite: 1 done, 0 for the slave's
 * step to take (no compiled one, an input not finite), -1 with the exception of the step it refused set, -2 for
 * a failure (an exception set). */
static int step_in_c(Component *c, double t, double h)
{
    double *reals = (double *)c->reals.buf;
    long long *integers = (long long *)c->integers.buf;
    int ready = entry_ready(c, "step_entry", STEP_TYPE_SUFFIX, (void **)&c->c_step, &c->step_model);

    if (ready <= 0) {
        return ready < 0 ? -2 : 0;
    }
    return c->c_step(c->step_model, t, h, reals + c->n_outputs, reals, integers + c->n_integer_outputs,
                     integers) == 0 ? 1 : -1;
}

/* One step as the slave's do_step(t, h) takes it: the compiled step where the slave has one (step_in_c), else,
 * while the slave steps and its inputs are finite, its step(t, h, inputs) with the inputs read and the outputs
 * written here, else its do_step: Py_True, Py_False (refused: the reason is logged) or NULL (an exception). */
static PyObject *step_slave(Component *c, double t, double h)
{
    PyObject *call[2 + MAX_INPUT_GROUPS], *outputs, *published;
    int ready, in_c = step_in_c(c, t, h);

    if (in_c != 0) {
        return in_c == 1 ? Py_NewRef(Py_True) : in_c == -1 ? refuse_step(c) : NULL;
    }
    if (!refill(&c->times[0], t) || !refill(&c->times[1], h)) {
        return NULL;
    }
    ready = c->step != NULL && c->stepping ? read_inputs(c) : 0;
    if (ready == 0) {
        return PyObject_Vectorcall(c->do_step, c->times, 2, NULL);
    }
    if (ready < 0) {
        return refuse_step(c);
    }
    call[0] = c->times[0];
    call[1] = c->times[1];
    memcpy(call + 2, c->inputs, c->n_groups * sizeof *call);
    outputs = PyObject_Vectorcall(c->step, call, 2 + c->n_groups, NULL);
    if (outputs == NULL) {
        return refuse_step(c);
    }
    if (write_outputs(c, outputs)) {
        Py_DECREF(outputs);
        Py_RETURN_TRUE;
    }
    published = PyObject_CallOneArg(c->publish, outputs);
    Py_DECREF(outputs);
    if (published == NULL) {
        return refuse_step(c);
    }
    Py_DECREF(published);
    Py_RETURN_TRUE;
}

static fmi2Status do_step(fmi2Component component, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *result;
    fmi2Status status;

    (void)no_set_prior;
    if (!may(c, "fmi2DoStep", MODE_STEP)) {
        return fmi2Error;
    }
    if (!isfinite(t) || !isfinite(h) || h <= 0.0) {
        char line[256];
        snprintf(line, sizeof line, "%s: fmi2DoStep: currentCommunicationPoint = %.17g, communicationStepSize = "
                 "%.17g: expected a finite time and a finite step > 0; step refused, state kept", c->name, t, h);
        host_log(c, fmi2Error, "logStatusError", line);
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    result = step_slave(c, t, h);
    if (result == NULL) {
        status = report_exception(c, "fmi2DoStep");
        c->state = ERROR_STATE; /* an exception escaped the slave: its state is not known */
    } else {
        status = result == Py_True ? fmi2OK : fmi2Error; /* False: refused, the reason is logged */
        if (result == Py_True) {
            c->time = t + h; /* the time of der(<state>) */
        }
        Py_DECREF(result);
    }
    if (PyList_GET_SIZE(c->log_queue) > 0) {
        status = finish(c, status);
    }
    PyGILState_Release(gil);
    return status;
}

static fmi2Status cancel_step(fmi2Component c)
{
    may((Component *)c, "fmi2CancelStep", STEP_IN_PROGRESS); /* logs the refusal: doStep never returns fmi2Pending */
    return fmi2Error;
}

/* ---- values -------------------------------------------------------------------------------- */

/* Log, through the slave, why value reference vr cannot be read or written as `kind`; fmi2Error. */
static fmi2Status refuse(Component *c, const char *action, const char *kind, fmi2ValueReference vr)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *result = call_method(c, "refuse_access", Py_BuildValue("(ssk)", action, kind, (unsigned long)vr),
                                   action[0] == 'g' ? "fmi2Get" : "fmi2Set");
    fmi2Status status;

    Py_XDECREF(result);
    status = finish(c, fmi2Error);
    PyGILState_Release(gil);
    return status;
}

/* Have the slave publish its outputs into the Real array if a set may have changed them. */
static fmi2Status refresh(Component *c)
{
    fmi2Status status = fmi2OK;
    if (c->stale) {
        status = run_method(c, "publish", NULL, NULL, "fmi2GetReal");
        c->stale = 0;
    }
    return status;
}

/* The slot in reals of value reference vr, -1 when it is no Real variable. */
static Py_ssize_t real_slot(const Component *c, fmi2ValueReference vr)
{
    return vr < c->n_vr && c->kind[vr] == 'R' ? c->slot[vr] : -1;
}

static fmi2Status get_real(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Component *c = (Component *)component;
    const double *reals;
    fmi2Status status;
    size_t i;

    if (!may(c, "fmi2GetReal", MODE_GET)) {
        return fmi2Error;
    }
    reals = (const double *)c->reals.buf;
    status = refresh(c);
    for (i = 0; c->n_states > 0 && status <= fmi2Warning && i < n; i++) {
        Py_ssize_t slot = real_slot(c, vr[i]);
        if (slot >= c->der_slot && slot < c->der_slot + c->n_states) { /* der(<state>): at the current values */
            status = evaluate_derivatives(c, (double *)c->reals.buf + c->der_slot, "fmi2GetReal");
            break;
        }
    }
    if (status > fmi2Warning) {
        return status;
    }
    for (i = 0; i < n; i++) {
        Py_ssize_t slot = real_slot(c, vr[i]);
        if (slot < 0) {
            return refuse(c, "get", "Real", vr[i]);
        }
        value[i] = reals[slot];
    }
    return status;
}

static fmi2Status set_real(fmi2Component component, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    Component *c = (Component *)component;
    double *reals;
    size_t i;

    if (!may(c, "fmi2SetReal", MODE_SET)) {
        return fmi2Error;
    }
    for (i = 0; i < n; i++) { /* all checked before any is written */
        if (vr[i] >= c->n_vr || c->kind[vr[i]] != 'R') {
            return refuse(c, "set", "Real", vr[i]);
        }
        if (!may_set(c, "fmi2SetReal", vr[i])) {
            return fmi2Error;
        }
    }
    reals = (double *)c->reals.buf;
    for (i = 0; i < n; i++) {
        reals[c->slot[vr[i]]] = value[i];
    }
    if (!c->stepping || c->me) { /* Model Exchange: outputs that are no state follow the inputs */
        c->stale = 1;
    }
    return fmi2OK;
}

static PyObject *reference_list(const fmi2ValueReference vr[], size_t n)
{
    PyObject *list = PyList_New((Py_ssize_t)n);
    size_t i;
    for (i = 0; list != NULL && i < n; i++) {
        PyObject *item = PyLong_FromUnsignedLong(vr[i]);
        if (item == NULL) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    return list;
}

/* The kinds of the slow path: how one value converts to and from Python. */
typedef enum { INTEGER, BOOLEAN, STRING } Kind;
static const char *const GETTERS[] = {"get_integer", "get_boolean", "get_string"};
static const char *const SETTERS[] = {"set_integer", "set_boolean", "set_string"};
static const char *const GET_CALLS[] = {"fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString"};
static const char *const SET_CALLS[] = {"fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"};
static const char KIND_CODES[] = {'I', 'B', 'S'};

static int store(Kind kind, PyObject *item, void *values, size_t i)
{
    switch (kind) {
    case INTEGER: {
        long v = PyLong_AsLong(item);
        ((fmi2Integer *)values)[i] = (fmi2Integer)v;
        return !(v == -1 && PyErr_Occurred());
    }
    case BOOLEAN: {
        int v = PyObject_IsTrue(item);
        ((fmi2Boolean *)values)[i] = v == 1 ? fmi2True : fmi2False;
        return v >= 0;
    }
    default: {
        /* valid until the next call on this instance (FMI 2.0): the string lives in the slave's variable */
        const char *v = PyUnicode_Check(item) ? PyUnicode_AsUTF8(item) : NULL;
        ((fmi2String *)values)[i] = v;
        if (v == NULL && !PyErr_Occurred()) {
            PyErr_SetString(PyExc_TypeError, "a String variable holds a non-str value");
        }
        return v != NULL;
    }
    }
}

static PyObject *load(Kind kind, const void *values, size_t i)
{
    switch (kind) {
    case INTEGER:
        return PyLong_FromLong(((const fmi2Integer *)values)[i]);
    case BOOLEAN:
        return PyBool_FromLong(((const fmi2Boolean *)values)[i]);
    default:
        return PyUnicode_FromString(((const fmi2String *)values)[i] ? ((const fmi2String *)values)[i] : "");
    }
}

/* Whether every value reference of vr is a variable of kind `code` ('I', 'B'): each has its slot in integers,
 * checked at instantiation. */
static int all_of_kind(const Component *c, char code, const fmi2ValueReference vr[], size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] >= c->n_vr || c->kind[vr[i]] != code) {
            return 0;
        }
    }
    return 1;
}

static fmi2Status get_values(Component *c, Kind kind, const fmi2ValueReference vr[], size_t n, void *values)
{
    PyGILState_STATE gil;
    PyObject *result, *items;
    fmi2Status status;
    size_t i;

    if (!may(c, GET_CALLS[kind], MODE_GET)) {
        return fmi2Error;
    }
    if (kind != STRING && all_of_kind(c, KIND_CODES[kind], vr, n)) { /* from the slave's array, no Python */
        const long long *integers = (const long long *)c->integers.buf;
        for (i = 0; i < n; i++) {
            long long v = integers[c->slot[vr[i]]];
            if (kind == INTEGER) {
                ((fmi2Integer *)values)[i] = (fmi2Integer)v;
            } else {
                ((fmi2Boolean *)values)[i] = v != 0 ? fmi2True : fmi2False;
            }
        }
        return fmi2OK;
    }
    gil = PyGILState_Ensure();
    result = call_method(c, GETTERS[kind], Py_BuildValue("(N)", reference_list(vr, n)), GET_CALLS[kind]);
    status = result != NULL ? fmi2OK : fmi2Error;
    items = result != NULL ? PySequence_Fast(result, "values") : NULL;

    if (items != NULL) {
        if ((size_t)PySequence_Fast_GET_SIZE(items) != n) {
            PyErr_Format(PyExc_ValueError, "%zu values for %zu value references", (size_t)PySequence_Fast_GET_SIZE(items), n);
        }
        for (i = 0; !PyErr_Occurred() && i < n; i++) {
            store(kind, PySequence_Fast_GET_ITEM(items, i), values, i);
        }
    }
    if (PyErr_Occurred()) {
        status = report_exception(c, GET_CALLS[kind]);
    }
    /* Strings stay alive in the slave's attributes; the result list may go. */
    Py_XDECREF(items);
    Py_XDECREF(result);
    status = finish(c, status);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status set_values(Component *c, Kind kind, const fmi2ValueReference vr[], size_t n, const void *values)
{
    PyGILState_STATE gil;
    PyObject *list, *result;
    fmi2Status status;
    size_t i;

    if (!may(c, SET_CALLS[kind], MODE_SET)) {
        return fmi2Error;
    }
    for (i = 0; i < n; i++) { /* unknown and mistyped value references are the slave's to refuse */
        if (vr[i] < c->n_vr && c->kind[vr[i]] == KIND_CODES[kind] && !may_set(c, SET_CALLS[kind], vr[i])) {
            return fmi2Error;
        }
    }
    if (kind != STRING && all_of_kind(c, KIND_CODES[kind], vr, n)) { /* into the slave's array, no Python */
        long long *integers = (long long *)c->integers.buf;
        for (i = 0; i < n; i++) {
            integers[c->slot[vr[i]]] = kind == INTEGER ? (long long)((const fmi2Integer *)values)[i]
                                                       : ((const fmi2Boolean *)values)[i] != fmi2False;
        }
        if (!c->stepping) {
            c->stale = 1;
        }
        return fmi2OK;
    }
    gil = PyGILState_Ensure();
    list = PyList_New((Py_ssize_t)n);
    for (i = 0; list != NULL && i < n; i++) {
        PyObject *item = load(kind, values, i);
        if (item == NULL) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    result = list != NULL ? call_method(c, SETTERS[kind], Py_BuildValue("(NN)", reference_list(vr, n), list),
                                        SET_CALLS[kind])
                          : NULL;
    if (list == NULL) {
        report_exception(c, SET_CALLS[kind]);
    }
    status = result != NULL ? fmi2OK : fmi2Error;
    Py_XDECREF(result);
    if (!c->stepping) {
        c->stale = 1;
    }
    status = finish(c, status);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status get_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    return get_values((Component *)c, INTEGER, vr, n, v);
}
static fmi2Status get_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    return get_values((Component *)c, BOOLEAN, vr, n, v);
}
static fmi2Status get_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    return get_values((Component *)c, STRING, vr, n, (void *)v);
}
static fmi2Status set_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    return set_values((Component *)c, INTEGER, vr, n, v);
}
static fmi2Status set_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    return set_values((Component *)c, BOOLEAN, vr, n, v);
}
static fmi2Status set_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    return set_values((Component *)c, STRING, vr, n, (const void *)v);
}

/* ---- FMU state: the slave's state (a Python object, _get_fmu_state()) and the call state it was taken in */

typedef struct {
    PyObject *value; /* serialized by the slave */
    int state;       /* a state bit; the first byte of the serialized form (state_byte) */
} FmuState;

/* The first byte of a serialized FMU state: the call state's bit, 0xFF for continuousTimeMode (bit 8). */
static fmi2Byte state_byte(int state)
{
    return (fmi2Byte)(state == CONTINUOUS_TIME_MODE ? 0xFF : state);
}

/* The call state of a serialized FMU state's first byte, 0 for none. */
static int byte_state(const fmi2Byte bytes[], size_t size)
{
    int state = size > 0 ? (unsigned char)bytes[0] : 0;
    if (state == 0xFF) {
        return CONTINUOUS_TIME_MODE;
    }
    return state != 0 && (state & (state - 1)) == 0 && (state & ALL_STATES) ? state : 0;
}

static fmi2Status get_fmu_state(fmi2Component component, fmi2FMUstate *state)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *value;
    fmi2Status status;
    FmuState *held;

    if (!may(c, "fmi2GetFMUstate", ALL_STATES)) {
        return fmi2Error;
    }
    if (state == NULL) {
        host_log(c, fmi2Error, "logStatusError", "fmi2GetFMUstate: no place for the state given (NULL)");
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    value = call_method(c, "_get_fmu_state", PyTuple_New(0), "fmi2GetFMUstate");
    held = (FmuState *)*state; /* FMI 2.0: a given state is overwritten */
    if (value != NULL && held == NULL && (held = (FmuState *)calloc(1, sizeof *held)) == NULL) {
        Py_CLEAR(value);
        PyErr_NoMemory();
        report_exception(c, "fmi2GetFMUstate");
    }
    if (value != NULL) {
        Py_XSETREF(held->value, value);
        held->state = c->state;
        *state = (fmi2FMUstate)held;
    }
    status = finish(c, value != NULL ? fmi2OK : fmi2Error);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status set_fmu_state(fmi2Component component, fmi2FMUstate state)
{
    Component *c = (Component *)component;
    const FmuState *held = (const FmuState *)state;
    PyGILState_STATE gil;
    PyObject *result;
    fmi2Status status;

    if (!may(c, "fmi2SetFMUstate", ALL_STATES)) {
        return fmi2Error;
    }
    if (held == NULL) {
        host_log(c, fmi2Error, "logStatusError", "fmi2SetFMUstate: no state given");
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    result = call_method(c, "_set_fmu_state", Py_BuildValue("(O)", held->value), "fmi2SetFMUstate");
    status = finish(c, result != NULL ? fmi2OK : fmi2Error);
    c->stepping = slave_started(c);
    c->stale = 1;
    Py_CLEAR(c->rate_model); /* the model may be another */
    Py_CLEAR(c->step_model);
    /* Py_False: refused unread, nothing changed; any other failure may have restored part of it */
    move(c, status, held->state, result == Py_False ? c->state : ERROR_STATE);
    Py_XDECREF(result);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status free_fmu_state(fmi2Component c, fmi2FMUstate *state)
{
    PyGILState_STATE gil;

    if (!may((Component *)c, "fmi2FreeFMUstate", ALL_STATES)) {
        return fmi2Error;
    }
    if (state == NULL || *state == NULL) {
        return fmi2OK;
    }
    gil = PyGILState_Ensure();
    Py_XDECREF(((FmuState *)*state)->value);
    PyGILState_Release(gil);
    free(*state);
    *state = NULL;
    return fmi2OK;
}

/* The slave's serialized bytes of `state` (new reference) or NULL after logging; the GIL is held. */
static PyObject *serialized(Component *c, fmi2FMUstate state, const char *call)
{
    PyObject *data;
    if (state == NULL) {
        PyErr_SetString(PyExc_ValueError, "no state given");
        report_exception(c, call);
        return NULL;
    }
    data = call_method(c, "_fmu_state_to_bytes", Py_BuildValue("(O)", ((const FmuState *)state)->value), call);
    if (data != NULL && !PyBytes_Check(data)) {
        Py_CLEAR(data);
        PyErr_SetString(PyExc_TypeError, "the serialized state is not bytes");
        report_exception(c, call);
    }
    return data;
}

static fmi2Status serialized_fmu_state_size(fmi2Component component, fmi2FMUstate state, size_t *size)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *data;
    fmi2Status status;

    if (!may(c, "fmi2SerializedFMUstateSize", ALL_STATES)) {
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    data = serialized(c, state, "fmi2SerializedFMUstateSize");
    status = data != NULL ? fmi2OK : fmi2Error;
    if (data != NULL) {
        *size = 1 + (size_t)PyBytes_GET_SIZE(data);
        Py_DECREF(data);
    }
    status = finish(c, status);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status serialize_fmu_state(fmi2Component component, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *data;
    fmi2Status status;

    if (!may(c, "fmi2SerializeFMUstate", ALL_STATES)) {
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    data = serialized(c, state, "fmi2SerializeFMUstate");
    status = data != NULL ? fmi2OK : fmi2Error;
    if (data != NULL) {
        size_t needed = 1 + (size_t)PyBytes_GET_SIZE(data);
        if (needed > size) {
            char line[256];
            snprintf(line, sizeof line, "%s: fmi2SerializeFMUstate: the state needs %zu bytes, %zu given", c->name,
                     needed, size);
            host_log(c, fmi2Error, "logStatusError", line);
            status = fmi2Error;
        } else {
            bytes[0] = state_byte(((const FmuState *)state)->state);
            memcpy(bytes + 1, PyBytes_AS_STRING(data), needed - 1);
        }
        Py_DECREF(data);
    }
    status = finish(c, status);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status deserialize_fmu_state(fmi2Component component, const fmi2Byte bytes[], size_t size,
                                        fmi2FMUstate *state)
{
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *value;
    fmi2Status status;
    FmuState *held;
    int call_state = byte_state(bytes, size);

    if (!may(c, "fmi2DeSerializeFMUstate", ALL_STATES)) {
        return fmi2Error;
    }
    if (state == NULL || call_state == 0) {
        char line[256];
        snprintf(line, sizeof line, "%s: fmi2DeSerializeFMUstate: %zu bytes that are no state of this FMU "
                 "(expected what fmi2SerializeFMUstate wrote)", c->name, size);
        host_log(c, fmi2Error, "logStatusError", line);
        return fmi2Error;
    }
    gil = PyGILState_Ensure();
    value = call_method(c, "_fmu_state_from_bytes", Py_BuildValue("(y#)", bytes + 1, (Py_ssize_t)(size - 1)),
                        "fmi2DeSerializeFMUstate");
    held = (FmuState *)*state;
    if (value != NULL && held == NULL && (held = (FmuState *)calloc(1, sizeof *held)) == NULL) {
        Py_CLEAR(value);
        PyErr_NoMemory();
        report_exception(c, "fmi2DeSerializeFMUstate");
    }
    if (value != NULL) {
        Py_XSETREF(held->value, value);
        held->state = call_state;
        *state = (fmi2FMUstate)held;
    }
    status = finish(c, value != NULL ? fmi2OK : fmi2Error);
    PyGILState_Release(gil);
    return status;
}

/* ---- Model Exchange (FMI 2.0.4 §3.2; docs/model-exchange.md) ----------------------------------- */

/* Whether Model Exchange call `call` may run now: the instance is one (else one line says it is co-simulation)
 * and `may` allows it in `states`. */
static int may_me(Component *c, const char *call, int states)
{
    char line[256];

    if (c != NULL && c->slave != NULL && !c->me) {
        snprintf(line, sizeof line, "%s: %s is a Model Exchange function; this instance is co-simulation "
                 "(fmi2Instantiate with fmi2CoSimulation)", c->name, call);
        host_log(c, fmi2Error, "logStatusError", line);
        return 0;
    }
    return may(c, call, states);
}

/* Whether n, an array length given to `call`, is `expected`; else one line says it and 0 is returned. */
static int has_length(Component *c, const char *call, const char *what, size_t n, Py_ssize_t expected)
{
    char line[256];

    if (n == (size_t)expected) {
        return 1;
    }
    snprintf(line, sizeof line, "%s: %s: %s = %zu: expected %zd (this FMU's number of them)", c->name, call, what, n,
             expected);
    host_log(c, fmi2Error, "logStatusError", line);
    return 0;
}

static fmi2Status enter_event_mode(fmi2Component component)
{
    Component *c = (Component *)component;

    if (!may_me(c, "fmi2EnterEventMode", c != NULL && c->fmi3 ? MODE3_ENTER_EVENT : MODE_ENTER_EVENT)) {
        return fmi2Error;
    }
    c->state = EVENT_MODE;
    return fmi2OK;
}

/* No discrete states, no time events, never terminating by itself: one event iteration ends the event. */
static fmi2Status new_discrete_states(fmi2Component component, fmi2EventInfo *info)
{
    Component *c = (Component *)component;

    if (!may_me(c, "fmi2NewDiscreteStates", MODE_EVENT)) {
        return fmi2Error;
    }
    if (info == NULL) {
        host_log(c, fmi2Error, "logStatusError", "fmi2NewDiscreteStates: no fmi2EventInfo given (NULL)");
        return fmi2Error;
    }
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

static fmi2Status enter_continuous_time_mode(fmi2Component component)
{
    Component *c = (Component *)component;

    if (!may_me(c, "fmi2EnterContinuousTimeMode", MODE_EVENT)) {
        return fmi2Error;
    }
    c->state = CONTINUOUS_TIME_MODE;
    return fmi2OK;
}

static fmi2Status completed_integrator_step(fmi2Component component, fmi2Boolean no_set_prior,
                                            fmi2Boolean *enter_event, fmi2Boolean *terminate_simulation)
{
    Component *c = (Component *)component;

    (void)no_set_prior;
    if (!may_me(c, "fmi2CompletedIntegratorStep", MODE_CONTINUOUS)) {
        return fmi2Error;
    }
    if (enter_event == NULL || terminate_simulation == NULL) {
        host_log(c, fmi2Error, "logStatusError", "fmi2CompletedIntegratorStep: an output argument is NULL");
        return fmi2Error;
    }
    *enter_event = fmi2False; /* no step events */
    *terminate_simulation = fmi2False;
    return fmi2OK;
}

static fmi2Status set_time(fmi2Component component, fmi2Real time)
{
    Component *c = (Component *)component;
    char line[256];

    if (!may_me(c, "fmi2SetTime", MODE_SET_TIME)) {
        return fmi2Error;
    }
    if (!isfinite(time)) {
        snprintf(line, sizeof line, "%s: fmi2SetTime: time = %.17g: expected a finite time (s)", c->name, time);
        host_log(c, fmi2Error, "logStatusError", line);
        return fmi2Error;
    }
    c->time = time;
    return fmi2OK;
}

static fmi2Status set_continuous_states(fmi2Component component, const fmi2Real x[], size_t nx)
{
    Component *c = (Component *)component;

    if (!may_me(c, "fmi2SetContinuousStates", MODE_CONTINUOUS)
        || !has_length(c, "fmi2SetContinuousStates", "nx", nx, c->n_states)) {
        return fmi2Error;
    }
    if (nx > 0) {
        memcpy(c->reals.buf, x, nx * sizeof *x);
    }
    return fmi2OK;
}

static fmi2Status get_continuous_states(fmi2Component component, fmi2Real x[], size_t nx)
{
    Component *c = (Component *)component;
    fmi2Status status;

    if (!may_me(c, "fmi2GetContinuousStates", MODE_GET_STATES)
        || !has_length(c, "fmi2GetContinuousStates", "nx", nx, c->n_states)) {
        return fmi2Error;
    }
    status = refresh(c); /* before exitInitializationMode the states are what the parameters imply */
    if (status <= fmi2Warning && nx > 0) {
        memcpy(x, c->reals.buf, nx * sizeof *x);
    }
    return status;
}

/* The compiled right-hand side at c->time into dx, while the slave steps and its inputs are finite: 1 done, 0 for
 * binding_derivatives to answer (no compiled one, an input not finite, a state it refuses, an Exception raised:
 * cleared), -1 for a failure (an exception set). */
static int rate_in_c(Component *c, double dx[])
{
    double *reals = (double *)c->reals.buf;
    int result, ready = entry_ready(c, "derivative_entry", RATE_TYPE_SUFFIX, (void **)&c->rate, &c->rate_model);

    if (ready <= 0) {
        return ready;
    }
    result = c->rate(c->rate_model, c->time, reals, reals + c->n_outputs, dx);
    if (result == -1 && PyErr_ExceptionMatches(PyExc_Exception)) {
        PyErr_Clear();
    }
    return result == 0 ? 1 : result == 1 || !PyErr_Occurred() ? 0 : -1;
}

/* The slave's derivatives at c->time into dx (n_states values) and the der(<state>) slots: the compiled
 * right-hand side's, else binding_derivatives' (from source, and for what the compiled one refuses: it checks the
 * states and inputs and logs why it refuses); `call` names the FMI call in messages. Holds the GIL itself. */
static fmi2Status evaluate_derivatives(Component *c, fmi2Real dx[], const char *call)
{
    PyGILState_STATE gil;
    PyObject *result = NULL;
    fmi2Status status = fmi2Error;
    int in_c;

    gil = PyGILState_Ensure();
    in_c = rate_in_c(c, dx);
    if (in_c == 0 && refill(&c->time_value, c->time)) {
        result = PyObject_CallOneArg(c->derivatives, c->time_value);
    }
    if (in_c == 1) {
        status = fmi2OK;
    } else if (result == NULL) {
        report_exception(c, call);
    } else if (result != Py_None) { /* None: refused, the reason is logged */
        if (floats_into(result, c->n_states, dx)) {
            status = fmi2OK;
        } else {
            PyErr_Format(PyExc_TypeError, "the slave's derivatives are not a tuple of %zd floats", c->n_states);
            report_exception(c, call);
        }
    }
    if (status == fmi2OK && dx != (double *)c->reals.buf + c->der_slot) {
        memcpy((double *)c->reals.buf + c->der_slot, dx, (size_t)c->n_states * sizeof *dx);
    }
    Py_XDECREF(result);
    status = finish(c, status);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status get_derivatives(fmi2Component component, fmi2Real dx[], size_t nx)
{
    Component *c = (Component *)component;

    if (!may_me(c, "fmi2GetDerivatives", MODE_DERIVATIVES)
        || !has_length(c, "fmi2GetDerivatives", "nx", nx, c->n_states)) {
        return fmi2Error;
    }
    return evaluate_derivatives(c, dx, "fmi2GetDerivatives");
}

static fmi2Status get_event_indicators(fmi2Component component, fmi2Real indicators[], size_t ni)
{
    Component *c = (Component *)component;

    (void)indicators;
    if (!may_me(c, "fmi2GetEventIndicators", MODE_GET_STATES)
        || !has_length(c, "fmi2GetEventIndicators", "ni", ni, 0)) {
        return fmi2Error;
    }
    return fmi2OK;
}

/* 1 for every state: the model's states are of order one in their units (m, rad, m/s, rad/s). */
static fmi2Status get_nominals(fmi2Component component, fmi2Real nominals[], size_t nx)
{
    Component *c = (Component *)component;
    size_t i;

    if (!may_me(c, "fmi2GetNominalsOfContinuousStates", c != NULL && c->fmi3 ? MODE3_NOMINALS : MODE_NOMINALS)
        || !has_length(c, "fmi2GetNominalsOfContinuousStates", "nx", nx, c->n_states)) {
        return fmi2Error;
    }
    for (i = 0; i < nx; i++) {
        nominals[i] = 1.0;
    }
    return fmi2OK;
}

/* ---- what the FMUs do not offer ---------------------------------------------------------- */

static fmi2Status unsupported(fmi2Component c, const char *call)
{
    char line[256];
    if (!may((Component *)c, call, ALL_STATES)) {
        return fmi2Error;
    }
    snprintf(line, sizeof line, "%s: %s is not supported by this FMU", ((Component *)c)->name, call);
    host_log((Component *)c, fmi2Error, "logStatusError", line);
    return fmi2Error;
}

static fmi2Status get_directional_derivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                             const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                             fmi2Real df[])
{
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)df;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

static fmi2Status set_real_input_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                             const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

static fmi2Status get_real_output_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

/* fmi2GetStatus and friends: no asynchronous step, never terminated by the FMU itself. */
static fmi2Status get_status(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value)
{
    if (!may((Component *)c, "fmi2GetStatus", MODE_STATUS)) {
        return fmi2Error;
    }
    if (kind != fmi2DoStepStatus) {
        return fmi2Discard;
    }
    *value = fmi2OK;
    return fmi2OK;
}

static fmi2Status get_real_status(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value)
{
    (void)kind, (void)value;
    if (!may((Component *)c, "fmi2GetRealStatus", MODE_STATUS)) {
        return fmi2Error;
    }
    return fmi2Discard;
}

static fmi2Status get_integer_status(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value)
{
    (void)kind, (void)value;
    if (!may((Component *)c, "fmi2GetIntegerStatus", MODE_STATUS)) {
        return fmi2Error;
    }
    return fmi2Discard;
}

static fmi2Status get_boolean_status(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value)
{
    if (!may((Component *)c, "fmi2GetBooleanStatus", MODE_STATUS)) {
        return fmi2Error;
    }
    if (kind != fmi2Terminated) {
        return fmi2Discard;
    }
    *value = fmi2False;
    return fmi2OK;
}

static fmi2Status get_string_status(fmi2Component c, const fmi2StatusKind kind, fmi2String *value)
{
    (void)kind, (void)value;
    if (!may((Component *)c, "fmi2GetStringStatus", MODE_STATUS)) {
        return fmi2Error;
    }
    return fmi2Discard;
}

static const Binding BINDING = {
    instantiate, free_instance, set_debug_logging, setup_experiment, enter_initialization_mode,
    exit_initialization_mode, terminate, reset, get_real, get_integer, get_boolean, get_string, set_real,
    set_integer, set_boolean, set_string, get_fmu_state, set_fmu_state, free_fmu_state,
    serialized_fmu_state_size, serialize_fmu_state, deserialize_fmu_state, get_directional_derivative,
    set_real_input_derivatives, get_real_output_derivatives, do_step, cancel_step, get_status,
    get_real_status, get_integer_status, get_boolean_status, get_string_status, instantiate_as,
    enter_event_mode, new_discrete_states, enter_continuous_time_mode, completed_integrator_step, set_time,
    set_continuous_states, get_derivatives, get_event_indicators, get_continuous_states, get_nominals,
};

__attribute__((visibility("default"))) const Binding *qauv_binding(void)
{
    return &BINDING;
}
