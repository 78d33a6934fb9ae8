/* The restructurable law's per-step kernel in C: RFCSLaw.step of rfcs.py with the fixed
 * distributor (allocator 0): the command filters, the references of rfcs_reference.py (the
 * raw references, the attitude integrals within their band, the second-order filters), the
 * output model of rfcs_model.py (OutputModel.terms, state_rates) at the state and moved along
 * the model's own state derivative (A'dot), the state-variable filter of
 * rfcs_identification.py on the law's own numpy arrays, the linearizing command U_CG, M_r and
 * the distributor of rfcs_distributor.py, the imaginary actuator, J and eq. 23.
 *
 * A statement of that Python code in C, operation for operation in the same order, so that
 * with -O2 -fno-fast-math -ffp-contract=off and the same libm (exp, sin, cos, tan, pow) its
 * results are CPython's bit for bit (tests/test_compiled_rfcs.py). Every constant comes from
 * Python in the parameter block (rfcs_compiled.py: kernel_parameters), none is typed here.
 *
 * The state stays the law object's: the kernel reads and writes the attributes of the law,
 * of its References and their SecondOrderFilters, of its Identifier and its
 * StateVariableFilter (whose x and last arrays it overwrites in place through the buffer
 * protocol). The rare events run the law's own Python, so numpy's summation orders are
 * numpy's: start (the first step), the covariance reset when a failure flag rises, the
 * regression (Identifier._regress: eq. 17-18 and the RLS update, every `every`-th sample),
 * the guarded inverse of B'_G (RFCSLaw._inverse, once per update) and the limit handling's
 * reduced solve (RFCSLaw._on_limits, while the elevator input is beyond its travel).
 *
 * Python entry point (METH_FASTCALL, one call per FMU step):
 *   step(params: bytes, law, s, t, h) -> [5 surface commands], s the inputs (attributes by contract name)
 */
#include "kernel_glue.h"
#include <math.h>

#define N_CH 4       /* rate outputs alpha, q, r, p = generic inputs e, s, a, r */
#define N_XI 6       /* state regressors */
#define N_PAR 10     /* parameters per channel */
#define N_SURF 5     /* surfaces, SPLIT_SURFACES order */
#define N_SAMPLE (2 * N_CH + N_CH * N_PAR)

enum {
    P_V_MIN, P_G0, P_TAU_CMD, P_TAU_BETA, P_T, P_DERIVATIVE_STEP, P_MEASURED_RATES, P_LIMIT_HANDLING,
    P_M_S, P_M_B, P_M_C, P_M_MASS, P_M_IXX, P_M_IYY, P_M_IZZ, P_M_IXZ, P_M_I11, P_M_I13, P_M_I33, P_M_THRUST,
    P_R_G_THETA, P_R_G_PHI, P_R_G_V, P_R_MASS, P_R_S, P_R_B, P_R_CL_A, P_R_THRUST, P_R_BAND,
    P_R_CY, /* CY_0, CY_b, CY_p, CY_r */
    P_OMEGA = P_R_CY + 4, /* per rate output */
    P_G1 = P_OMEGA + N_CH, P_G2 = P_G1 + N_CH,
    P_TIME_CONSTANTS = P_G2 + N_CH, /* per surface */
    P_DIST = P_TIME_CONSTANTS + N_SURF, /* P [5 x 4], rows */
    P_LOWER = P_DIST + N_SURF * N_CH, P_UPPER = P_LOWER + N_SURF,
    P_SHARED = P_UPPER + N_SURF, /* per generic input: shares a surface (scaled by M_r) */
    P_SHARED_ROWS = P_SHARED + N_CH, /* per surface: a row of a shared input */
    P_CLIPS = P_SHARED_ROWS + N_SURF, /* per generic input: lo, hi of its own surface (the others: unused) */
    P_RHO0 = P_CLIPS + 2 * N_CH, P_LAPSE, P_T0, P_EXPONENT, P_H_TROPOPAUSE, P_RHO_TROPOPAUSE, P_K_STRATOSPHERE,
    P_COUNT
};

/* The attribute names the kernel reads and writes (interned at import). */
#define NAMES(X) \
    X(started) X(start) X(_theta) X(_phi) X(_v) X(_command_gains) X(p_c) X(q_c) X(beta_c) X(betadot_c) \
    X(refs) X(alpha_released) X(on_limit) X(theta_ref) X(phi_ref) X(v_ref) X(alpha0) X(cl0) X(filters) \
    X(y) X(yd) X(ydd) X(identifier) X(_failed) X(rls) X(reset) X(filter) X(lam) X(_h) X(_a) X(_b) X(x) \
    X(last) X(count) X(every) X(_regress) X(rows) X(updates) X(_inverse_at) X(_inverse) X(_e_limits) \
    X(_on_limits) X(m_r) X(u_cd) X(_lag) X(u_g) X(_history) X(append) X(J) \
    X(p_ref) X(q_ref) X(beta_ref) X(p) X(q) X(r) X(V) X(beta) X(phi) X(theta) X(alpha) X(h) \
    X(qdot) X(rdot) X(pdot) X(de_left_m) X(de_right_m) X(da_left_m) X(da_right_m) X(dr_m) \
    X(de_left_failed) X(de_right_failed) X(da_left_failed) X(da_right_failed) X(dr_failed)
