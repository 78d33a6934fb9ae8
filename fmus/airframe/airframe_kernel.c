/* The airframe's per-step kernel in C: the RK4 step and the outputs of model.py.
 *
 * A statement of model.py's build_kernels / AirframeModel.step / output_values in C, operation
 * for operation in the same order, so that with -O2 -fno-fast-math -ffp-contract=off (no FMA
 * contraction, SSE2 doubles) and the same libm (sin, cos, atan2, asin, sqrt, pow, exp) its
 * results are CPython's bit for bit (tests/test_compiled_kernels.py). Every constant comes from
 * Python in the parameter block (compiled.py: kernel_parameters), none is typed here.
 *
 * Python entry points (METH_FASTCALL, one call per FMU step each):
 *   step(params: bytes, x, de, da, dr, thrust, h, substeps, wind, asym) -> list of 12 states
 *   output_values(params: bytes, x, de, da, dr, thrust, wind, asym) -> tuple of 14 outputs
 */
#include "kernel_glue.h"
#include <math.h>

/* The parameter block: doubles in this order (compiled.py PARAMETER_NAMES). */
enum {
    P_S, P_b, P_c, P_CL0, P_CLa, P_CLq, P_CLde, P_CD0, P_CDk, P_Cm0, P_Cma, P_Cmq, P_Cmde,
    P_CY0, P_CYb, P_CYp, P_CYr, P_CYda, P_CYdr, P_Cl0, P_Clb, P_Clp, P_Clr, P_Clda, P_Cldr,
    P_Cn0, P_Cnb, P_Cnp, P_Cnr, P_Cnda, P_Cndr, P_Cla, P_Clq, P_Clded, P_CLdas, P_Cmdas, P_Cnda2,
    P_Ixx, P_Iyy, P_Izz, P_Ixz, P_minus_Ixz, P_i11, P_i13, P_i22, P_i33,
    P_aero_on, P_thrust_on, P_g, P_m, P_mg,
    P_RHO0, P_LAPSE, P_T0, P_EXPONENT, P_H_TROPOPAUSE, P_RHO_TROPOPAUSE, P_K_STRATOSPHERE,
    P_ground_on, P_ground_elevation, P_ge_scale, P_ge_A, P_ge_ref, P_ge_min,
    P_COUNT
};

/* The held inputs of a step, in this order. */
enum { I_de, I_da, I_dr, I_ded, I_das, I_da2, I_thrust, I_wn, I_we, I_wd, I_pg, I_qg, I_rg, I_COUNT };

/* forces(): out = X, Y, Z, L, M, N, V, alpha, beta, rho, qbar (air-relative u..r). */
static void forces(const double *P, double u, double v, double w, double p, double q, double r,
                   double z_d, const double *in, double *out)
{
    const double V = sqrt(u * u + v * v + w * w);
    const double rho = isa_density(P + P_RHO0, -z_d);
    const double qbar = 0.5 * rho * V * V;
    double X = 0.0, Y = 0.0, Z = 0.0, L = 0.0, M = 0.0, N = 0.0, alpha = 0.0, beta = 0.0;
    if (V > 0.0) {
        alpha = atan2(w, u);
        double sin_beta = v / V;
        if (sin_beta > 1.0)
            sin_beta = 1.0;
        else if (sin_beta < -1.0)
            sin_beta = -1.0;
        beta = asin(sin_beta);
        if (P[P_aero_on] != 0.0) {
            const double b = P[P_b], c = P[P_c];
            const double de = in[I_de], da = in[I_da], dr = in[I_dr];
            const double two_V = 2.0 * V;
            const double qhat = q * c / V;
            const double phat = p * b / two_V;
            const double rhat = r * b / two_V;
            double CL = P[P_CL0] + P[P_CLa] * alpha + P[P_CLq] * qhat + P[P_CLde] * de
                        + P[P_CLdas] * in[I_das];
            double CD;
            if (P[P_ground_on] != 0.0) {    /* ground_effect.factors */
                double height = -z_d - P[P_ground_elevation];
                if (height < P[P_ge_min])
                    height = P[P_ge_min];
                const double x = P[P_ge_scale] * height;
                const double x2 = x * x;
                const double phi_ge = x2 / (1.0 + x2);
                const double A_e = P[P_ge_A] / phi_ge;
                const double k_L = A_e / (2.0 + sqrt(A_e * A_e + 4.0)) * P[P_ge_ref];
                CL = k_L * CL;
                CD = P[P_CD0] + phi_ge * P[P_CDk] * CL * CL;
            } else {
                CD = P[P_CD0] + P[P_CDk] * CL * CL;
            }
            const double sa = sin(alpha), ca = cos(alpha);
            const double qS = qbar * P[P_S];
            const double qSb = qS * b;
            X = qS * (CL * sa - CD * ca);
            Y = qS * (P[P_CY0] + P[P_CYb] * beta + P[P_CYp] * phat + P[P_CYr] * rhat + P[P_CYda] * da
                      + P[P_CYdr] * dr);
            Z = qS * (-CL * ca - CD * sa);
            L = qSb * (P[P_Cl0] + P[P_Clb] * beta + P[P_Clp] * phat + P[P_Clr] * rhat + P[P_Clda] * da
                       + P[P_Cldr] * dr + P[P_Clded] * in[I_ded] + P[P_Cla] * alpha + P[P_Clq] * qhat);
            M = qS * c * (P[P_Cm0] + P[P_Cma] * alpha + P[P_Cmq] * qhat + P[P_Cmde] * de
                          + P[P_Cmdas] * in[I_das]);
            N = qSb * (P[P_Cn0] + P[P_Cnb] * beta + P[P_Cnp] * phat + P[P_Cnr] * rhat + P[P_Cnda] * da
                       + P[P_Cndr] * dr + P[P_Cnda2] * in[I_da2]);
        }
    }
    if (P[P_thrust_on] != 0.0)
        X += in[I_thrust];
    out[0] = X; out[1] = Y; out[2] = Z; out[3] = L; out[4] = M; out[5] = N;
    out[6] = V; out[7] = alpha; out[8] = beta; out[9] = rho; out[10] = qbar;
}

