/* The part of the CPython C API the boundary uses, as function pointers looked up at run time.
 *
 * The FMU binary has no link-time dependency on libpython: which libpython it uses is decided when the first
 * instance is created (docs/runtime.md, search order), and a Python host's own interpreter is used when there is
 * one. So no macro that touches a libpython symbol (Py_None, Py_DECREF's _Py_Dealloc, ...) may appear in the C
 * sources: everything goes through PY.<name>. Python.h is included for the types (PyObject, PyConfig) only;
 * `nm -u` on the built library lists no Py* symbol (tests/test_native_boundary.py checks it).
 */
#ifndef OFFROAD_PYAPI_H
#define OFFROAD_PYAPI_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#undef Py_CompileString /* a macro for Py_CompileStringExFlags; libpython exports the function too */

#define OFFROAD_PYAPI(X)                                                                                         \
    X(int, Py_IsInitialized, (void))                                                                            \
    X(PyGILState_STATE, PyGILState_Ensure, (void))                                                              \
    X(void, PyGILState_Release, (PyGILState_STATE))                                                             \
    X(PyThreadState *, PyEval_SaveThread, (void))                                                               \
    X(void, PyEval_RestoreThread, (PyThreadState *))                                                            \
    X(int, Py_FinalizeEx, (void))                                                                               \
    X(void, PyConfig_InitIsolatedConfig, (PyConfig *))                                                          \
    X(PyStatus, PyConfig_SetBytesString, (PyConfig *, wchar_t **, const char *))                                \
    X(void, PyConfig_Clear, (PyConfig *))                                                                       \
    X(PyStatus, PyWideStringList_Append, (PyWideStringList *, const wchar_t *))                                 \
    X(PyStatus, Py_InitializeFromConfig, (const PyConfig *))                                                    \
    X(int, PyStatus_Exception, (PyStatus))                                                                      \
    X(wchar_t *, Py_DecodeLocale, (const char *, size_t *))                                                     \
    X(void, PyMem_RawFree, (void *))                                                                            \
    X(void, Py_IncRef, (PyObject *))                                                                            \
    X(void, Py_DecRef, (PyObject *))                                                                            \
    X(PyObject *, PyUnicode_FromString, (const char *))                                                         \
    X(PyObject *, PyUnicode_InternFromString, (const char *))                                                   \
    X(const char *, PyUnicode_AsUTF8, (PyObject *))                                                             \
    X(PyObject *, PyLong_FromUnsignedLong, (unsigned long))                                                     \
    X(PyObject *, PyLong_FromLong, (long))                                                                      \
    X(long, PyLong_AsLong, (PyObject *))                                                                        \
    X(PyObject *, PyFloat_FromDouble, (double))                                                                 \
    X(double, PyFloat_AsDouble, (PyObject *))                                                                   \
    X(PyObject *, PyBool_FromLong, (long))                                                                      \
    X(int, PyObject_IsTrue, (PyObject *))                                                                       \
    X(PyObject *, PyList_New, (Py_ssize_t))                                                                     \
    X(int, PyList_SetItem, (PyObject *, Py_ssize_t, PyObject *))                                                \
    X(PyObject *, PyList_GetItem, (PyObject *, Py_ssize_t))                                                     \
    X(Py_ssize_t, PyList_Size, (PyObject *))                                                                    \
    X(int, PyList_SetSlice, (PyObject *, Py_ssize_t, Py_ssize_t, PyObject *))                                   \
    X(PyObject *, PySequence_List, (PyObject *))                                                                \
    X(PyObject *, PyObject_GetAttr, (PyObject *, PyObject *))                                                   \
    X(PyObject *, PyObject_GetAttrString, (PyObject *, const char *))                                           \
    X(PyObject *, PyObject_CallObject, (PyObject *, PyObject *))                                                \
    X(PyObject *, PyObject_CallMethodObjArgs, (PyObject *, PyObject *, ...))                                    \
    X(PyObject *, PyObject_CallFunctionObjArgs, (PyObject *, ...))                                              \
    X(PyObject *, PyObject_Str, (PyObject *))                                                                   \
    X(PyObject *, PyDict_New, (void))                                                                           \
    X(int, PyDict_SetItemString, (PyObject *, const char *, PyObject *))                                        \
    X(PyObject *, PyDict_GetItemString, (PyObject *, const char *))                                             \
    X(PyObject *, PyDict_GetItem, (PyObject *, PyObject *))                                                     \
    X(int, PyDict_SetItem, (PyObject *, PyObject *, PyObject *))                                                \
    X(PyObject *, PyTuple_GetItem, (PyObject *, Py_ssize_t))                                                    \
    X(char *, PyByteArray_AsString, (PyObject *))                                                               \
    X(Py_ssize_t, PyByteArray_Size, (PyObject *))                                                               \
    X(PyObject *, PyEval_GetBuiltins, (void))                                                                   \
    X(PyObject *, PyEval_EvalCode, (PyObject *, PyObject *, PyObject *))                                        \
    X(PyObject *, Py_CompileString, (const char *, const char *, int))                                          \
    X(PyObject *, PyErr_Occurred, (void))                                                                       \
    X(void, PyErr_Fetch, (PyObject **, PyObject **, PyObject **))                                               \
    X(void, PyErr_NormalizeException, (PyObject **, PyObject **, PyObject **))                                  \
    X(void, PyErr_Clear, (void))                                                                                \
    X(PyObject *, PyBytes_FromStringAndSize, (const char *, Py_ssize_t))                                        \
    X(int, PyBytes_AsStringAndSize, (PyObject *, char **, Py_ssize_t *))

typedef struct {
#define OFFROAD_PYAPI_FIELD(ret, name, args) ret(*name) args;
    OFFROAD_PYAPI(OFFROAD_PYAPI_FIELD)
#undef OFFROAD_PYAPI_FIELD
} PyApi;

extern PyApi PY;

#endif
