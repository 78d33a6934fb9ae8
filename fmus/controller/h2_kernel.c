/* The H2 landing law's per-step kernel in C: H2Law.step of h2.py after its first step (the
 * go-around check, the references, the plant deviation, the mode, u = u_trim + K x_a + u_fade
 * limited, the integrators of x_a, the path-angle filter, the fade of the engagement residual
 * and eq. 49's thrust). A kernel of its own beside controller_kernel.c: H2Law is no RateLaw
 * (five surfaces and the thrust, not RateLaw.step's frame of three).
 *
 * A statement of that Python code in C, operation for operation in the same order, compiled
 * with -O2 -fno-fast-math -ffp-contract=off and calling the same libm (sin, cos, asin, exp,
 * remainder), so that every result is CPython's bit for bit except one: K x_a. The Python
 * takes it with numpy's matmul (BLAS gemv, whose summation order and FMA use depend on the
 * BLAS build and the processor); the kernel sums each row left to right. The surfaces
 * therefore agree to a stated bound (compiled.py's h2 block, tests/test_compiled_h2.py, in
 * lockstep over the law's reference flights); nothing of the law's state depends on them, so
 * every state and the thrust and the mode are the Python law's bit for bit.
 *
 * The first step (the bumpless engagement: a least-squares fit) is the law's own Python step
 * (H2Law.step, called through the law's class). Every constant comes from Python in the
 * parameter block (h2_compiled.py: kernel_parameters); none is typed here. The state stays
 * the law object's (x_a and u_fade are its numpy arrays, written in place; surfaces a new
 * array each step, as the Python law's), so the FMU adapter, FMU state save/restore and tests
 * see the Python law.
 *
 * Python entry point (METH_FASTCALL, one call per FMU step):
 *   step(params: bytes, law, s, t, h) -> (surfaces, thrust), s the inputs (attributes by contract name)
 */
#include "kernel_glue.h"
#include <math.h>
#include <string.h>

enum { NU = 5, NP = 10, NX = 15 };      /* surfaces, x_p, x_a (kernel_parameters checks them) */

enum {
    P_K,                                   /* NU x NX, rows */
    P_MU = P_K + NU * NX, P_SURFACES, /* the trim surfaces (NU) */
    P_STATE = P_SURFACES + NU,        /* the trim state x_p (NP) */
    P_THRUST = P_STATE + NP, P_AIRSPEED, P_K_U, P_K_W, P_K_IV, P_MASS, P_G0, P_ALPHA_MAX, P_V_GLIDE, P_V_FLARE,
    P_THRUST_FLOOR, P_LO, /* NU */
    P_HI = P_LO + NU,     /* NU */
    P_H_FLARE = P_HI + NU, P_TAU_ENGAGE, P_TAU_PATH, P_GO_AROUND, P_GO_AROUND_DV, P_GO_AROUND_CLIMB,
    P_GO_AROUND_HEIGHT, P_SCALED_SIDE_VELOCITY, P_TAU, P_GLIDE, P_FLARE, P_GO_AROUND_MODE,
    P_COUNT
};

/* The attribute names the kernel reads and writes (interned at import). */
#define NAMES(X) \
    X(started) X(x_a) X(u_fade) X(i_V) X(mode) X(surfaces) X(thrust) X(gamma_f) X(runway_heading) \
    X(go_around_start) X(step) X(copy) \
    X(u) X(v) X(w) X(p) X(q) X(r) X(phi) X(theta) X(psi) X(V) X(beta) X(d_lat) X(h_runway) X(h_ref) \
    X(hdot_ref) X(alpha)
#define AS_ENUM(name) N_##name,
#define AS_TEXT(name) #name,
enum { NAMES(AS_ENUM) N_COUNT };
static const char *const NAME_TEXT[N_COUNT] = {NAMES(AS_TEXT)};
static PyObject *name_object[N_COUNT];