/* angular_acceleration(): I wdot = M - w x (I w); out = pdot, qdot, rdot. */
static void angular_acceleration(const double *P, double p, double q, double r, double L, double M,
                                 double N, double *out)
{
    const double hx = P[P_Ixx] * p - P[P_Ixz] * r;
    const double hy = P[P_Iyy] * q;
    const double hz = P[P_minus_Ixz] * p + P[P_Izz] * r;
    const double mx = L - (q * hz - r * hy);
    const double my = M - (r * hx - p * hz);
    const double mz = N - (p * hy - q * hx);
    out[0] = P[P_i11] * mx + P[P_i13] * mz;
    out[1] = P[P_i22] * my;
    out[2] = P[P_i13] * mx + P[P_i33] * mz;
}

/* attitude(): a = sphi, cphi, sth, cth, then the body->NED rotation row-wise (r11..r33). */
static void attitude(double phi, double theta, double psi, double *a)
{
    const double sphi = sin(phi), cphi = cos(phi);
    const double sth = sin(theta), cth = cos(theta);
    const double spsi = sin(psi), cpsi = cos(psi);
    const double sphi_sth = sphi * sth, cphi_sth = cphi * sth;
    a[0] = sphi; a[1] = cphi; a[2] = sth; a[3] = cth;
    a[4] = cth * cpsi; a[5] = sphi_sth * cpsi - cphi * spsi; a[6] = cphi_sth * cpsi + sphi * spsi;
    a[7] = cth * spsi; a[8] = sphi_sth * spsi + cphi * cpsi; a[9] = cphi_sth * spsi - sphi * cpsi;
    a[10] = -sth; a[11] = sphi * cth; a[12] = cphi * cth;
}

/* The wind in body axes (R_bn = R_nb^T) at the rotation a[4..12]. */
static void body_wind(const double *a, const double *in, double *uvw)
{
    const double wn = in[I_wn], we = in[I_we], wd = in[I_wd];
    uvw[0] = a[4] * wn + a[7] * we + a[10] * wd;
    uvw[1] = a[5] * wn + a[8] * we + a[11] * wd;
    uvw[2] = a[6] * wn + a[9] * we + a[12] * wd;
}

/* state_derivative(): s = u, v, w, p, q, r, phi, theta, psi, z_d; d = the 12 derivatives. */
static void state_derivative(const double *P, const double *s, const double *in, double *d)
{
    const double u = s[0], v = s[1], w = s[2], p = s[3], q = s[4], r = s[5];
    double a[13], bw[3], f[11], acc[3];
    attitude(s[6], s[7], s[8], a);
    const double sphi = a[0], cphi = a[1], sth = a[2], cth = a[3];
    body_wind(a, in, bw);
    forces(P, u - bw[0], v - bw[1], w - bw[2], p - in[I_pg], q - in[I_qg], r - in[I_rg], s[9], in, f);
    const double g = P[P_g], m = P[P_m];
    const double g_cth = g * cth;
    d[0] = r * v - q * w + f[0] / m - g * sth;
    d[1] = p * w - r * u + f[1] / m + g_cth * sphi;
    d[2] = q * u - p * v + f[2] / m + g_cth * cphi;
    angular_acceleration(P, p, q, r, f[3], f[4], f[5], acc);
    d[3] = acc[0]; d[4] = acc[1]; d[5] = acc[2];
    const double qs_rc = q * sphi + r * cphi;
    d[6] = p + qs_rc * sth / cth;
    d[7] = q * cphi - r * sphi;
    d[8] = qs_rc / cth;
    d[9] = a[4] * u + a[5] * v + a[6] * w;
    d[10] = a[7] * u + a[8] * v + a[9] * w;
    d[11] = a[10] * u + a[11] * v + a[12] * w;
}

/* RK4 over h in `substeps` substeps with the inputs held; x (12 states) is advanced in place.
 * Stage states: the 9 of u..psi and z_d (x_n, y_e enter no derivative). */
