/* The actuators' per-step kernel in C: ActuatorModel.step of model.py (the mixer, the five
 * servos' exact step, the limits, the active failure blocks) and the axis deflections.
 *
 * A statement of model.py's Servo.advance, ActiveFailure.position and ActuatorModel.step (after
 * the activation of due failures, which stays in Python) in C, operation for operation in the
 * same order, so that with -O2 -fno-fast-math -ffp-contract=off and the same libm (exp, expm1)
 * its results are CPython's bit for bit (tests/test_compiled_actuators.py). Every constant
 * comes from Python (compiled.py: kernel_parameters, failure_record), none is typed here.
 *
 * Python entry point (METH_FASTCALL, one call per FMU step):
 *   step(params: bytes, measured: list, applied: list, commands, alpha, t, h, failures: list)
 *     -> (de, da, dr, de_m, da_m, dr_m)
 *   measured and applied (5 floats each) are overwritten with the new positions; failures is
 *   the flat list of the active failure records (F_COUNT doubles each), whose float_position
 *   is overwritten.
 */
#include "kernel_glue.h"
#include <math.h>

#define SURFACES 5

/* The parameter block: per surface (SPLIT_SURFACES order) bandwidth, lower, upper, rate limit;
 * then the mixer switch (0: the axis commands through the mixer, 1: the five surface commands). */
enum { S_W, S_LOWER, S_UPPER, S_RATE, S_COUNT };
enum { P_SURFACE_COMMANDS = SURFACES * S_COUNT, P_COUNT };

/* One active failure record (compiled.py FAILURE_FIELDS), in this order. */
enum {
    F_INDEX, F_MODE, F_SHARE, F_OFFSET, F_LOCK_AT_ANGLE, F_LOCK_ANGLE, F_FACTOR, F_FLOAT_GAIN,
    F_FLOAT_SHARE, F_RUNAWAY_RATE, F_HELD, F_ACTIVATION_TIME, F_FLOAT_POSITION, F_COUNT
};
/* failures.FailureMode */
enum { MODE_HARDOVER = 1, MODE_LOCK = 2, MODE_LOSS = 3, MODE_FLOATING = 4, MODE_RUNAWAY = 5 };

static double clip(double value, double lower, double upper)
{
    return value < lower ? lower : value > upper ? upper : value;
}

/* Servo.advance: the position after h from x with the command c held. */
static double advance(const double *S, double x, double c, double h)
{
    const double w = S[S_W], r = S[S_RATE];
    const double gain = -expm1(-w * h);
    const double d = c - x;
    double y;
    if (r > 0.0 && fabs(d) * w > r) {
        const double band = r / w;
        const double t_sat = (fabs(d) - band) / r;
        if (t_sat >= h)
            y = x + copysign(r * h, d);
        else
            y = c - copysign(band, d) * exp(-w * (h - t_sat));
    } else {
        y = x + d * gain;
    }
    if (y != y)
        return x;
    return y < S[S_LOWER] ? S[S_LOWER] : y > S[S_UPPER] ? S[S_UPPER] : y;
}

/* ActiveFailure.position: the applied position of a failed surface whose healthy servo is at u;
 * -1 with an exception set for an unknown mode. */
static int failed_position(const double *S, double *F, double u, double alpha, double t, double h, double *out)
{
    const double lo = S[S_LOWER], hi = S[S_UPPER];
    switch ((int)F[F_MODE]) {
    case MODE_HARDOVER:
        *out = clip(F[F_SHARE] * u + F[F_OFFSET], lo, hi);
        return 0;
    case MODE_LOCK:
        *out = F[F_LOCK_AT_ANGLE] != 0.0 ? F[F_LOCK_ANGLE] : F[F_HELD];
        return 0;
    case MODE_LOSS:
        *out = clip(F[F_FACTOR] * u, lo, hi);
        return 0;
    case MODE_FLOATING: {
        const double z = F[F_FLOAT_POSITION] = advance(S, F[F_FLOAT_POSITION], F[F_FLOAT_GAIN] * alpha, h);
        const double share = F[F_FLOAT_SHARE];
        *out = share == 0.0 ? z : clip(share * u + (1.0 - share) * z, lo, hi);
        return 0;
    }
    case MODE_RUNAWAY:
        *out = clip(F[F_HELD] + F[F_RUNAWAY_RATE] * (t + h - F[F_ACTIVATION_TIME]), lo, hi);
        return 0;
    default:
        PyErr_Format(PyExc_ValueError, "actuators_kernel: failure mode %g not implemented", F[F_MODE]);
        return -1;
    }
}

