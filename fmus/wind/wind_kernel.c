/* The wind's per-step kernel in C: WindModel.step of model.py after the noise draw (the
 * Dryden filters with their cached coefficients and the coefficients' recomputation of
 * turbulence.py, the [Liao2005] log gust, the 1 - cos gust, the shear and mean-wind
 * profiles of profiles.py, and compose).
 *
 * A statement of model.py's Dryden.cached_coefficients, Dryden.coefficients, Dryden.step,
 * Dryden.output, WindModel.step and WindModel.compose, turbulence.py's scales,
 * low_altitude_scales, high_altitude_sigma, sigma_p, lag, dryden2, first_order_hold_lag and
 * profiles.py's functions in C, operation for operation in the same order, so that with -O2
 * -fno-fast-math -ffp-contract=off and the same libm (expm1, sqrt, pow, log, sin, cos) its
 * results are CPython's bit for bit (tests/test_compiled_wind.py). Every named constant comes
 * from Python (compiled.py: kernel_parameters); only the numbers inside the formulas are
 * restated here, as they are written there.
 *
 * Python entry point (METH_FASTCALL, one call per FMU step):
 *   step(params: bytes, model, x: list | None, cache: bytearray, n: tuple | None, t, dt, h, V, psi)
 *     -> (wind_n, wind_e, wind_d, p_g, q_g, r_g)
 *   model is the Python WindModel: the kernel reads its x_log_gust, gust_distance, and sets
 *   them (where the Python step changes them), turbulent (with turbulence), time and output;
 *   x is the Dryden filter state (10 floats, overwritten; None without turbulence); cache is
 *   the cached coefficients (C_COUNT doubles, overwritten when recomputed); n the step's five
 *   standard normals (None where the model draws none).
 */
#include "kernel_glue.h"
#include <math.h>

#define POE_POINTS 12

/* The parameter block (compiled.py kernel_parameters), in this order. */
enum {
    /* WindModel */
    P_H_GROUND, P_AIRSPEED_MIN, P_RANDOM, P_TURBULENCE, P_ENABLED, /* 6 switches */
    P_LOG_GUST = P_ENABLED + 6, P_LOG_GUST_U0, P_LOG_GUST_VARIANCE,
    P_GUST_AMPLITUDE, P_GUST_LENGTH, P_GUST_START, P_GUST_AXIS, P_GUST_HOLD,
    P_MICROBURST, P_MICROBURST_W0, P_MICROBURST_H_SHEAR, P_WIND_PROFILE, P_MEAN_N, P_MEAN_E,
    /* Dryden */
    P_W20, P_SPAN, P_DRYDEN_AIRSPEED_MIN, P_TOLERANCE, P_AIRSPEED_TOLERANCE, P_GAIN_Q, P_GAIN_R,
    P_POE_ALTITUDES_FT, P_POE_SIGMA_FT_S = P_POE_ALTITUDES_FT + POE_POINTS,
    /* turbulence.py and profiles.py constants */
    P_FT = P_POE_SIGMA_FT_S + POE_POINTS, P_LOW_ALTITUDE_TOP, P_HIGH_ALTITUDE_BOTTOM, P_HIGH_ALTITUDE_SCALE,
    P_MIN_HEIGHT, P_C1, P_C2, P_PI, P_PI_SQUARED, P_PROFILE_KNEE, P_PROFILE_TOP, P_PROFILE_FACTOR, P_LOG_PROFILE_TOP,
    P_LOG_PROFILE_BOTTOM, P_LOG_51,
    P_COUNT
};

/* The cache (Dryden._cached flattened): valid flag, dt, h, V, then the coefficients. */
enum {
    C_VALID, C_DT, C_H, C_V,
    C_AU, C_BU, C_AV, C_EV, C_GV1, C_GV2, C_AW, C_EW, C_GW1, C_GW2, C_AP, C_BP,
    C_AQ, C_Q0, C_Q1, C_AR, C_R0, C_R1,
    C_L_U, C_L_V, C_L_W, C_SIGMA_U, C_SIGMA_V, C_SIGMA_W, C_SIGMA_P,
    C_COUNT
};

/* The Dryden state (Dryden.x), in this order. */
enum { X_U, X_V1, X_V2, X_W1, X_W2, X_P, X_ZQ, X_ZR, X_YV, X_YW, X_COUNT };

static PyObject *name_x_log_gust, *name_gust_distance, *name_turbulent, *name_time, *name_output;

