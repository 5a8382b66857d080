/* fmi2SetReal / fmi2GetReal and fmi2SetInteger / fmi2GetInteger without running Python code: the per-step path of a
 * host (docs/runtime.md, "Fast value path").
 *
 * At slave creation the slave's fast_table("Real") and fast_table("Integer") (fmu_src/fmi_layer.py) give every
 * Real (Integer) variable's value reference, name and declared range, and a bytearray of flags the slave keeps up to date: flags[i] = 1 where a set
 * of variable i needs nothing but its range check (an input of plain range, initialised, whose set has no side
 * effect left: fmi_layer.TableSlave.fast_set_allowed); flags[n] = 1 where reading needs no model (not in
 * Initialization Mode before initialisation). A call whose every reference qualifies and whose every value is in
 * range reads or writes the slave's `values` dict directly (the dict the Python getters and setters use, the one
 * source of truth); any other call, and any value out of range, goes to the Python set_real / get_real (set_integer /
 * get_integer), which apply nothing and fail with their message (variable, value, allowed range), exactly as before.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"

static PyObject *name_values, *name_table;

static void table_free(FastTable **table) {
    FastTable *f = *table;
    if (!f) return;
    for (size_t i = 0; i < f->n; i++)
        if (f->keys && f->keys[i]) PY.Py_DecRef(f->keys[i]);
    if (f->flags_object) PY.Py_DecRef(f->flags_object);
    free(f->keys), free(f->low), free(f->high), free(f->slot_of);
    free(f);
    *table = NULL;
}

void fast_values_free(Instance *c) {
    table_free(&c->fast_real);
    table_free(&c->fast_integer);
}

/* The slave's table of one kind (the GIL held); NULL for a slave without one, or a malformed one: the Python path. */
static FastTable *table_init(Instance *c, const char *kind) {
    if (!name_values) name_values = PY.PyUnicode_InternFromString("values");
    if (!name_table) name_table = PY.PyUnicode_InternFromString("fast_table");
    PyObject *kind_name = PY.PyUnicode_FromString(kind);
    PyObject *result = kind_name ? PY.PyObject_CallMethodObjArgs(c->slave, name_table, kind_name, NULL) : NULL;
    if (kind_name) PY.Py_DecRef(kind_name);
    if (!result) {
        PY.PyErr_Clear();
        return NULL;
    }
    PyObject *rows = PY.PyTuple_GetItem(result, 0), *flags = PY.PyTuple_GetItem(result, 1);
    Py_ssize_t n = rows ? PY.PyList_Size(rows) : -1;
    FastTable *f = calloc(1, sizeof *f);
    int ok = f && n >= 0 && flags && PY.PyByteArray_Size(flags) == n + 1;
    if (ok) {
        f->n = (size_t)n;
        f->keys = calloc(n ? n : 1, sizeof *f->keys);
        f->low = calloc(n ? n : 1, sizeof *f->low);
        f->high = calloc(n ? n : 1, sizeof *f->high);
        unsigned long max_vr = 0;
        for (Py_ssize_t i = 0; ok && i < n; i++) {
            PyObject *row = PY.PyList_GetItem(rows, i);
            long vr = PY.PyLong_AsLong(PY.PyTuple_GetItem(row, 0));
            if (vr < 0) ok = 0;
            else if ((unsigned long)vr > max_vr) max_vr = (unsigned long)vr;
        }
        f->n_vr = max_vr + 1;
        f->slot_of = malloc(f->n_vr * sizeof *f->slot_of);
        for (size_t v = 0; ok && v < f->n_vr; v++) f->slot_of[v] = -1;
        for (Py_ssize_t i = 0; ok && i < n; i++) {
            PyObject *row = PY.PyList_GetItem(rows, i);
            long vr = PY.PyLong_AsLong(PY.PyTuple_GetItem(row, 0));
            PyObject *key = PY.PyTuple_GetItem(row, 1);
            f->low[i] = PY.PyFloat_AsDouble(PY.PyTuple_GetItem(row, 2));
            f->high[i] = PY.PyFloat_AsDouble(PY.PyTuple_GetItem(row, 3));
            if (!key || PY.PyErr_Occurred()) {
                ok = 0;
                break;
            }
            PY.Py_IncRef(key);
            f->keys[i] = key;
            f->slot_of[vr] = (int)i;
        }
    }
    if (ok) {
        PY.Py_IncRef(flags);
        f->flags_object = flags;
        f->flags = PY.PyByteArray_AsString(flags);  /* the slave never resizes it */
    }
    PY.Py_DecRef(result);
    if (PY.PyErr_Occurred()) PY.PyErr_Clear();
    if (!ok) table_free(&f);
    return f;
}

