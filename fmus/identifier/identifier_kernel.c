/* The identifier's per-step kernel in C: IdentifierModel.step_signals of model.py, whole.
 *
 * One call per FMU step does what the Python step does: the deflection delay, the skip test,
 * the coefficient reconstruction (reconstruction.py), the sample's preparation (filters.py:
 * the excitation gate of excitation.py, the detection rows, the random walks and the leak
 * compensation), the batched RLS update (rls.py), the normalized innovations and the noise
 * variance (normalization.py), the three monitors (monitors.py), the published estimates and
 * the monitor check (model.py: metric, calibration window, re-arming). Every constant comes
 * from Python in the parameter block (compiled.py: kernel_parameters), none is typed here.
 *
 * The state stays the Python model's: at bind time the kernel takes a buffer of each numpy
 * array the step reads or writes (the arrays themselves, never copies) and the instance dicts
 * of the model and its parts, whose scalars (updates, the sample times, the gate's and the
 * monitors' counters, the arming flags) it reads and writes there. Rare events run the
 * model's own Python: the monitors' exact re-summation (InnovationMonitors._recompute, every
 * L samples), and IdentifierModel._check on the step where the calibration window ends or a
 * channel fires (the kernel then leaves the check's state untouched and calls it).
 *
 * Operation order: the same as the Python code's, so that with -O2 -fno-fast-math
 * -ffp-contract=off and the same libm (pow, exp, sqrt) every elementwise result is numpy's
 * bit for bit. The exceptions are numpy's dot products (vecmat, vecdot: OpenBLAS's ddot and
 * its gemm-to-gemv path, whose summation order depends on the CPU's kernel): here each is a
 * plain sum in index order, so a result may differ from numpy's in the last bits
 * (tests/test_compiled_identifier.py bounds it).
 *
 * Python entry points (METH_FASTCALL):
 *   bind(params: bytes, arrays: tuple, parts: tuple) -> binding (a capsule), parts the model's
 *        (filters, gate, monitors, noise)
 *   step(binding, model, t, V, alpha, beta, p, q, r, pdot, qdot, rdot, Ax, Ay, Az, h, thrust,
 *        de_m, da_m, dr_m) -> bool (IdentifierModel.step_signals)
 */
#include "kernel_glue.h"
#include <math.h>
#include <string.h>

#define MAX_CHANNELS 8
#define MAX_ROWS (2 * MAX_CHANNELS)
#define MAX_N 8
#define MAX_ESTIMATES (MAX_CHANNELS * MAX_N)
#define N_INPUTS 17
#define CAPSULE "identifier_kernel.binding"

/* The parameter block: doubles in this order (compiled.py: kernel_parameters). */
enum {
    P_CHANNELS, P_ROWS, P_N, P_GATE_ON, P_TWO_FILTERS, P_WALKING, P_LEAK, P_WEIGHTING, P_NORMALIZED,
    P_A_PRIORI, P_MONITOR, P_METRIC_SOURCE, P_METRIC_ROW, P_DELAY, P_FORGETTING, P_ALL_AUTO,
    P_V_MIN, P_CAL_START, P_CAL_END, P_HOLDOFF, P_SNR2, P_GATE_TAU, P_GATE_NOISE_TAU,
    P_NOISE_TAU, P_NOISE_TAU_RISE, P_FLOOR2, P_CLIP,
    P_RING_ROWS, P_WINDOW0, P_WINDOW1, P_WINDOW2, P_WINDOW3, P_K_GAP, P_LENGTH,
    P_S, P_B, P_CBAR, P_MG, P_IXX, P_IYY, P_IZZ, P_IXZ, P_IZZ_IYY, P_IXX_IZZ, P_IYY_IXX, P_HALF_B,
    P_RHO0, P_LAPSE, P_T0, P_EXPONENT, P_H_TROPOPAUSE, P_RHO_TROPOPAUSE, P_K_STRATOSPHERE,
    P_ESTIMATES, P_ESTIMATE_INDEX,      /* then P_ESTIMATES flat indices into W */
    P_FIXED = P_ESTIMATE_INDEX
};

/* The numpy arrays, in the order of compiled.py's ARRAYS: name, element kind (d double, ? bool). */
#define ARRAYS(X) \
    X(OUT, 'd') X(M2, 'd') X(RESIDUAL2, 'd') X(NU, 'd') X(W, 'd') X(LAM, 'd') X(P0, 'd') X(P0_LAM, 'd') \
    X(FORGET, 'd') X(S_OVER_LAMBDA, 'd') X(MASK, '?') X(WALK_RATE, 'd') X(MEASURED, '?') X(LP, 'd') \
    X(NOISE2, 'd') X(PREV, 'd') X(EXCITED, '?') X(ACTIVE, '?') X(SHIFT, 'd') X(UNGATED, '?') X(RING, 'd') \
    X(SUMS, 'd') X(SCALE, 'd') X(VAR, 'd') X(ARMED, '?') X(REARM, 'd') X(REARM_AT, 'd') X(LAST_RESET, 'd') \
    X(CONTROL, '?') X(PEAK, 'd') X(FACTOR, 'd') X(FLOOR, 'd') X(AUTO, '?') X(GIVEN, 'd')
