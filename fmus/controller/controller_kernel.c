/* The controllers' per-step kernel in C: RateLaw.step of common.py (the reset edge, the command
 * filters, the sideslip outer loop, the limits and the anti-windup integrators) with the
 * surfaces of PILaw (pi.py), of ANDILaw (andi.py: the PI fallback, the engagement by time,
 * the virtual control of rotational.py, the guarded inversion of the on-board model of
 * onboard_model.py), of INDILaw (indi.py: the low-pass filters of the rate differences or
 * the measured accelerations and of the delayed measured positions, with their ZOH
 * coefficients, and the incremental inversion), of ANSCLaw (ansc.py: the RBF features, the
 * sliding and network terms, the inversion of OnboardModel.accel_terms, the measured
 * inversion error of inversion_error.py and the weight updates; Python 3.11's sum(), see
 * compiled.py) or of SAMILaw (sami.py: the known forcing, the servo model of onboard_model.py,
 * the prediction error of sami_prediction.py, the update laws with their dead zones and
 * projections, the inversion with the adapted C_a, D, E; Python 3.11's sum() too).
 *
 * A statement of that Python code in C, operation for operation in the same order, so that
 * with -O2 -fno-fast-math -ffp-contract=off and the same libm (exp, sin, cos, pow, sqrt, log2,
 * ceil) its results are CPython's bit for bit (tests/test_compiled_controllers.py). Every
 * constant comes from Python in the parameter block (compiled.py: kernel_parameters), none is
 * typed here.
 *
 * The state stays the law object's: the kernel reads and writes the law's attributes (its
 * instance dict, the names of common.py, andi.py, indi.py, ansc.py and sami.py; INDI's position
 * history is the law's deque, appended to by its own append; ANSC's weights are the law's lists,
 * its inversion error the law's InversionError; SAMI's C_a, D, E are its Adaptation's lists, its
 * servo and measurement the law's ServoLag and AccelerationMeasurement) and the guard's, so everything that reads a law
 * (the FMU adapter, FMU state save/restore, tests) sees the Python law. Rare events call the
 * law's own Python methods: start (the first step) and reset_integrators.
 *
 * Python entry point (METH_FASTCALL, one call per FMU step):
 *   step(params: bytes, law, s, t, h) -> (de, da, dr), s the inputs (attributes by contract name)
 */
#include "kernel_glue.h"
#include <math.h>

enum {
    P_LAW, P_READS_RESET, P_TAU_CMD, P_TAU_BETA, P_K_BETA, P_KI_BETA, P_BETA_FEEDFORWARD, P_TURN_COORDINATION, P_G0, P_V_MIN,
    P_DE_LO, P_DE_HI, P_DA_LO, P_DA_HI, P_DR_LO, P_DR_HI,
    P_PI_KP_DA, P_PI_KI_DA, P_PI_KP_DE, P_PI_KI_DE, P_PI_KP_DR, P_PI_KI_DR,
    P_KP_P, P_KI_P, P_KP_Q, P_KI_Q, P_KP_R, P_KI_R, P_FEEDFORWARD,
    P_S, P_B, P_C, P_IXX, P_IYY, P_IZZ, P_IXZ,
    P_ENGAGE_TIME,
    P_PRIOR_LDA, P_LO_LDA, P_HI_LDA, P_PRIOR_MDE, P_LO_MDE, P_HI_MDE, P_PRIOR_NDR, P_LO_NDR, P_HI_NDR,
    P_PRIOR_LDR, P_PRIOR_NDA, P_CROSS_RATIO,
    P_INDI_M_DE, P_INDI_L_DA, P_INDI_L_DR, P_INDI_N_DA, P_INDI_N_DR, P_FILTER_WN, P_FILTER_ZETA,
    P_MEASURED_ACCELERATION,
    P_ANSC_GAINS, /* per axis p, q, r: K, h, eps, gamma, eta, k_eps */
    P_ANSC_COMPENSATION = P_ANSC_GAINS + 18, P_ANSC_COMPOSITE, P_ANSC_EPS_DEAD,
    P_NET_WIDTH, P_NET_BIAS, P_NET_P_SCALE, P_NET_Q_SCALE, P_NET_R_SCALE, P_NET_BETA_SCALE, P_NET_PDOT_SCALE,
    P_NET_QDOT_SCALE,
    P_INERTIA_INVERSE, /* 3 x 3, rows */
    P_AXIS_LIMITS = P_INERTIA_INVERSE + 9, /* per axis: lo, hi of its surface */
    P_AXIS_SURFACES = P_AXIS_LIMITS + 6, /* per axis: its surface's index in (de, da, dr) */
    P_DERIVATIVES = P_AXIS_SURFACES + 3, /* the data file's 16, in the order of E_CL0 ... E_CNDR */
    P_SAMI_LAM = P_DERIVATIVES + 16, /* lambda per axis p, q, r */
    P_SAMI_KH = P_SAMI_LAM + 3, /* -A_h per axis */
    P_SAMI_WEIGHT = P_SAMI_KH + 3, /* Adaptation.P per axis */
    P_SAMI_GAMMA_E = P_SAMI_WEIGHT + 3, /* per surface (de, da, dr) */
    P_SAMI_GAMMA_D = P_SAMI_GAMMA_E + 3, /* per surface */
    P_SAMI_E_LIMITS = P_SAMI_GAMMA_D + 3, /* per surface: lo, hi */
    P_SAMI_ORDER = P_SAMI_E_LIMITS + 6, /* sami.py SUM_ORDER: the surfaces' indices */
    P_SAMI_ADAPT = P_SAMI_ORDER + 3, P_SAMI_U_REF2, P_SAMI_GAMMA_CA, P_SAMI_D_MIN, P_SAMI_D_MAX, P_SAMI_CA_BOUND,
    P_SAMI_FREEZE, P_SAMI_HEDGE, P_SAMI_SERVO_REGRESSOR, P_SAMI_DEAD_ZONE, P_SAMI_DEAD_ZONE_R, P_SAMI_PREDICTION,
    P_SAMI_PREDICTION_RATE, P_SAMI_PREDICTION_DELAY, P_SAMI_MEASURED_ACCELERATION, P_SAMI_DEAD_ZONE_PREDICTION,
    P_SAMI_FILTER_BANDWIDTH, P_SAMI_SERVO_BANDWIDTH,
    P_RHO0, P_LAPSE, P_T0, P_EXPONENT, P_H_TROPOPAUSE, P_RHO_TROPOPAUSE, P_K_STRATOSPHERE,
    P_COUNT
};
enum { LAW_PI = 0, LAW_ANDI = 1, LAW_INDI = 2, LAW_ANSC = 3, LAW_SAMI = 4 };

/* The attribute names the kernel reads and writes (interned at import). */
#define NAMES(X) \
    X(started) X(_reset_prev) X(_h) X(_g_cmd) X(_g_beta) X(p_c) X(q_c) X(beta_c) X(pdot_c) X(qdot_c) \
    X(betadot_c) X(r_c) X(i_p) X(i_q) X(i_r) X(i_beta) X(de) X(da) X(dr) X(engaged) X(engage_at) \
    X(_int_sign) X(_cmd) X(guard) X(accepted) X(rejections) X(start) X(reset_integrators) \
    X(reset) X(p_ref) X(q_ref) X(beta_ref) X(beta) X(phi) X(theta) X(V) X(p) X(q) X(r) X(de_trim) \
    X(h) X(alpha) X(Cl_0) X(Cl_b) X(Cl_p) X(Cl_r) X(Cl_da) X(Cl_dr) X(Cm_0) X(Cm_a) X(Cm_q) X(Cm_de) \
    X(Cn_0) X(Cn_b) X(Cn_p) X(Cn_r) X(Cn_da) X(Cn_dr) \
    X(xf) X(_u_hist) X(_coef) X(_coef_h) X(_w_prev) X(wdot0) X(u0) X(append) X(de_m) X(da_m) X(dr_m) \
    X(pdot) X(qdot) X(rdot) \
    X(weights) X(s) X(nu) X(nu_s) X(nu_nn) X(prediction_error) X(inversion_error) X(_difference) \
    X(previous) X(_prev) X(delta) \
    X(y) X(_unlimited) X(y_known) X(_w_r_prev) X(eps) X(adaptation) X(servo) X(measurement) X(C) X(D) X(E) \
    X(frozen) X(position) X(_g) X(_gf) X(_filtered) X(_a_prev) X(_b_prev) X(_primed)
#define AS_ENUM(name) N_##name,
#define AS_TEXT(name) #name,
enum { NAMES(AS_ENUM) N_COUNT };
static const char *const NAME_TEXT[N_COUNT] = {NAMES(AS_TEXT)};
static PyObject *name_object[N_COUNT];

/* A float attribute of the law (its instance dict) or of the inputs (any attribute). */
static int law_get(PyObject *dict, int name, double *out)
{
    return glue_float_item(dict, name_object[name], "controller_kernel: the law has no %U", out);
}

static int law_set_object(PyObject *dict, int name, PyObject *value)
{
    return glue_set_item(dict, name_object[name], value);
}

static int law_set(PyObject *dict, int name, double value)
{
    return law_set_object(dict, name, PyFloat_FromDouble(value));
}

/* Item i of list `list` set to a new float. */
static int law_set_list_item(PyObject *list, Py_ssize_t i, double value)
{
    PyObject *item = PyFloat_FromDouble(value);
    return (item == NULL || PyList_SetItem(list, i, item) < 0) ? -1 : 0;
}

static int input_get(PyObject *s, int name, double *out)
{
    return glue_float_attribute(s, name_object[name], out);
}

static int inputs_get(PyObject *s, const int *names, double *out, int n)
{
    for (int i = 0; i < n; i++)
        if (input_get(s, names[i], &out[i]) < 0)
            return -1;
    return 0;
}