void fast_values_init(Instance *c) {
    fast_values_free(c);
    c->fast_real = table_init(c, "Real");
    c->fast_integer = table_init(c, "Integer");
}

static int slot(const FastTable *f, fmi2ValueReference vr) { return vr < f->n_vr ? f->slot_of[vr] : -1; }

/* 1: done (all values applied), 0: the call goes to Python (nothing applied). The GIL is taken here. */
static int fast_set(Instance *c, FastTable *f, const fmi2ValueReference vr[], size_t n, const fmi2Real *real,
                    const fmi2Integer *integer) {
    if (!f || n == 0) return 0;
    for (size_t i = 0; i < n; i++) {
        int k = slot(f, vr[i]);
        double v = real ? real[i] : (double)integer[i];
        /* the test of fmi_layer.range_problem: NaN fails the comparisons, +-inf the second term */
        if (k < 0 || !f->flags[k] || !(f->low[k] <= v && v <= f->high[k] && v - v == 0.0)) return 0;
    }
    GIL_ENTER;
    PyObject *values = PY.PyObject_GetAttr(c->slave, name_values);
    int done = values != NULL;
    for (size_t i = 0; done && i < n; i++) {
        PyObject *number = real ? PY.PyFloat_FromDouble(real[i]) : PY.PyLong_FromLong(integer[i]);
        done = number && PY.PyDict_SetItem(values, f->keys[slot(f, vr[i])], number) == 0;
        if (number) PY.Py_DecRef(number);
    }
    if (values) PY.Py_DecRef(values);
    if (!done) PY.PyErr_Clear();  /* cannot happen with a dict; the Python path then gives the message */
    GIL_LEAVE;
    return done;
}

static int fast_get(Instance *c, FastTable *f, const fmi2ValueReference vr[], size_t n, fmi2Real *real,
                    fmi2Integer *integer) {
    if (!f || n == 0 || !f->flags[f->n]) return 0;
    for (size_t i = 0; i < n; i++)
        if (slot(f, vr[i]) < 0) return 0;
    GIL_ENTER;
    PyObject *values = PY.PyObject_GetAttr(c->slave, name_values);
    int done = values != NULL;
    for (size_t i = 0; done && i < n; i++) {
        PyObject *item = PY.PyDict_GetItem(values, f->keys[slot(f, vr[i])]);  /* borrowed */
        if (real) real[i] = item ? PY.PyFloat_AsDouble(item) : NAN;
        else integer[i] = item ? (fmi2Integer)PY.PyLong_AsLong(item) : 0;
        done = item && !PY.PyErr_Occurred();
    }
    if (values) PY.Py_DecRef(values);
    if (!done) PY.PyErr_Clear();
    GIL_LEAVE;
    return done;
}

int fast_set_real(Instance *c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    return fast_set(c, c->fast_real, vr, n, value, NULL);
}
int fast_get_real(Instance *c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    return fast_get(c, c->fast_real, vr, n, value, NULL);
}
int fast_set_integer(Instance *c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    return fast_set(c, c->fast_integer, vr, n, NULL, value);
}
int fast_get_integer(Instance *c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    return fast_get(c, c->fast_integer, vr, n, NULL, value);
}
