"""The rotational model every inversion-based law shares (pure model code, plain floats).

With the moment model of seed 000 eq. 1.7-1.8 and M = I wdot + w x I w (eq. 1.13), the
angular accelerations are affine in u = [da, de, dr]:

    wdot = a(x) + b(x) u
    a(x) = I^-1 ( qbar S [b Cl_x, c Cm_x, b Cn_x] - w x I w )
    b(x) = I^-1 qbar S [[b Cl_da, 0, b Cl_dr], [0, c Cm_de, 0], [b Cn_da, 0, b Cn_dr]]

(Cl_x etc.: the moment coefficients without the control terms, Cl_0 included; qbar from the
on-board ISA density). ``accel_terms`` gives a(x) and b(x) from any set of derivatives: the
identifier's live estimates (ANDI) or the data file's values (``citation().aero``: the model
SAMI and ANSC invert). ``virtual_control`` is the linear loop every NDI law puts on the
single integrators wdot = v, with the gains of ``RateLoopGains`` (one declaration of those
FMU parameters; each law passes its own defaults as an instance, e.g.
``parameters_of(RateLoopGains, defaults=INDI_DEFAULT_GAINS)``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..common.aircraft import Aircraft
from ..common.atmosphere import density
from ..common.parameters import param
from .common import V_MIN, check_gain


@dataclass
class RateLoopGains:
    """Gains of the linear loops on the single integrators wdot = v of an NDI law (each
    field is the FMU parameter of the same name; no field defaults: each law has its own,
    e.g. ``andi.ANDI_DEFAULT_GAINS``, ``indi.INDI_DEFAULT_GAINS``).

    kp_*: proportional [1/s] (rad/s2 of v per rad/s of rate error); ki_*: integral [1/s2].
    feedforward: add the command filter's derivative to v (model following).
    """

    kp_p: float = param(unit="1/s", text="roll channel: proportional gain of the virtual acceleration "
                                         "on the rate error")
    ki_p: float = param(unit="1/s2", text="roll channel: integral gain")
    kp_q: float = param(unit="1/s", text="pitch channel: proportional gain")
    ki_q: float = param(unit="1/s2", text="pitch channel: integral gain")
    kp_r: float = param(unit="1/s", text="yaw channel: proportional gain")
    ki_r: float = param(unit="1/s2", text="yaw channel: integral gain")
    feedforward: bool = param(True, text="add the command filter's derivative to the virtual "
                                         "acceleration (model following)")

    def check(self, integral_may_be_zero: bool = False) -> None:
        """Raise ValueError naming the first invalid gain: proportional gains must be > 0,
        integral gains > 0 (or >= 0 with ``integral_may_be_zero``)."""
        for name in ("kp_p", "ki_p", "kp_q", "ki_q", "kp_r", "ki_r"):
            value = getattr(self, name)
            if name.startswith("kp") or not integral_may_be_zero:
                check_gain(name, value, sign=1)
            else:
                check_gain(name, value)
                if value < 0.0:
                    raise ValueError(f"{name} = {value!r}: must be >= 0")


def virtual_control(gains: RateLoopGains, e_p: float, e_q: float, e_r: float, i_p: float, i_q: float, i_r: float,
                    pdot_c: float, qdot_c: float) -> tuple[float, float, float]:
    """Virtual accelerations v = wdot_c + kp e + ki int(e) [rad/s2] per axis (p, q, r).

    ``gains`` (a ``RateLoopGains``) has kp_p, ki_p, kp_q, ki_q, kp_r, ki_r and ``feedforward`` (add the command
    filter's derivatives ``pdot_c``, ``qdot_c``; the yaw axis, commanded by the sideslip
    loop, has none); e_* [rad/s] are the rate errors, i_* [rad] their integrals.
    """
    vp = gains.kp_p * e_p + gains.ki_p * i_p
    vq = gains.kp_q * e_q + gains.ki_q * i_q
    vr = gains.kp_r * e_r + gains.ki_r * i_r
    if gains.feedforward:
        vp += pdot_c
        vq += qdot_c
    return vp, vq, vr


def accel_terms(est: dict[str, float], aircraft: Aircraft, V: float, alpha: float, beta: float,
                p: float, q: float, r: float, h: float) -> tuple[list[float], list[list[float]]]:
    """a(x) [rad/s2] and b(x) [rad/s2 per rad, columns da, de, dr] of eq. 1.14 from
    estimates ``est`` (a clear reference implementation; the law inlines the same sums)."""
    ac = aircraft
    V = max(V, V_MIN)
    qS = 0.5 * density(h) * V * V * ac.S
    ph, qh, rh = p * ac.b / (2 * V), q * ac.c / V, r * ac.b / (2 * V)
    Lx = qS * ac.b * (est["Cl_0"] + est["Cl_b"] * beta + est["Cl_p"] * ph + est["Cl_r"] * rh)
    Mx = qS * ac.c * (est["Cm_0"] + est["Cm_a"] * alpha + est["Cm_q"] * qh)
    Nx = qS * ac.b * (est["Cn_0"] + est["Cn_b"] * beta + est["Cn_p"] * ph + est["Cn_r"] * rh)
    Ixx, Iyy, Izz, Ixz = ac.Ixx, ac.Iyy, ac.Izz, ac.Ixz
    hx, hy, hz = Ixx * p - Ixz * r, Iyy * q, -Ixz * p + Izz * r
    m = (Lx - (q * hz - r * hy), Mx - (r * hx - p * hz), Nx - (p * hy - q * hx))
    G = [[qS * ac.b * est["Cl_da"], 0.0, qS * ac.b * est["Cl_dr"]],
         [0.0, qS * ac.c * est["Cm_de"], 0.0],
         [qS * ac.b * est["Cn_da"], 0.0, qS * ac.b * est["Cn_dr"]]]
    inv = _inertia_inverse(ac)
    a = [sum(inv[i][j] * m[j] for j in range(3)) for i in range(3)]
    b = [[sum(inv[i][k] * G[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return a, b


def _inertia_inverse(ac: Aircraft) -> list[list[float]]:
    gamma = ac.Ixx * ac.Izz - ac.Ixz * ac.Ixz
    return [[ac.Izz / gamma, 0.0, ac.Ixz / gamma], [0.0, 1.0 / ac.Iyy, 0.0],
            [ac.Ixz / gamma, 0.0, ac.Ixx / gamma]]