#define AS_ARRAY_ENUM(name, kind) A_##name,
#define AS_ARRAY_KIND(name, kind) kind,
#define AS_ARRAY_TEXT(name, kind) #name,
enum { ARRAYS(AS_ARRAY_ENUM) A_COUNT };
static const char ARRAY_KIND[A_COUNT] = {ARRAYS(AS_ARRAY_KIND)};
static const char *const ARRAY_TEXT[A_COUNT] = {ARRAYS(AS_ARRAY_TEXT)};

/* The objects whose instance dicts hold the scalars: the model (an argument of every step:
 * the binding, which the model holds, must not hold it) and its parts, bound in this order. */
enum { O_MODEL, O_FILTERS, O_GATE, O_MONITORS, O_NOISE, O_COUNT };

/* The attribute names read and written (interned at import). */
#define NAMES(X) \
    X(updates) X(_t_first) X(_t_last) X(_qbar_ref) X(_calibrated) X(_disarmed) X(fault_detected) \
    X(_deflections) X(_t_gate) X(_t_diffused) X(samples) X(i) X(_since_recompute) X(_recompute) X(_check)
#define AS_ENUM(name) N_##name,
#define AS_TEXT(name) #name,
enum { NAMES(AS_ENUM) N_COUNT };
static const char *const NAME_TEXT[N_COUNT] = {NAMES(AS_TEXT)};
static PyObject *name_object[N_COUNT];

typedef struct {
    double P[P_FIXED];
    Py_ssize_t estimate_index[MAX_ESTIMATES];
    int C, R, n, m, ne;
    Py_buffer buffer[A_COUNT];
    int held;                          /* buffers taken so far */
    double *d[A_COUNT];                /* the double arrays */
    unsigned char *b[A_COUNT];         /* the bool arrays */
    PyObject *object[O_COUNT], *dict[O_COUNT];
} Binding;

/* Python's min(a, b) and max(a, b) of two floats (the first unless the second is smaller /
 * larger), numpy's minimum and maximum (NaN propagates). */
static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }
static double np_min(double a, double b) { return (a <= b || isnan(a)) ? a : b; }
static double np_max(double a, double b) { return (a >= b || isnan(a)) ? a : b; }

/* ---------------------------------------------------------------- the scalars in the dicts */

static PyObject *dict_item(Binding *k, int object, int name)
{
    return glue_item(k->dict[object], name_object[name], "identifier_kernel: no attribute %U");
}

static int set_item(Binding *k, int object, int name, PyObject *value)
{
    if (value == NULL)
        return -1;
    const int status = PyDict_SetItem(k->dict[object], name_object[name], value);
    Py_DECREF(value);
    return status;
}

/* A float-or-None attribute: 1 and *out if a number, 0 if None, -1 with an exception set. */
static int get_optional(Binding *k, int object, int name, double *out)
{
    PyObject *value = dict_item(k, object, name);
    if (value == NULL)
        return -1;
    if (value == Py_None)
        return 0;
    *out = PyFloat_AsDouble(value);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 1;
}

static int set_double(Binding *k, int object, int name, double value)
{
    return set_item(k, object, name, PyFloat_FromDouble(value));
}

