"""The references of the restructurable law (pure model code, no FMI): Y* = [alpha*, q*,
r*, p*] with their first and second derivatives, from the pilot's rate and sideslip
commands.

The project's pilot commands p_ref, q_ref and beta_ref (a rate-command system); the paper
commands alpha, theta, v and phi. The link ([OchiKanai1991] eq. 35-36):

- theta* and phi* are the kinematic integrals of the filtered rate commands,
  theta*' = q_c cos(phi) - r sin(phi) and phi*' = p_c + (q sin(phi) + r cos(phi)) tan(theta),
  started at the measured attitude; then eq. 35-36,
      q* = (r sin(phi) + G_q (theta - theta*) + theta*') / cos(phi)
      p* = -(q sin(phi) + r cos(phi)) tan(theta) + G_p (phi - phi*) + phi*'
  give q* = q_c and p* = p_c on the attitude reference, and the attitude errors decay at
  G_q, G_p (eq. 37-38): a rate command with attitude hold;
- v* = V sin(beta_c), the side velocity of the commanded sideslip, reached through the yaw
  rate as theta through q (eq. 10-13 with Y1 = v, Y2 = r): from v' = p w - r u + g cos(theta)
  sin(phi) + Y/m,
      r* = (p w + g cos(theta) sin(phi) + qbar S CY / m - v*' - G_v (v - v*)) / u
  (CY of the state from the data file), so v - v* decays at G_v; in a steady turn r* is the
  turn's yaw rate (turn coordination is built in);
- theta* and phi* stay within ``band`` of the measured attitude (the law's
  ``attitude_band`` with its ``limit_handling``): an attitude the aircraft cannot follow
  (the pitch authority gone) does not run away, and the attitude loops do not wind up;
- alpha* is the angle of attack the commanded motion needs (or, while the law has
  ``alpha_released`` it, the measured alpha: the elevator input on its limit, the direct
  lift flying the flight path instead): the lift that makes alpha' = 0
  at q = q_c (the alpha equation of ``rfcs_model``) at the current speed, attitude and
  altitude, as an increment on the trimmed alpha through CL_a of the data file. In steady
  flight the direct-lift input then has nothing left to do, and in a turn alpha rises with
  the load factor as the pilot expects.

Each raw reference passes a critically damped second-order filter (bandwidth per channel),
whose states give Y*, Y*' and Y*'' (the law's eq. 8 needs both derivatives); plain floats.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..common.aircraft import Aircraft
from ..common.atmosphere import G0, density
from .common import V_MIN


class SecondOrderFilters:
    """Critically damped y'' = w^2 (u - y) - 2 w y' per channel (semi-implicit steps);
    ``y``, ``yd``, ``ydd`` are lists of floats."""

    def __init__(self, omega: Sequence[float]) -> None:
        self.omega = [float(w) for w in omega]
        self.y = [0.0] * len(self.omega)
        self.yd = [0.0] * len(self.omega)
        self.ydd = [0.0] * len(self.omega)

    def start(self, u: Sequence[float]) -> None:
        """At rest on u."""
        self.y = [float(x) for x in u]
        self.yd = [0.0] * len(self.y)
        self.ydd = [0.0] * len(self.y)

    def step(self, u: Sequence[float], h: float) -> None:
        """Advance over h [s] towards u."""
        ydd = [w * w * (u_i - y) - 2.0 * w * yd for w, u_i, y, yd in zip(self.omega, u, self.y, self.yd)]
        self.ydd = ydd
        self.yd = [yd + h * a for yd, a in zip(self.yd, ydd)]
        self.y = [y + h * v for y, v in zip(self.y, self.yd)]


class References:
    """The raw references and their filters (module text); ``y``, ``yd``, ``ydd`` [4] in the
    order alpha, q, r, p, the attitude references ``theta_ref``, ``phi_ref`` [rad] and the
    side velocity's ``v_ref`` [m/s]; ``gains`` are G_q, G_p, G_v [1/s]."""

    def __init__(self, omega: Sequence[float], gains: tuple[float, float, float], aircraft: Aircraft,
                 thrust: float, band: float = math.inf) -> None:
        self.filters = SecondOrderFilters(omega)
        self.g_theta, self.g_phi, self.g_v = gains
        ac = aircraft
        self.mass, self.S, self.b, self.CL_a, self.thrust = ac.mass, ac.S, ac.b, ac.aero["CL_a"], thrust
        self.CY = tuple(ac.aero.get(f"CY_{k}", 0.0) for k in ("0", "b", "p", "r"))
        self.theta_ref = self.phi_ref = 0.0
        self.band = band
        self.alpha_released = False
        self.v_ref = 0.0
        self.alpha0 = self.cl0 = 0.0

    def lift_needed(self, s, q_c: float) -> float:
        """CL that makes alpha' = 0 at q = q_c (beta and p, r terms left out)."""
        V = max(s.V, V_MIN)
        qS = 0.5 * density(s.h) * V * V * self.S
        ca, sa = math.cos(s.alpha), math.sin(s.alpha)
        gravity = G0 * (ca * math.cos(s.theta) * math.cos(s.phi) + sa * math.sin(s.theta))
        return (self.mass * (V * q_c + gravity) - self.thrust * sa) / qS

    def start(self, s, q_c: float) -> None:
        """At the measured state ``s`` (attributes alpha, theta, phi, V, h, ...)."""
        self.theta_ref, self.phi_ref = s.theta, s.phi
        self.alpha0, self.cl0 = s.alpha, self.lift_needed(s, q_c)
        self.filters.start(self.raw(s, 0.0, q_c, 0.0, 0.0, 0.0))

    def yaw_rate_needed(self, s, beta_c: float, betadot_c: float) -> float:
        """r* of the v loop (module text); sets ``v_ref``."""
        V = max(s.V, V_MIN)
        cb = math.cos(s.beta)
        u, w = V * cb * math.cos(s.alpha), V * cb * math.sin(s.alpha)
        qS = 0.5 * density(s.h) * V * V * self.S
        c0, cb_, cp, cr = self.CY
        side = qS / self.mass * (c0 + cb_ * s.beta + cp * s.p * self.b / (2.0 * V) + cr * s.r * self.b / (2.0 * V))
        self.v_ref = V * math.sin(beta_c)
        v_ref_rate = V * math.cos(beta_c) * betadot_c
        v = V * math.sin(s.beta)
        return (s.p * w + G0 * math.cos(s.theta) * math.sin(s.phi) + side - v_ref_rate
                - self.g_v * (v - self.v_ref)) / max(u, V_MIN)

    def raw(self, s, p_c: float, q_c: float, beta_c: float, betadot_c: float, h: float) -> list[float]:
        """The raw references [alpha*, q*, r*, p*]; advances theta*, phi* over h [s]."""
        sph, cph = math.sin(s.phi), math.cos(s.phi)
        cph_div = cph if abs(cph) > 0.1 else math.copysign(0.1, cph)
        theta_rate = q_c * cph - s.r * sph
        phi_rate = p_c + (s.q * sph + s.r * cph) * math.tan(s.theta)
        q_ref = (s.r * sph + self.g_theta * (s.theta - self.theta_ref) + theta_rate) / cph_div
        p_ref = -(s.q * sph + s.r * cph) * math.tan(s.theta) + self.g_phi * (s.phi - self.phi_ref) + phi_rate
        band = self.band
        self.theta_ref = min(max(self.theta_ref + h * theta_rate, s.theta - band), s.theta + band)
        self.phi_ref = min(max(self.phi_ref + h * phi_rate, s.phi - band), s.phi + band)
        if self.alpha_released:
            alpha_ref = s.alpha
        else:
            alpha_ref = self.alpha0 + (self.lift_needed(s, q_c) - self.cl0) / self.CL_a
        return [alpha_ref, q_ref, self.yaw_rate_needed(s, beta_c, betadot_c), p_ref]

    def step(self, s, p_c: float, q_c: float, beta_c: float, betadot_c: float, h: float) -> None:
        """One step of the references from the filtered pilot commands (and the sideslip
        command's rate)."""
        self.filters.step(self.raw(s, p_c, q_c, beta_c, betadot_c, h), h)

    @property
    def y(self) -> list[float]:
        return self.filters.y

    @property
    def yd(self) -> list[float]:
        return self.filters.yd

    @property
    def ydd(self) -> list[float]:
        return self.filters.ydd