/* Python's max(a, b) of two floats: b only where b > a. */
static double py_max(double a, double b)
{
    return b > a ? b : a;
}

/* turbulence._table: linear interpolation, held constant outside the table. */
static double table(double h, const double *xs, const double *ys)
{
    int i = 0;
    while (i < POE_POINTS && xs[i] < h)     /* bisect_left */
        i++;
    if (i == 0)
        return ys[0];
    if (i == POE_POINTS)
        return ys[POE_POINTS - 1];
    const double f = (h - xs[i - 1]) / (xs[i] - xs[i - 1]);
    return ys[i - 1] + f * (ys[i] - ys[i - 1]);
}

/* turbulence.scales: L_u, L_v, L_w, sigma_u, sigma_v, sigma_w at height h into sc. */
static void scales(const double *P, double h, double *sc)
{
    const double FT = P[P_FT], low_top = P[P_LOW_ALTITUDE_TOP], high_bottom = P[P_HIGH_ALTITUDE_BOTTOM];
    if (h <= low_top) {     /* low_altitude_scales */
        const double h_ft = py_max(h, P[P_MIN_HEIGHT]) / FT;
        const double k = 0.177 + 0.000823 * h_ft;
        const double L_uv = FT * h_ft / pow(k, 1.2);
        const double sigma_w = 0.1 * P[P_W20];
        const double sigma_uv = sigma_w / pow(k, 0.4);
        sc[0] = L_uv, sc[1] = L_uv, sc[2] = FT * h_ft, sc[3] = sigma_uv, sc[4] = sigma_uv, sc[5] = sigma_w;
        return;
    }
    const double high_sigma = FT * table(py_max(h, high_bottom) / FT, P + P_POE_ALTITUDES_FT, P + P_POE_SIGMA_FT_S);
    if (h >= high_bottom) {
        const double L = P[P_HIGH_ALTITUDE_SCALE];
        sc[0] = L, sc[1] = L, sc[2] = L, sc[3] = high_sigma, sc[4] = high_sigma, sc[5] = high_sigma;
        return;
    }
    const double f = (h - low_top) / (high_bottom - low_top);
    const double L = low_top + f * (P[P_HIGH_ALTITUDE_SCALE] - low_top);
    const double sigma_low = 0.1 * P[P_W20];
    const double sigma = sigma_low + f * (high_sigma - sigma_low);
    sc[0] = L, sc[1] = L, sc[2] = L, sc[3] = sigma, sc[4] = sigma, sc[5] = sigma;
}

/* turbulence.sigma_p */
static double sigma_p(const double *P, double sigma_w, double L_w)
{
    const double pi = P[P_PI], span = P[P_SPAN];
    return sigma_w * sqrt(0.8 * pow(pi * L_w / (4.0 * span), 1.0 / 3.0) * P[P_PI_SQUARED] / (8.0 * span * L_w));
}

/* turbulence.lag into c[0], c[1] */
static void lag(double eps, double em, double *c)
{
    (void)eps;
    c[0] = 1.0 - em;
    c[1] = sqrt(em * (2.0 - em));
}

/* turbulence.dryden2 into c[0..3] (a, e, g1, g2) */
static void dryden2(const double *P, double eps, double em, double *c)
{
    const double C1 = P[P_C1], C2 = P[P_C2];
    const double a = 1.0 - em;
    const double e = eps * a;
    const double gamma1 = em, gamma2 = em - e;
    const double d = em * (2.0 - em);
    const double P11 = gamma1 * gamma1 / d;
    const double P12 = (e * a * P11 + gamma1 * gamma2) / d;
    const double P22 = (e * e * P11 + 2.0 * e * a * P12 + gamma2 * gamma2) / d;
    const double var_y = C1 * C1 * P11 + 2.0 * C1 * C2 * P12 + C2 * C2 * P22;
    const double s = 1.0 / sqrt(var_y);
    c[0] = a, c[1] = e, c[2] = gamma1 * s, c[3] = gamma2 * s;
}

/* turbulence.first_order_hold_lag into c[0..2] (a, b0, b1) */
static void first_order_hold_lag(double eps, double em, double *c)
{
    const double a = 1.0 - em;
    const double k = em / eps;
    c[0] = a, c[1] = k - a, c[2] = 1.0 - k;
}

