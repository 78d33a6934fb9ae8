/* The text of results.csv's rows in C (ftfc.csv_kernel): each value as Python's "%.17g" % x
 * writes it (17 significant digits, correctly rounded with ties to even, trailing zeros
 * dropped, "nan" for NaN of either sign), without a Python object per value and with the GIL
 * released, the rows split over up to `threads` threads. The digits of 1e-11 <= |x| < 1e38
 * come from exact 128-bit integer arithmetic (put_exact: about 35 ns a value), the others from
 * the C library's printf (correctly rounded too: about 270 ns, as CPython's own
 * PyOS_double_to_string). tests/test_csv_kernel.py checks the bytes against numpy.savetxt's,
 * the reference and the fallback, on the edges of the integer path, exact ties and carries. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define VALUE_CHARS 32 /* "%.17g" needs at most 24 characters ("-2.2250738585072014e-308") */
#define MAX_THREADS 8

#ifdef __SIZEOF_INT128__
/* The exact path: |x| = m 2^e (m < 2^53), and its 17 significant digits D, correctly rounded
 * (ties to even), are round(|x| 10^k) for k = 16 - E, E = floor(log10 |x|), computed in 128-bit
 * integers without error: m 5^k 2^(e + k) for 0 <= k <= 27 (5^27 < 2^63: the product stays
 * below 2^116), m 2^e / 10^-k for -22 <= k < 0 (m 2^e < 2^127). Other magnitudes (below 1e-11
 * or above 1e38) go to the C library's printf. About 30 ns a value against printf's 270. */
typedef unsigned __int128 u128;

static const uint64_t POW5[28] = {
    1ULL, 5ULL, 25ULL, 125ULL, 625ULL, 3125ULL, 15625ULL, 78125ULL, 390625ULL, 1953125ULL,
    9765625ULL, 48828125ULL, 244140625ULL, 1220703125ULL, 6103515625ULL, 30517578125ULL,
    152587890625ULL, 762939453125ULL, 3814697265625ULL, 19073486328125ULL, 95367431640625ULL,
    476837158203125ULL, 2384185791015625ULL, 11920928955078125ULL, 59604644775390625ULL,
    298023223876953125ULL, 1490116119384765625ULL, 7450580596923828125ULL};
#define D_LOW 10000000000000000ULL  /* 10^16: D has 17 digits */
#define D_HIGH 100000000000000000ULL /* 10^17 */

/* floor(|x| 10^k) into *q and the rounding's direction (1: round up, 0: down, -1: exact
 * half) ; 0 if k is outside the exact path's range. */
static int scaled(uint64_t m, int e, int k, uint64_t *q, int *up)
{
    u128 n, rest, half;
    if (k >= 0) {
        if (k > 27)
            return 0;
        n = (u128)m * POW5[k];
        int s = e + k;
        if (s >= 0) {
            if (s > 60 || (n << s) >> s != n || (n << s) >= ((u128)D_HIGH << 4))
                return 0;
            *q = (uint64_t)(n << s);
            *up = 0;
            return 1;
        }
        if (-s > 126)
            return 0;
        u128 shifted = n >> -s;
        if (shifted >= ((u128)D_HIGH << 4))
            return 0;
        *q = (uint64_t)shifted;
        rest = n - (shifted << -s);
        half = (u128)1 << (-s - 1);
    } else {
        if (k < -22 || e < 0 || e > 73)
            return 0;
        u128 p10 = 1;
        for (int i = 0; i < -k; i++)
            p10 *= 10;
        n = (u128)m << e;
        u128 quotient = n / p10;
        if (quotient >= ((u128)D_HIGH << 4))
            return 0;
        *q = (uint64_t)quotient;
        rest = (n - quotient * p10) * 2;
        half = p10;
    }
    *up = rest > half ? 1 : rest == half ? (rest == 0 ? 0 : -1) : 0;
    return 1;
}

/* The 17 digits D (10^16 <= D < 10^17) and exponent E of |x| = m 2^e > 0, as %.17g rounds
 * them; 0 when |x| is outside the exact path. */