static void rk4_step(const double *P, double *x, const double *in, double h, long substeps)
{
    static const int S[10] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 11};
    const double dt = h / (double)substeps;
    const double half_dt = 0.5 * dt;
    const double sixth_dt = dt / 6.0;
    double s[10], k1[12], k2[12], k3[12], k4[12];
    for (long n = 0; n < substeps; n++) {
        for (int i = 0; i < 10; i++) s[i] = x[S[i]];
        state_derivative(P, s, in, k1);
        for (int i = 0; i < 10; i++) s[i] = x[S[i]] + half_dt * k1[S[i]];
        state_derivative(P, s, in, k2);
        for (int i = 0; i < 10; i++) s[i] = x[S[i]] + half_dt * k2[S[i]];
        state_derivative(P, s, in, k3);
        for (int i = 0; i < 10; i++) s[i] = x[S[i]] + dt * k3[S[i]];
        state_derivative(P, s, in, k4);
        for (int i = 0; i < 12; i++) x[i] += sixth_dt * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/* output_values(): the 14 outputs of model.OUTPUT_NAMES at state x. */
static void outputs(const double *P, const double *x, const double *in, double *o)
{
    double a[13], bw[3], f[11], acc[3];
    const double u = x[0], v = x[1], w = x[2], p = x[3], q = x[4], r = x[5];
    attitude(x[6], x[7], x[8], a);
    body_wind(a, in, bw);
    forces(P, u - bw[0], v - bw[1], w - bw[2], p - in[I_pg], q - in[I_qg], r - in[I_rg], x[11], in, f);
    angular_acceleration(P, p, q, r, f[3], f[4], f[5], acc);
    const double xdot = a[4] * u + a[5] * v + a[6] * w;
    const double ydot = a[7] * u + a[8] * v + a[9] * w;
    const double zdot = a[10] * u + a[11] * v + a[12] * w;
    const double V_ground = sqrt(xdot * xdot + ydot * ydot);
    const double mg = P[P_mg];
    o[0] = f[6]; o[1] = f[7]; o[2] = f[8];
    o[3] = f[0] / mg; o[4] = f[1] / mg; o[5] = f[2] / mg;
    o[6] = acc[0]; o[7] = acc[1]; o[8] = acc[2];
    o[9] = f[9]; o[10] = f[10];
    o[11] = V_ground; o[12] = atan2(ydot, xdot); o[13] = atan2(-zdot, V_ground);
}

/* ------------------------------------------------------------------ Python glue */

/* de, da, dr, thrust, then the asymmetry and the wind sequences, into in[]. */
static int read_inputs(PyObject *const *args, PyObject *wind, PyObject *asym, double *in)
{
    double axes[4];
    if (read_arguments(args, axes, 4) < 0)
        return -1;
    in[I_de] = axes[0];
    in[I_da] = axes[1];
    in[I_dr] = axes[2];
    in[I_thrust] = axes[3];
    if (read_doubles(asym, in + I_ded, 3, "asym") < 0)
        return -1;
    return read_doubles(wind, in + I_wn, 6, "wind");
}

static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 10) {
        PyErr_SetString(PyExc_TypeError, "step(params, x, de, da, dr, thrust, h, substeps, wind, asym)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "airframe_kernel");
    double x[12], in[I_COUNT];
    if (P == NULL || read_doubles(args[1], x, 12, "x") < 0 || read_inputs(args + 2, args[8], args[9], in) < 0)
        return NULL;
    const double h = PyFloat_AsDouble(args[6]);
    const long substeps = PyLong_AsLong(args[7]);
    if (PyErr_Occurred())
        return NULL;
    if (substeps < 1) {
        PyErr_SetString(PyExc_ValueError, "substeps must be >= 1");
        return NULL;
    }
    rk4_step(P, x, in, h, substeps);
    return new_floats(x, 12, 0);
}

static PyObject *py_output_values(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "output_values(params, x, de, da, dr, thrust, wind, asym)");
        return NULL;
    }
    const double *P = parameter_block(args[0], P_COUNT, "airframe_kernel");
    double x[12], in[I_COUNT], o[14];
    if (P == NULL || read_doubles(args[1], x, 12, "x") < 0 || read_inputs(args + 2, args[6], args[7], in) < 0)
        return NULL;
    outputs(P, x, in, o);
    return new_floats(o, 14, 1);
}

KERNEL_PARAMETER_COUNT(P_COUNT)

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(params, x, de, da, dr, thrust, h, substeps, wind, asym): x advanced by RK4 (a list)"},
    {"output_values", (PyCFunction)(void (*)(void))py_output_values, METH_FASTCALL,
     "output_values(params, x, de, da, dr, thrust, wind, asym): the 14 outputs (a tuple)"},
    {"parameter_count", py_parameter_count, METH_NOARGS, "the number of doubles in the parameter block"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "airframe_kernel", "The airframe's RK4 step and outputs in C (see model.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_airframe_kernel(void)
{
    return PyModule_Create(&module);
}