/* The truth of the law's attribute `name` (0/1, -1 with an exception set). */
static int law_truth(PyObject *dict, int name)
{
    PyObject *value = PyDict_GetItemWithError(dict, name_object[name]);
    if (value == NULL) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_AttributeError, "controller_kernel: the law has no %s", NAME_TEXT[name]);
        return -1;
    }
    return PyObject_IsTrue(value);
}

/* Three floats out of the law's tuple attribute `name` (_int_sign, _cmd). */
static int law_triple(PyObject *dict, int name, double *out)
{
    PyObject *value = PyDict_GetItemWithError(dict, name_object[name]);
    if (value == NULL) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_AttributeError, "controller_kernel: the law has no %s", NAME_TEXT[name]);
        return -1;
    }
    return read_doubles(value, out, 3, NAME_TEXT[name]);
}

/* The law's _int_sign: its own (PI, ANDI) or its class's (RateLaw's, INDI). */
static int law_signs(PyObject *law, PyObject *dict, double *out)
{
    PyObject *value = PyDict_GetItemWithError(dict, name_object[N__int_sign]);
    if (value != NULL)
        return read_doubles(value, out, 3, "_int_sign");
    if (PyErr_Occurred())
        return -1;
    value = PyObject_GetAttr(law, name_object[N__int_sign]);
    if (value == NULL)
        return -1;
    const int status = read_doubles(value, out, 3, "_int_sign");
    Py_DECREF(value);
    return status;
}

static int call_method(PyObject *law, int name, PyObject *arg)
{
    PyObject *result = arg ? PyObject_CallMethodOneArg(law, name_object[name], arg)
                           : PyObject_CallMethodNoArgs(law, name_object[name]);
    Py_XDECREF(result);
    return result == NULL ? -1 : 0;
}

/* The law's state of one step (common.py RateLaw's attributes). */
typedef struct {
    double p_c, q_c, beta_c, pdot_c, qdot_c, betadot_c, r_c, i_p, i_q, i_r, i_beta;
} Frame;

static double lag_gain(double tau, double h)
{
    return tau <= 0.0 ? 1.0 : 1.0 - exp(-h / tau);
}

static double clip(double value, double lower, double upper)
{
    return value < lower ? lower : value > upper ? upper : value;
}

static int frame_reset(PyObject *law, PyObject *dict, PyObject *s);
static int frame_step_size(const double *P, PyObject *dict, double h, double *g);

/* The start, the reset edge and the step-size cache of RateLaw.step. */
static int frame_begin(const double *P, PyObject *law, PyObject *dict, PyObject *s, double h, double *g)
{
    int started = law_truth(dict, N_started);
    if (started < 0 || (!started && call_method(law, N_start, s) < 0))
        return -1;
    if (P[P_READS_RESET] != 0.0 && frame_reset(law, dict, s) < 0)
        return -1;
    return frame_step_size(P, dict, h, g);
}

/* The reset edge: reset_integrators on a rising edge of the reset input. */
static int frame_reset(PyObject *law, PyObject *dict, PyObject *s)
{
    PyObject *reset = PyObject_GetAttr(s, name_object[N_reset]);
    if (reset == NULL)
        return -1;
    const int now = PyObject_IsTrue(reset), before = law_truth(dict, N__reset_prev);
    if (now < 0 || before < 0 || (now && !before && call_method(law, N_reset_integrators, NULL) < 0)) {
        Py_DECREF(reset);
        return -1;
    }
    return law_set_object(dict, N__reset_prev, reset);
}

/* The step-size cache: the command filters' gains g (recomputed when h changed). */
static int frame_step_size(const double *P, PyObject *dict, double h, double *g)
{
    double h_cached;
    if (law_get(dict, N__h, &h_cached) < 0)
        return -1;
    if (h != h_cached) {
        g[0] = lag_gain(P[P_TAU_CMD], h);
        g[1] = lag_gain(P[P_TAU_BETA], h);
        if (law_set(dict, N__h, h) < 0 || law_set(dict, N__g_cmd, g[0]) < 0 || law_set(dict, N__g_beta, g[1]) < 0)
            return -1;
        return 0;
    }
    return (law_get(dict, N__g_cmd, &g[0]) < 0 || law_get(dict, N__g_beta, &g[1]) < 0) ? -1 : 0;
}

static const int FRAME_NAMES[11] = {N_p_c, N_q_c, N_beta_c, N_pdot_c, N_qdot_c, N_betadot_c, N_r_c,
                                    N_i_p, N_i_q, N_i_r, N_i_beta};

static int frame_read(PyObject *dict, Frame *f)
{
    double *v = &f->p_c;
    for (int i = 0; i < 11; i++)
        if (law_get(dict, FRAME_NAMES[i], &v[i]) < 0)
            return -1;
    return 0;
}

static int frame_write(PyObject *dict, const Frame *f)
{
    const double *v = &f->p_c;
    for (int i = 0; i < 11; i++)
        if (law_set(dict, FRAME_NAMES[i], v[i]) < 0)
            return -1;
    return 0;
}

enum { S_P_REF, S_Q_REF, S_BETA_REF, S_BETA, S_PHI, S_THETA, S_V, S_P, S_Q, S_R, S_DE_TRIM, S_COUNT };
static const int STEP_INPUTS[S_COUNT] = {N_p_ref, N_q_ref, N_beta_ref, N_beta, N_phi, N_theta, N_V, N_p, N_q,
                                         N_r, N_de_trim};

/* The command filters and the sideslip loop: the errors e_p, e_q, e_r, e_beta. */
static void frame_errors(const double *P, Frame *f, const double *in, const double *g, double *e)
{
    const double p_ref = in[S_P_REF], q_ref = in[S_Q_REF], beta_ref = in[S_BETA_REF];
    f->p_c += g[0] * (p_ref - f->p_c);
    f->q_c += g[0] * (q_ref - f->q_c);
    f->beta_c += g[1] * (beta_ref - f->beta_c);
    if (P[P_TAU_CMD] > 0.0) {
        f->pdot_c = (p_ref - f->p_c) / P[P_TAU_CMD];
        f->qdot_c = (q_ref - f->q_c) / P[P_TAU_CMD];
    }
    if (P[P_TAU_BETA] > 0.0)
        f->betadot_c = (beta_ref - f->beta_c) / P[P_TAU_BETA];
    const double e_beta = f->beta_c - in[S_BETA];
    double r_c = -(P[P_K_BETA] * e_beta + P[P_KI_BETA] * f->i_beta);
    if (P[P_BETA_FEEDFORWARD] != 0.0)
        r_c -= f->betadot_c;
    if (P[P_TURN_COORDINATION] != 0.0) {
        const double V = in[S_V];
        r_c += P[P_G0] * sin(in[S_PHI]) * cos(in[S_THETA]) / (V < P[P_V_MIN] ? P[P_V_MIN] : V);
    }
    f->r_c = r_c;
    e[0] = f->p_c - in[S_P];
    e[1] = f->q_c - in[S_Q];
    e[2] = r_c - in[S_R];
    e[3] = e_beta;
}

/* The limits and the anti-windup of RateLaw.step: u (de, da, dr) limited in place. */
static void frame_limits(const double *P, Frame *f, const double *sign, const double *e, double h, double *u)
{
    const double de = u[0], da = u[1], dr = u[2];
    const double de_l = clip(de, P[P_DE_LO], P[P_DE_HI]);
    const double da_l = clip(da, P[P_DA_LO], P[P_DA_HI]);
    const double dr_l = clip(dr, P[P_DR_LO], P[P_DR_HI]);
    if ((da - da_l) * sign[0] * e[0] <= 0.0)
        f->i_p += e[0] * h;
    if ((de - de_l) * sign[1] * e[1] <= 0.0)
        f->i_q += e[1] * h;
    if ((dr - dr_l) * sign[2] * e[2] <= 0.0)
        f->i_r += e[2] * h;
    if ((dr - dr_l) * sign[2] * e[3] >= 0.0)
        f->i_beta += e[3] * h;
    u[0] = de_l, u[1] = da_l, u[2] = dr_l;
}

static void pi_surfaces(const double *P, const Frame *f, double de_trim, const double *e, double *u)
{
    u[0] = de_trim + P[P_PI_KP_DE] * e[1] + P[P_PI_KI_DE] * f->i_q;
    u[1] = P[P_PI_KP_DA] * e[0] + P[P_PI_KI_DA] * f->i_p;
    u[2] = P[P_PI_KP_DR] * e[2] + P[P_PI_KI_DR] * f->i_r;
}

/* The guard's state (andi.py EffectivenessGuard): accepted (a list of 3) and rejections. */
typedef struct {
    PyObject *dict, *accepted;
    double value[3];
    long rejected;
} Guard;

static int guard_open(PyObject *law_dict, Guard *g)
{
    PyObject *guard = PyDict_GetItemWithError(law_dict, name_object[N_guard]);
    if (guard == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_AttributeError, "controller_kernel: the law has no guard");
        return -1;
    }
    g->dict = PyObject_GenericGetDict(guard, NULL);
    if (g->dict == NULL)
        return -1;
    g->accepted = PyDict_GetItemWithError(g->dict, name_object[N_accepted]);
    g->rejected = 0;
    if (g->accepted == NULL || !PyList_Check(g->accepted) || read_doubles(g->accepted, g->value, 3, "accepted") < 0) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "controller_kernel: guard.accepted must be a list of 3 floats");
        Py_DECREF(g->dict);
        return -1;
    }
    return 0;
}

/* Write the accepted values and the rejections back; close. */
static int guard_close(Guard *g, int ok)
{
    int status = ok ? 0 : -1;
    for (Py_ssize_t i = 0; status == 0 && i < 3; i++) {
        PyObject *value = PyFloat_FromDouble(g->value[i]);
        if (value == NULL || PyList_SetItem(g->accepted, i, value) < 0)
            status = -1;
    }
    if (status == 0 && g->rejected) {
        PyObject *count = PyDict_GetItemWithError(g->dict, name_object[N_rejections]);
        PyObject *more = count ? PyLong_FromLong(PyLong_AsLong(count) + g->rejected) : NULL;
        if (more == NULL || PyErr_Occurred() || law_set_object(g->dict, N_rejections, more) < 0)
            status = -1;
    }
    Py_DECREF(g->dict);
    return status;
}