/* Dryden.coefficients into the cache's coefficient slots */
static void coefficients(const double *P, double dt, double h, double V, double *c)
{
    V = V > P[P_DRYDEN_AIRSPEED_MIN] ? V : P[P_DRYDEN_AIRSPEED_MIN];
    double *sc = c + C_L_U;
    scales(P, h, sc);
    const double eps_u = dt * V / sc[0];
    const double eps_w = dt * V / sc[2];
    const double eps_pq = dt * V * P[P_GAIN_Q];
    const double eps_r = dt * V * P[P_GAIN_R];
    const double em_u = -expm1(-eps_u), em_w = -expm1(-eps_w), em_pq = -expm1(-eps_pq), em_r = -expm1(-eps_r);
    double eps_v = eps_u, em_v = em_u;
    if (!(sc[1] == sc[0])) {
        eps_v = dt * V / sc[1];
        em_v = -expm1(-eps_v);
    }
    lag(eps_u, em_u, c + C_AU);
    dryden2(P, eps_v, em_v, c + C_AV);
    dryden2(P, eps_w, em_w, c + C_AW);
    lag(eps_pq, em_pq, c + C_AP);
    first_order_hold_lag(eps_pq, em_pq, c + C_AQ);
    first_order_hold_lag(eps_r, em_r, c + C_AR);
    c[C_SIGMA_P] = sigma_p(P, sc[5], sc[2]);
}

/* Dryden.cached_coefficients: recompute into c where the cache is stale */
static void cached_coefficients(const double *P, double dt, double h, double V, double *c)
{
    if (c[C_VALID] == 0.0 || dt != c[C_DT] || fabs(h - c[C_H]) > P[P_TOLERANCE] * py_max(c[C_H], P[P_MIN_HEIGHT])
        || fabs(V - c[C_V]) > P[P_AIRSPEED_TOLERANCE]) {
        c[C_VALID] = 1.0, c[C_DT] = dt, c[C_H] = h, c[C_V] = V;
        coefficients(P, dt, h, V, c);
    }
}

/* Dryden.step (on x) and Dryden.output, gated by the channel switches, into out[6] */
static void dryden_step(const double *P, double *c, double *x, const double *n, double dt, double h, double V,
                        double *out)
{
    cached_coefficients(P, dt, h, V, c);
    const double C1 = P[P_C1], C2 = P[P_C2];
    const double nv = n[1], nw = n[2];
    const double yv = x[X_YV], yw = x[X_YW];
    const double xu = c[C_AU] * x[X_U] + c[C_BU] * n[0];
    const double xv1 = c[C_AV] * x[X_V1] + c[C_GV1] * nv;
    const double xv2 = c[C_AV] * x[X_V2] + c[C_EV] * x[X_V1] + c[C_GV2] * nv;
    const double xw1 = c[C_AW] * x[X_W1] + c[C_GW1] * nw;
    const double xw2 = c[C_AW] * x[X_W2] + c[C_EW] * x[X_W1] + c[C_GW2] * nw;
    const double xp = c[C_AP] * x[X_P] + c[C_BP] * n[3];
    const double yv_new = C1 * xv1 + C2 * xv2;
    const double yw_new = C1 * xw1 + C2 * xw2;
    const double zq = c[C_AQ] * x[X_ZQ] + c[C_Q0] * yw + c[C_Q1] * yw_new;
    const double zr = c[C_AR] * x[X_ZR] + c[C_R0] * yv + c[C_R1] * yv_new;
    x[X_U] = xu, x[X_V1] = xv1, x[X_V2] = xv2, x[X_W1] = xw1, x[X_W2] = xw2, x[X_P] = xp;
    x[X_ZQ] = zq, x[X_ZR] = zr, x[X_YV] = yv_new, x[X_YW] = yw_new;
    const double sigma_v = c[C_SIGMA_V], sigma_w = c[C_SIGMA_W];
    const double values[6] = {c[C_SIGMA_U] * xu, sigma_v * yv_new, sigma_w * yw_new, c[C_SIGMA_P] * xp,
                              P[P_GAIN_Q] * sigma_w * (zq - yw_new), P[P_GAIN_R] * sigma_v * (yv_new - zr)};
    for (int i = 0; i < 6; i++)
        out[i] = P[P_ENABLED + i] != 0.0 ? values[i] : 0.0;
}

/* profiles.log_profile */
static double log_profile(const double *P, double h)
{
    return 1.0 + log(py_max(h, P[P_LOG_PROFILE_BOTTOM]) / P[P_LOG_PROFILE_TOP]) / P[P_LOG_51];
}

