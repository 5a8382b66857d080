/* The FMU's fmi2* entry points (FMI 2.0 co-simulation): a native boundary in front of the pythonfmu slave.
 *
 * fmi2Instantiate normalises the resource URI (uri.c), makes sure an interpreter runs (runtime.c: the host's own,
 * or one configured from the FMU's runtime record before Python starts), and creates the pythonfmu Fmi2Slave
 * object through fmu_boundary.py. Every other call holds the GIL for its duration and calls the slave's method
 * directly (set_real, do_step, get_real, ...), as pythonfmu's own C++ layer does; the slave's log queue is passed
 * to the FMI logger after each call. A Python exception is fmi2Error with the exception in the log; a step the
 * slave refuses (do_step returns False) is fmi2Discard and leaves the instance usable (not terminated).
 * docs/c_hosts.md and docs/runtime.md describe what a host sees.
 */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "instance.h"
#include "runtime.h"
#include "uri.h"

/* ---- FMI 2.0 common functions ------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    Instance *c = comp;
    if (!c) return fmi2Error;
    if (n > 0 && !categories) {
        emit(&c->cb, c->name, fmi2Error, "logStatusError", "fmi2SetDebugLogging: NULL categories array");
        return fmi2Error;
    }
    /* pythonfmu's categories are per status (logStatusWarning, ..., logAll); a list without logAll keeps the
     * fmi2OK information out, messages of any other status always pass */
    int all = n == 0;
    for (size_t i = 0; i < n && !all; i++) all = categories[i] && !strcmp(categories[i], "logAll");
    c->logging_on = loggingOn != fmi2False;
    c->ok_messages = c->logging_on && all;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char msg[MSG], folder[PATH_MAX];
    (void)fmuGUID;
    const char *name = instanceName ? instanceName : "";
    if (fmuType != fmi2CoSimulation) {
        instantiate_failed(functions, name, "OffroadTire: fmi2Instantiate: only fmi2CoSimulation is supported");
        return NULL;
    }
    if (resource_folder(fmuResourceLocation, folder, sizeof folder, msg, sizeof msg)) {
        char line[MSG + 64];
        snprintf(line, sizeof line, "OffroadTire: fmi2Instantiate: %s", msg);
        instantiate_failed(functions, name, line);
        return NULL;
    }
    if (runtime_ensure_python(folder, msg, sizeof msg)) {
        instantiate_failed(functions, name, msg);
        return NULL;
    }
    Instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->name = strdup(name);
    if (functions) c->cb = *functions;
    c->logging_on = c->ok_messages = loggingOn != fmi2False;
    c->visible = visible != fmi2False;
    snprintf(c->resources, sizeof c->resources, "%s", folder);

    GIL_ENTER;
    int rc = boundary ? 0 : load_boundary(folder, msg, sizeof msg);
    if (!rc) rc = create_slave(c, msg, sizeof msg);
    if (!rc) {
        char line[PATH_MAX + 4400];
        snprintf(line, sizeof line, "OffroadTire: Python runtime: %s", runtime_description());
        drain(c);
        slave_log(c, fmi2OK, "logAll", line);
    }
    GIL_LEAVE;
    if (rc) {
        instantiate_failed(functions, name, msg);
        free(c->name);
        free(c);
        return NULL;
    }
    return c;
}

static void free_strings(Instance *c) {
    for (size_t i = 0; i < c->n_strings; i++) free(c->strings[i]);
    free(c->strings);
    c->strings = NULL;
    c->n_strings = 0;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = comp;
    if (!c) return;
    if (c->slave && !runtime_finalised()) {  /* after finalisation its objects are gone with the interpreter */
        GIL_ENTER;
        drain(c);
        fast_values_free(c);
        PY.Py_DecRef(c->slave);
        GIL_LEAVE;
    }
    free_strings(c);
    free(c->name);
    free(c);
}