/* EffectivenessGuard.primary: i 0 Cl_da, 1 Cm_de, 2 Cn_dr. */
static double guard_primary(const double *P, Guard *g, int i, double estimate)
{
    const double *B = P + P_PRIOR_LDA + 3 * i;      /* prior, lo, hi */
    const double prior = B[0];
    if (estimate * prior > 0.0 && estimate == estimate) {
        double mag = fabs(estimate);
        mag = clip(mag, B[1], B[2]);
        const double value = prior < 0.0 ? -mag : mag;
        g->value[i] = value;
        return value;
    }
    g->rejected += 1;
    return g->value[i];
}

enum { E_CL0, E_CLB, E_CLP, E_CLR, E_CLDA, E_CLDR, E_CM0, E_CMA, E_CMQ, E_CMDE, E_CN0, E_CNB, E_CNP, E_CNR,
       E_CNDA, E_CNDR, E_V, E_H, E_ALPHA, E_BETA, E_P, E_Q, E_R, E_COUNT };
static const int INVERT_INPUTS[E_COUNT] = {N_Cl_0, N_Cl_b, N_Cl_p, N_Cl_r, N_Cl_da, N_Cl_dr, N_Cm_0, N_Cm_a,
                                           N_Cm_q, N_Cm_de, N_Cn_0, N_Cn_b, N_Cn_p, N_Cn_r, N_Cn_da, N_Cn_dr,
                                           N_V, N_h, N_alpha, N_beta, N_p, N_q, N_r};

/* OnboardModel.required_moments: I v + w x I w - M_x [N m] from the derivatives d (E_CL0 ...
 * E_CNDR) at V (at least V_MIN), alpha, beta, p, q, r and qS, with the caller's pitch damping. */
static void required_moments(const double *P, const double *d, double V, double alpha, double beta, double p,
                             double q, double r, double qS, const double *v, double pitch_damping, double *out)
{
    const double Ixx = P[P_IXX], Iyy = P[P_IYY], Izz = P[P_IZZ], Ixz = P[P_IXZ], b = P[P_B], c = P[P_C];
    const double ph = p * b / (2.0 * V), rh = r * b / (2.0 * V);
    const double hx = Ixx * p - Ixz * r, hy = Iyy * q, hz = -Ixz * p + Izz * r;
    out[0] = Ixx * v[0] - Ixz * v[2] + (q * hz - r * hy)
             - qS * b * (d[E_CL0] + d[E_CLB] * beta + d[E_CLP] * ph + d[E_CLR] * rh);
    out[1] = Iyy * v[1] + (r * hx - p * hz) - qS * c * (d[E_CM0] + d[E_CMA] * alpha + pitch_damping);
    out[2] = -Ixz * v[0] + Izz * v[2] + (p * hy - q * hx)
             - qS * b * (d[E_CN0] + d[E_CNB] * beta + d[E_CNP] * ph + d[E_CNR] * rh);
}

/* onboard_model.py solve_lateral: [[l_a, l_r], [n_a, n_r]] [da, dr] = [k_l, k_n], Cramer's rule. */
static void solve_lateral(double l_a, double l_r, double n_a, double n_r, double k_l, double k_n, double *da,
                          double *dr)
{
    const double det = l_a * n_r - l_r * n_a;
    *da = (k_l * n_r - l_r * k_n) / det;
    *dr = (l_a * k_n - n_a * k_l) / det;
}

/* ANDILaw.invert with OnboardModel.condition / required_moments and solve_lateral: 1 when u
 * is finite, 0 when not, -1 with an exception set. */
static int andi_invert(const double *P, Guard *g, const double *d, const double *v, double *u)
{
    double V = d[E_V];
    if (V < P[P_V_MIN])
        V = P[P_V_MIN];
    const double qS = 0.5 * isa_density(P + P_RHO0, d[E_H]) * V * V * P[P_S];
    const double q = d[E_Q], b = P[P_B], c = P[P_C];
    double moments[3];
    required_moments(P, d, V, d[E_ALPHA], d[E_BETA], d[E_P], q, d[E_R], qS, v, d[E_CMQ] * q * c / V, moments);
    const double dL = moments[0], dM = moments[1], dN = moments[2];
    const double m_de = guard_primary(P, g, 1, d[E_CMDE]);
    const double l_da = guard_primary(P, g, 0, d[E_CLDA]);
    const double n_dr = guard_primary(P, g, 2, d[E_CNDR]);
    double l_dr = d[E_CLDR], n_da = d[E_CNDA];
    if (!(isfinite(l_dr) && isfinite(n_da)))
        l_dr = P[P_PRIOR_LDR], n_da = P[P_PRIOR_NDA];
    const double cross = fabs(l_dr * n_da);
    const double limit = P[P_CROSS_RATIO] * fabs(l_da * n_dr);
    if (cross > limit) {
        const double k = sqrt(limit / cross);
        l_dr = k * l_dr, n_da = k * n_da;
    }
    const double de = dM / (qS * c * m_de);
    const double qSb = qS * b;
    double da, dr;
    solve_lateral(l_da, l_dr, n_da, n_dr, dL / qSb, dN / qSb, &da, &dr);
    if (!(fabs(de) < INFINITY && fabs(da) < INFINITY && fabs(dr) < INFINITY))
        return 0;
    u[0] = de, u[1] = da, u[2] = dr;
    return 1;
}

/* rotational.py virtual_control: v = wdot_c + kp e + ki int(e) (ANDI, INDI). */
static void virtual_control(const double *P, const Frame *f, const double *e, double *v)
{
    v[0] = P[P_KP_P] * e[0] + P[P_KI_P] * f->i_p;
    v[1] = P[P_KP_Q] * e[1] + P[P_KI_Q] * f->i_q;
    v[2] = P[P_KP_R] * e[2] + P[P_KI_R] * f->i_r;
    if (P[P_FEEDFORWARD] != 0.0) {
        v[0] += f->pdot_c;
        v[1] += f->qdot_c;
    }
}

/* ANDILaw._surfaces once engaged: the virtual control, the inversion, or the held commands. */
static int andi_surfaces(const double *P, PyObject *dict, PyObject *s, const Frame *f, const double *e, double *u)
{
    double v[3], d[E_COUNT];
    virtual_control(P, f, e, v);
    Guard g;
    if (inputs_get(s, INVERT_INPUTS, d, E_COUNT) < 0 || guard_open(dict, &g) < 0)
        return -1;
    const int finite = andi_invert(P, &g, d, v, u);
    if (guard_close(&g, 1) < 0)
        return -1;
    if (!finite)
        return law_triple(dict, N__cmd, u);
    return law_set_object(dict, N__cmd, new_floats(u, 3, 1));
}

/* ANDILaw.engage(t) when due; 1 if engaged (now or before), 0 if not, -1 on error. */
static int andi_engagement(const double *P, PyObject *law, PyObject *dict, Frame *f, double t)
{
    const int engaged = law_truth(dict, N_engaged);
    if (engaged != 0)
        return engaged;
    if (!(P[P_ENGAGE_TIME] >= 0.0 && t >= P[P_ENGAGE_TIME] - 1e-9))
        return 0;
    const double minus_one[3] = {-1.0, -1.0, -1.0};
    Py_INCREF(Py_True);
    if (law_set_object(dict, N_engaged, Py_True) < 0 || law_set(dict, N_engage_at, t) < 0
        || law_set_object(dict, N__int_sign, new_floats(minus_one, 3, 1)) < 0
        || call_method(law, N_reset_integrators, NULL) < 0)
        return -1;
    f->i_p = f->i_q = f->i_r = f->i_beta = 0.0;
    return 1;
}

/* indi.py expm2: the matrix exponential of a 2x2 matrix (scaling and squaring of a Taylor
 * series), the Python's loops and their order. */
static void expm2(const double a[2][2], double result[2][2])
{
    const double row0 = fabs(a[0][0]) + fabs(a[0][1]), row1 = fabs(a[1][0]) + fabs(a[1][1]);
    const double norm = row1 > row0 ? row1 : row0;
    int k = 0;
    if (norm > 0) {
        k = (int)ceil(log2(norm)) + 4;
        k = k < 0 ? 0 : k;
    }
    const double s = pow(2.0, (double)-k);
    const double m[2][2] = {{a[0][0] * s, a[0][1] * s}, {a[1][0] * s, a[1][1] * s}};
    double term[2][2] = {{1.0, 0.0}, {0.0, 1.0}}, next[2][2];
    result[0][0] = 1.0, result[0][1] = 0.0, result[1][0] = 0.0, result[1][1] = 1.0;
    for (int n = 1; n < 20; n++) {
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                next[i][j] = (term[i][0] * m[0][j] + term[i][1] * m[1][j]) / (double)n;
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++) {
                term[i][j] = next[i][j];
                result[i][j] = result[i][j] + term[i][j];
            }
    }
    for (int step = 0; step < k; step++) {
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                next[i][j] = result[i][0] * result[0][j] + result[i][1] * result[1][j];
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                result[i][j] = next[i][j];
    }
}

/* indi.py lowpass_filter: (P11, P12, P21, P22, G1, G2) of the ZOH discretization over h. */
static void lowpass_filter(double wn, double zeta, double h, double *coef)
{
    const double a[2][2] = {{0.0, h}, {-wn * wn * h, -2.0 * zeta * wn * h}};
    double E[2][2];
    expm2(a, E);
    const double b2 = wn * wn;
    const double m01 = E[0][1] * b2, m11 = (E[1][1] - 1.0) * b2;
    coef[0] = E[0][0], coef[1] = E[0][1], coef[2] = E[1][0], coef[3] = E[1][1];
    coef[4] = -2.0 * zeta / wn * m01 - m11 / b2;
    coef[5] = m01;
}