/* profiles.log_gust_rate */
static double log_gust_rate(const double *P, double h, double V)
{
    const double h_ft = py_max(h, P[P_LOG_PROFILE_BOTTOM]) / P[P_FT];
    const double V_ft = V / P[P_FT];
    return h_ft > 230.0 ? V_ft / (100.0 * pow(h_ft, 1.0 / 3.0)) : V_ft / 600.0;
}

/* profiles.discrete_gust */
static double discrete_gust(const double *P, double distance)
{
    const double amplitude = P[P_GUST_AMPLITUDE], length = P[P_GUST_LENGTH];
    const int hold = P[P_GUST_HOLD] != 0.0;
    if (distance <= 0.0)
        return 0.0;
    if (distance < length || (!hold && distance < 2.0 * length))
        return 0.5 * amplitude * (1.0 - cos(P[P_PI] * distance / length));
    return hold ? amplitude : 0.0;
}

/* profiles.microburst (with its default top, 510 ft) */
static double microburst(const double *P, double h)
{
    if (h > P[P_LOG_PROFILE_TOP])
        return 0.0;
    const double w0 = P[P_MICROBURST_W0];
    const double w = h > P[P_MICROBURST_H_SHEAR] ? w0 : -w0;
    return -w * log_profile(P, h);
}

/* profiles.mean_wind_factor */
static double mean_wind_factor(const double *P, double h)
{
    if (P[P_WIND_PROFILE] == 0.0)
        return 1.0;
    if (h <= 0.0 || h > P[P_PROFILE_TOP])
        return 0.0;
    if (h > P[P_PROFILE_KNEE])
        return P[P_PROFILE_FACTOR];
    const double f = (pow(h, 0.2545) - 0.4097) / 1.3470;
    return f > 0.0 ? f : 0.0;
}

/* WindModel.compose: the outputs from the turbulent values tv, at h_agl and heading psi */
static void compose(const double *P, const double *tv, double gust_distance, double x_log_gust, double h_agl,
                    double psi, double *out)
{
    double u = tv[0], v = tv[1], w = tv[2];
    if (P[P_GUST_AMPLITUDE] != 0.0) {
        const double gust = discrete_gust(P, gust_distance);
        if (P[P_GUST_AXIS] == 1.0)
            u += gust;
        else if (P[P_GUST_AXIS] == 2.0)
            v += gust;
        else
            w += gust;
    }
    if (P[P_LOG_GUST] != 0.0) {
        const double u_gc = h_agl >= P[P_LOG_PROFILE_BOTTOM] ? -P[P_LOG_GUST_U0] * log_profile(P, h_agl) : 0.0;
        u += u_gc + 0.2 * fabs(u_gc) * sqrt(P[P_LOG_GUST_VARIANCE]) * x_log_gust;
    }
    if (P[P_MICROBURST] != 0.0)
        w += microburst(P, h_agl);
    const double factor = mean_wind_factor(P, h_agl);
    const double spsi = sin(psi), cpsi = cos(psi);
    out[0] = P[P_MEAN_N] * factor + u * cpsi - v * spsi;
    out[1] = P[P_MEAN_E] * factor + u * spsi + v * cpsi;
    out[2] = w, out[3] = tv[3], out[4] = tv[4], out[5] = tv[5];
}