static int get_long(Binding *k, int object, int name, long *out)
{
    PyObject *value = dict_item(k, object, name);
    if (value == NULL)
        return -1;
    *out = PyLong_AsLong(value);
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

static int set_long(Binding *k, int object, int name, long value)
{
    return set_item(k, object, name, PyLong_FromLong(value));
}

/* The truth of an attribute (0/1, -1 with an exception set). */
static int get_truth(Binding *k, int object, int name)
{
    PyObject *value = dict_item(k, object, name);
    return value == NULL ? -1 : PyObject_IsTrue(value);
}

static int set_truth(Binding *k, int object, int name, int value)
{
    return set_item(k, object, name, PyBool_FromLong(value));
}

/* ---------------------------------------------------------------- reconstruction (reconstruction.py) */

enum { I_V, I_ALPHA, I_BETA, I_P, I_Q, I_R, I_PDOT, I_QDOT, I_RDOT, I_AX, I_AY, I_AZ, I_H, I_THRUST,
       I_DE, I_DA, I_DR };

/* _rows: the 6 x 7 entries of M (channels X, Y, Z, L, M, N) into out, from the inputs x and rho. */
static void measurements(const double *P, const double *x, double rho, double *out)
{
    const double V = x[I_V], alpha = x[I_ALPHA], beta = x[I_BETA], p = x[I_P], q = x[I_Q], r = x[I_R];
    const double pdot = x[I_PDOT], qdot = x[I_QDOT], rdot = x[I_RDOT], Ixz = P[P_IXZ], mg = P[P_MG];
    const double qS = 0.5 * rho * V * V * P[P_S];
    const double qSb = qS * P[P_B];
    const double CX = (mg * x[I_AX] - x[I_THRUST]) / qS;
    const double CY = mg * x[I_AY] / qS;
    const double CZ = mg * x[I_AZ] / qS;
    const double Cl = (pdot * P[P_IXX] + q * r * P[P_IZZ_IYY] - (p * q + rdot) * Ixz) / qSb;
    const double Cm = (qdot * P[P_IYY] + r * p * P[P_IXX_IZZ] + (p * p - r * r) * Ixz) / (qS * P[P_CBAR]);
    const double Cn = (rdot * P[P_IZZ] + p * q * P[P_IYY_IXX] + (q * r - pdot) * Ixz) / qSb;
    const double half_b_V = P[P_HALF_B] / V;
    const double qhat = q * P[P_CBAR] / V;
    const double phat = p * half_b_V;
    const double rhat = r * half_b_V;
    const double zero = V * 0.0;
    const double one = zero + 1.0;
    const double de = x[I_DE], da = x[I_DA], dr = x[I_DR];
    const double rows[42] = {one, alpha, alpha * alpha, qhat, de, zero, CX,
                             one, beta, phat, rhat, da, dr, CY,
                             one, alpha, qhat, de, zero, zero, CZ,
                             one, beta, phat, rhat, da, dr, Cl,
                             one, alpha, qhat, de, zero, zero, Cm,
                             one, beta, phat, rhat, da, dr, Cn};
    memcpy(out, rows, sizeof rows);
}

/* ---------------------------------------------------------------- the sample's preparation (filters.py) */

/* RegressorGate.apply on the estimator rows of M2, dt after the previous sample. */
static int gate_apply(Binding *k, double dt)
{
    const double *P = k->P;
    const int C = k->C, n = k->n, m = k->m;
    long samples;
    if (get_long(k, O_GATE, N_samples, &samples) < 0 || set_long(k, O_GATE, N_samples, samples + 1) < 0)
        return -1;
    samples += 1;
    double *M = k->d[A_M2], *lp = k->d[A_LP], *noise2 = k->d[A_NOISE2], *prev0 = k->d[A_PREV];
    double *prev1 = prev0 + C * n, *shift = k->d[A_SHIFT];
    const double *W = k->d[A_W];
    if (samples == 1) {
        for (int c = 0; c < C; c++)
            for (int i = 0; i < n; i++)
                lp[c * n + i] = prev0[c * n + i] = prev1[c * n + i] = M[c * m + i];
        return 0;
    }
    const double w = samples > 2 ? py_max(1.0 / (double)(samples - 2), py_min(dt / P[P_GATE_NOISE_TAU], 1.0)) : 0.0;
    const double gain = py_min(dt / P[P_GATE_TAU], 1.0);
    for (int c = 0; c < C; c++) {
        double *a = M + c * m;
        double dot = 0.0;
        for (int i = 0; i < n; i++) {
            const int e = c * n + i;
            if (samples > 2) {
                const double d2 = a[i] - 2.0 * prev1[e] + prev0[e];
                noise2[e] += w * (d2 * d2 / 6.0 - noise2[e]);
            }
            prev0[e] = prev1[e];
            prev1[e] = a[i];
            lp[e] += gain * (a[i] - lp[e]);
            double dev = a[i] - lp[e];
            k->b[A_ACTIVE][e] = dev * dev > P[P_SNR2] * noise2[e];
            k->b[A_EXCITED][e] = k->b[A_ACTIVE][e] || k->b[A_UNGATED][e];
            if (k->b[A_EXCITED][e])
                dev = 0.0;
            shift[e] = dev;
            dot += dev * W[(c * m + i) * m + n];        /* theta = W[c, i, n] */
        }
        a[n] -= dot;
        for (int i = 0; i < n; i++)
            if (!k->b[A_EXCITED][c * n + i])
                a[i] = lp[c * n + i];
    }
    return 0;
}

/* BatchRLS.diffuse: P += q I on each used parameter whose grown variance stays <= P0. */
static void diffuse_entry(Binding *k, int row, int i, double q)
{
    const int m = k->m;
    double *diag = k->d[A_W] + (row * m + i) * m + i;
    const double grown = *diag + q;
    if (grown <= k->d[A_P0][row])
        *diag = grown;
}

/* IdentificationFilters._diffuse (the random walk) and _compensate_leak, w the sample's weight. */
static int diffuse(Binding *k, double t, double w)
{
    const double *P = k->P;
    const int C = k->C, R = k->R, n = k->n, m = k->m;
    double last;
    const int known = get_optional(k, O_FILTERS, N__t_diffused, &last);
    if (known < 0)
        return -1;
    if (known && t > last) {
        const double dt = t - last;
        if (P[P_WALKING] != 0.0)
            for (int r = 0; r < R; r++)
                for (int i = 0; i < n; i++)
                    if (k->b[A_MASK][r * n + i])
                        diffuse_entry(k, r, i, k->d[A_WALK_RATE][r * n + i] * dt);
        if (P[P_LEAK] != 0.0) {
            const double alpha = py_min(dt / P[P_GATE_TAU], 1.0);
            const double scale = P[P_LEAK] * w * w * alpha / (2.0 - alpha);
            const double *lp = k->d[A_LP], *noise2 = k->d[A_NOISE2], *W = k->d[A_W];
            for (int r = 0; r < C; r++)          /* the estimator's rows: a walk of 0 */
                for (int i = 0; i < n; i++)
                    if (k->b[A_MASK][r * n + i])
                        diffuse_entry(k, r, i, 0.0);
            for (int c = 0; c < C; c++)
                for (int i = 0; i < n; i++) {
                    const int e = c * n + i, row = C + c;
                    const int leak = k->b[A_MEASURED][e] > k->b[A_ACTIVE][e] && lp[e] * lp[e] < P[P_SNR2] * noise2[e];
                    const double d = W[(row * m + i) * m + i];
                    const double q = (leak ? 1.0 : 0.0) * (d * d * noise2[e] * scale);
                    if (k->b[A_MASK][row * n + i])
                        diffuse_entry(k, row, i, q);
                }
        }
    }
    return set_double(k, O_FILTERS, N__t_diffused, t);
}

/* IdentificationFilters.prepare: gate, detection rows, walks, weight. */
static int prepare(Binding *k, double t, double w)
{
    const double *P = k->P;
    const int C = k->C, n = k->n, m = k->m, two = P[P_TWO_FILTERS] != 0.0;
    double *M2 = k->d[A_M2], z[MAX_CHANNELS];
    const double *W = k->d[A_W];
    for (int c = 0; c < C; c++)
        z[c] = M2[c * m + n];
    if (P[P_GATE_ON] != 0.0) {
        double last;
        const int known = get_optional(k, O_FILTERS, N__t_gate, &last);
        if (known < 0 || gate_apply(k, known ? t - last : 0.0) < 0 || set_double(k, O_FILTERS, N__t_gate, t) < 0)
            return -1;
    }
    if (two)
        for (int c = 0; c < C; c++) {
            double *det = M2 + (C + c) * m;
            memcpy(det, M2 + c * m, n * sizeof(double));
            double dot = 0.0;
            if (P[P_GATE_ON] != 0.0)
                for (int i = 0; i < n; i++)
                    dot += k->d[A_SHIFT][c * n + i] * W[((C + c) * m + i) * m + n];
            det[n] = P[P_GATE_ON] != 0.0 ? z[c] - dot : z[c];
        }
    if ((P[P_WALKING] != 0.0 || P[P_LEAK] != 0.0) && diffuse(k, t, w) < 0)
        return -1;
    if (w != 1.0)
        for (int e = 0; e < k->R * m; e++)
            M2[e] *= w;
    return 0;
}

/* ---------------------------------------------------------------- the RLS update (rls.py) */

/* BatchRLS.update_augmented on M2: e_prior and (residual != NULL) the a-posteriori residuals. */
static void rls_update(Binding *k, double *e_prior, double *residual)
{
    const int R = k->R, n = k->n, m = k->m;
    double *W = k->d[A_W], s[MAX_ROWS];
    const double *Az = k->d[A_M2], *lam = k->d[A_LAM];
    for (int r = 0; r < R; r++) {
        const double *a = Az + r * m;
        double *Wr = W + r * m * m, u[MAX_N + 1], g[MAX_N + 1];
        for (int j = 0; j < m; j++) {
            double sum = 0.0;
            for (int i = 0; i < m; i++)
                sum += a[i] * Wr[i * m + j];
            u[j] = sum;
        }
        double sr = 0.0;
        for (int i = 0; i < n; i++)
            sr += u[i] * a[i];
        sr += lam[r];
        const double root = sqrt(sr);
        for (int j = 0; j < m; j++)
            g[j] = u[j] / root;
        for (int i = 0; i < m; i++) {
            const double gi = i < n ? g[i] : 0.0;
            for (int j = 0; j < m; j++)
                Wr[i * m + j] -= gi * g[j];
        }
        e_prior[r] = -u[n];
        s[r] = sr;
    }
    if (k->P[P_FORGETTING] != 0.0)
        for (int r = 0; r < R; r++) {
            double *Wr = W + r * m * m;
            int grows = 1;
            for (int i = 0; i < m; i++)
                grows = grows && Wr[i * m + i] <= k->d[A_P0_LAM][r];
            if (grows)
                for (int e = 0; e < m * m; e++)
                    Wr[e] *= k->d[A_FORGET][r * m * m + e];
            s[r] /= lam[r];
        }
    for (int r = 0; r < R; r++) {
        k->d[A_S_OVER_LAMBDA][r] = s[r];
        if (residual != NULL)
            residual[r] = e_prior[r] / s[r];
    }
}

/* ---------------------------------------------------------------- normalization and monitors */

/* IdentifierModel._normalize (NoiseVariance.normalize and .update): nu into A_NU. */
static int normalize(Binding *k, double t, const double *e)
{
    const double *P = k->P;
    const int C = k->C;
    const double *s_ratio = k->d[A_S_OVER_LAMBDA] + (P[P_TWO_FILTERS] != 0.0 ? C : 0);
    double *var = k->d[A_VAR], last, first;
    for (int c = 0; c < C; c++)
        k->d[A_NU][c] = e[c] / sqrt(var[c] * s_ratio[c]);
    const int known = get_optional(k, O_MODEL, N__t_last, &last);
    const int started = get_optional(k, O_MODEL, N__t_first, &first);
    if (known < 0 || started < 0 || (!started && set_double(k, O_MODEL, N__t_first, t) < 0)
        || set_double(k, O_MODEL, N__t_last, t) < 0)
        return -1;
    if (!(t >= P[P_CAL_START]))
        return 0;
    const double dt = known ? t - last : 0.0;
    long samples;
    const int clip = get_truth(k, O_MODEL, N__calibrated);
    if (clip < 0 || get_long(k, O_NOISE, N_samples, &samples) < 0 || set_long(k, O_NOISE, N_samples, samples + 1) < 0)
        return -1;
    const double gain = py_max(1.0 / (double)(samples + 1), py_min(dt / P[P_NOISE_TAU], 1.0));
    const double rise = py_max(gain, py_min(dt / P[P_NOISE_TAU_RISE], 1.0));
    for (int c = 0; c < C; c++) {
        double w = e[c] * e[c] / s_ratio[c];
        if (clip)
            w = np_min(w, P[P_CLIP] * var[c]);
        double updated = var[c] + (w > var[c] ? rise : gain) * (w - var[c]);
        updated = np_max(updated, P[P_FLOOR2]);
        if (k->b[A_ARMED][c])          /* frozen: ~armed */
            var[c] = updated;
    }
    return 0;
}

/* InnovationMonitors.update with the statistic delta: acorr, mavg, var into the report. */
static int monitors_update(Binding *k, const double *delta)
{
    const double *P = k->P;
    const int C = k->C;
    const long rows = (long)P[P_RING_ROWS];
    long i, since;
    if (get_long(k, O_MONITORS, N_i, &i) < 0 || get_long(k, O_MONITORS, N__since_recompute, &since) < 0)
        return -1;
    double *ring = k->d[A_RING], *sums = k->d[A_SUMS], *row = ring + i * 4 * C;
    const long windows[4] = {(long)P[P_WINDOW0], (long)P[P_WINDOW1], (long)P[P_WINDOW2], (long)P[P_WINDOW3]};
    const long lagged = ((i - (long)P[P_K_GAP]) % rows + rows) % rows;
    for (int c = 0; c < C; c++)
        row[3 * C + c] = delta[c];
    for (int c = 0; c < C; c++) {
        double leaving[4];
        for (int j = 0; j < 4; j++)
            leaving[j] = ring[(((i - windows[j]) % rows + rows) % rows * 4 + j) * C + c];
        const double d = row[3 * C + c];
        row[c] = ring[(lagged * 4 + 3) * C + c] * d;
        row[C + c] = d * d;
        row[2 * C + c] = d * d;
        for (int j = 0; j < 4; j++)
            sums[j * C + c] = sums[j * C + c] - leaving[j] + row[j * C + c];
    }
    i += 1;
    if (set_long(k, O_MONITORS, N_i, i == rows ? 0 : i) < 0)
        return -1;
    since += 1;
    if (since == (long)P[P_LENGTH]) {
        PyObject *result = PyObject_CallMethodNoArgs(k->object[O_MONITORS], name_object[N__recompute]);
        if (result == NULL)
            return -1;
        Py_DECREF(result);
    } else if (set_long(k, O_MONITORS, N__since_recompute, since) < 0) {
        return -1;
    }
    double *acorr = k->d[A_OUT] + k->ne + 3 * C;      /* report rows acorr, mavg, var */
    const double *scale = k->d[A_SCALE];
    for (int j = 0; j < 3; j++)
        for (int c = 0; c < C; c++)
            acorr[j * C + c] = sums[j * C + c] * scale[j * C + c];
    for (int c = 0; c < C; c++) {
        double mean = sums[3 * C + c] * scale[3 * C + c];
        mean = mean * mean;
        acorr[2 * C + c] = acorr[2 * C + c] - mean;
    }
    return 0;
}

/* IdentifierModel._update: the prepared sample's RLS update, innovations, monitors, estimates. */
static int update(Binding *k, double t, double w)
{
    const double *P = k->P;
    const int C = k->C, det = P[P_TWO_FILTERS] != 0.0 ? C : 0;
    double e_prior[MAX_ROWS];
    double *innov = k->d[A_OUT] + k->ne, *residual = k->d[A_RESIDUAL2];
    const double *statistic = innov;
    if (prepare(k, t, w) < 0)
        return -1;
    if (P[P_NORMALIZED] != 0.0) {
        rls_update(k, e_prior, residual);
        for (int c = 0; c < C; c++)
            innov[c] = P[P_A_PRIORI] != 0.0 ? e_prior[det + c] : residual[det + c];
        if (normalize(k, t, e_prior + det) < 0)
            return -1;
        statistic = k->d[A_NU];
    } else if (P[P_A_PRIORI] != 0.0) {
        rls_update(k, e_prior, NULL);
        memcpy(innov, e_prior, C * sizeof(double));
    } else {
        rls_update(k, e_prior, innov);
    }
    if (w != 1.0)
        for (int c = 0; c < C; c++)
            innov[c] /= w;
    if (monitors_update(k, statistic) < 0)
        return -1;
    for (int e = 0; e < k->ne; e++)
        k->d[A_OUT][e] = k->d[A_W][k->estimate_index[e]];
    long updates;
    if (get_long(k, O_MODEL, N_updates, &updates) < 0)
        return -1;
    return set_long(k, O_MODEL, N_updates, updates + 1);
}

/* ---------------------------------------------------------------- the check (model.py _check) */

/* The calibrated mode's thresholds from the calibration peaks (_set_thresholds, threshold_mode 0). */
static void calibrate(Binding *k)
{
    const int C = k->C, row = (int)k->P[P_METRIC_ROW] - 3;
    double *report = k->d[A_OUT] + k->ne, *peak = k->d[A_PEAK], *threshold = report + 2 * C;
    for (int c = 0; c < C; c++) {
        peak[c] = np_max(peak[c], fabs(report[3 * C + c]));
        peak[C + c] = np_max(peak[C + c], report[4 * C + c]);
        peak[2 * C + c] = np_max(peak[2 * C + c], report[5 * C + c]);
    }
    for (int c = 0; c < C; c++) {
        const double automatic = np_max(peak[row * C + c] * k->d[A_FACTOR][c], k->d[A_FLOOR][c]);
        threshold[c] = (k->P[P_ALL_AUTO] != 0.0 || k->b[A_AUTO][c]) ? automatic : k->d[A_GIVEN][c];
    }
}

/* The re-arming and the reset test of a calibrated check; 1: a channel fires (nothing written). */
static int rearm(Binding *k, double t)
{
    const int C = k->C;
    const double *report = k->d[A_OUT] + k->ne, *metric = report + C, *threshold = report + 2 * C;
    const int disarmed = get_truth(k, O_MODEL, N__disarmed);
    if (disarmed < 0)
        return -1;
    unsigned char armed[MAX_CHANNELS];
    double rearm_at[MAX_CHANNELS];
    for (int c = 0; c < C; c++) {
        armed[c] = k->b[A_ARMED][c];
        rearm_at[c] = threshold[c] * k->d[A_REARM][c];
        if (disarmed)
            armed[c] |= !(metric[c] > rearm_at[c]) && (t - k->d[A_LAST_RESET][c] >= k->P[P_HOLDOFF]);
        if (metric[c] > threshold[c] && armed[c])
            return 1;
    }
    if (!disarmed)
        return 0;
    int all = 1, control = 1;
    for (int c = 0; c < C; c++) {
        k->b[A_ARMED][c] = armed[c];
        k->d[A_REARM_AT][c] = rearm_at[c];
        all = all && armed[c];
        control = control && (armed[c] || !k->b[A_CONTROL][c]);
    }
    return (set_truth(k, O_MODEL, N__disarmed, !all) < 0 || set_truth(k, O_MODEL, N_fault_detected, !control) < 0)
        ? -1 : 0;
}

/* IdentifierModel._check: 0 done, 1 the model's Python _check must run (calibration end, a reset). */
static int check(Binding *k, double t)
{
    const double *P = k->P;
    const int C = k->C;
    double *report = k->d[A_OUT] + k->ne, *metric = report + C;
    const double *source = report + (int)P[P_METRIC_SOURCE] * C;
    for (int c = 0; c < C; c++)
        metric[c] = P[P_MONITOR] == 1.0 ? fabs(report[3 * C + c]) : source[c];
    const int calibrated = get_truth(k, O_MODEL, N__calibrated);
    if (calibrated < 0)
        return -1;
    if (!calibrated) {
        if (!(t < P[P_CAL_END]))
            return 1;
        if (t >= P[P_CAL_START] && P[P_NORMALIZED] == 0.0)
            calibrate(k);
        return 0;
    }
    return rearm(k, t);
}

/* ---------------------------------------------------------------- the step */

/* The deflection delay (step_signals): the history's oldest deflections into x[I_DE..I_DR]. */
static int delay_deflections(Binding *k, PyObject *const *deflections, double *x)
{
    PyObject *history = dict_item(k, O_MODEL, N__deflections);
    if (history == NULL)
        return -1;
    if (!PyList_Check(history)) {
        PyErr_SetString(PyExc_TypeError, "identifier_kernel: _deflections must be a list");
        return -1;
    }
    PyObject *sample = PyTuple_Pack(3, deflections[0], deflections[1], deflections[2]);
    if (sample == NULL || PyList_Append(history, sample) < 0) {
        Py_XDECREF(sample);
        return -1;
    }
    Py_DECREF(sample);
    const Py_ssize_t delay = (Py_ssize_t)k->P[P_DELAY];
    while (PyList_GET_SIZE(history) <= delay)
        if (PyList_Insert(history, 0, PyList_GET_ITEM(history, 0)) < 0)
            return -1;
    PyObject *oldest = PyList_GET_ITEM(history, 0);
    Py_INCREF(oldest);
    const int status = (PyList_SetSlice(history, 0, 1, NULL) < 0 || read_doubles(oldest, x + I_DE, 3, "_deflections") < 0)
        ? -1 : 0;
    Py_DECREF(oldest);
    return status;
}

/* IdentifierModel._weight of the sample's dynamic pressure. */
static int weight(Binding *k, double qbar, double *w)
{
    *w = 1.0;
    if (k->P[P_WEIGHTING] == 0.0)
        return 0;
    double reference;
    const int known = get_optional(k, O_MODEL, N__qbar_ref, &reference);
    if (known < 0)
        return -1;
    if (!known) {
        reference = qbar;
        if (set_double(k, O_MODEL, N__qbar_ref, qbar) < 0)
            return -1;
    }
    *w = qbar / reference;
    return 0;
}

/* step_signals on the bound state of the model k->object[O_MODEL] (whose dict is k->dict[O_MODEL]):
 * 1 updated, 0 skipped, -1 with an exception set. */
static int step_inputs(Binding *k, PyObject *const *args, PyObject *time)
{
    double t, x[N_INPUTS], w;
    if (read_arguments(&time, &t, 1) < 0 || read_arguments(args, x, N_INPUTS) < 0)
        return -1;
    if (k->P[P_DELAY] != 0.0 && delay_deflections(k, args + I_DE, x) < 0)
        return -1;
    if (!(x[I_V] >= k->P[P_V_MIN] && x[I_V] > 0.0))
        return 0;
    double sum = 0.0;          /* sum(args): the skip test of non-finite inputs */
    for (int i = 0; i < N_INPUTS; i++)
        sum += x[i];
    if (!isfinite(sum))
        return 0;
    const double rho = isa_density(k->P + P_RHO0, x[I_H]);
    measurements(k->P, x, rho, k->d[A_M2]);
    if (weight(k, 0.5 * rho * x[I_V] * x[I_V], &w) < 0 || update(k, t, w) < 0)
        return -1;
    if (k->P[P_MONITOR] == 0.0)
        return 1;
    const int status = check(k, t);
    if (status != 1)
        return status < 0 ? -1 : 1;
    PyObject *result = PyObject_CallMethodOneArg(k->object[O_MODEL], name_object[N__check], time);
    Py_XDECREF(result);
    return result == NULL ? -1 : 1;
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 3 + N_INPUTS) {
        PyErr_Format(PyExc_TypeError, "identifier_kernel.step: %d arguments, expected %d", (int)nargs, 3 + N_INPUTS);
        return NULL;
    }
    Binding *k = PyCapsule_GetPointer(args[0], CAPSULE);
    if (k == NULL)
        return NULL;
    k->object[O_MODEL] = args[1];
    k->dict[O_MODEL] = PyObject_GenericGetDict(args[1], NULL);
    if (k->dict[O_MODEL] == NULL)
        return NULL;
    const int status = step_inputs(k, args + 3, args[2]);
    Py_CLEAR(k->dict[O_MODEL]);
    k->object[O_MODEL] = NULL;
    return status < 0 ? NULL : PyBool_FromLong(status);
}