#define AS_ENUM(name) N_##name,
#define AS_TEXT(name) #name,
enum { NAMES(AS_ENUM) N_COUNT };
static const char *const NAME_TEXT[N_COUNT] = {NAMES(AS_TEXT)};
static PyObject *name_object[N_COUNT];
static PyObject *numpy_asarray;

/* The inputs the step reads, in this order (ControllerRFCS.INPUTS and the common ones). */
enum { S_P_REF, S_Q_REF, S_BETA_REF, S_P, S_Q, S_R, S_V, S_BETA, S_PHI, S_THETA, S_ALPHA, S_H, S_QDOT, S_RDOT,
       S_PDOT, S_MEASURED, S_COUNT = S_MEASURED + N_SURF };
static const int STEP_INPUTS[S_COUNT] = {
    N_p_ref, N_q_ref, N_beta_ref, N_p, N_q, N_r, N_V, N_beta, N_phi, N_theta, N_alpha, N_h, N_qdot, N_rdot, N_pdot,
    N_de_left_m, N_de_right_m, N_da_left_m, N_da_right_m, N_dr_m};
static const int FAILED_INPUTS[N_SURF] = {
    N_de_left_failed, N_de_right_failed, N_da_left_failed, N_da_right_failed, N_dr_failed};

/* ------------------------------------------------------------------ attribute glue */

/* The item `name` of an instance dict (a borrowed reference; NULL with an exception set). */
#define MISSING "rfcs_kernel: no attribute %U"

static PyObject *item(PyObject *dict, int name)
{
    return glue_item(dict, name_object[name], MISSING);
}

static int get_double(PyObject *dict, int name, double *out)
{
    return glue_float_item(dict, name_object[name], MISSING, out);
}

static int get_doubles(PyObject *dict, int name, double *out, Py_ssize_t n)
{
    PyObject *value = item(dict, name);
    return value == NULL ? -1 : read_doubles(value, out, n, NAME_TEXT[name]);
}

/* Sets `name` to `value` and releases it (NULL: the error of its making). */
static int set_object(PyObject *dict, int name, PyObject *value)
{
    return glue_set_item(dict, name_object[name], value);
}

static int set_double(PyObject *dict, int name, double value)
{
    return set_object(dict, name, PyFloat_FromDouble(value));
}

static int set_floats(PyObject *dict, int name, const double *values, Py_ssize_t n, int as_tuple)
{
    return set_object(dict, name, new_floats(values, n, as_tuple));
}

static int set_bool(PyObject *dict, int name, int value)
{
    return PyDict_SetItem(dict, name_object[name], value ? Py_True : Py_False);
}

/* The instance dict of the object in attribute `name` of `dict` (a new reference). */
static PyObject *part_dict(PyObject *dict, int name)
{
    PyObject *part = item(dict, name);
    return part == NULL ? NULL : PyObject_GenericGetDict(part, NULL);
}

static int input_get(PyObject *s, int name, double *out)
{
    return glue_float_attribute(s, name_object[name], out);
}

/* The method `name` of the object in attribute `owner` (NULL: of the law) called with up to
 * two arguments; the result (a new reference) or NULL with an exception set. */
