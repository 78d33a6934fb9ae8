/* The text of results.csv's rows in C (ftfc.csv_kernel): each value by the function Python's
 * "%.17g" % x calls, PyOS_double_to_string(x, 'g', 17, 0, NULL) (correctly rounded, "nan"
 * and "inf" as Python writes them), without a Python object per value (about 1.35 times
 * numpy.savetxt's speed; the digit generation itself is the rest). tests/test_csv_kernel.py
 * checks the bytes against numpy.savetxt's. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define VALUE_CHARS 32 /* "%.17g" needs at most 24 characters ("-2.2250738585072014e-308") */

static char *put_value(char *p, double x)
{
    char *text = PyOS_double_to_string(x, 'g', 17, 0, NULL);
    if (text == NULL)
        return NULL;
    size_t n = strlen(text);
    memcpy(p, text, n);
    PyMem_Free(text);
    return p + n;
}

static int get_doubles(PyObject *obj, Py_buffer *view, int ndim, const char *what)
{
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return -1;
    if (view->ndim != ndim || view->itemsize != 8 || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s: a C-contiguous float64 array of %d dimension(s) is needed", what, ndim);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* format_rows(time, block) -> bytes: row i is time[i], then block[i, :], comma-separated,
 * each row ending in "\n". */
static PyObject *format_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer tv, bv;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "format_rows(time, block) takes 2 arguments");
        return NULL;
    }
    if (get_doubles(args[0], &tv, 1, "time") < 0)
        return NULL;
    if (get_doubles(args[1], &bv, 2, "block") < 0) {
        PyBuffer_Release(&tv);
        return NULL;
    }
    Py_ssize_t rows = tv.shape[0], cols = bv.shape[1];
    PyObject *out = NULL;
    if (bv.shape[0] != rows) {
        PyErr_SetString(PyExc_ValueError, "format_rows: time and block have different row counts");
        goto done;
    }
    out = PyBytes_FromStringAndSize(NULL, rows * (cols + 1) * (VALUE_CHARS + 1) + 1);
    if (out == NULL)
        goto done;
    const double *t = (const double *)tv.buf, *b = (const double *)bv.buf;
    char *start = PyBytes_AS_STRING(out), *p = start;
    for (Py_ssize_t i = 0; i < rows && p != NULL; i++) {
        p = put_value(p, t[i]);
        for (Py_ssize_t j = 0; j < cols && p != NULL; j++) {
            *p++ = ',';
            p = put_value(p, b[i * cols + j]);
        }
        if (p != NULL)
            *p++ = '\n';
    }
    if (p == NULL)
        Py_CLEAR(out);
    else
        _PyBytes_Resize(&out, p - start);
done:
    PyBuffer_Release(&tv);
    PyBuffer_Release(&bv);
    return out;
}

static PyMethodDef methods[] = {
    {"format_rows", (PyCFunction)(void (*)(void))format_rows, METH_FASTCALL,
     "format_rows(time, block) -> bytes: the rows of results.csv, each value as %.17g"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "csv_text", "results.csv's row text in C", -1, methods};

PyMODINIT_FUNC PyInit_csv_text(void) { return PyModule_Create(&module); }