/* ---------------------------------------------------------------- binding */

static void release(Binding *k)
{
    for (int a = 0; a < k->held; a++)
        PyBuffer_Release(&k->buffer[a]);
    for (int o = O_FILTERS; o < O_COUNT; o++) {
        Py_XDECREF(k->object[o]);
        Py_XDECREF(k->dict[o]);
    }
    PyMem_Free(k);
}

static void capsule_release(PyObject *capsule)
{
    release(PyCapsule_GetPointer(capsule, CAPSULE));
}

/* The expected number of elements of each array. */
static Py_ssize_t array_size(const Binding *k, int a)
{
    const Py_ssize_t C = k->C, R = k->R, n = k->n, m = k->m, ring = (Py_ssize_t)k->P[P_RING_ROWS];
    switch (a) {
    case A_OUT: return k->ne + 6 * C;
    case A_M2: return R * m;
    case A_W: case A_FORGET: return R * m * m;
    case A_RESIDUAL2: case A_LAM: case A_P0: case A_P0_LAM: case A_S_OVER_LAMBDA: return R;
    case A_MASK: case A_WALK_RATE: return R * n;
    case A_MEASURED: case A_LP: case A_NOISE2: case A_EXCITED: case A_ACTIVE: case A_SHIFT: case A_UNGATED: return C * n;
    case A_PREV: return 2 * C * n;
    case A_RING: return ring * 4 * C;
    case A_SUMS: case A_SCALE: return 4 * C;
    case A_PEAK: return 3 * C;
    default: return C;
    }
}

