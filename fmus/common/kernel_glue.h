/* The CPython glue every compiled kernel shares (see common/kernels.py and docs/custom-controller.md).
 *
 * A kernel is a CPython extension module written in C: its Python entry points take a
 * parameter block (the model's constants as bytes of doubles, packed once in Python) and the
 * step's values, and return new Python floats; the state stays in Python objects, so FMU
 * state save/restore (a deep copy of the instance) needs nothing more. ftfc build compiles it
 * with -I to this folder: #include "kernel_glue.h".
 */
#ifndef FTFC_KERNEL_GLUE_H
#define FTFC_KERNEL_GLUE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

/* The ISA density of common/atmosphere.py (``density``) at altitude h [m], from the seven
 * constants kernels.isa_parameters() puts in a kernel's parameter block, in this order. */
enum { ISA_RHO0, ISA_LAPSE, ISA_T0, ISA_EXPONENT, ISA_H_TROPOPAUSE, ISA_RHO_TROPOPAUSE, ISA_K_STRATOSPHERE, ISA_COUNT };

static double isa_density(const double *isa, double h)
{
    if (h <= isa[ISA_H_TROPOPAUSE])
        return isa[ISA_RHO0] * pow(1.0 + isa[ISA_LAPSE] * h / isa[ISA_T0], isa[ISA_EXPONENT]);
    return isa[ISA_RHO_TROPOPAUSE] * exp(isa[ISA_K_STRATOSPHERE] * (h - isa[ISA_H_TROPOPAUSE]));
}

/* n doubles out of a sequence (list or tuple) into dst; 0 on success, -1 with an exception set. */
static int read_doubles(PyObject *seq, double *dst, Py_ssize_t n, const char *what)
{
    PyObject *fast = PySequence_Fast(seq, what);
    if (fast == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(fast) != n) {
        PyErr_Format(PyExc_ValueError, "%s: %zd values, expected %zd", what, PySequence_Fast_GET_SIZE(fast), n);
        Py_DECREF(fast);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (Py_ssize_t i = 0; i < n; i++) {
        dst[i] = PyFloat_AsDouble(items[i]);
        if (dst[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

/* n Python arguments (floats or ints) into dst; 0 on success, -1 with an exception set. */
static int read_arguments(PyObject *const *args, double *dst, Py_ssize_t n)
{
    for (Py_ssize_t i = 0; i < n; i++) {
        dst[i] = PyFloat_AsDouble(args[i]);
        if (dst[i] == -1.0 && PyErr_Occurred())
            return -1;
    }
    return 0;
}

/* The parameter block of `count` doubles out of a bytes object; NULL with an exception set. */
static const double *parameter_block(PyObject *block, Py_ssize_t count, const char *kernel)
{
    if (!PyBytes_Check(block) || PyBytes_GET_SIZE(block) != count * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s: the parameter block must be %zd doubles as bytes", kernel, count);
        return NULL;
    }
    return (const double *)PyBytes_AS_STRING(block);
}

/* Every kernel's `parameter_count()` (METH_NOARGS): the number of doubles of its parameter block
 * (the tests check the packed block against it). A kernel writes KERNEL_PARAMETER_COUNT(its
 * count) once and lists py_parameter_count in its method table. */
#define KERNEL_PARAMETER_COUNT(count)                                     \
    static PyObject *py_parameter_count(PyObject *self, PyObject *unused) \
    {                                                                     \
        (void)self;                                                       \
        (void)unused;                                                     \
        return PyLong_FromLong(count);                                    \
    }

/* A new list (as_tuple 0) or tuple (1) of n Python floats; NULL with an exception set. */
static PyObject *new_floats(const double *values, Py_ssize_t n, int as_tuple)
{
    PyObject *result = as_tuple ? PyTuple_New(n) : PyList_New(n);
    if (result == NULL)
        return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *value = PyFloat_FromDouble(values[i]);
        if (value == NULL) {
            Py_DECREF(result);
            return NULL;
        }
        if (as_tuple)
            PyTuple_SET_ITEM(result, i, value);
        else
            PyList_SET_ITEM(result, i, value);
    }
    return result;
}

/* The attribute names a kernel reads and writes, interned once at import (texts[i] into
 * objects[i]); 0, or -1 with an exception set. */
static inline int intern_names(PyObject **objects, const char *const *texts, int n)
{
    for (int i = 0; i < n; i++) {
        objects[i] = PyUnicode_InternFromString(texts[i]);
        if (objects[i] == NULL)
            return -1;
    }
    return 0;
}

/* The item `name` of an instance dict (a borrowed reference); NULL with an exception set: the
 * dict's, or an AttributeError from `missing` (a format with one %U, the name) when it has none. */
static inline PyObject *glue_item(PyObject *dict, PyObject *name, const char *missing)
{
    PyObject *value = PyDict_GetItemWithError(dict, name);
    if (value == NULL && !PyErr_Occurred())
        PyErr_Format(PyExc_AttributeError, missing, name);
    return value;
}

/* The float item `name` of an instance dict into *out (glue_item's `missing`); 0, or -1 with
 * an exception set. */
static inline int glue_float_item(PyObject *dict, PyObject *name, const char *missing, double *out)
{
    PyObject *value = glue_item(dict, name, missing);
    if (value == NULL)
        return -1;
    *out = PyFloat_AsDouble(value);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* Sets the item `name` of an instance dict to `value` and releases `value` (NULL: the error of
 * its making); 0, or -1 with an exception set. */
static inline int glue_set_item(PyObject *dict, PyObject *name, PyObject *value)
{
    if (value == NULL)
        return -1;
    const int status = PyDict_SetItem(dict, name, value);
    Py_DECREF(value);
    return status;
}

/* The float attribute `name` of any object (a step's inputs) into *out; 0, or -1 with an
 * exception set. */
static inline int glue_float_attribute(PyObject *obj, PyObject *name, double *out)
{
    PyObject *value = PyObject_GetAttr(obj, name);
    if (value == NULL)
        return -1;
    *out = PyFloat_AsDouble(value);
    Py_DECREF(value);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

#endif