/* A float attribute of the model; -1 with an exception set. */
static int get_float(PyObject *model, PyObject *name, double *value)
{
    PyObject *obj = PyObject_GetAttr(model, name);
    if (obj == NULL)
        return -1;
    *value = PyFloat_AsDouble(obj);
    Py_DECREF(obj);
    return (*value == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* Set a float attribute of the model; -1 with an exception set. */
static int set_float(PyObject *model, PyObject *name, double value)
{
    PyObject *obj = PyFloat_FromDouble(value);
    if (obj == NULL)
        return -1;
    const int status = PyObject_SetAttr(model, name, obj);
    Py_DECREF(obj);
    return status;
}

/* Set a tuple-of-floats attribute of the model; -1 with an exception set. */
static int set_tuple(PyObject *model, PyObject *name, const double *values)
{
    PyObject *obj = new_floats(values, 6, 1);
    if (obj == NULL)
        return -1;
    const int status = PyObject_SetAttr(model, name, obj);
    Py_DECREF(obj);
    return status;
}

/* Overwrite the X_COUNT items of the list x with new floats of values. */
static int write_state(PyObject *x, const double *values)
{
    for (Py_ssize_t i = 0; i < X_COUNT; i++) {
        PyObject *value = PyFloat_FromDouble(values[i]);
        if (value == NULL || PyList_SetItem(x, i, value) < 0)
            return -1;
    }
    return 0;
}

/* The turbulent values: Dryden's new ones, or the model's (without turbulence); -1 with an exception set. */
static int turbulent_values(const double *P, PyObject *const *args, const double *n, double dt, double h_agl, double V,
                            double *tv)
{
    PyObject *model = args[1], *xs = args[2], *cache = args[3];
    if (P[P_TURBULENCE] == 0.0) {
        PyObject *turbulent = PyObject_GetAttr(model, name_turbulent);
        if (turbulent == NULL)
            return -1;
        const int status = read_doubles(turbulent, tv, 6, "turbulent");
        Py_DECREF(turbulent);
        return status;
    }
    if (!PyList_Check(xs) || !PyByteArray_Check(cache) || PyByteArray_GET_SIZE(cache) != C_COUNT * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_TypeError, "wind_kernel: x must be a list of %d floats and cache a bytearray of %d doubles",
                     X_COUNT, C_COUNT);
        return -1;
    }
    double x[X_COUNT];
    if (read_doubles(xs, x, X_COUNT, "x") < 0)
        return -1;
    double *c = (double *)PyByteArray_AS_STRING(cache);
    dryden_step(P, c, x, n, dt, h_agl, V, tv);
    if (write_state(xs, x) < 0 || set_tuple(model, name_turbulent, tv) < 0)
        return -1;
    return 0;
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 10) {
        PyErr_SetString(PyExc_TypeError, "step(params, model, x, cache, n, t, dt, h, V, psi)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "wind_kernel");
    double a[5], n[5] = {0.0, 0.0, 0.0, 0.0, 0.0}, tv[6], x_log_gust, gust_distance, out[6];
    if (P == NULL || read_arguments(args + 5, a, 5) < 0
        || (P[P_RANDOM] != 0.0 && read_doubles(args[4], n, 5, "n") < 0)
        || get_float(args[1], name_x_log_gust, &x_log_gust) < 0
        || get_float(args[1], name_gust_distance, &gust_distance) < 0)
        return NULL;
    const double t = a[0], dt = a[1], h = a[2], V = a[3], psi = a[4];
    const double h_agl = h - P[P_H_GROUND];
    if (turbulent_values(P, args, n, dt, h_agl, V, tv) < 0)
        return NULL;
    if (P[P_LOG_GUST] != 0.0) {
        const double V_eff = V > P[P_AIRSPEED_MIN] ? V : P[P_AIRSPEED_MIN];
        const double eps = dt * log_gust_rate(P, h_agl, V_eff);
        double ab[2];
        lag(eps, -expm1(-eps), ab);
        x_log_gust = ab[0] * x_log_gust + ab[1] * n[4];
        if (set_float(args[1], name_x_log_gust, x_log_gust) < 0)
            return NULL;
    }
    if (P[P_GUST_AMPLITUDE] != 0.0 && t >= P[P_GUST_START] - 1e-9 * dt) {
        gust_distance += py_max(V, 0.0) * dt;
        if (set_float(args[1], name_gust_distance, gust_distance) < 0)
            return NULL;
    }
    compose(P, tv, gust_distance, x_log_gust, h_agl, psi, out);
    if (set_float(args[1], name_time, t + dt) < 0)
        return NULL;
    PyObject *result = new_floats(out, 6, 1);
    if (result == NULL || PyObject_SetAttr(args[1], name_output, result) < 0) {
        Py_XDECREF(result);
        return NULL;
    }
    return result;
}

KERNEL_PARAMETER_COUNT(P_COUNT)

static PyObject *py_cache_count(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    return PyLong_FromLong(C_COUNT);
}

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(params, model, x, cache, n, t, dt, h, V, psi): one step, the outputs"},
    {"parameter_count", py_parameter_count, METH_NOARGS, "the number of doubles in the parameter block"},
    {"cache_count", py_cache_count, METH_NOARGS, "the number of doubles in the coefficient cache"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "wind_kernel", "The wind's step in C (see model.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_wind_kernel(void)
{
    name_x_log_gust = PyUnicode_InternFromString("x_log_gust");
    name_gust_distance = PyUnicode_InternFromString("gust_distance");
    name_turbulent = PyUnicode_InternFromString("turbulent");
    name_time = PyUnicode_InternFromString("time");
    name_output = PyUnicode_InternFromString("output");
    if (!name_x_log_gust || !name_gust_distance || !name_turbulent || !name_time || !name_output)
        return NULL;
    return PyModule_Create(&module);
}