static int take_buffer(Binding *k, PyObject *array, int a)
{
    Py_buffer *view = &k->buffer[a];
    if (PyObject_GetBuffer(array, view, PyBUF_WRITABLE | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0)
        return -1;
    k->held = a + 1;
    const char kind = ARRAY_KIND[a];
    const Py_ssize_t itemsize = kind == 'd' ? (Py_ssize_t)sizeof(double) : 1;
    if (view->format == NULL || view->format[0] != kind || view->format[1] != '\0' || view->itemsize != itemsize
        || view->len != array_size(k, a) * itemsize) {
        PyErr_Format(PyExc_ValueError, "identifier_kernel.bind: array %s is not %zd contiguous %s", ARRAY_TEXT[a],
                     array_size(k, a), kind == 'd' ? "float64" : "bool");
        return -1;
    }
    k->d[a] = kind == 'd' ? (double *)view->buf : NULL;
    k->b[a] = kind == '?' ? (unsigned char *)view->buf : NULL;
    return 0;
}

/* The parameter block into the binding (its sizes checked). */
static int read_parameters(Binding *k, PyObject *block)
{
    if (!PyBytes_Check(block) || PyBytes_GET_SIZE(block) < (Py_ssize_t)(P_FIXED * sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "identifier_kernel: the parameter block is too short");
        return -1;
    }
    const double *P = (const double *)PyBytes_AS_STRING(block);
    memcpy(k->P, P, sizeof k->P);
    k->C = (int)P[P_CHANNELS], k->R = (int)P[P_ROWS], k->n = (int)P[P_N], k->m = k->n + 1, k->ne = (int)P[P_ESTIMATES];
    if (k->C < 1 || k->C > MAX_CHANNELS || k->R < k->C || k->R > MAX_ROWS || k->n < 1 || k->n > MAX_N
        || k->ne < 0 || k->ne > MAX_ESTIMATES) {
        PyErr_SetString(PyExc_ValueError, "identifier_kernel: a model shape the kernel does not know");
        return -1;
    }
    if (parameter_block(block, P_FIXED + k->ne, "identifier_kernel") == NULL)
        return -1;
    for (int e = 0; e < k->ne; e++)
        k->estimate_index[e] = (Py_ssize_t)P[P_ESTIMATE_INDEX + e];
    return 0;
}

static PyObject *py_bind(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 3 || !PyTuple_Check(args[1]) || PyTuple_GET_SIZE(args[1]) != A_COUNT || !PyTuple_Check(args[2])
        || PyTuple_GET_SIZE(args[2]) != O_COUNT - 1) {
        PyErr_Format(PyExc_TypeError, "identifier_kernel.bind(params, %d arrays, %d parts)", A_COUNT, O_COUNT - 1);
        return NULL;
    }
    Binding *k = PyMem_Calloc(1, sizeof(Binding));
    if (k == NULL)
        return PyErr_NoMemory();
    int status = read_parameters(k, args[0]);
    for (int a = 0; status == 0 && a < A_COUNT; a++)
        status = take_buffer(k, PyTuple_GET_ITEM(args[1], a), a);
    for (int o = O_FILTERS; status == 0 && o < O_COUNT; o++) {
        k->object[o] = Py_NewRef(PyTuple_GET_ITEM(args[2], o - O_FILTERS));
        k->dict[o] = PyObject_GenericGetDict(k->object[o], NULL);
        status = k->dict[o] == NULL ? -1 : 0;
    }
    PyObject *capsule = status == 0 ? PyCapsule_New(k, CAPSULE, capsule_release) : NULL;
    if (capsule == NULL)
        release(k);
    return capsule;
}

KERNEL_PARAMETER_COUNT(P_FIXED)

static PyObject *py_array_names(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    PyObject *names = PyTuple_New(A_COUNT);
    for (int a = 0; names != NULL && a < A_COUNT; a++) {
        PyObject *name = PyUnicode_FromString(ARRAY_TEXT[a]);
        if (name == NULL) {
            Py_CLEAR(names);
            break;
        }
        PyTuple_SET_ITEM(names, a, name);
    }
    return names;
}

static PyMethodDef methods[] = {
    {"bind", (PyCFunction)(void (*)(void))py_bind, METH_FASTCALL,
     "bind(params, arrays, objects): the binding of one model's state (a capsule)"},
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(binding, model, t, *inputs): IdentifierModel.step_signals; False when the sample is skipped"},
    {"parameter_count", py_parameter_count, METH_NOARGS,
     "the number of doubles in the parameter block before the estimates' indices"},
    {"array_names", py_array_names, METH_NOARGS, "the arrays bind takes, in order"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "identifier_kernel", "The identifier's step in C (see model.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_identifier_kernel(void)
{
    if (intern_names(name_object, NAME_TEXT, N_COUNT) < 0)
        return NULL;
    return PyModule_Create(&module);
}
