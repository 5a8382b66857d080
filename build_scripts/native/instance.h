/* What the fmi2* entry points share (fmi2.c, fmi2_state.c) and the slave side of the boundary (slave.c). */
#ifndef OFFROAD_INSTANCE_H
#define OFFROAD_INSTANCE_H

#include <limits.h>
#include <stddef.h>

#include "fmi2Functions.h"
#include "pyapi.h"

#define MSG 8192
#define ERROR_FILE_ENV "OFFROAD_TIRE_ERROR_FILE"
#define GIL_ENTER PyGILState_STATE gil_ = PY.PyGILState_Ensure()
#define GIL_LEAVE PY.PyGILState_Release(gil_)

/* The fast value path's table of one kind (fast_values.c): slot per value reference, the slave's keys, ranges
 * and flags. */
typedef struct {
    size_t n, n_vr;
    int *slot_of;              /* value reference -> slot, -1: not a Real variable of the table */
    PyObject **keys;           /* slot -> variable name (the key in the slave's values dict) */
    double *low, *high;        /* slot -> declared range (+-inf: unbounded) */
    PyObject *flags_object;    /* the slave's bytearray */
    char *flags;               /* its bytes: slot -> set may bypass Python; [n]: get may bypass Python */
} FastTable;

typedef struct {
    PyObject *slave;
    FastTable *fast_real;      /* NULL: every fmi2SetReal / fmi2GetReal goes to Python */
    FastTable *fast_integer;   /* the same for fmi2SetInteger / fmi2GetInteger */
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    int ok_messages;           /* fmi2OK information passes: logging on, and no category list without logAll */
    int visible;
    char resources[PATH_MAX];
    char **strings;            /* fmi2GetString results, valid until the next fmi2GetString */
    size_t n_strings;
    double time;               /* end of the last successful step */
} Instance;

typedef struct { PyObject *state; } StateBox;

extern PyObject *boundary, *name_set_real, *name_set_integer, *name_set_boolean, *name_set_string, *name_get_real,
    *name_get_integer, *name_get_boolean, *name_get_string, *name_do_step, *name_log_queue;

void emit(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status, const char *category,
          const char *text);
void instantiate_failed(const fmi2CallbackFunctions *cb, const char *name, const char *text);
void slave_log(Instance *c, fmi2Status status, const char *category, const char *text);
void drain(Instance *c);
void exception_text(char *out, size_t n);
fmi2Status finish(Instance *c, PyObject *result, const char *call);
fmi2Status call_method(Instance *c, const char *method, const char *call, PyObject *a, PyObject *b, PyObject *d);
int usable(Instance *c, const char *call);
int arrays_ok(Instance *c, const char *call, size_t n, const void *vr, const void *values);
PyObject *vr_list(const fmi2ValueReference vr[], size_t n);
int load_boundary(const char *resources, char *msg, size_t n);
int create_slave(Instance *c, char *msg, size_t n);
void fast_values_init(Instance *c);
void fast_values_free(Instance *c);
int fast_set_real(Instance *c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]);
int fast_get_real(Instance *c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]);
int fast_set_integer(Instance *c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]);
int fast_get_integer(Instance *c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]);

#endif