/* The filter coefficients of INDILaw._filter: recomputed (and stored) when h changed. */
static int indi_coefficients(const double *P, PyObject *dict, double h, double *coef)
{
    double h_cached;
    if (law_get(dict, N__coef_h, &h_cached) < 0)
        return -1;
    if (h == h_cached) {
        PyObject *stored = PyDict_GetItemWithError(dict, name_object[N__coef]);
        if (stored == NULL && !PyErr_Occurred())
            PyErr_SetString(PyExc_AttributeError, "controller_kernel: the law has no _coef");
        return stored == NULL ? -1 : read_doubles(stored, coef, 6, "_coef");
    }
    lowpass_filter(P[P_FILTER_WN], P[P_FILTER_ZETA], h, coef);
    return (law_set_object(dict, N__coef, new_floats(coef, 6, 1)) < 0 || law_set(dict, N__coef_h, h) < 0) ? -1 : 0;
}

/* A tuple of the inputs' attribute objects (as the Python law stores them), their values in out. */
static PyObject *input_tuple(PyObject *s, const int *names, double *out)
{
    PyObject *tuple = PyTuple_New(3);
    for (int i = 0; tuple != NULL && i < 3; i++) {
        PyObject *value = PyObject_GetAttr(s, name_object[names[i]]);
        if (value == NULL || (out[i] = PyFloat_AsDouble(value), out[i] == -1.0 && PyErr_Occurred())) {
            Py_XDECREF(value);
            Py_CLEAR(tuple);
            break;
        }
        PyTuple_SET_ITEM(tuple, i, value);
    }
    return tuple;
}

static const int POSITIONS[3] = {N_de_m, N_da_m, N_dr_m}, RATES[3] = {N_p, N_q, N_r},
                 ACCELERATIONS[3] = {N_pdot, N_qdot, N_rdot};

/* INDILaw._filter's six inputs: the rate differences (or pdot, qdot, rdot) and the oldest
 * positions of the history after appending today's; _w_prev updated. */
static int indi_signals(const double *P, PyObject *dict, PyObject *s, double h, double *signals)
{
    PyObject *hist = PyDict_GetItemWithError(dict, name_object[N__u_hist]);
    if (hist == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_AttributeError, "controller_kernel: the law has no _u_hist");
        return -1;
    }
    double now[3], w[3], w_prev[3];
    PyObject *positions = input_tuple(s, POSITIONS, now);
    if (positions == NULL || call_method(hist, N_append, positions) < 0) {
        Py_XDECREF(positions);
        return -1;
    }
    Py_DECREF(positions);
    PyObject *oldest = PySequence_GetItem(hist, 0);
    const int read = oldest == NULL ? -1 : read_doubles(oldest, signals + 3, 3, "_u_hist[0]");
    Py_XDECREF(oldest);
    PyObject *rates = read < 0 ? NULL : input_tuple(s, RATES, w);
    if (rates == NULL)
        return -1;
    if (P[P_MEASURED_ACCELERATION] != 0.0) {
        if (inputs_get(s, ACCELERATIONS, signals, 3) < 0) {
            Py_DECREF(rates);
            return -1;
        }
    } else {
        if (law_triple(dict, N__w_prev, w_prev) < 0) {
            Py_DECREF(rates);
            return -1;
        }
        for (int i = 0; i < 3; i++)
            signals[i] = (w[i] - w_prev[i]) / h;
    }
    return law_set_object(dict, N__w_prev, rates);
}

/* The six second-order low-pass filters of INDILaw._filter on the law's xf (a list of six
 * [x1, x2] lists, overwritten in place); wdot0 and u0 are their outputs x1. */
static int indi_filter(PyObject *dict, const double *coef, const double *signals, double *wdot0, double *u0)
{
    PyObject *xf = PyDict_GetItemWithError(dict, name_object[N_xf]);
    if (xf == NULL || !PyList_Check(xf) || PyList_GET_SIZE(xf) != 6) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "controller_kernel: the law's xf must be a list of 6 lists");
        return -1;
    }
    double x1[6];
    for (Py_ssize_t i = 0; i < 6; i++) {
        PyObject *x = PyList_GET_ITEM(xf, i);
        double old[2];
        if (!PyList_Check(x) || read_doubles(x, old, 2, "xf") < 0) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_TypeError, "controller_kernel: the law's xf must be a list of 6 lists");
            return -1;
        }
        const double u = signals[i];
        x1[i] = coef[0] * old[0] + coef[1] * old[1] + coef[4] * u;
        const double x2 = coef[2] * old[0] + coef[3] * old[1] + coef[5] * u;
        PyObject *first = PyFloat_FromDouble(x1[i]);
        if (first == NULL || PyList_SetItem(x, 0, first) < 0 || law_set_list_item(x, 1, x2) < 0)
            return -1;
    }
    for (int i = 0; i < 3; i++)
        wdot0[i] = x1[i], u0[i] = x1[3 + i];
    return (law_set_object(dict, N_wdot0, new_floats(wdot0, 3, 1)) < 0
            || law_set_object(dict, N_u0, new_floats(u0, 3, 1)) < 0) ? -1 : 0;
}

/* INDILaw._surfaces: the filters, the virtual control and the incremental inversion
 * (OnboardModel.condition, inertia_times, solve_lateral). */
static int indi_surfaces(const double *P, PyObject *dict, PyObject *s, const Frame *f, const double *e, double h,
                         double *u)
{
    double coef[6], signals[6], wdot0[3], u0[3], v[3], air[2];
    static const int AIR[2] = {N_V, N_h};
    if (indi_coefficients(P, dict, h, coef) < 0 || indi_signals(P, dict, s, h, signals) < 0
        || indi_filter(dict, coef, signals, wdot0, u0) < 0 || inputs_get(s, AIR, air, 2) < 0)
        return -1;
    virtual_control(P, f, e, v);
    double V = air[0];
    if (V < P[P_V_MIN])
        V = P[P_V_MIN];
    const double qS = 0.5 * isa_density(P + P_RHO0, air[1]) * V * V * P[P_S];
    const double x = v[0] - wdot0[0], y = v[1] - wdot0[1], z = v[2] - wdot0[2];
    const double Ixz = P[P_IXZ];
    const double iL = P[P_IXX] * x - Ixz * z, iM = P[P_IYY] * y, iN = -Ixz * x + P[P_IZZ] * z;
    const double qSb = qS * P[P_B];
    double da, dr;
    solve_lateral(P[P_INDI_L_DA], P[P_INDI_L_DR], P[P_INDI_N_DA], P[P_INDI_N_DR], iL / qSb, iN / qSb, &da, &dr);
    u[0] = u0[0] + iM / (qS * P[P_C]) / P[P_INDI_M_DE];
    u[1] = u0[1] + da;
    u[2] = u0[2] + dr;
    return 0;
}

/* ---------------------------------------------------------------- ANSC (ansc.py) */

enum { NET_P = 8, NET_Q = 6, NET_R = 8, NET_MAX = 8 };     /* units per axis: 2 + 2 len(NETWORK_INPUTS[i]) */
static const int NET_UNITS[3] = {NET_P, NET_Q, NET_R};

/* ansc.py rbf_features of n inputs x: [bias, g(0), g(+e1), g(-e1), ...] (sum() as Python 3.11's). */
static void rbf_features(const double *x, int n, double width, double bias, double *zeta)
{
    const double k = 0.5 / (width * width);
    double r2 = 0.0;
    for (int i = 0; i < n; i++)
        r2 += x[i] * x[i];
    zeta[0] = bias;
    zeta[1] = exp(-k * r2);
    for (int i = 0; i < n; i++) {
        zeta[2 + 2 * i] = exp(-k * (r2 - 2.0 * x[i] + 1.0));
        zeta[3 + 2 * i] = exp(-k * (r2 + 2.0 * x[i] + 1.0));
    }
}

/* ANSCLaw.features: zeta per axis from p, q, r, beta and the filtered commands' rates. */
static void ansc_features(const double *P, const Frame *f, const double *in, double zeta[3][NET_MAX])
{
    const double p = in[S_P] / P[P_NET_P_SCALE], q = in[S_Q] / P[P_NET_Q_SCALE], r = in[S_R] / P[P_NET_R_SCALE];
    const double beta = in[S_BETA] / P[P_NET_BETA_SCALE];
    const double roll[3] = {p, f->pdot_c / P[P_NET_PDOT_SCALE], beta}, pitch[2] = {q, f->qdot_c / P[P_NET_QDOT_SCALE]};
    const double yaw[3] = {r, beta, p};
    rbf_features(roll, 3, P[P_NET_WIDTH], P[P_NET_BIAS], zeta[0]);
    rbf_features(pitch, 2, P[P_NET_WIDTH], P[P_NET_BIAS], zeta[1]);
    rbf_features(yaw, 3, P[P_NET_WIDTH], P[P_NET_BIAS], zeta[2]);
}

/* OnboardModel.accel_terms on the data file's derivatives: a(x) and b(x) (rows p, q, r). */
static void accel_terms(const double *P, double V, double alpha, double beta, double p, double q, double r, double h,
                        double *a, double b[3][3])
{
    const double *d = P + P_DERIVATIVES, *inv = P + P_INERTIA_INVERSE;
    if (V < P[P_V_MIN])
        V = P[P_V_MIN];
    const double qS = 0.5 * isa_density(P + P_RHO0, h) * V * V * P[P_S];
    const double zero[3] = {0.0, 0.0, 0.0};
    double need[3];
    required_moments(P, d, V, alpha, beta, p, q, r, qS, zero, d[E_CMQ] * (q * P[P_C] / V), need);
    const double m[3] = {-need[0], -need[1], -need[2]};
    const double G[3][3] = {{0.0, qS * P[P_B] * d[E_CLDA], qS * P[P_B] * d[E_CLDR]},
                            {qS * P[P_C] * d[E_CMDE], 0.0, 0.0},
                            {0.0, qS * P[P_B] * d[E_CNDA], qS * P[P_B] * d[E_CNDR]}};
    for (int i = 0; i < 3; i++) {
        a[i] = 0.0 + inv[3 * i] * m[0] + inv[3 * i + 1] * m[1] + inv[3 * i + 2] * m[2];
        for (int j = 0; j < 3; j++)
            b[i][j] = 0.0 + inv[3 * i] * G[0][j] + inv[3 * i + 1] * G[1][j] + inv[3 * i + 2] * G[2][j];
    }
}