/* The inputs of one step, in this order (alpha apart: the Python reads it only when it must). */
enum { S_U, S_V_SIDE, S_W, S_P, S_Q, S_R, S_PHI, S_THETA, S_PSI, S_V, S_BETA, S_D_LAT, S_H_RUNWAY, S_H_REF,
       S_HDOT_REF, S_COUNT };
static const int STEP_INPUTS[S_COUNT] = {N_u, N_v, N_w, N_p, N_q, N_r, N_phi, N_theta, N_psi, N_V, N_beta, N_d_lat,
                                         N_h_runway, N_h_ref, N_hdot_ref};

/* The law's state of one step (h2.py H2Law's attributes; x and fade the arrays' memory). */
typedef struct {
    Py_buffer x_view, fade_view;
    double *x, *fade, i_V, gamma_f, runway_heading, thrust, t0, h0;
    long mode;
    int go_around;      /* go_around_start is (t0, h0), not None */
} State;

#define MISSING "h2_kernel: the law has no %U"

static PyObject *dict_item(PyObject *dict, int name)
{
    return glue_item(dict, name_object[name], MISSING);
}

static int law_get(PyObject *dict, int name, double *out)
{
    return glue_float_item(dict, name_object[name], MISSING, out);
}

static int law_set_object(PyObject *dict, int name, PyObject *value)
{
    return glue_set_item(dict, name_object[name], value);
}

static int input_get(PyObject *s, int name, double *out)
{
    return glue_float_attribute(s, name_object[name], out);
}

/* The writable memory of `array`, a float64 array of n values; NULL with an exception set. */
static double *array_open_object(PyObject *array, Py_buffer *view, Py_ssize_t n, const char *what)
{
    if (PyObject_GetBuffer(array, view, PyBUF_CONTIG | PyBUF_FORMAT) < 0)
        return NULL;
    if (view->itemsize != 8 || view->format == NULL || strcmp(view->format, "d") != 0 || view->len != n * 8) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_TypeError, "h2_kernel: the law's %s must be a float64 array of %zd", what, n);
        return NULL;
    }
    return (double *)view->buf;
}

/* The memory of the law's array attribute `name` of n values (x_a, u_fade). */
static double *array_open(PyObject *dict, int name, Py_buffer *view, Py_ssize_t n)
{
    PyObject *array = dict_item(dict, name);
    return array == NULL ? NULL : array_open_object(array, view, n, NAME_TEXT[name]);
}

/* go_around_start: None (0), (t0, h0) (1), or -1 with an exception set. */
static int go_around_read(PyObject *dict, State *st)
{
    PyObject *start = dict_item(dict, N_go_around_start);
    if (start == NULL)
        return -1;
    if (start == Py_None)
        return 0;
    double pair[2];
    if (read_doubles(start, pair, 2, "go_around_start") < 0)
        return -1;
    st->t0 = pair[0], st->h0 = pair[1];
    return 1;
}

static int state_open(PyObject *dict, State *st)
{
    static const int FLOATS[4] = {N_i_V, N_gamma_f, N_runway_heading, N_thrust};
    double *v[4] = {&st->i_V, &st->gamma_f, &st->runway_heading, &st->thrust};
    for (int i = 0; i < 4; i++)
        if (law_get(dict, FLOATS[i], v[i]) < 0)
            return -1;
    PyObject *mode = dict_item(dict, N_mode);
    if (mode == NULL || ((st->mode = PyLong_AsLong(mode)) == -1 && PyErr_Occurred()))
        return -1;
    if ((st->go_around = go_around_read(dict, st)) < 0)
        return -1;
    if ((st->x = array_open(dict, N_x_a, &st->x_view, NX)) == NULL)
        return -1;
    if ((st->fade = array_open(dict, N_u_fade, &st->fade_view, NU)) == NULL) {
        PyBuffer_Release(&st->x_view);
        return -1;
    }
    return 0;
}