/* The surface commands out of the axis commands (the mixer) or the surface commands themselves. */
static int surface_commands(const double *P, PyObject *commands, double *c)
{
    if (P[P_SURFACE_COMMANDS] != 0.0)
        return read_doubles(commands, c, SURFACES, "commands");
    double axis[3];
    if (read_doubles(commands, axis, 3, "commands") < 0)
        return -1;
    const double half = 0.5 * axis[1];
    c[0] = axis[0], c[1] = axis[0], c[2] = half, c[3] = half, c[4] = axis[2];
    return 0;
}

/* The active failure blocks applied onto a (the records of the flat list `failures`). */
static int apply_failures(const double *P, PyObject *failures, const double *m, double *a,
                          double alpha, double t, double h)
{
    const Py_ssize_t n = PyList_GET_SIZE(failures);
    if (n % F_COUNT != 0) {
        PyErr_Format(PyExc_ValueError, "failures: %zd values, not records of %d", n, F_COUNT);
        return -1;
    }
    for (Py_ssize_t k = 0; k < n; k += F_COUNT) {
        double F[F_COUNT];
        for (Py_ssize_t j = 0; j < F_COUNT; j++)
            F[j] = PyFloat_AsDouble(PyList_GET_ITEM(failures, k + j));
        if (PyErr_Occurred())
            return -1;
        const int i = (int)F[F_INDEX];
        if (i < 0 || i >= SURFACES || (double)i != F[F_INDEX]) {
            PyErr_Format(PyExc_ValueError, "failures: surface index %g outside 0-4", F[F_INDEX]);
            return -1;
        }
        if (failed_position(P + i * S_COUNT, F, m[i], alpha, t, h, &a[i]) < 0)
            return -1;
        if ((int)F[F_MODE] == MODE_FLOATING) {
            PyObject *z = PyFloat_FromDouble(F[F_FLOAT_POSITION]);
            if (z == NULL || PyList_SetItem(failures, k + F_FLOAT_POSITION, z) < 0)
                return -1;
        }
    }
    return 0;
}

/* Overwrite the 5 items of the list `target` with new floats of values. */
static int write_list(PyObject *target, const double *values)
{
    for (Py_ssize_t i = 0; i < SURFACES; i++) {
        PyObject *value = PyFloat_FromDouble(values[i]);
        if (value == NULL || PyList_SetItem(target, i, value) < 0)
            return -1;
    }
    return 0;
}

static int check_list(PyObject *obj, Py_ssize_t n, const char *what)
{
    if (!PyList_Check(obj) || (n >= 0 && PyList_GET_SIZE(obj) != n)) {
        PyErr_Format(PyExc_TypeError, "%s: must be a list%s", what, n >= 0 ? " of 5 floats" : "");
        return -1;
    }
    return 0;
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "step(params, measured, applied, commands, alpha, t, h, failures)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "actuators_kernel");
    double m[SURFACES], a[SURFACES], c[SURFACES], ath[3];
    if (P == NULL || check_list(args[1], SURFACES, "measured") < 0 || check_list(args[2], SURFACES, "applied") < 0
        || check_list(args[7], -1, "failures") < 0 || read_doubles(args[1], m, SURFACES, "measured") < 0
        || surface_commands(P, args[3], c) < 0 || read_arguments(args + 4, ath, 3) < 0)
        return NULL;
    const double alpha = ath[0], t = ath[1], h = ath[2];
    for (int i = 0; i < SURFACES; i++)
        m[i] = advance(P + i * S_COUNT, m[i], c[i], h);
    for (int i = 0; i < SURFACES; i++)
        a[i] = m[i];
    if (apply_failures(P, args[7], m, a, alpha, t, h) < 0 || write_list(args[1], m) < 0 || write_list(args[2], a) < 0)
        return NULL;
    const double axes[6] = {0.5 * (a[0] + a[1]), a[2] + a[3], a[4], 0.5 * (m[0] + m[1]), m[2] + m[3], m[4]};
    return new_floats(axes, 6, 1);
}

KERNEL_PARAMETER_COUNT(P_COUNT)

static PyObject *py_failure_fields(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    return PyLong_FromLong(F_COUNT);
}

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(params, measured, applied, commands, alpha, t, h, failures): one step, the axis deflections"},
    {"parameter_count", py_parameter_count, METH_NOARGS, "the number of doubles in the parameter block"},
    {"failure_fields", py_failure_fields, METH_NOARGS, "the number of doubles in a failure record"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "actuators_kernel", "The actuators' step in C (see model.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_actuators_kernel(void)
{
    return PyModule_Create(&module);
}