/* A law attribute that must be a list of n floats (read into out when out is not NULL). */
static PyObject *law_list(PyObject *dict, int name, Py_ssize_t n, double *out)
{
    PyObject *list = PyDict_GetItemWithError(dict, name_object[name]);
    if (list == NULL || !PyList_Check(list) || PyList_GET_SIZE(list) != n) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_TypeError, "controller_kernel: the law's %s must be a list of %zd", NAME_TEXT[name], n);
        return NULL;
    }
    return (out != NULL && read_doubles(list, out, n, NAME_TEXT[name]) < 0) ? NULL : list;
}

/* The sliding and network terms and the pseudo-controls nu of ANSCLaw._surfaces (nu_s and
 * nu_nn overwritten in place, s and nu new lists, as the Python law). */
static int ansc_pseudo_controls(const double *P, PyObject *dict, const Frame *f, const double *e,
                                double zeta[3][NET_MAX], double weights[3][NET_MAX], double *sv, double *nu,
                                double *nu_nn)
{
    PyObject *nu_s_list = law_list(dict, N_nu_s, 3, NULL), *nu_nn_list = law_list(dict, N_nu_nn, 3, NULL);
    if (nu_s_list == NULL || nu_nn_list == NULL)
        return -1;
    const double ff[3] = {f->pdot_c, f->qdot_c, 0.0};
    const int on = P[P_ANSC_COMPENSATION] != 0.0;
    for (int i = 0; i < 3; i++) {
        const double *G = P + P_ANSC_GAINS + 6 * i;      /* K, h, eps */
        sv[i] = -e[i];
        double nu_s = 0.0, network = 0.0;
        if (on) {
            const double x = sv[i] / G[2];
            nu_s = -G[1] * (x < -1.0 ? -1.0 : x > 1.0 ? 1.0 : x);
            double sum = 0.0;
            for (int k = 0; k < NET_UNITS[i]; k++)
                sum += weights[i][k] * zeta[i][k];
            network = -sum;
        }
        nu_nn[i] = network;
        if (law_set_list_item(nu_s_list, i, nu_s) < 0 || law_set_list_item(nu_nn_list, i, network) < 0)
            return -1;
        nu[i] = ff[i] - G[0] * sv[i] + nu_s + network;
    }
    return (law_set_object(dict, N_s, new_floats(sv, 3, 0)) < 0 || law_set_object(dict, N_nu, new_floats(nu, 3, 0)) < 0)
               ? -1 : 0;
}

/* The network weights (a list of three lists) into w, or back from w (write 1). */
static int ansc_weights(PyObject *dict, double w[3][NET_MAX], int write)
{
    PyObject *all = law_list(dict, N_weights, 3, NULL);
    if (all == NULL)
        return -1;
    for (int i = 0; i < 3; i++) {
        PyObject *list = PyList_GET_ITEM(all, i);
        if (!PyList_Check(list) || PyList_GET_SIZE(list) != NET_UNITS[i]) {
            PyErr_SetString(PyExc_TypeError, "controller_kernel: the law's weights must be lists of 8, 6, 8");
            return -1;
        }
        for (int k = 0; k < NET_UNITS[i]; k++) {
            if (write ? law_set_list_item(list, k, w[i][k]) < 0
                      : (w[i][k] = PyFloat_AsDouble(PyList_GET_ITEM(list, k)), w[i][k] == -1.0 && PyErr_Occurred()))
                return -1;
        }
    }
    return 0;
}

/* An attribute of the instance dict `dict` (a borrowed reference; NULL with an exception set). */
static PyObject *dict_item(PyObject *dict, int name)
{
    PyObject *value = PyDict_GetItemWithError(dict, name_object[name]);
    if (value == NULL && !PyErr_Occurred())
        PyErr_Format(PyExc_AttributeError, "controller_kernel: no attribute %s", NAME_TEXT[name]);
    return value;
}

/* a and b as the Python law's lists (a list of 3, a list of 3 lists of 3). */
static PyObject *model_lists(const double *a, double b[3][3], PyObject **b_list)
{
    *b_list = PyList_New(3);
    for (int i = 0; *b_list != NULL && i < 3; i++) {
        PyObject *row = new_floats(b[i], 3, 0);
        if (row == NULL)
            Py_CLEAR(*b_list);
        else
            PyList_SET_ITEM(*b_list, i, row);
    }
    return *b_list == NULL ? NULL : new_floats(a, 3, 0);
}

/* RateDifference.update of the inversion error: (w - previous) / h into wdot, 1 if there was a
 * previous sample, 0 if not; previous becomes list(w). */
static int rate_difference(PyObject *difference, PyObject *s, double h, double *wdot)
{
    PyObject *dict = PyObject_GenericGetDict(difference, NULL);
    if (dict == NULL)
        return -1;
    double w[3], before[3];
    PyObject *previous = dict_item(dict, N_previous), *rates = input_tuple(s, RATES, w);
    PyObject *list = rates == NULL ? NULL : PySequence_List(rates);
    Py_XDECREF(rates);
    int status = (previous == NULL || list == NULL) ? -1 : previous == Py_None ? 0 : 1;
    if (status == 1 && read_doubles(previous, before, 3, "previous") < 0)
        status = -1;
    if (status >= 0 && law_set_object(dict, N_previous, list) < 0)
        status = -1;
    else if (status < 0)
        Py_XDECREF(list);
    for (int i = 0; status == 1 && i < 3; i++)
        wdot[i] = (w[i] - before[i]) / h;
    Py_DECREF(dict);
    return status;
}

/* The previous step's (u_m, a, b) out of InversionError._prev into u0, a0, b0. */
static int inversion_previous(PyObject *prev, double *u0, double *a0, double b0[3][3])
{
    if (!PyTuple_Check(prev) || PyTuple_GET_SIZE(prev) != 3) {
        PyErr_SetString(PyExc_TypeError, "controller_kernel: InversionError._prev must be (u_m, a, b)");
        return -1;
    }
    PyObject *b = PyTuple_GET_ITEM(prev, 2);
    if (read_doubles(PyTuple_GET_ITEM(prev, 0), u0, 3, "_prev u_m") < 0
        || read_doubles(PyTuple_GET_ITEM(prev, 1), a0, 3, "_prev a") < 0 || !PyList_Check(b) || PyList_GET_SIZE(b) != 3) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "controller_kernel: InversionError._prev b must be 3 lists");
        return -1;
    }
    for (int i = 0; i < 3; i++)
        if (read_doubles(PyList_GET_ITEM(b, i), b0[i], 3, "_prev b") < 0)
            return -1;
    return 0;
}

/* InversionError.update: Delta of the step that ended now into delta (1), or 0 at the first
 * calls; its state (_difference, _prev, delta) updated as the Python object's. */
static int inversion_error(PyObject *error, PyObject *s, const double *a, double b[3][3], double h, double *delta)
{
    PyObject *dict = PyObject_GenericGetDict(error, NULL);
    if (dict == NULL)
        return -1;
    double wdot[3], u_m[3], u0[3], a0[3], b0[3][3];
    PyObject *difference = dict_item(dict, N__difference);
    int status = difference == NULL ? -1 : rate_difference(difference, s, h, wdot);
    PyObject *positions = status < 0 ? NULL : input_tuple(s, POSITIONS, u_m), *b_list = NULL;
    PyObject *a_list = positions == NULL ? NULL : model_lists(a, b, &b_list);
    PyObject *prev = a_list == NULL ? NULL : dict_item(dict, N__prev);
    if (prev == NULL) {
        Py_XDECREF(positions), Py_XDECREF(a_list), Py_XDECREF(b_list);
        Py_DECREF(dict);
        return -1;
    }
    Py_INCREF(prev);
    if (status == 1 && prev != Py_None && inversion_previous(prev, u0, a0, b0) < 0)
        status = -1;
    PyObject *now = PyTuple_Pack(3, positions, a_list, b_list);
    Py_DECREF(positions), Py_DECREF(a_list), Py_DECREF(b_list);
    if (law_set_object(dict, N__prev, now) < 0)
        status = -1;
    if (status == 1 && prev != Py_None) {
        for (int i = 0; i < 3; i++) {
            double sum = 0.0;
            for (int j = 0; j < 3; j++)
                sum += (b0[i][j] + b[i][j]) * u0[j];
            delta[i] = wdot[i] - (0.5 * (a0[i] + a[i]) + 0.5 * sum);
        }
        if (law_set_object(dict, N_delta, new_floats(delta, 3, 1)) < 0)
            status = -1;
    } else if (status == 1) {
        status = 0;
    }
    Py_DECREF(prev);
    Py_DECREF(dict);
    return status;
}

/* ANSCLaw._prediction_errors: eps = Delta + nu_nn (prediction_error), zeros when composite
 * learning is off or before the first complete step. */
static int ansc_prediction_errors(const double *P, PyObject *dict, PyObject *s, const double *a, double b[3][3],
                                  double h, const double *nu_nn, double *eps)
{
    eps[0] = eps[1] = eps[2] = 0.0;
    if (P[P_ANSC_COMPOSITE] == 0.0)
        return 0;
    PyObject *error = dict_item(dict, N_inversion_error);
    double delta[3];
    const int status = error == NULL ? -1 : inversion_error(error, s, a, b, h, delta);
    if (status <= 0)
        return status;
    for (int i = 0; i < 3; i++)
        eps[i] = delta[i] + nu_nn[i];
    return law_set_object(dict, N_prediction_error, new_floats(eps, 3, 0));
}