/* Write the float state back (x and fade were written in place); release the arrays. */
static int state_close(PyObject *dict, State *st, int status, int started_go_around, double t, double h_runway)
{
    PyBuffer_Release(&st->x_view);
    PyBuffer_Release(&st->fade_view);
    if (status < 0)
        return -1;
    if (started_go_around && law_set_object(dict, N_go_around_start, Py_BuildValue("(dd)", t, h_runway)) < 0)
        return -1;
    if (law_set_object(dict, N_mode, PyLong_FromLong(st->mode)) < 0
        || law_set_object(dict, N_i_V, PyFloat_FromDouble(st->i_V)) < 0
        || law_set_object(dict, N_gamma_f, PyFloat_FromDouble(st->gamma_f)) < 0
        || law_set_object(dict, N_thrust, PyFloat_FromDouble(st->thrust)) < 0)
        return -1;
    return 0;
}

/* h2.py path_angle: asin(max(-1, min(1, hdot_ref / max(V, 1)))) with Python's min and max. */
static double path_angle(double hdot_ref, double V)
{
    const double x = hdot_ref / (1.0 > V ? 1.0 : V);
    const double upper = x < 1.0 ? x : 1.0;
    return asin(upper > -1.0 ? upper : -1.0);
}

/* h2.py vertical_speed: hdot [m/s] from the body velocity and attitude. */
static double vertical_speed(const double *in)
{
    return in[S_U] * sin(in[S_THETA]) - in[S_V_SIDE] * sin(in[S_PHI]) * cos(in[S_THETA])
           - in[S_W] * cos(in[S_PHI]) * cos(in[S_THETA]);
}

/* H2Law.unstabilized (its alpha read only when the overspeed test fails, as the Python's `or`):
 * 1, 0 or -1 with an exception set. */
static int unstabilized(const double *P, const State *st, PyObject *s, const double *in)
{
    if (st->mode != (long)P[P_FLARE] && st->thrust <= P[P_THRUST_FLOOR]
        && in[S_V] > P[P_V_GLIDE] + P[P_GO_AROUND_DV])
        return 1;
    double alpha;
    if (input_get(s, N_alpha, &alpha) < 0)
        return -1;
    return alpha >= P[P_ALPHA_MAX];
}

/* H2Law.references: (h_ref, hdot_ref) of the runway, or of the go-around's climb. */
static void references(const double *P, const State *st, const double *in, double t, double *ref)
{
    if (!st->go_around) {
        ref[0] = in[S_H_REF], ref[1] = in[S_HDOT_REF];
        return;
    }
    const double top = P[P_GO_AROUND_HEIGHT] > st->h0 ? P[P_GO_AROUND_HEIGHT] : st->h0;
    const double h_ref = st->h0 + P[P_GO_AROUND_CLIMB] * (t - st->t0);
    ref[0] = h_ref < top ? h_ref : top;
    ref[1] = h_ref < top ? P[P_GO_AROUND_CLIMB] : 0.0;
}

/* H2Law.plant_deviation into x_p (Python's math.remainder: a ValueError for an infinite angle). */
static int plant_deviation(const double *P, const State *st, const double *in, double *x_p)
{
    const double *x0 = P + P_STATE, angle = in[S_PSI] - st->runway_heading - x0[8];
    if (isinf(angle)) {
        PyErr_SetString(PyExc_ValueError, "math domain error");
        return -1;
    }
    double dv = in[S_V_SIDE] - x0[1];
    if (P[P_SCALED_SIDE_VELOCITY] != 0.0 && in[S_V] > 0.0)
        dv *= P[P_AIRSPEED] / in[S_V];
    const double values[NP] = {in[S_U] - x0[0], in[S_W] - x0[2], in[S_Q], in[S_THETA] - x0[7] - st->gamma_f, dv,
                               in[S_P], in[S_R], in[S_PHI], remainder(angle, P[P_TAU]), in[S_D_LAT]};
    memcpy(x_p, values, sizeof values);
    return 0;
}

