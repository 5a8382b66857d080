/* The slave side of the boundary: fmu_boundary.py, the slave object, its log queue and exceptions (fmi2.c). */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "instance.h"
#include "runtime.h"

PyObject *boundary;     /* fmu_boundary.py's namespace (one per loaded copy of this library) */
PyObject *name_set_real, *name_set_integer, *name_set_boolean, *name_set_string, *name_get_real,
    *name_get_integer, *name_get_boolean, *name_get_string, *name_do_step, *name_log_queue;
static char last_error[MSG];

/* The last fmi2Instantiate failure of this library, also when the host has no logger (docs/runtime.md). */
FMI2_Export const char *OffroadTire_lastError(void) { return last_error; }

void emit(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status, const char *category,
          const char *text) {
    if (cb && cb->logger) cb->logger(cb->componentEnvironment, name ? name : "", status, category, "%s", text);
}

/* An fmi2Instantiate failure: the logger (status fmi2Error, allowed with logging off: it is not debug logging),
 * OffroadTire_lastError() and the documented file. */
void instantiate_failed(const fmi2CallbackFunctions *cb, const char *name, const char *text) {
    snprintf(last_error, sizeof last_error, "%s", text);
    emit(cb, name, fmi2Error, "logStatusError", text);
    char path[PATH_MAX];
    const char *file = getenv(ERROR_FILE_ENV);
    if (!file || !*file) {
        const char *tmp = getenv("TMPDIR");
        snprintf(path, sizeof path, "%s/OffroadTire-%ld-last-error.txt", tmp && *tmp ? tmp : "/tmp", (long)getuid());
        file = path;
    }
    FILE *f = fopen(file, "w");
    if (f) {
        fprintf(f, "%s\n", text);
        fclose(f);
    }
}

void slave_log(Instance *c, fmi2Status status, const char *category, const char *text) {
    if (status == fmi2OK && !c->ok_messages) return;  /* errors and warnings are never debug logging */
    emit(&c->cb, c->name, status, category, text);
}

/* Passes the slave's queued LogMsg objects to the logger and empties the queue. Call with the GIL held. */
void drain(Instance *c) {
    PyObject *queue = c->slave ? PY.PyObject_GetAttr(c->slave, name_log_queue) : NULL;
    if (!queue) {
        PY.PyErr_Clear();
        return;
    }
    Py_ssize_t n = PY.PyList_Size(queue);
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PY.PyList_GetItem(queue, i);
        PyObject *status = PY.PyObject_GetAttrString(item, "status");
        PyObject *category = PY.PyObject_GetAttrString(item, "category");
        PyObject *msg = PY.PyObject_GetAttrString(item, "msg");
        long s = status ? PY.PyLong_AsLong(status) : fmi2Error;
        const char *cat = category ? PY.PyUnicode_AsUTF8(category) : NULL;
        PyObject *text = msg ? PY.PyObject_Str(msg) : NULL;
        const char *t = text ? PY.PyUnicode_AsUTF8(text) : NULL;
        if (PY.PyErr_Occurred()) PY.PyErr_Clear();
        slave_log(c, (fmi2Status)(s < fmi2OK || s > fmi2Pending ? fmi2Error : s), cat ? cat : "logAll",
                  t ? t : "(unprintable message)");
        for (PyObject **o = (PyObject *[]){status, category, msg, text}, **end = o + 4; o < end; o++)
            if (*o) PY.Py_DecRef(*o);
    }
    if (n > 0) PY.PyList_SetSlice(queue, 0, n, NULL);
    PY.Py_DecRef(queue);
}

/* The pending Python exception as text (clears it). Call with the GIL held. */
void exception_text(char *out, size_t n) {
    PyObject *kind = NULL, *value = NULL, *tb = NULL, *text = NULL;
    PY.PyErr_Fetch(&kind, &value, &tb);
    PY.PyErr_NormalizeException(&kind, &value, &tb);
    PyObject *describe = boundary ? PY.PyDict_GetItemString(boundary, "describe") : NULL;
    if (describe && kind)
        text = PY.PyObject_CallFunctionObjArgs(describe, kind, value ? value : kind, tb ? tb : kind, NULL);
    const char *t = text ? PY.PyUnicode_AsUTF8(text) : NULL;
    snprintf(out, n, "%s", t ? t : "unknown Python error");
    if (PY.PyErr_Occurred()) PY.PyErr_Clear();
    for (PyObject **o = (PyObject *[]){kind, value, tb, text}, **end = o + 4; o < end; o++)
        if (*o) PY.Py_DecRef(*o);
}

/* Ends a call: the slave's messages, then the exception if result is NULL. Returns the call's status. */
fmi2Status finish(Instance *c, PyObject *result, const char *call) {
    char text[MSG] = "";
    if (!result) exception_text(text, sizeof text);
    drain(c);
    if (!result) {
        char line[MSG + 128];
        snprintf(line, sizeof line, "%s: Python exception in slave code: %s", call, text);
        slave_log(c, fmi2Error, "logStatusError", line);
        return fmi2Error;
    }
    PY.Py_DecRef(result);
    return fmi2OK;
}

