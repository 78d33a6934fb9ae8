"""The output equations of the restructurable law ([OchiKanai1991] eq. 6 and 17) for the
Citation (pure model code, numpy; no FMI).

The law controls Y = [alpha, theta, v, phi]; theta and phi through the rates q and p
([OchiKanai1991] eq. 10-14), and on the Citation the side velocity v through the yaw rate r
in the same way (its rudder's side force, CY_dr = 0.23, is a weak direct path next to its
yawing moment: an inversion of v' in the rudder asks for the rudder's whole travel and
rings; ``rfcs_reference``). So the outputs whose derivatives carry the generic inputs U_G
are the four ``OUTPUTS`` alpha, q, r, p. For each of them

    Ydot_i = k_i(X) + s_i(X) * (xi(X)^T eta_A,i + U_G^T eta_B,i)          (eq. 6, 17)

k_i is the known part (kinematics, gravity, inertia coupling, thrust), s_i the known scale
(dynamic pressure over mass or inertia) and the bracket the aerodynamic coefficient of the
channel, linear in the constant parameters eta_i = [eta_A,i, eta_B,i]:

    alpha:  Ydot = q - tan(beta)(p cos a + r sin a) + g (cos a cos th cos ph + sin a sin th)/(V cos b)
                   - T sin a / (m V cos b)   -   qbar S / (m V cos b) * CL
    q:      Ydot = -(r h_x - p h_z)/Iyy      +   qbar S c / Iyy * Cm
    r:      Ydot = -i13 (q h_z - r h_y) - i33 (p h_y - q h_x)  +  qbar S b i33 * (Cn + (Ixz/Ixx) Cl)
    p:      Ydot = -i11 (q h_z - r h_y) - i13 (p h_y - q h_x)  +  qbar S b i11 * (Cl + (Ixz/Izz) Cn)

(h = I w the angular momentum, i11 = Izz / (Ixx Izz - Ixz^2), i13 = Ixz / (...), i33 =
Ixx / (...), the airframe's own equations; the channel coefficients of r and p are the
angular accelerations' mixes of Cl and Cn). The regressor
xi = [1, alpha, beta, p b/2V, q c/V, r b/2V] is the same for every channel, so each
channel has 6 + 4 = 10 parameters (40 in all; the paper's fighter with
second-order polynomials had 139). The initial parameters are the data file's derivatives
at the trim mapped through the distributor P (``initial_parameters``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..common.aircraft import Aircraft
from ..common.atmosphere import G0, density
from .common import V_MIN

OUTPUTS = ("alpha", "q", "r", "p")
"""The outputs whose derivatives hold the generic inputs, in the order of every vector."""
REGRESSORS = ("1", "alpha", "beta", "phat", "qhat", "rhat")
"""The state regressors xi(X) of every channel (phat = p b/2V, qhat = q c/V, rhat = r b/2V)."""
GENERIC = ("e", "s", "a", "r")
"""The generic inputs U_G: symmetric elevator, symmetric aileron (direct lift), roll, rudder."""
N_PARAMETERS = len(REGRESSORS) + len(GENERIC)
"""Parameters per channel."""


class OutputModel:
    """k(X), s(X) and xi(X) of the four channels for one aircraft (SI units, radians)."""

    def __init__(self, aircraft: Aircraft, thrust: float) -> None:
        self.S, self.b, self.c, self.m = aircraft.S, aircraft.b, aircraft.c, aircraft.mass
        self.Ixx, self.Iyy, self.Izz, self.Ixz = aircraft.Ixx, aircraft.Iyy, aircraft.Izz, aircraft.Ixz
        gamma = self.Ixx * self.Izz - self.Ixz * self.Ixz
        self.i11, self.i13, self.i33 = self.Izz / gamma, self.Ixz / gamma, self.Ixx / gamma
        self.thrust = thrust

    def terms(self, V: float, alpha: float, beta: float, p: float, q: float, r: float,
              phi: float, theta: float, h: float) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """(k, s, xi): the known parts [4], the scales [4] and the state regressor [6], as
        tuples of floats (the law's step is plain Python: numpy's call overhead on vectors
        of four was most of its cost)."""
        V = max(V, V_MIN)
        qS = 0.5 * density(h) * V * V * self.S
        ca, sa, cb = math.cos(alpha), math.sin(alpha), math.cos(beta)
        cth, sth, cph = math.cos(theta), math.sin(theta), math.cos(phi)
        hx, hy, hz = self.Ixx * p - self.Ixz * r, self.Iyy * q, -self.Ixz * p + self.Izz * r
        k = (q - math.tan(beta) * (p * ca + r * sa) + (G0 * (ca * cth * cph + sa * sth)
                                                        - self.thrust * sa / self.m) / (V * cb),
             -(r * hx - p * hz) / self.Iyy,
             -self.i13 * (q * hz - r * hy) - self.i33 * (p * hy - q * hx),
             -self.i11 * (q * hz - r * hy) - self.i13 * (p * hy - q * hx))
        s = (-qS / (self.m * V * cb), qS * self.c / self.Iyy, qS * self.b * self.i33, qS * self.b * self.i11)
        xi = (1.0, alpha, beta, p * self.b / (2.0 * V), q * self.c / V, r * self.b / (2.0 * V))
        return k, s, xi


def channel_derivatives(aircraft: Aircraft) -> dict[str, dict[str, float]]:
    """Each channel's coefficient derivatives from the data file: by state regressor and by
    axis deflection (de, da, dr; ded the differential elevator, das the symmetric aileron),
    with the split-surface estimates the data file enables."""
    a = aircraft.aero
    est = {n: (e.value if e.enabled else 0.0) for n, e in aircraft.estimates.items()}
    roll_mix, yaw_mix = aircraft.Ixz / aircraft.Izz, aircraft.Ixz / aircraft.Ixx

    def coefficient(prefix: str) -> dict[str, float]:
        return {"1": a.get(f"{prefix}_0", 0.0), "alpha": a.get(f"{prefix}_a", 0.0),
                "beta": a.get(f"{prefix}_b", 0.0), "phat": a.get(f"{prefix}_p", 0.0),
                "qhat": a.get(f"{prefix}_q", 0.0), "rhat": a.get(f"{prefix}_r", 0.0),
                "de": a.get(f"{prefix}_de", 0.0), "da": a.get(f"{prefix}_da", 0.0),
                "dr": a.get(f"{prefix}_dr", 0.0), "ded": est.get(f"{prefix}_ded", 0.0),
                "das": est.get(f"{prefix}_das", 0.0)}

    cl, cn = coefficient("Cl"), coefficient("Cn")
    return {"alpha": coefficient("CL"), "q": coefficient("Cm"),
            "r": {key: cn[key] + yaw_mix * cl[key] for key in cl},
            "p": {key: cl[key] + roll_mix * cn[key] for key in cl}}


def initial_parameters(aircraft: Aircraft, axis_of_generic: np.ndarray) -> np.ndarray:
    """eta_i [4 x 10] at the data file's values: the state derivatives, then each generic
    input's effect through the distributor. ``axis_of_generic`` [5 x 4] gives the axis
    deflections (de, da, dr, ded, das) one unit of each generic input makes
    (``Distributor.axis_of_generic``)."""
    derivs = channel_derivatives(aircraft)
    eta = np.zeros((len(OUTPUTS), N_PARAMETERS))
    for i, name in enumerate(OUTPUTS):
        d = derivs[name]
        eta[i, :len(REGRESSORS)] = [d[key] for key in REGRESSORS]
        per_axis = np.array([d["de"], d["da"], d["dr"], d["ded"], d["das"]])
        eta[i, len(REGRESSORS):] = per_axis @ axis_of_generic
    return eta


def state_rates(k: Sequence[float], s: Sequence[float], xi: Sequence[float],
                eta: Sequence[Sequence[float]]) -> list[float]:
    """A' of eq. 6 [4] at one state with the parameters ``eta`` (4 rows of ``N_PARAMETERS``:
    the state parameters, then the generic inputs'), plain floats."""
    x0, x1, x2, x3, x4, x5 = xi
    return [k_i + s_i * (row[0] * x0 + row[1] * x1 + row[2] * x2 + row[3] * x3 + row[4] * x4 + row[5] * x5)
            for k_i, s_i, row in zip(k, s, eta)]


def rates(k: Sequence[float], s: Sequence[float], xi: Sequence[float],
          eta: Sequence[Sequence[float]]) -> tuple[list[float], list[list[float]]]:
    """(A', B'_G) of eq. 6 at one state: Ydot = A' + B'_G U_G with the parameters ``eta``,
    plain floats: A' [4] (``state_rates``) and B'_G [4 rows of 4]."""
    n = len(REGRESSORS)
    return state_rates(k, s, xi, eta), [[s_i * e for e in row[n:]] for s_i, row in zip(s, eta)]