static int seventeen_digits(uint64_t m, int e, uint64_t *D, int *E)
{
    /* 2^(bits + e - 1) <= |x| < 2^(bits + e), so floor((bits + e) log10(2)) is E or E + 1
     * (78913 / 2^18 is log10(2) to 3e-8: over the exponents of doubles the estimate may also
     * be off by one the other way); the loop corrects it */
    int bits = 64 - __builtin_clzll(m);
    int exponent = (int)(((int64_t)(bits + e) * 78913) >> 18);
    for (int attempt = 0; attempt < 3; attempt++) {
        uint64_t q;
        int up;
        if (!scaled(m, e, 16 - exponent, &q, &up))
            return 0;
        if (q < D_LOW) {
            exponent--;      /* log10 rounded up across a power of ten */
            continue;
        }
        if (q >= D_HIGH) {
            exponent++;
            continue;
        }
        if (up == 1 || (up == -1 && (q & 1)))
            q++;
        if (q == D_HIGH) {
            q = D_LOW;
            exponent++;
        }
        *D = q;
        *E = exponent;
        return 1;
    }
    return 0;
}

/* D's digits as %g lays them out with exponent E (fixed for -4 <= E < 17, else d.ddde+XX),
 * trailing zeros dropped. */
static char *put_digits(char *p, uint64_t D, int E)
{
    static const char PAIRS[201] =
        "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
        "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
        "8081828384858687888990919293949596979899";
    char digits[17];
    uint32_t high = (uint32_t)(D / 100000000ULL), low = (uint32_t)(D % 100000000ULL);
    for (int i = 15; i >= 9; i -= 2) {      /* digits 9-16: the low eight */
        memcpy(digits + i, PAIRS + 2 * (low % 100), 2);
        low /= 100;
    }
    for (int i = 7; i >= 1; i -= 2) {       /* digits 0-8: the high nine */
        memcpy(digits + i, PAIRS + 2 * (high % 100), 2);
        high /= 100;
    }
    digits[0] = (char)('0' + high);
    int n = 17;
    while (n > 1 && digits[n - 1] == '0')
        n--;
    if (E >= 17 || E < -4) {
        *p++ = digits[0];
        if (n > 1) {
            *p++ = '.';
            memcpy(p, digits + 1, n - 1);
            p += n - 1;
        }
        *p++ = 'e';
        *p++ = E < 0 ? '-' : '+';
        int a = E < 0 ? -E : E;
        if (a >= 100)
            *p++ = (char)('0' + a / 100);
        *p++ = (char)('0' + a / 10 % 10);
        *p++ = (char)('0' + a % 10);
        return p;
    }
    if (E < 0) {
        *p++ = '0';
        *p++ = '.';
        for (int i = 0; i < -E - 1; i++)
            *p++ = '0';
        memcpy(p, digits, n);
        return p + n;
    }
    memcpy(p, digits, E + 1);      /* the integer part: E + 1 of the 17 digits */
    p += E + 1;
    if (n > E + 1) {
        *p++ = '.';
        memcpy(p, digits + E + 1, n - E - 1);
        p += n - E - 1;
    }
    return p;
}

static char *put_exact(char *p, double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    int biased = (int)(u >> 52 & 0x7ff);
    if (biased == 0x7ff || (biased == 0 && (u << 1) != 0))
        return NULL;                          /* inf, nan, subnormal: printf */
    if (u >> 63)
        *p++ = '-';
    if (biased == 0) {
        *p++ = '0';                           /* signed zero */
        return p;
    }
    uint64_t m = (u & ((1ULL << 52) - 1)) | (1ULL << 52), D;   /* |x| = m 2^(biased - 1075) */
    int E;
    if (!seventeen_digits(m, biased - 1075, &D, &E))
        return NULL;
    return put_digits(p, D, E);
}
#endif

static char *put_value(char *p, double x)
{
    if (isnan(x)) {
        memcpy(p, "nan", 3);
        return p + 3;
    }
#ifdef __SIZEOF_INT128__
    char *end = put_exact(p, x);
    if (end != NULL)
        return end;
#endif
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