/* ANSCLaw._learn with weight_update: each axis's Euler step, frozen while its surface is
 * beyond a limit and the update would push it further. */
static void ansc_learn(const double *P, double zeta[3][NET_MAX], const double *sv, const double *eps, const double *u,
                       double b[3][3], double h, double weights[3][NET_MAX])
{
    const double width = P[P_ANSC_EPS_DEAD];
    for (int i = 0; i < 3; i++) {
        const double *G = P + P_ANSC_GAINS + 6 * i, gamma = G[3], eta = G[4], k_eps = G[5], si = sv[i];
        const double x = eps[i], eps_i = x > width ? x - width : x < -width ? x + width : 0.0;
        const double lo = P[P_AXIS_LIMITS + 2 * i], hi = P[P_AXIS_LIMITS + 2 * i + 1];
        const int j = (int)P[P_AXIS_SURFACES + i];
        const double excess = u[j] > hi ? u[j] - hi : u[j] < lo ? u[j] - lo : 0.0;
        if (excess != 0.0) {
            const double drive = si + k_eps * eps_i, sign = drive > 0.0 ? 1.0 : drive < 0.0 ? -1.0 : 0.0;
            const double d_surface = -gamma * sign / b[i][j];
            if (d_surface * excess > 0.0)
                continue;
        }
        const double g = gamma * h, leak = eta * fabs(si), drive = si + k_eps * eps_i;
        for (int k = 0; k < NET_UNITS[i]; k++)
            weights[i][k] += g * (zeta[i][k] * drive - leak * weights[i][k]);
    }
}

/* ANSCLaw._surfaces: the pseudo-controls, the inversion of the data file's model, the learning. */
static int ansc_surfaces(const double *P, PyObject *dict, PyObject *s, const Frame *f, const double *in,
                         const double *e, double h, double *u)
{
    double zeta[3][NET_MAX], weights[3][NET_MAX], sv[3], nu[3], nu_nn[3], a[3], b[3][3], eps[3], air[2];
    static const int AIR[2] = {N_alpha, N_h};
    const int on = P[P_ANSC_COMPENSATION] != 0.0;
    if (on) {
        ansc_features(P, f, in, zeta);
        if (ansc_weights(dict, weights, 0) < 0)
            return -1;
    }
    if (ansc_pseudo_controls(P, dict, f, e, zeta, weights, sv, nu, nu_nn) < 0 || inputs_get(s, AIR, air, 2) < 0)
        return -1;
    accel_terms(P, in[S_V], air[0], in[S_BETA], in[S_P], in[S_Q], in[S_R], air[1], a, b);
    solve_lateral(b[0][1], b[0][2], b[2][1], b[2][2], nu[0] - a[0], nu[2] - a[2], &u[1], &u[2]);
    u[0] = (nu[1] - a[1]) / b[1][0];
    if (!on)
        return 0;
    if (ansc_prediction_errors(P, dict, s, a, b, h, nu_nn, eps) < 0)
        return -1;
    ansc_learn(P, zeta, sv, eps, u, b, h, weights);
    return ansc_weights(dict, weights, 1);
}

/* --- SAMILaw (sami.py, sami_prediction.py): the adaptation and the inversion. Sums over the
 * surfaces run in SUM_ORDER (P_SAMI_ORDER) from 0.0, as Python 3.11's sum() of floats. */

/* Three floats of an object's attribute (a list or tuple of 3) into out. */
static int attribute_triple(PyObject *dict, int name, double *out)
{
    PyObject *value = dict_item(dict, name);
    return value == NULL ? -1 : read_doubles(value, out, 3, NAME_TEXT[name]);
}

/* A 3x3 list of lists (SAMI's C_a, the measurement's _b_prev) into out. */
static int read_matrix(PyObject *rows, double out[3][3], const char *what)
{
    if (!PyList_Check(rows) || PyList_GET_SIZE(rows) != 3) {
        PyErr_Format(PyExc_TypeError, "controller_kernel: %s must be a list of 3 lists", what);
        return -1;
    }
    for (int i = 0; i < 3; i++)
        if (read_doubles(PyList_GET_ITEM(rows, i), out[i], 3, what) < 0)
            return -1;
    return 0;
}

/* The instance dict of the law's attribute `name` (a new reference; NULL with an exception set). */
static PyObject *member_dict(PyObject *dict, int name)
{
    PyObject *member = dict_item(dict, name);
    return member == NULL ? NULL : PyObject_GenericGetDict(member, NULL);
}

/* The adapted parameters of sami.py Adaptation (C_a rows, D, E: the object's lists). */
typedef struct {
    PyObject *dict, *C, *D, *E;
    double c[3][3], d[3], e[3];
} Adaptation;

static int adaptation_open(PyObject *law_dict, Adaptation *ad)
{
    ad->dict = member_dict(law_dict, N_adaptation);
    if (ad->dict == NULL)
        return -1;
    ad->C = law_list(ad->dict, N_C, 3, NULL);
    ad->D = ad->C ? law_list(ad->dict, N_D, 3, ad->d) : NULL;
    ad->E = ad->D ? law_list(ad->dict, N_E, 3, ad->e) : NULL;
    if (ad->E == NULL || read_matrix(ad->C, ad->c, "Adaptation.C") < 0) {
        Py_DECREF(ad->dict);
        return -1;
    }
    return 0;
}

/* Write C_a, D, E back into the adaptation's lists (changed: the update laws ran); close. */
static int adaptation_close(Adaptation *ad, int changed)
{
    int status = 0;
    for (int i = 0; changed && status == 0 && i < 3; i++) {
        PyObject *row = PyList_GET_ITEM(ad->C, i);
        for (int k = 0; status == 0 && k < 3; k++)
            status = law_set_list_item(row, k, ad->c[i][k]);
        if (status == 0)
            status = (law_set_list_item(ad->D, i, ad->d[i]) < 0 || law_set_list_item(ad->E, i, ad->e[i]) < 0) ? -1 : 0;
    }
    Py_DECREF(ad->dict);
    return status;
}

/* onboard_model.py solve3: x with m x = v (Cramer's rule), NaN if m is singular. */
static void solve3(double m[3][3], const double *v, double *x)
{
    const double a = m[0][0], b = m[0][1], c = m[0][2], d = m[1][0], e = m[1][1], f = m[1][2];
    const double g = m[2][0], h = m[2][1], i = m[2][2];
    const double co0 = e * i - f * h, co1 = f * g - d * i, co2 = d * h - e * g;
    const double det = a * co0 + b * co1 + c * co2;
    if (det == 0.0) {
        x[0] = x[1] = x[2] = NAN;
        return;
    }
    x[0] = (v[0] * co0 + v[1] * (c * h - b * i) + v[2] * (b * f - c * e)) / det;
    x[1] = (v[0] * co1 + v[1] * (a * i - c * g) + v[2] * (c * d - a * f)) / det;
    x[2] = (v[0] * co2 + v[1] * (b * g - a * h) + v[2] * (a * e - b * d)) / det;
}

static int all_finite(const double *v)
{
    return fabs(v[0]) < INFINITY && fabs(v[1]) < INFINITY && fabs(v[2]) < INFINITY;
}

/* SAMILaw._known_forcing: y_known (the law's list) stepped over h, _w_r_prev the commands now. */
static int sami_known_forcing(const double *P, PyObject *dict, const Frame *f, double b[3][3], const double *D,
                              const double *u, const double *unlimited, double h, double *y_known)
{
    const double *o = P + P_SAMI_ORDER, *kh = P + P_SAMI_KH;
    double du[3] = {0.0, 0.0, 0.0}, prev[3];
    const double w_r[3] = {f->p_c, f->q_c, f->r_c};
    if (P[P_SAMI_HEDGE] != 0.0)
        for (int j = 0; j < 3; j++)
            du[j] = D[j] * (u[j] - unlimited[j]);
    PyObject *stored = dict_item(dict, N__w_r_prev), *list = law_list(dict, N_y_known, 3, y_known);
    if (stored == NULL || list == NULL)
        return -1;
    if (stored == Py_None)
        prev[0] = w_r[0], prev[1] = w_r[1], prev[2] = w_r[2];
    else if (read_doubles(stored, prev, 3, "_w_r_prev") < 0)
        return -1;
    const double feedforward_missing = P[P_FEEDFORWARD] != 0.0 ? 0.0 : 1.0;
    const double missing[3] = {feedforward_missing, feedforward_missing, 1.0};
    const int j0 = (int)o[0], j1 = (int)o[1], j2 = (int)o[2];
    for (int i = 0; i < 3; i++) {
        const double fe = exp(-kh[i] * h);
        const double drive = (0.0 + b[i][j0] * du[j0] + b[i][j1] * du[j1] + b[i][j2] * du[j2])
                             - missing[i] * (w_r[i] - prev[i]) / h;
        y_known[i] = fe * y_known[i] + (1.0 - fe) / kh[i] * drive;
        if (law_set_list_item(list, i, y_known[i]) < 0)
            return -1;
    }
    return law_set_object(dict, N__w_r_prev, new_floats(w_r, 3, 1));
}

/* ServoLag.step of the law's servo (step 0: not stepped): flown the positions the airframe
 * flew over the step that ended now (previous, or the one before the step with
 * prediction_delay 0), position the newest. */