static PyObject *optional(fmi2Boolean defined, double value) {
    if (defined) return PY.PyFloat_FromDouble(value);
    PyObject *none = PY.PyDict_GetItemString(PY.PyEval_GetBuiltins(), "None");  /* borrowed; no Py_None macro */
    if (!none) {  /* builtins has no None entry: evaluate it */
        PyObject *globals = PY.PyDict_New();
        PyObject *code = PY.Py_CompileString("None", "<none>", Py_eval_input);
        none = code ? PY.PyEval_EvalCode(code, globals, globals) : NULL;
        if (code) PY.Py_DecRef(code);
        PY.Py_DecRef(globals);
        return none;
    }
    PY.Py_IncRef(none);
    return none;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = comp;
    if (!usable(c, "fmi2SetupExperiment")) return fmi2Error;
    GIL_ENTER;
    c->time = startTime;
    PyObject *start = PY.PyFloat_FromDouble(startTime), *stop = optional(stopTimeDefined, stopTime),
             *tol = optional(toleranceDefined, tolerance);
    fmi2Status s = call_method(c, "setup_experiment", "fmi2SetupExperiment", start, stop, tol);
    PY.Py_DecRef(start), PY.Py_DecRef(stop), PY.Py_DecRef(tol);
    GIL_LEAVE;
    return s;
}

static fmi2Status simple(fmi2Component comp, const char *method, const char *call) {
    Instance *c = comp;
    if (!usable(c, call)) return fmi2Error;
    GIL_ENTER;
    fmi2Status s = call_method(c, method, call, NULL, NULL, NULL);
    GIL_LEAVE;
    return s;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return simple(c, "enter_initialization_mode", "fmi2EnterInitializationMode");
}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return simple(c, "exit_initialization_mode", "fmi2ExitInitializationMode");
}
fmi2Status fmi2Terminate(fmi2Component c) { return simple(c, "terminate", "fmi2Terminate"); }

fmi2Status fmi2Reset(fmi2Component comp) {
    /* as pythonfmu does: a new slave object, the instance back in the instantiated state */
    Instance *c = comp;
    if (!usable(c, "fmi2Reset")) return fmi2Error;
    char msg[MSG];
    GIL_ENTER;
    drain(c);
    fast_values_free(c);
    PY.Py_DecRef(c->slave);
    c->slave = NULL;
    int rc = create_slave(c, msg, sizeof msg);
    if (rc) emit(&c->cb, c->name, fmi2Error, "logStatusError", msg);
    else drain(c);
    GIL_LEAVE;
    return rc ? fmi2Error : fmi2OK;
}

/* ---- getters and setters ----------------------------------------------------------------------------------- */

typedef enum { REAL, INTEGER, BOOLEAN, STRING } Kind;

static fmi2Status set_values(fmi2Component comp, Kind kind, const fmi2ValueReference vr[], size_t n,
                             const void *values, const char *call) {
    Instance *c = comp;
    if (!usable(c, call) || !arrays_ok(c, call, n, vr, values)) return fmi2Error;
    GIL_ENTER;
    PyObject *refs = vr_list(vr, n), *list = PY.PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; i++) {
        PyObject *v;
        if (kind == REAL) v = PY.PyFloat_FromDouble(((const fmi2Real *)values)[i]);
        else if (kind == INTEGER) v = PY.PyLong_FromLong(((const fmi2Integer *)values)[i]);
        else if (kind == BOOLEAN) v = PY.PyBool_FromLong(((const fmi2Boolean *)values)[i] != fmi2False);
        else {
            const char *s = ((const fmi2String *)values)[i];
            v = PY.PyUnicode_FromString(s ? s : "");
        }
        PY.PyList_SetItem(list, (Py_ssize_t)i, v);
    }
    PyObject *name = kind == REAL ? name_set_real : kind == INTEGER ? name_set_integer
                   : kind == BOOLEAN ? name_set_boolean : name_set_string;
    PyObject *result = refs && list ? PY.PyObject_CallMethodObjArgs(c->slave, name, refs, list, NULL) : NULL;
    if (refs) PY.Py_DecRef(refs);
    if (list) PY.Py_DecRef(list);
    fmi2Status s = finish(c, result, call);
    GIL_LEAVE;
    return s;
}

