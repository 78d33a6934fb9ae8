/* The text of results.csv's rows in C (ftfc.csv_kernel): each value as C's "%.17g" (correctly
 * rounded by the C library, ties to even, as Python's "%.17g" % x; NaN of either sign as
 * "nan", as Python writes it), without a Python object per value and with the GIL released,
 * the rows split over up to `threads` threads (the digit generation, about 270 ns a value,
 * is the whole cost). tests/test_csv_kernel.py checks the bytes against numpy.savetxt's,
 * the reference and the fallback, including the values whose 18th digit is an exact tie. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define VALUE_CHARS 32 /* "%.17g" needs at most 24 characters ("-2.2250738585072014e-308") */
#define MAX_THREADS 8

static char *put_value(char *p, double x)
{
    if (isnan(x)) {
        memcpy(p, "nan", 3);
        return p + 3;
    }
    return p + snprintf(p, VALUE_CHARS, "%.17g", x);
}

/* One thread's share: rows [first, last) written into its own buffer. */
typedef struct {
    const double *t, *b;
    Py_ssize_t first, last, cols;
    char *text;
    size_t length;
} RowRange;

static void *format_range(void *arg)
{
    RowRange *r = (RowRange *)arg;
    char *p = r->text;
    for (Py_ssize_t i = r->first; i < r->last; i++) {
        p = put_value(p, r->t[i]);
        const double *row = r->b + i * r->cols;
        for (Py_ssize_t j = 0; j < r->cols; j++) {
            *p++ = ',';
            p = put_value(p, row[j]);
        }
        *p++ = '\n';
    }
    r->length = (size_t)(p - r->text);
    return NULL;
}

/* Format every range (the first in this thread, the others in threads of their own; a range
 * whose thread does not start is formatted here). 0, or -1 when a buffer is not allocated. */
static int format_ranges(RowRange *ranges, int n)
{
    pthread_t ids[MAX_THREADS];
    int started[MAX_THREADS] = {0};
    for (int k = 0; k < n; k++)
        if ((ranges[k].text = malloc((size_t)(ranges[k].last - ranges[k].first) * (ranges[k].cols + 1) * (VALUE_CHARS + 1) + 1)) == NULL) {
            for (int m = 0; m < k; m++)
                free(ranges[m].text);
            return -1;
        }
    for (int k = 1; k < n; k++)
        started[k] = pthread_create(&ids[k], NULL, format_range, &ranges[k]) == 0;
    format_range(&ranges[0]);
    for (int k = 1; k < n; k++) {
        if (started[k])
            pthread_join(ids[k], NULL);
        else
            format_range(&ranges[k]);
    }
    return 0;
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

/* format_rows(time, block[, threads]) -> bytes: row i is time[i], then block[i, :],
 * comma-separated, each row ending in "\n"; the rows split over `threads` threads (default 1). */
static PyObject *format_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    Py_buffer tv, bv;
    if (nargs != 2 && nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "format_rows(time, block[, threads]) takes 2 or 3 arguments");
        return NULL;
    }
    int threads = 1;
    if (nargs == 3 && ((threads = (int)PyLong_AsLong(args[2])) == -1 && PyErr_Occurred()))
        return NULL;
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
    int n = threads < 1 ? 1 : threads > MAX_THREADS ? MAX_THREADS : threads;
    if (n > rows)
        n = rows > 0 ? (int)rows : 1;
    RowRange ranges[MAX_THREADS];
    for (int k = 0; k < n; k++)
        ranges[k] = (RowRange){(const double *)tv.buf, (const double *)bv.buf, rows * k / n, rows * (k + 1) / n, cols, NULL, 0};
    int failed;
    Py_BEGIN_ALLOW_THREADS
    failed = format_ranges(ranges, n);
    Py_END_ALLOW_THREADS
    if (failed) {
        PyErr_NoMemory();
        goto done;
    }
    size_t total = 0;
    for (int k = 0; k < n; k++)
        total += ranges[k].length;
    out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)total);
    if (out != NULL) {
        char *p = PyBytes_AS_STRING(out);
        for (int k = 0; k < n; k++) {
            memcpy(p, ranges[k].text, ranges[k].length);
            p += ranges[k].length;
        }
    }
    for (int k = 0; k < n; k++)
        free(ranges[k].text);
done:
    PyBuffer_Release(&tv);
    PyBuffer_Release(&bv);
    return out;
}

static PyMethodDef methods[] = {
    {"format_rows", (PyCFunction)(void (*)(void))format_rows, METH_FASTCALL,
     "format_rows(time, block[, threads]) -> bytes: the rows of results.csv, each value as %.17g"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "csv_text", "results.csv's row text in C", -1, methods};

PyMODINIT_FUNC PyInit_csv_text(void) { return PyModule_Create(&module); }