static int sami_servo(const double *P, PyObject *law_dict, const double *u, double h, int step, double *flown,
                      double *position)
{
    PyObject *dict = member_dict(law_dict, N_servo);
    if (dict == NULL)
        return -1;
    double previous[3], x[3], h_cached, g;
    PyObject *x_list = dict_item(dict, N_position);
    int status = (x_list == NULL || attribute_triple(dict, N_previous, previous) < 0
                  || read_doubles(x_list, x, 3, "position") < 0) ? -1 : 0;
    for (int j = 0; status == 0 && j < 3; j++)
        flown[j] = (step && P[P_SAMI_PREDICTION_DELAY] == 0.0) ? x[j] : previous[j], position[j] = x[j];
    if (status == 0 && step) {
        status = (law_get(dict, N__h, &h_cached) < 0 || law_get(dict, N__g, &g) < 0) ? -1 : 0;
        if (status == 0 && h != h_cached) {
            g = 1.0 - exp(-P[P_SAMI_SERVO_BANDWIDTH] * h);
            status = (law_set(dict, N__h, h) < 0 || law_set(dict, N__g, g) < 0) ? -1 : 0;
        }
        for (int j = 0; status == 0 && j < 3; j++)
            position[j] = x[j] + g * (u[j] - x[j]);
        if (status == 0) {
            Py_INCREF(x_list);          /* law_set_object releases it */
            if (law_set_object(dict, N_previous, x_list) < 0
                || law_set_object(dict, N_position, new_floats(position, 3, 0)) < 0)
                status = -1;
        }
    }
    Py_DECREF(dict);
    return status;
}

/* AccelerationMeasurement.step's rate difference and mid-step model terms (measured_acceleration false). */
static int sami_rate_difference(PyObject *dict, const double *w, const double *a, double b[3][3], double h,
                                double *wdot, double *a_m, double b_m[3][3])
{
    PyObject *ddict = member_dict(dict, N__difference);
    if (ddict == NULL)
        return -1;
    double before[3] = {w[0], w[1], w[2]}, a_prev[3], b_prev[3][3];
    PyObject *previous = dict_item(ddict, N_previous);
    int status = previous == NULL ? -1 : 0;
    if (status == 0 && previous != Py_None && read_doubles(previous, before, 3, "previous") < 0)
        status = -1;
    if (status == 0 && law_set_object(ddict, N_previous, new_floats(w, 3, 0)) < 0)
        status = -1;
    Py_DECREF(ddict);
    const int primed = status < 0 ? -1 : law_truth(dict, N__primed);
    PyObject *b_stored = primed > 0 ? dict_item(dict, N__b_prev) : NULL;
    if (primed < 0 || (primed && (b_stored == NULL || attribute_triple(dict, N__a_prev, a_prev) < 0
                                  || read_matrix(b_stored, b_prev, "_b_prev") < 0)))
        return -1;
    for (int i = 0; i < 3; i++) {
        wdot[i] = (w[i] - before[i]) / h;
        for (int j = 0; j < 3; j++) {
            const double bp = primed ? b_prev[i][j] : b[i][j];
            b_m[i][j] = 0.5 * (b[i][j] + bp);
        }
        a_m[i] = 0.5 * (a[i] + (primed ? a_prev[i] : a[i]));
    }
    PyObject *b_list, *a_list = model_lists(a, b, &b_list);
    if (a_list == NULL)
        return -1;
    Py_INCREF(Py_True);
    return (law_set_object(dict, N__a_prev, a_list) < 0 || law_set_object(dict, N__b_prev, b_list) < 0
            || law_set_object(dict, N__primed, Py_True) < 0) ? -1 : 0;
}

/* AccelerationMeasurement._filter: the low-pass states (_filtered) on wdot, a_m, flown, in place. */
static int sami_filter(PyObject *dict, double g, double *wdot, double *a_m, double *flown)
{
    double *signal[3] = {wdot, a_m, flown}, state[3][3];
    PyObject *stored = dict_item(dict, N__filtered);
    if (stored == NULL)
        return -1;
    const int fresh = stored == Py_None;
    for (int n = 0; fresh && n < 3; n++)
        for (int i = 0; i < 3; i++)
            state[n][i] = signal[n][i];
    if (!fresh && read_matrix(stored, state, "_filtered") < 0)
        return -1;
    for (int n = 0; n < 3; n++)
        for (int i = 0; i < 3; i++) {
            state[n][i] += g * (signal[n][i] - state[n][i]);
            signal[n][i] = state[n][i];
        }
    if (fresh) {
        PyObject *rows, *first = model_lists(state[0], state, &rows);
        Py_XDECREF(first);
        return law_set_object(dict, N__filtered, rows);
    }
    for (int n = 0; n < 3; n++)
        for (int i = 0; i < 3; i++)
            if (law_set_list_item(PyList_GET_ITEM(stored, n), i, state[n][i]) < 0)
                return -1;
    return 0;
}

/* AccelerationMeasurement.measured / step: wdot, the model terms a_m, b_m, flown (filtered in place). */
static int sami_measurement(const double *P, PyObject *law_dict, PyObject *s, const double *in, const double *a,
                            double b[3][3], double h, double *wdot, double *a_m, double b_m[3][3], double *flown)
{
    static const int ACCELERATIONS[3] = {N_pdot, N_qdot, N_rdot};
    PyObject *dict = member_dict(law_dict, N_measurement);
    if (dict == NULL)
        return -1;
    double h_cached, gf;
    int status;
    if (P[P_SAMI_MEASURED_ACCELERATION] != 0.0) {
        status = inputs_get(s, ACCELERATIONS, wdot, 3);
        for (int i = 0; i < 3; i++) {
            a_m[i] = a[i];
            for (int j = 0; j < 3; j++)
                b_m[i][j] = b[i][j];
        }
    } else {
        const double w[3] = {in[S_P], in[S_Q], in[S_R]};
        status = sami_rate_difference(dict, w, a, b, h, wdot, a_m, b_m);
    }
    if (status == 0)
        status = (law_get(dict, N__h, &h_cached) < 0 || law_get(dict, N__gf, &gf) < 0) ? -1 : 0;
    if (status == 0 && h != h_cached) {
        const double bandwidth = P[P_SAMI_FILTER_BANDWIDTH];
        gf = bandwidth > 0.0 ? 1.0 - exp(-bandwidth * h) : 1.0;
        status = (law_set(dict, N__h, h) < 0 || law_set(dict, N__gf, gf) < 0) ? -1 : 0;
    }
    if (status == 0 && gf < 1.0)
        status = sami_filter(dict, gf, wdot, a_m, flown);
    Py_DECREF(dict);
    return status;
}

/* Adaptation.predict: C_a A + B (D u + E) for positions u. */
static void sami_predict(const double *P, const Adaptation *ad, const double *a, double b[3][3], const double *u,
                         double *predicted)
{
    const double *o = P + P_SAMI_ORDER;
    double applied[3];
    for (int j = 0; j < 3; j++)
        applied[j] = ad->d[j] * u[j] + ad->e[j];
    for (int i = 0; i < 3; i++) {
        double sum = 0.0;
        for (int k = 0; k < 3; k++) {
            const int j = (int)o[k];
            sum += ad->c[i][k] * a[k] + b[i][j] * applied[j];
        }
        predicted[i] = sum;
    }
}

/* The weighted errors of one update: w with its regressors A, B, u. */
typedef struct {
    double w[3];
    const double *a, *u;
    double (*b)[3];
} Term;

/* Adaptation._step: the Euler step of the laws on `terms` with the projections. */
static void sami_euler(const double *P, Adaptation *ad, const Term *terms, int n, double h)
{
    double grad_c[3][3] = {{0.0}}, grad_d[3] = {0.0, 0.0, 0.0}, grad_e[3] = {0.0, 0.0, 0.0};
    for (int t = 0; t < n; t++) {
        const double *w = terms[t].w, *a = terms[t].a, *u = terms[t].u;
        double (*b)[3] = terms[t].b;
        for (int j = 0; j < 3; j++) {
            const double btw = b[0][j] * w[0] + b[1][j] * w[1] + b[2][j] * w[2];
            grad_d[j] += btw * u[j];
            grad_e[j] += btw;
        }
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++)
                grad_c[i][k] += w[i] * a[k];
    }
    const double bound = P[P_SAMI_CA_BOUND], gc = P[P_SAMI_GAMMA_CA] * h;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            const double one = i == k ? 1.0 : 0.0, c = ad->c[i][k] + gc * grad_c[i][k];
            ad->c[i][k] = c < one - bound ? one - bound : c > one + bound ? one + bound : c;
        }
    for (int j = 0; j < 3; j++) {
        const double d = ad->d[j] + h * P[P_SAMI_GAMMA_D + j] * grad_d[j];
        ad->d[j] = d < P[P_SAMI_D_MIN] ? P[P_SAMI_D_MIN] : d > P[P_SAMI_D_MAX] ? P[P_SAMI_D_MAX] : d;
        const double lo = P[P_SAMI_E_LIMITS + 2 * j], hi = P[P_SAMI_E_LIMITS + 2 * j + 1];
        const double e = ad->e[j] + h * P[P_SAMI_GAMMA_E + j] * grad_e[j];
        ad->e[j] = e < lo ? lo : e > hi ? hi : e;
    }
}

/* The prediction term of Adaptation.update (eps radially shrunk, R eps scaled): 1 if it adds one. */
static int sami_prediction_term(const double *P, const double *eps, double h, Term *term)
{
    const double *o = P + P_SAMI_ORDER, *g = P + P_SAMI_GAMMA_E, zone = P[P_SAMI_DEAD_ZONE_PREDICTION];
    const double norm = sqrt(0.0 + eps[0] * eps[0] + eps[1] * eps[1] + eps[2] * eps[2]);
    double ez[3] = {0.0, 0.0, 0.0}, m[3][3], r_eps[3];
    if (!(norm <= zone)) {
        const double scale = 1.0 - zone / norm;
        for (int i = 0; i < 3; i++)
            ez[i] = scale * eps[i];
    }
    if (!(ez[0] != 0.0 || ez[1] != 0.0 || ez[2] != 0.0))
        return 0;
    const double *u = term->u, inverse_h = 1.0 / h, rate = P[P_SAMI_PREDICTION_RATE];
    double u2 = 0.0;
    for (int n = 0; n < 3; n++)
        u2 += u[(int)o[n]] * u[(int)o[n]];
    const double k = (inverse_h < rate ? inverse_h : rate) / (1.0 + u2 / P[P_SAMI_U_REF2]);
    for (int i = 0; i < 3; i++)
        for (int kk = 0; kk < 3; kk++) {
            double sum = 0.0;
            for (int n = 0; n < 3; n++) {
                const int j = (int)o[n];
                sum += term->b[i][j] * g[j] * term->b[kk][j];
            }
            m[i][kk] = sum;
        }
    solve3(m, ez, r_eps);
    if (!all_finite(r_eps))
        return 0;
    for (int i = 0; i < 3; i++)
        term->w[i] = k * r_eps[i];
    return 1;
}