/* H2Law._mode. */
static long landing_mode(const double *P, const State *st, const double *in)
{
    if (st->go_around)
        return (long)P[P_GO_AROUND_MODE];
    if (in[S_H_RUNWAY] < P[P_H_FLARE])
        return (long)P[P_FLARE];
    return (st->mode >= (long)P[P_GLIDE] || in[S_HDOT_REF] < 0.0) ? (long)P[P_GLIDE] : 0;
}

/* u = u_trim + K x + u_fade (each row of K x summed left to right: the stated bound against
 * numpy's matmul), limited as np.minimum(np.maximum(u, lo), hi). */
static void surface_commands(const double *P, const double *x, const double *fade, double *u)
{
    for (int i = 0; i < NU; i++) {
        const double *K = P + P_K + NX * i;
        double sum = 0.0;
        for (int j = 0; j < NX; j++)
            sum += K[j] * x[j];
        const double value = P[P_SURFACES + i] + sum + fade[i];
        const double lo = P[P_LO + i], hi = P[P_HI + i];
        const double raised = (value >= lo || isnan(value)) ? value : lo;
        u[i] = (raised <= hi || isnan(raised)) ? raised : hi;
    }
}

/* H2Law._thrust_without_integral and _thrust: eq. 49, at least thrust_floor, its integral held
 * while the floor limits it and the airspeed is above V_r. */
static double thrust_command(const double *P, State *st, const double *in, double h, double hdot_ref)
{
    const double *x0 = P + P_STATE, m = P[P_MASS];
    const double V_r = st->mode == (long)P[P_FLARE] ? P[P_V_FLARE] : P[P_V_GLIDE];
    const double without = P[P_THRUST] + m * P[P_G0] * sin(path_angle(hdot_ref, in[S_V]))
                           - m * (P[P_K_U] * (in[S_U] - x0[0]) + P[P_K_W] * (in[S_W] - x0[2]));
    const double want = without + m * P[P_K_IV] * st->i_V;
    const double error = V_r - in[S_V];
    if (!(want <= P[P_THRUST_FLOOR] && error < 0.0))
        st->i_V += error * h;
    return P[P_THRUST_FLOOR] > want ? P[P_THRUST_FLOOR] : want;
}

/* The rest of H2Law.step after the command: the integrators, the path-angle filter, the fade. */
static void integrate(const double *P, State *st, const double *in, double h, double e_h, double hdot_ref)
{
    double *x = st->x;
    const double hdot = vertical_speed(in);
    x[0] += -in[S_BETA] * h;
    x[1] += h * P[P_MU] * ((hdot_ref - hdot) - x[1]);
    x[2] += -in[S_D_LAT] * h;
    x[4] += e_h * h;
    const double tau = P[P_TAU_PATH];
    st->gamma_f += (path_angle(hdot_ref, in[S_V]) - st->gamma_f) * (tau > 0.0 ? 1.0 - exp(-h / tau) : 1.0);
    const double fade = P[P_TAU_ENGAGE] > 0.0 ? exp(-h / P[P_TAU_ENGAGE]) : 0.0;
    for (int i = 0; i < NU; i++)
        st->fade[i] *= fade;
}

/* One step after the first on an open state: u (the limited surfaces); started_go_around set
 * when the go-around begins now. */
static int law_step(const double *P, State *st, PyObject *s, const double *in, double t, double h, double *u,
                    int *started_go_around)
{
    *started_go_around = 0;
    if (!st->go_around && P[P_GO_AROUND] != 0.0) {
        const int unstable = unstabilized(P, st, s, in);
        if (unstable < 0)
            return -1;
        if (unstable) {
            st->go_around = *started_go_around = 1;
            st->t0 = t, st->h0 = in[S_H_RUNWAY];
        }
    }
    double ref[2];
    references(P, st, in, t, ref);
    if (plant_deviation(P, st, in, st->x + (NX - NP)) < 0)
        return -1;
    st->mode = landing_mode(P, st, in);
    const double e_h = ref[0] - in[S_H_RUNWAY];
    st->x[3] = e_h;
    surface_commands(P, st->x, st->fade, u);
    integrate(P, st, in, h, e_h, ref[1]);
    st->thrust = thrust_command(P, st, in, h, ref[1]);
    return 0;
}