int usable(Instance *c, const char *call) {
    if (!c) return 0;
    if (runtime_finalised()) {
        char line[256];
        snprintf(line, sizeof line, "%s: the process is exiting and Python has been finalised", call);
        emit(&c->cb, c->name, fmi2Error, "logStatusError", line);
        return 0;
    }
    if (!c->slave) {
        char line[256];
        snprintf(line, sizeof line, "%s: the instance has no slave (a failed fmi2Reset)", call);
        emit(&c->cb, c->name, fmi2Error, "logStatusError", line);
        return 0;
    }
    return 1;
}

int arrays_ok(Instance *c, const char *call, size_t n, const void *vr, const void *values) {
    if (n == 0 || (vr && values)) return 1;
    char line[256];
    snprintf(line, sizeof line, "%s: NULL array for %zu values", call, n);
    emit(&c->cb, c->name, fmi2Error, "logStatusError", line);
    return 0;
}

PyObject *vr_list(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = PY.PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; i++) PY.PyList_SetItem(list, (Py_ssize_t)i, PY.PyLong_FromUnsignedLong(vr[i]));
    return list;
}

int load_boundary(const char *resources, char *msg, size_t n) {
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/fmu_boundary.py", resources);
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(msg, n, "OffroadTire: %s is missing (a damaged FMU: rebuild it)", path);
        return -1;
    }
    char *source = NULL;
    size_t size = 0;
    FILE *mem = open_memstream(&source, &size);
    for (int ch; (ch = fgetc(f)) != EOF;) fputc(ch, mem);
    fclose(f);
    fclose(mem);
    PyObject *globals = PY.PyDict_New();
    PY.PyDict_SetItemString(globals, "__builtins__", PY.PyEval_GetBuiltins());
    PyObject *name = PY.PyUnicode_FromString("offroad_tire_fmu_boundary");
    PY.PyDict_SetItemString(globals, "__name__", name);
    PY.Py_DecRef(name);
    PyObject *code = PY.Py_CompileString(source, path, Py_file_input);
    free(source);
    PyObject *done = code ? PY.PyEval_EvalCode(code, globals, globals) : NULL;
    if (code) PY.Py_DecRef(code);
    if (!done) {
        char text[MSG];
        exception_text(text, sizeof text);
        snprintf(msg, n, "OffroadTire: %s failed: %s", path, text);
        PY.Py_DecRef(globals);
        return -1;
    }
    PY.Py_DecRef(done);
    boundary = globals;
    name_set_real = PY.PyUnicode_InternFromString("set_real");
    name_set_integer = PY.PyUnicode_InternFromString("set_integer");
    name_set_boolean = PY.PyUnicode_InternFromString("set_boolean");
    name_set_string = PY.PyUnicode_InternFromString("set_string");
    name_get_real = PY.PyUnicode_InternFromString("get_real");
    name_get_integer = PY.PyUnicode_InternFromString("get_integer");
    name_get_boolean = PY.PyUnicode_InternFromString("get_boolean");
    name_get_string = PY.PyUnicode_InternFromString("get_string");
    name_do_step = PY.PyUnicode_InternFromString("do_step");
    name_log_queue = PY.PyUnicode_InternFromString("log_queue");
    return 0;
}

/* A new slave object for c (the GIL held): 0, or -1 with msg. */
int create_slave(Instance *c, char *msg, size_t n) {
    PyObject *load = PY.PyDict_GetItemString(boundary, "load_class");
    PyObject *create = PY.PyDict_GetItemString(boundary, "create");
    PyObject *folder = PY.PyUnicode_FromString(c->resources);
    PyObject *cls = folder ? PY.PyObject_CallFunctionObjArgs(load, folder, NULL) : NULL;
    PyObject *name = PY.PyUnicode_FromString(c->name), *visible = PY.PyBool_FromLong(c->visible);
    PyObject *slave = cls && name ? PY.PyObject_CallFunctionObjArgs(create, cls, name, folder, visible, NULL) : NULL;
    int rc = 0;
    if (!slave) {
        char text[MSG];
        exception_text(text, sizeof text);
        snprintf(msg, n, "OffroadTire: the Python slave could not be created (Python runtime: %s): %s",
                 runtime_description(), text);
        rc = -1;
    }
    c->slave = slave;
    if (slave) fast_values_init(c);
    for (PyObject **o = (PyObject *[]){folder, cls, name, visible}, **end = o + 4; o < end; o++)
        if (*o) PY.Py_DecRef(*o);
    return rc;
}

/* slave.<method>(a, b, d): up to three arguments, the first NULL ends the list. */
fmi2Status call_method(Instance *c, const char *method, const char *call, PyObject *a, PyObject *b,
                       PyObject *d) {
    PyObject *name = PY.PyUnicode_InternFromString(method);
    PyObject *result = PY.PyObject_CallMethodObjArgs(c->slave, name, a, b, d, NULL);
    PY.Py_DecRef(name);
    return finish(c, result, call);
}