static PyObject *call(PyObject *law, PyObject *dict, int owner, int name, PyObject *a, PyObject *b)
{
    PyObject *self = owner < 0 ? law : item(dict, owner);
    if (self == NULL)
        return NULL;
    PyObject *args[3] = {self, a, b};
    const size_t n = a == NULL ? 1 : b == NULL ? 2 : 3;
    return PyObject_VectorcallMethod(name_object[name], args, n | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
}

static int call_status(PyObject *result)
{
    Py_XDECREF(result);
    return result == NULL ? -1 : 0;
}

/* Python's max(a, b) and min(a, b) of floats (NaN kept where Python keeps it). */
static double py_max(double a, double b) { return b > a ? b : a; }
static double py_min(double a, double b) { return b < a ? b : a; }

static double lag_gain(double tau, double h)
{
    return tau <= 0.0 ? 1.0 : 1.0 - exp(-h / tau);
}

/* ------------------------------------------------------------------ the model (rfcs_model.py) */

typedef struct {
    double k[N_CH], s[N_CH], xi[N_XI];
} Terms;

/* OutputModel.terms. */
static void model_terms(const double *P, double V, double alpha, double beta, double p, double q, double r,
                        double phi, double theta, double h, Terms *out)
{
    V = py_max(V, P[P_V_MIN]);
    const double qS = 0.5 * isa_density(P + P_RHO0, h) * V * V * P[P_M_S];
    const double ca = cos(alpha), sa = sin(alpha), cb = cos(beta);
    const double cth = cos(theta), sth = sin(theta), cph = cos(phi);
    const double Ixx = P[P_M_IXX], Iyy = P[P_M_IYY], Izz = P[P_M_IZZ], Ixz = P[P_M_IXZ];
    const double i11 = P[P_M_I11], i13 = P[P_M_I13], i33 = P[P_M_I33], m = P[P_M_MASS], b = P[P_M_B];
    const double hx = Ixx * p - Ixz * r, hy = Iyy * q, hz = -Ixz * p + Izz * r;
    out->k[0] = q - tan(beta) * (p * ca + r * sa) + (P[P_G0] * (ca * cth * cph + sa * sth)
                                                     - P[P_M_THRUST] * sa / m) / (V * cb);
    out->k[1] = -(r * hx - p * hz) / Iyy;
    out->k[2] = -i13 * (q * hz - r * hy) - i33 * (p * hy - q * hx);
    out->k[3] = -i11 * (q * hz - r * hy) - i13 * (p * hy - q * hx);
    out->s[0] = -qS / (m * V * cb);
    out->s[1] = qS * P[P_M_C] / Iyy;
    out->s[2] = qS * b * i33;
    out->s[3] = qS * b * i11;
    const double xi[N_XI] = {1.0, alpha, beta, p * b / (2.0 * V), q * P[P_M_C] / V, r * b / (2.0 * V)};
    for (int j = 0; j < N_XI; j++)
        out->xi[j] = xi[j];
}

/* state_rates: A' of eq. 6 with the parameter rows. */
static void state_rates(const Terms *t, double rows[N_CH][N_PAR], double *A)
{
    const double *x = t->xi;
    for (int i = 0; i < N_CH; i++) {
        const double *row = rows[i];
        A[i] = t->k[i] + t->s[i] * (row[0] * x[0] + row[1] * x[1] + row[2] * x[2] + row[3] * x[3] + row[4] * x[4]
                                    + row[5] * x[5]);
    }
}

/* ------------------------------------------------------------------ the references (rfcs_reference.py) */

typedef struct {
    double p_c, q_c, beta_c, betadot_c;
} Commands;

static double refs_lift_needed(const double *P, const double *in, double q_c)
{
    const double V = py_max(in[S_V], P[P_V_MIN]);
    const double qS = 0.5 * isa_density(P + P_RHO0, in[S_H]) * V * V * P[P_R_S];
    const double ca = cos(in[S_ALPHA]), sa = sin(in[S_ALPHA]);
    const double gravity = P[P_G0] * (ca * cos(in[S_THETA]) * cos(in[S_PHI]) + sa * sin(in[S_THETA]));
    return (P[P_R_MASS] * (V * q_c + gravity) - P[P_R_THRUST] * sa) / qS;
}

/* References.yaw_rate_needed: r* of the v loop, and v_ref. */
static double refs_yaw_rate_needed(const double *P, const double *in, double beta_c, double betadot_c,
                                   double *v_ref)
{
    const double V = py_max(in[S_V], P[P_V_MIN]), cb = cos(in[S_BETA]);
    const double u = V * cb * cos(in[S_ALPHA]), w = V * cb * sin(in[S_ALPHA]);
    const double qS = 0.5 * isa_density(P + P_RHO0, in[S_H]) * V * V * P[P_R_S];
    const double *CY = P + P_R_CY, b = P[P_R_B];
    const double side = qS / P[P_R_MASS] * (CY[0] + CY[1] * in[S_BETA] + CY[2] * in[S_P] * b / (2.0 * V)
                                            + CY[3] * in[S_R] * b / (2.0 * V));
    *v_ref = V * sin(beta_c);
    const double v_ref_rate = V * cos(beta_c) * betadot_c;
    const double v = V * sin(in[S_BETA]);
    return (in[S_P] * w + P[P_G0] * cos(in[S_THETA]) * sin(in[S_PHI]) + side - v_ref_rate
            - P[P_R_G_V] * (v - *v_ref)) / py_max(u, P[P_V_MIN]);
}

/* The filtered references Y*, Y*', Y*'' after a step. */
typedef struct {
    double y[N_CH], yd[N_CH], ydd[N_CH];
} Reference;

/* References.raw (the attitude references advanced in `refs`, the References' dict) and
 * SecondOrderFilters.step; the new filter states in `out`. */
static int refs_step(const double *P, PyObject *refs, const double *in, const Commands *c, double h, Reference *out)
{
    double theta_ref, phi_ref, alpha0, cl0, v_ref;
    double *y = out->y, *yd = out->yd, *ydd = out->ydd;
    PyObject *flag = item(refs, N_alpha_released);
    const int released = flag == NULL ? -1 : PyObject_IsTrue(flag);
    PyObject *filters = released < 0 ? NULL : part_dict(refs, N_filters);
    if (filters == NULL)
        return -1;
    int status = (get_double(refs, N_theta_ref, &theta_ref) < 0 || get_double(refs, N_phi_ref, &phi_ref) < 0
                  || get_double(refs, N_alpha0, &alpha0) < 0 || get_double(refs, N_cl0, &cl0) < 0
                  || get_doubles(filters, N_y, y, N_CH) < 0 || get_doubles(filters, N_yd, yd, N_CH) < 0) ? -1 : 0;
    if (status == 0) {
        const double sph = sin(in[S_PHI]), cph = cos(in[S_PHI]), tth = tan(in[S_THETA]);
        const double cph_div = fabs(cph) > 0.1 ? cph : copysign(0.1, cph);
        const double theta_rate = c->q_c * cph - in[S_R] * sph;
        const double phi_rate = c->p_c + (in[S_Q] * sph + in[S_R] * cph) * tth;
        double raw[N_CH];
        raw[1] = (in[S_R] * sph + P[P_R_G_THETA] * (in[S_THETA] - theta_ref) + theta_rate) / cph_div;
        raw[3] = -(in[S_Q] * sph + in[S_R] * cph) * tth + P[P_R_G_PHI] * (in[S_PHI] - phi_ref) + phi_rate;
        const double band = P[P_R_BAND];
        theta_ref = py_min(py_max(theta_ref + h * theta_rate, in[S_THETA] - band), in[S_THETA] + band);
        phi_ref = py_min(py_max(phi_ref + h * phi_rate, in[S_PHI] - band), in[S_PHI] + band);
        raw[0] = released ? in[S_ALPHA] : alpha0 + (refs_lift_needed(P, in, c->q_c) - cl0) / P[P_R_CL_A];
        raw[2] = refs_yaw_rate_needed(P, in, c->beta_c, c->betadot_c, &v_ref);
        for (int i = 0; i < N_CH; i++) {
            const double w = P[P_OMEGA + i];
            ydd[i] = w * w * (raw[i] - y[i]) - 2.0 * w * yd[i];
            yd[i] = yd[i] + h * ydd[i];
            y[i] = y[i] + h * yd[i];
        }
        status = (set_double(refs, N_theta_ref, theta_ref) < 0 || set_double(refs, N_phi_ref, phi_ref) < 0
                  || set_double(refs, N_v_ref, v_ref) < 0 || set_floats(filters, N_ydd, ydd, N_CH, 0) < 0
                  || set_floats(filters, N_yd, yd, N_CH, 0) < 0 || set_floats(filters, N_y, y, N_CH, 0) < 0)
                 ? -1 : 0;
    }
    Py_DECREF(filters);
    return status;
}

/* RFCSLaw._filter_commands (the gains cached per step size in _command_gains). */
static int filter_commands(const double *P, PyObject *dict, const double *in, double h, Commands *c)
{
    double gains[3];
    if (get_doubles(dict, N__command_gains, gains, 3) < 0 || get_double(dict, N_p_c, &c->p_c) < 0
        || get_double(dict, N_q_c, &c->q_c) < 0 || get_double(dict, N_beta_c, &c->beta_c) < 0)
        return -1;
    if (gains[0] != h) {
        gains[0] = h;
        gains[1] = lag_gain(P[P_TAU_CMD], h);
        gains[2] = lag_gain(P[P_TAU_BETA], h);
        if (set_floats(dict, N__command_gains, gains, 3, 1) < 0)
            return -1;
    }
    c->p_c += gains[1] * (in[S_P_REF] - c->p_c);
    c->q_c += gains[1] * (in[S_Q_REF] - c->q_c);
    c->beta_c += gains[2] * (in[S_BETA_REF] - c->beta_c);
    const double tau = P[P_TAU_BETA];
    c->betadot_c = tau > 0.0 ? (in[S_BETA_REF] - c->beta_c) / tau : 0.0;
    return (set_double(dict, N_p_c, c->p_c) < 0 || set_double(dict, N_q_c, c->q_c) < 0
            || set_double(dict, N_beta_c, c->beta_c) < 0 || set_double(dict, N_betadot_c, c->betadot_c) < 0)
           ? -1 : 0;
}

/* ------------------------------------------------------------------ identification (rfcs_identification.py) */

/* A writable C-contiguous buffer of N_SAMPLE doubles (a numpy array of the filter). */
static int sample_buffer(PyObject *dict, int name, Py_buffer *view)
{
    PyObject *array = item(dict, name);
    if (array == NULL || PyObject_GetBuffer(array, view, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0)
        return -1;
    if (view->len != N_SAMPLE * (Py_ssize_t)sizeof(double) || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_ValueError, "rfcs_kernel: the filter's %s must be %d float64", NAME_TEXT[name], N_SAMPLE);
        return -1;
    }
    return 0;
}

/* StateVariableFilter.step on Identifier._sample (the arrays x and last overwritten). */
static int filter_step(PyObject *filter, const double *sample, double h)
{
    double lam, last_h, a, b;
    if (get_double(filter, N_lam, &lam) < 0 || get_double(filter, N__h, &last_h) < 0
        || get_double(filter, N__a, &a) < 0 || get_double(filter, N__b, &b) < 0)
        return -1;
    if (h != last_h) {
        a = exp(-lam * h);
        b = 0.5 * (1.0 - a) / lam;
        if (set_double(filter, N__h, h) < 0 || set_double(filter, N__a, a) < 0 || set_double(filter, N__b, b) < 0)
            return -1;
    }
    Py_buffer xv, lv;
    if (sample_buffer(filter, N_x, &xv) < 0)
        return -1;
    if (sample_buffer(filter, N_last, &lv) < 0) {
        PyBuffer_Release(&xv);
        return -1;
    }
    double *x = xv.buf, *last = lv.buf;
    for (int i = 0; i < N_SAMPLE; i++) {
        x[i] = a * x[i] + b * (last[i] + sample[i]);
        last[i] = sample[i];
    }
    PyBuffer_Release(&lv);
    PyBuffer_Release(&xv);
    return 0;
}

/* Identifier.step: the sample [Y, k, s (xi, U_G)] filtered, and every `every`-th sample the
 * Identifier's own _regress (numpy: eq. 17-18 and the RLS update). */
static int identifier_step(PyObject *law_dict, const double *outputs, const Terms *t, const double *u_delayed,
                           double h)
{
    double sample[N_SAMPLE];
    for (int i = 0; i < N_CH; i++) {
        sample[i] = outputs[i];
        sample[N_CH + i] = t->k[i];
        for (int j = 0; j < N_PAR; j++)
            sample[2 * N_CH + N_PAR * i + j] = t->s[i] * (j < N_XI ? t->xi[j] : u_delayed[j - N_XI]);
    }
    PyObject *ident = part_dict(law_dict, N_identifier);
    if (ident == NULL)
        return -1;
    PyObject *filter = part_dict(ident, N_filter);
    PyObject *count = item(ident, N_count), *every = item(ident, N_every);
    long n = -1, m = -1;
    int status = (filter == NULL || count == NULL || every == NULL) ? -1 : filter_step(filter, sample, h);
    if (status == 0) {
        n = PyLong_AsLong(count);
        m = PyLong_AsLong(every);
        status = (PyErr_Occurred() || m <= 0 || set_object(ident, N_count, PyLong_FromLong(n + 1)) < 0) ? -1 : 0;
    }
    if (status == 0 && (n + 1) % m == 0) {
        PyObject *y = new_floats(outputs, N_CH, 1);
        PyObject *y_array = y == NULL ? NULL : PyObject_CallOneArg(numpy_asarray, y);
        Py_XDECREF(y);
        PyObject *x = y_array == NULL ? NULL : item(filter, N_x);
        status = x == NULL ? -1 : call_status(call(item(law_dict, N_identifier), NULL, -1, N__regress, y_array, x));
        Py_XDECREF(y_array);
    }
    Py_XDECREF(filter);
    Py_DECREF(ident);
    return status;
}

/* The Identifier's estimates as rows of floats (its `rows`). */
static int parameter_rows(PyObject *law_dict, double rows[N_CH][N_PAR])
{
    PyObject *ident = part_dict(law_dict, N_identifier);
    if (ident == NULL)
        return -1;
    PyObject *list = item(ident, N_rows);
    int status = list == NULL ? -1 : 0;
    PyObject *fast = status == 0 ? PySequence_Fast(list, "rows") : NULL;
    if (fast != NULL && PySequence_Fast_GET_SIZE(fast) == N_CH) {
        for (int i = 0; i < N_CH && status == 0; i++)
            status = read_doubles(PySequence_Fast_GET_ITEM(fast, i), rows[i], N_PAR, "rows");
    } else if (status == 0) {
        if (fast != NULL)
            PyErr_SetString(PyExc_ValueError, "rfcs_kernel: the identifier's rows must be 4");
        status = -1;
    }
    Py_XDECREF(fast);
    Py_DECREF(ident);
    return status;
}

/* ------------------------------------------------------------------ the law (rfcs.py) */

/* RFCSLaw._inverse: read from the cache _inverse_at, or formed by the law's Python (numpy's
 * guarded inverse) after an update. */
static int inverse(PyObject *law, PyObject *dict, double m[N_CH][N_CH])
{
    PyObject *ident = part_dict(dict, N_identifier);
    PyObject *cache = item(dict, N__inverse_at), *updates = ident == NULL ? NULL : item(ident, N_updates);
    int status = -1;
    if (cache != NULL && updates != NULL) {
        PyObject *at = PySequence_GetItem(cache, 0);
        const int same = at == NULL ? -1 : PyObject_RichCompareBool(at, updates, Py_EQ);
        Py_XDECREF(at);
        PyObject *rows = same < 0 ? NULL : same ? PySequence_GetItem(cache, 1) : call(law, dict, -1, N__inverse, NULL, NULL);
        PyObject *fast = rows == NULL ? NULL : PySequence_Fast(rows, "_inverse");
        if (fast != NULL && PySequence_Fast_GET_SIZE(fast) == N_CH) {
            status = 0;
            for (int i = 0; i < N_CH && status == 0; i++)
                status = read_doubles(PySequence_Fast_GET_ITEM(fast, i), m[i], N_CH, "_inverse");
        } else if (fast != NULL) {
            PyErr_SetString(PyExc_ValueError, "rfcs_kernel: the inverse must have 4 rows");
        }
        Py_XDECREF(fast);
        Py_XDECREF(rows);
    }
    Py_XDECREF(ident);
    return status;
}

/* RFCSLaw._model_change: A'dot along the model's own state derivative. */
static void model_change(const double *P, const double *in, const double *model_rates, const double *A,
                         double rows[N_CH][N_PAR], double *A_dot)
{
    const double d = P[P_DERIVATIVE_STEP];
    const double sph = sin(in[S_PHI]), cph = cos(in[S_PHI]);
    const double theta_dot = in[S_Q] * cph - in[S_R] * sph;
    const double phi_dot = in[S_P] + (in[S_Q] * sph + in[S_R] * cph) * tan(in[S_THETA]);
    Terms moved;
    double A1[N_CH];
    model_terms(P, in[S_V], in[S_ALPHA] + d * model_rates[0], in[S_BETA], in[S_P] + d * model_rates[3],
                in[S_Q] + d * model_rates[1], in[S_R] + d * model_rates[2], in[S_PHI] + d * phi_dot,
                in[S_THETA] + d * theta_dot, in[S_H], &moved);
    state_rates(&moved, rows, A1);
    for (int i = 0; i < N_CH; i++)
        A_dot[i] = (A1[i] - A[i]) / d;
}

/* The limit handling: U_CG from the law's Python _on_limits (numpy's reduced solve). */
static int on_limits(PyObject *law, PyObject *dict, double e, const double *nu, double *u_cg)
{
    PyObject *arg_e = PyFloat_FromDouble(e), *arg_nu = new_floats(nu, N_CH, 0);
    PyObject *result = (arg_e == NULL || arg_nu == NULL) ? NULL : call(law, dict, -1, N__on_limits, arg_e, arg_nu);
    Py_XDECREF(arg_e);
    Py_XDECREF(arg_nu);
    if (result == NULL)
        return -1;
    const int status = read_doubles(result, u_cg, N_CH, "_on_limits");
    Py_DECREF(result);
    return status;
}

/* RFCSLaw._linearizing_command: U_CG of eq. 15 (sets the law's y and on_limit). */
static int linearizing_command(const double *P, PyObject *law, PyObject *dict, const double *in, const Terms *t,
                               const Reference *ref, const double *u_g, double *u_cg)
{
    double rows[N_CH][N_PAR], A[N_CH], model_rates[N_CH], A_dot[N_CH], y[N_CH], nu[N_CH], m[N_CH][N_CH], lim[2];
    if (parameter_rows(dict, rows) < 0)
        return -1;
    state_rates(t, rows, A);
    for (int i = 0; i < N_CH; i++)
        model_rates[i] = A[i] + t->s[i] * (rows[i][N_XI] * u_g[0] + rows[i][N_XI + 1] * u_g[1]
                                           + rows[i][N_XI + 2] * u_g[2] + rows[i][N_XI + 3] * u_g[3]);
    model_change(P, in, model_rates, A, rows, A_dot);
    const double outputs[N_CH] = {in[S_ALPHA], in[S_Q], in[S_R], in[S_P]};
    const int measured = P[P_MEASURED_RATES] != 0.0;
    const double rates_now[N_CH] = {model_rates[0], measured ? in[S_QDOT] : model_rates[1],
                                    measured ? in[S_RDOT] : model_rates[2], measured ? in[S_PDOT] : model_rates[3]};
    for (int i = 0; i < N_CH; i++) {
        y[i] = outputs[i] - ref->y[i];
        nu[i] = (ref->ydd[i] + P[P_G1 + i] * y[i] + P[P_G2 + i] * (rates_now[i] - ref->yd[i]) - A_dot[i]) / t->s[i];
    }
    if (set_floats(dict, N_y, y, N_CH, 0) < 0 || inverse(law, dict, m) < 0 || get_doubles(dict, N__e_limits, lim, 2) < 0)
        return -1;
    for (int i = 0; i < N_CH; i++)
        u_cg[i] = u_g[i] + P[P_T] * (m[i][0] * nu[0] + m[i][1] * nu[1] + m[i][2] * nu[2] + m[i][3] * nu[3]);
    const int on_limit = P[P_LIMIT_HANDLING] != 0.0 && !(lim[0] <= u_cg[0] && u_cg[0] <= lim[1]);
    if (set_bool(dict, N_on_limit, on_limit) < 0)
        return -1;
    if (!on_limit)
        return 0;
    nu[0] = (P[P_G2] * (model_rates[0] - (in[S_Q] - ref->y[1])) - A_dot[0]) / t->s[0];
    return on_limits(law, dict, u_cg[0], nu, u_cg);
}

/* Distributor.surfaces: U = P U_G over the nonzero entries. */
static void surfaces(const double *P, const double *u_g, double *u)
{
    for (int i = 0; i < N_SURF; i++) {
        double x = 0.0;
        for (int j = 0; j < N_CH; j++) {
            const double p = P[P_DIST + N_CH * i + j];
            if (p != 0.0)
                x += p * u_g[j];
        }
        u[i] = x;
    }
}

/* Distributor.ratio of one surface. */
static double ratio(const double *P, int i, double x)
{
    return x >= 0.0 ? x / P[P_UPPER + i] : x / P[P_LOWER + i];
}

/* Distributor.modify: the shared generic inputs scaled by M_r (eq. 25), the others clipped. */
static double modify(const double *P, const double *u_cg, double *out)
{
    double shared_only[N_CH], u[N_SURF], m_r = 1.0;
    int any = 0;
    for (int i = 0; i < N_SURF; i++)
        any = any || P[P_SHARED_ROWS + i] != 0.0;
    if (any) {
        for (int j = 0; j < N_CH; j++)
            shared_only[j] = P[P_SHARED + j] != 0.0 ? u_cg[j] : 0.0;
        surfaces(P, shared_only, u);
        int first = 1;
        double largest = 0.0;
        for (int i = 0; i < N_SURF; i++) {
            if (P[P_SHARED_ROWS + i] == 0.0)
                continue;
            const double r = ratio(P, i, u[i]);
            largest = first ? r : py_max(largest, r);
            first = 0;
        }
        m_r = py_max(1.0, largest);
    }
    for (int j = 0; j < N_CH; j++)
        out[j] = P[P_SHARED + j] != 0.0 ? u_cg[j] / m_r : u_cg[j];
    for (int j = 0; j < N_CH; j++)
        if (P[P_SHARED + j] == 0.0)
            out[j] = py_min(py_max(out[j], P[P_CLIPS + 2 * j]), P[P_CLIPS + 2 * j + 1]);
    return m_r;
}

/* Distributor.usage: J (eq. 39), Python's sum (an int 0 when every surface has failed). */
static PyObject *usage(const double *P, const double *u_cd, const int *failed)
{
    double J = 0.0;
    int healthy = 0;
    for (int i = 0; i < N_SURF; i++)
        if (!failed[i]) {
            J += ratio(P, i, u_cd[i]);
            healthy = 1;
        }
    return healthy ? PyFloat_FromDouble(J) : PyLong_FromLong(0);
}

/* The failure flags: the law's _failed updated, the identification's covariance reset by
 * its own Python when one rises. */
static int failure_flags(PyObject *dict, PyObject *s, int *failed)
{
    int before[N_SURF], rising = 0;
    PyObject *previous = item(dict, N__failed), *now = PyTuple_New(N_SURF);
    if (now == NULL)
        return -1;
    int status = previous == NULL ? -1 : 0;
    for (int i = 0; i < N_SURF && status == 0; i++) {
        PyObject *value = PyObject_GetAttr(s, name_object[FAILED_INPUTS[i]]);
        PyObject *was = value == NULL ? NULL : PySequence_GetItem(previous, i);
        failed[i] = value == NULL ? -1 : PyObject_IsTrue(value);
        before[i] = was == NULL ? -1 : PyObject_IsTrue(was);
        Py_XDECREF(value);
        Py_XDECREF(was);
        status = (failed[i] < 0 || before[i] < 0) ? -1 : 0;
        if (status == 0) {
            PyTuple_SET_ITEM(now, i, Py_NewRef(failed[i] ? Py_True : Py_False));
            rising = rising || (failed[i] && !before[i]);
        }
    }
    if (status == 0 && rising) {
        PyObject *ident = part_dict(dict, N_identifier);
        status = ident == NULL ? -1 : call_status(call(NULL, ident, N_rls, N_reset, NULL, NULL));
        Py_XDECREF(ident);
    }
    if (status < 0) {
        Py_DECREF(now);
        return -1;
    }
    return set_object(dict, N__failed, now);
}

/* The delayed generic inputs (the history's oldest) and the appended new ones. */
static int history_oldest(PyObject *dict, double *u)
{
    PyObject *history = item(dict, N__history);
    PyObject *oldest = history == NULL ? NULL : PySequence_GetItem(history, 0);
    if (oldest == NULL)
        return -1;
    const int status = read_doubles(oldest, u, N_CH, "_history");
    Py_DECREF(oldest);
    return status;
}

/* The end of the step: M_r, U_CD, the imaginary actuator (the lag cached per step size in
 * _lag), the history, J; eq. 23's commands in `commands`. */
static int finish(const double *P, PyObject *dict, const double *in, const double *u_g, const double *u_cg_in,
                  const int *failed, double h, double *commands)
{
    double u_cg[N_CH], u_cd[N_SURF], lag[2], next[N_CH];
    const double m_r = modify(P, u_cg_in, u_cg);
    surfaces(P, u_cg, u_cd);
    if (get_doubles(dict, N__lag, lag, 2) < 0)
        return -1;
    if (lag[0] != h) {
        lag[0] = h;
        lag[1] = lag_gain(P[P_T], h);
        if (set_floats(dict, N__lag, lag, 2, 1) < 0)
            return -1;
    }
    for (int j = 0; j < N_CH; j++)
        next[j] = u_g[j] + lag[1] * (u_cg[j] - u_g[j]);
    PyObject *entry = new_floats(next, N_CH, 1);
    if (entry == NULL || call_status(call(NULL, dict, N__history, N_append, entry, NULL)) < 0) {
        Py_XDECREF(entry);
        return -1;
    }
    Py_DECREF(entry);
    if (set_double(dict, N_m_r, m_r) < 0 || set_floats(dict, N_u_cd, u_cd, N_SURF, 0) < 0
        || set_floats(dict, N_u_g, next, N_CH, 0) < 0 || set_object(dict, N_J, usage(P, u_cd, failed)) < 0)
        return -1;
    for (int i = 0; i < N_SURF; i++) {
        const double r = P[P_TIME_CONSTANTS + i] / P[P_T];
        commands[i] = (1.0 - r) * in[S_MEASURED + i] + r * u_cd[i];
    }
    return 0;
}

/* RFCSLaw.step after the start: everything but the first step's start. */
static int law_step(const double *P, PyObject *law, PyObject *dict, PyObject *s, double h, double *commands)
{
    double in[S_COUNT], u_g[N_CH], u_delayed[N_CH], u_cg[N_CH];
    int failed[N_SURF];
    for (int i = 0; i < S_COUNT; i++)
        if (input_get(s, STEP_INPUTS[i], &in[i]) < 0)
            return -1;
    Commands c;
    Reference ref;
    Terms t;
    if (set_double(dict, N__theta, in[S_THETA]) < 0 || set_double(dict, N__phi, in[S_PHI]) < 0
        || set_double(dict, N__v, py_max(in[S_V], P[P_V_MIN]) * sin(in[S_BETA])) < 0
        || filter_commands(P, dict, in, h, &c) < 0)
        return -1;
    PyObject *refs = part_dict(dict, N_refs);
    PyObject *on_limit = item(dict, N_on_limit);
    const int status = (refs == NULL || on_limit == NULL
                        || PyDict_SetItem(refs, name_object[N_alpha_released], on_limit) < 0
                        || refs_step(P, refs, in, &c, h, &ref) < 0) ? -1 : 0;
    Py_XDECREF(refs);
    if (status < 0)
        return -1;
    model_terms(P, in[S_V], in[S_ALPHA], in[S_BETA], in[S_P], in[S_Q], in[S_R], in[S_PHI], in[S_THETA], in[S_H], &t);
    const double outputs[N_CH] = {in[S_ALPHA], in[S_Q], in[S_R], in[S_P]};
    if (failure_flags(dict, s, failed) < 0 || history_oldest(dict, u_delayed) < 0
        || identifier_step(dict, outputs, &t, u_delayed, h) < 0 || get_doubles(dict, N_u_g, u_g, N_CH) < 0
        || linearizing_command(P, law, dict, in, &t, &ref, u_g, u_cg) < 0)
        return -1;
    return finish(P, dict, in, u_g, u_cg, failed, h, commands);
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "step(params, law, s, t, h)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "rfcs_kernel");
    double th[2], commands[N_SURF];
    if (P == NULL || read_arguments(args + 3, th, 2) < 0)
        return NULL;
    PyObject *law = args[1], *s = args[2];
    PyObject *dict = PyObject_GenericGetDict(law, NULL);
    if (dict == NULL)
        return NULL;
    PyObject *started = item(dict, N_started);
    int status = started == NULL ? -1 : PyObject_IsTrue(started);
    if (status == 0)
        status = call_status(call(law, dict, -1, N_start, s, args[4]));
    else if (status == 1)
        status = 0;
    if (status == 0)
        status = law_step(P, law, dict, s, th[1], commands);
    Py_DECREF(dict);
    return status < 0 ? NULL : new_floats(commands, N_SURF, 0);
}

KERNEL_PARAMETER_COUNT(P_COUNT)

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(params, law, s, t, h): RFCSLaw.step (fixed distributor), the five surface commands"},
    {"parameter_count", py_parameter_count, METH_NOARGS, "the number of doubles in the parameter block"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "rfcs_kernel", "The restructurable law's step in C (see rfcs.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_rfcs_kernel(void)
{
    if (intern_names(name_object, NAME_TEXT, N_COUNT) < 0)
        return NULL;
    PyObject *numpy = PyImport_ImportModule("numpy");
    numpy_asarray = numpy == NULL ? NULL : PyObject_GetAttrString(numpy, "asarray");
    Py_XDECREF(numpy);
    if (numpy_asarray == NULL)
        return NULL;
    return PyModule_Create(&module);
}