/* Adaptation.update: the tracking term (unless frozen) and the prediction term (prediction
 * not NULL: its a, b, u set, eps in its w); 1 if the update laws ran. */
static int sami_update(const double *P, Adaptation *ad, int frozen, const double *y, const double *a,
                       double b[3][3], const double *u, double h, Term *prediction)
{
    Term terms[2];
    int n = 0;
    if (!frozen) {
        const double zone[3] = {P[P_SAMI_DEAD_ZONE], P[P_SAMI_DEAD_ZONE], P[P_SAMI_DEAD_ZONE_R]};
        double yz[3];
        for (int i = 0; i < 3; i++)
            yz[i] = y[i] > zone[i] ? y[i] - zone[i] : y[i] < -zone[i] ? y[i] + zone[i] : 0.0;
        if (yz[0] != 0.0 || yz[1] != 0.0 || yz[2] != 0.0) {
            for (int i = 0; i < 3; i++)
                terms[n].w[i] = P[P_SAMI_WEIGHT + i] * yz[i];
            terms[n].a = a, terms[n].b = b, terms[n].u = u;
            n++;
        }
    }
    if (prediction != NULL) {
        terms[n] = *prediction;
        if (sami_prediction_term(P, prediction->w, h, &terms[n]))
            n++;
    }
    if (n > 0)
        sami_euler(P, ad, terms, n, h);
    return n > 0;
}

/* SAMILaw._saturated: last step's unlimited command beyond a position limit. */
static int sami_saturated(const double *P, const double *unlimited)
{
    for (int j = 0; j < 3; j++)
        if (unlimited[j] < P[P_DE_LO + 2 * j] || unlimited[j] > P[P_DE_HI + 2 * j])
            return 1;
    return 0;
}

/* SAMILaw._adapt: the known forcing removed from y, the servo, the prediction error, the
 * update laws; 1 if C_a, D, E changed, -1 on error. */
static int sami_adapt(const double *P, PyObject *dict, PyObject *s, const Frame *f, const double *in,
                      const double *a, double b[3][3], double *y, double h, Adaptation *ad)
{
    static const int COMMANDS[3] = {N_de, N_da, N_dr};
    double u[3], unlimited[3], y_known[3], flown[3], position[3], a_m[3], b_m[3][3], predicted[3];
    for (int j = 0; j < 3; j++)
        if (law_get(dict, COMMANDS[j], &u[j]) < 0)
            return -1;
    if (attribute_triple(dict, N__unlimited, unlimited) < 0
        || sami_known_forcing(P, dict, f, b, ad->d, u, unlimited, h, y_known) < 0)
        return -1;
    for (int i = 0; i < 3; i++)
        y[i] = y[i] - y_known[i];
    const int frozen = P[P_SAMI_FREEZE] != 0.0 && sami_saturated(P, unlimited);
    PyObject *flag = frozen ? Py_True : Py_False;
    Py_INCREF(flag);
    const int prediction = P[P_SAMI_PREDICTION] != 0.0, regressor = P[P_SAMI_SERVO_REGRESSOR] != 0.0;
    if (law_set_object(ad->dict, N_frozen, flag) < 0
        || sami_servo(P, dict, u, h, prediction || regressor, flown, position) < 0)
        return -1;
    Term term;
    if (prediction) {
        if (sami_measurement(P, dict, s, in, a, b, h, term.w, a_m, b_m, flown) < 0)
            return -1;
        sami_predict(P, ad, a_m, b_m, flown, predicted);
        for (int i = 0; i < 3; i++)
            term.w[i] = term.w[i] - predicted[i];
        if (law_set_object(dict, N_eps, new_floats(term.w, 3, 0)) < 0)
            return -1;
        term.a = a_m, term.b = b_m, term.u = flown;
    }
    return sami_update(P, ad, frozen, y, a, b, regressor ? position : u, h, prediction ? &term : NULL);
}

/* Adaptation.command: u = D^-1 (B^-1 (psi - C_a A) - E), B's columns in SUM_ORDER; 1 if finite. */
static int sami_command(const double *P, const Adaptation *ad, const double *psi, const double *a, double b[3][3],
                        double *u)
{
    const double *o = P + P_SAMI_ORDER;
    double rhs[3], m[3][3], z[3];
    for (int i = 0; i < 3; i++) {
        rhs[i] = psi[i] - (0.0 + ad->c[i][0] * a[0] + ad->c[i][1] * a[1] + ad->c[i][2] * a[2]);
        for (int n = 0; n < 3; n++)
            m[i][n] = b[i][(int)o[n]];
    }
    solve3(m, rhs, z);
    for (int n = 0; n < 3; n++) {
        const int j = (int)o[n];
        u[j] = (z[n] - ad->e[j]) / ad->d[j];
    }
    return all_finite(u);
}

/* SAMILaw._surfaces: y, the adaptation, psi, the inversion with the adapted parameters. */
static int sami_surfaces(const double *P, PyObject *dict, PyObject *s, const Frame *f, const double *in,
                         const double *e, double h, double *u)
{
    static const int AIR[2] = {N_alpha, N_h};
    const double *lam = P + P_SAMI_LAM;
    double air[2], a[3], b[3][3], y[3], psi[3];
    if (inputs_get(s, AIR, air, 2) < 0)
        return -1;
    accel_terms(P, in[S_V], air[0], in[S_BETA], in[S_P], in[S_Q], in[S_R], air[1], a, b);
    y[0] = -(e[0] + lam[0] * f->i_p);
    y[1] = -(e[1] + lam[1] * f->i_q);
    y[2] = -(e[2] + lam[2] * f->i_r);
    Adaptation ad;
    if (law_set_object(dict, N_y, new_floats(y, 3, 0)) < 0 || adaptation_open(dict, &ad) < 0)
        return -1;
    const int changed = P[P_SAMI_ADAPT] != 0.0 ? sami_adapt(P, dict, s, f, in, a, b, y, h, &ad) : 0;
    if (adaptation_close(&ad, changed > 0) < 0 || changed < 0)
        return -1;
    virtual_control(P, f, e, psi);
    if (!sami_command(P, &ad, psi, a, b, u))
        return law_triple(dict, N__cmd, u);
    return (law_set_object(dict, N__unlimited, new_floats(u, 3, 0)) < 0
            || law_set_object(dict, N__cmd, new_floats(u, 3, 1)) < 0) ? -1 : 0;
}

/* The unlimited surfaces u of the law's _surfaces (PI, ANDI, INDI, ANSC or SAMI). */
static int law_surfaces(const double *P, PyObject *law, PyObject *dict, PyObject *s, Frame *f, const double *in,
                        const double *e, double t, double h, double *u)
{
    if (P[P_LAW] == LAW_INDI)
        return indi_surfaces(P, dict, s, f, e, h, u);
    if (P[P_LAW] == LAW_ANSC)
        return ansc_surfaces(P, dict, s, f, in, e, h, u);
    if (P[P_LAW] == LAW_SAMI)
        return sami_surfaces(P, dict, s, f, in, e, h, u);
    const int engaged = P[P_LAW] == LAW_ANDI ? andi_engagement(P, law, dict, f, t) : 0;
    if (engaged < 0)
        return -1;
    if (engaged)
        return andi_surfaces(P, dict, s, f, e, u);
    pi_surfaces(P, f, in[S_DE_TRIM], e, u);
    return 0;
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "step(params, law, s, t, h)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "controller_kernel");
    double th[2];
    if (P == NULL || read_arguments(args + 3, th, 2) < 0)
        return NULL;
    PyObject *law = args[1], *s = args[2];
    const double t = th[0], h = th[1];
    PyObject *dict = PyObject_GenericGetDict(law, NULL);
    if (dict == NULL)
        return NULL;
    Frame f;
    double g[2], in[S_COUNT], e[4], u[3], sign[3];
    int status = frame_begin(P, law, dict, s, h, g);
    if (status == 0)
        status = (frame_read(dict, &f) < 0 || inputs_get(s, STEP_INPUTS, in, S_COUNT) < 0) ? -1 : 0;
    if (status == 0) {
        frame_errors(P, &f, in, g, e);
        status = law_surfaces(P, law, dict, s, &f, in, e, t, h, u);
    }
    if (status == 0 && law_signs(law, dict, sign) == 0) {
        frame_limits(P, &f, sign, e, h, u);
        status = (frame_write(dict, &f) < 0 || law_set(dict, N_de, u[0]) < 0 || law_set(dict, N_da, u[1]) < 0
                  || law_set(dict, N_dr, u[2]) < 0) ? -1 : 0;
    } else {
        status = -1;
    }
    Py_DECREF(dict);
    return status < 0 ? NULL : new_floats(u, 3, 1);
}

KERNEL_PARAMETER_COUNT(P_COUNT)

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(params, law, s, t, h): the law's step (RateLaw.step with its surfaces), (de, da, dr)"},
    {"parameter_count", py_parameter_count, METH_NOARGS, "the number of doubles in the parameter block"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "controller_kernel", "The rate laws' step in C (PI, ANDI, INDI, ANSC and SAMI; see common.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_controller_kernel(void)
{
    if (intern_names(name_object, NAME_TEXT, N_COUNT) < 0)
        return NULL;
    return PyModule_Create(&module);
}