static fmi2Status get_values(fmi2Component comp, Kind kind, const fmi2ValueReference vr[], size_t n, void *values,
                             const char *call) {
    Instance *c = comp;
    if (!usable(c, call) || !arrays_ok(c, call, n, vr, values)) return fmi2Error;
    GIL_ENTER;
    PyObject *refs = vr_list(vr, n);
    PyObject *name = kind == REAL ? name_get_real : kind == INTEGER ? name_get_integer
                   : kind == BOOLEAN ? name_get_boolean : name_get_string;
    PyObject *result = refs ? PY.PyObject_CallMethodObjArgs(c->slave, name, refs, NULL) : NULL;
    if (refs) PY.Py_DecRef(refs);
    PyObject *list = result ? PY.PySequence_List(result) : NULL;
    fmi2Status s;
    if (result && !list) {
        s = finish(c, NULL, call);
        PY.Py_DecRef(result);
    } else if (list && PY.PyList_Size(list) != (Py_ssize_t)n) {
        PY.Py_DecRef(result);
        drain(c);
        char line[256];
        snprintf(line, sizeof line, "%s: the slave returned %zd values for %zu references", call,
                 PY.PyList_Size(list), n);
        slave_log(c, fmi2Error, "logStatusError", line);
        s = fmi2Error;
    } else if (!list) {
        s = finish(c, NULL, call);
    } else {
        if (kind == STRING) free_strings(c);
        if (kind == STRING) c->strings = calloc(n ? n : 1, sizeof(char *));
        for (size_t i = 0; i < n; i++) {
            PyObject *item = PY.PyList_GetItem(list, (Py_ssize_t)i);
            if (kind == REAL) ((fmi2Real *)values)[i] = PY.PyFloat_AsDouble(item);
            else if (kind == INTEGER) ((fmi2Integer *)values)[i] = (fmi2Integer)PY.PyLong_AsLong(item);
            else if (kind == BOOLEAN) ((fmi2Boolean *)values)[i] = PY.PyObject_IsTrue(item) > 0;
            else {
                PyObject *text = PY.PyObject_Str(item);
                const char *t = text ? PY.PyUnicode_AsUTF8(text) : NULL;
                c->strings[i] = strdup(t ? t : "");
                c->n_strings = i + 1;
                ((fmi2String *)values)[i] = c->strings[i];
                if (text) PY.Py_DecRef(text);
            }
        }
        if (PY.PyErr_Occurred()) {
            PY.Py_DecRef(result);
            result = NULL;  /* a value of the wrong type: the exception is the message */
        }
        s = finish(c, result, call);
    }
    if (list) PY.Py_DecRef(list);
    GIL_LEAVE;
    return s;
}

/* Real and Integer gets and sets first try the fast path (fast_values.c): no Python code for a host's per-step
 * calls */
#define FAST(kind, call) (c && ((Instance *)c)->kind && vr && value && !runtime_finalised() && call(c, vr, n, value))

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    if (FAST(fast_real, fast_get_real))
        return fmi2OK;
    return get_values(c, REAL, vr, n, value, "fmi2GetReal");
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    if (FAST(fast_integer, fast_get_integer))
        return fmi2OK;
    return get_values(c, INTEGER, vr, n, value, "fmi2GetInteger");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    return get_values(c, BOOLEAN, vr, n, value, "fmi2GetBoolean");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    return get_values(c, STRING, vr, n, value, "fmi2GetString");
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    if (FAST(fast_real, fast_set_real))
        return fmi2OK;
    return set_values(c, REAL, vr, n, value, "fmi2SetReal");
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    if (FAST(fast_integer, fast_set_integer))
        return fmi2OK;
    return set_values(c, INTEGER, vr, n, value, "fmi2SetInteger");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    return set_values(c, BOOLEAN, vr, n, value, "fmi2SetBoolean");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    return set_values(c, STRING, vr, n, value, "fmi2SetString");
}

/* ---- co-simulation ----------------------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!usable(c, "fmi2DoStep")) return fmi2Error;
    GIL_ENTER;
    PyObject *pt = PY.PyFloat_FromDouble(t), *ph = PY.PyFloat_FromDouble(h);
    PyObject *result = PY.PyObject_CallMethodObjArgs(c->slave, name_do_step, pt, ph, NULL);
    PY.Py_DecRef(pt), PY.Py_DecRef(ph);
    int accepted = result ? PY.PyObject_IsTrue(result) : 0;
    if (result) {
        PY.Py_IncRef(result);  /* finish() drops one reference */
    }
    fmi2Status s = finish(c, result, "fmi2DoStep");
    if (result) PY.Py_DecRef(result);
    if (s == fmi2OK && accepted != 1) s = fmi2Discard;  /* the slave refused the step: repair and step again */
    if (s == fmi2OK) c->time = t + h;
    GIL_LEAVE;
    return s;
}