/* The law's new surfaces array (a copy of its last one, filled with u); NULL with an exception set. */
static PyObject *surfaces_array(PyObject *dict, const double *u)
{
    PyObject *last = dict_item(dict, N_surfaces);
    PyObject *array = last == NULL ? NULL : PyObject_CallMethodNoArgs(last, name_object[N_copy]);
    Py_buffer view;
    double *memory = array == NULL ? NULL : array_open_object(array, &view, NU, "surfaces");
    if (memory == NULL) {
        Py_XDECREF(array);
        return NULL;
    }
    memcpy(memory, u, NU * sizeof(double));
    PyBuffer_Release(&view);
    return array;
}

/* The first step: the law's own Python step (its class's), the bumpless engagement. */
static PyObject *python_step(PyObject *law, PyObject *const *args)
{
    PyObject *method = PyObject_GetAttr((PyObject *)Py_TYPE(law), name_object[N_step]);
    if (method == NULL)
        return NULL;
    PyObject *call[4] = {law, args[0], args[1], args[2]};
    PyObject *result = PyObject_Vectorcall(method, call, 4, NULL);
    Py_DECREF(method);
    return result;
}

static int inputs_get(PyObject *s, double *in)
{
    for (int i = 0; i < S_COUNT; i++)
        if (input_get(s, STEP_INPUTS[i], &in[i]) < 0)
            return -1;
    return 0;
}

/* One step of the started law: its state opened, stepped, written back; (surfaces, thrust). */
static PyObject *started_step(const double *P, PyObject *dict, PyObject *s, double t, double h)
{
    State st;
    double in[S_COUNT], u[NU];
    int started_go_around = 0;
    if (inputs_get(s, in) < 0 || state_open(dict, &st) < 0)
        return NULL;
    int status = law_step(P, &st, s, in, t, h, u, &started_go_around);
    if (state_close(dict, &st, status, started_go_around, t, in[S_H_RUNWAY]) < 0)
        return NULL;
    PyObject *surfaces = surfaces_array(dict, u);
    if (surfaces == NULL || PyDict_SetItem(dict, name_object[N_surfaces], surfaces) < 0) {
        Py_XDECREF(surfaces);
        return NULL;
    }
    return Py_BuildValue("(Nd)", surfaces, st.thrust);
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "step(params, law, s, t, h)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "h2_kernel");
    double th[2];
    if (P == NULL || read_arguments(args + 3, th, 2) < 0)
        return NULL;
    PyObject *law = args[1];
    PyObject *dict = PyObject_GenericGetDict(law, NULL);
    if (dict == NULL)
        return NULL;
    PyObject *started = dict_item(dict, N_started);
    const int truth = started == NULL ? -1 : PyObject_IsTrue(started);
    PyObject *result = truth < 0 ? NULL : truth ? started_step(P, dict, args[2], th[0], th[1]) : python_step(law, args + 2);
    Py_DECREF(dict);
    return result;
}

KERNEL_PARAMETER_COUNT(P_COUNT)

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(params, law, s, t, h): H2Law.step, (surfaces, thrust)"},
    {"parameter_count", py_parameter_count, METH_NOARGS, "the number of doubles in the parameter block"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "h2_kernel", "The H2 landing law's step in C (see h2.py).", -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_h2_kernel(void)
{
    if (intern_names(name_object, NAME_TEXT, N_COUNT) < 0)
        return NULL;
    return PyModule_Create(&module);
}
