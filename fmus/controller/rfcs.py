"""Restructurable flight control by feedback linearization with a control distributor
([OchiKanai1991]): the law (pure model code, plain floats per step, numpy for the RLS
and the allocator; no FMI).

Outputs Y = [alpha, theta, v, phi], theta and phi through q* and p* (eq. 10-14, 35-36),
v through r* in the same way (``rfcs_reference``); four generic inputs U_G = [e, s, a, r] distributed onto the five
surfaces by P (eq. 4-5; ``rfcs_distributor``). Every step, for the rate outputs
Y' = [alpha, q, r, p] with Y'dot = A'(X) + B'_G(X) U_G (eq. 6; ``rfcs_model``) and the
imaginary actuator U_G' = (U_CG - U_G) / T (eq. 22), the law

    U_CG = U_G + T B'_G^-1 [ Y*'' + G1 y + G2 ydot - A'dot - B'_Gdot U_G ]       (eq. 7-8, 15)

with y = Y' - Y*, ydot = (A' + B'_G U_G) - Y*' and A'dot, B'_Gdot the change of the
identified model along its own state derivative (eq. 7b's dA/dX Xdot, with Xdot from the
model, not measured: an unmodelled disturbance must reach the law through the
identification, not through the derivative; B'_Gdot is zero along it, ``_model_change``),
then M_r (eq. 25) on U_CD = P U_CG, the imaginary actuator,
and eq. 23 for servos with other time constants. The parameters of A' and B'_G are
identified on line (eq. 16-18; ``rfcs_identification``) unless ``restructure`` is off
(the paper's "without restructure": parameters frozen at their initial values).

A near-singular B'_G (an axis a failure left without effector) is inverted by least
squares with a cutoff (``singular_cutoff``): the unreachable direction gets no command
instead of a huge one.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..common.aircraft import Aircraft, citation
from ..common.parameters import param
from ..common.surfaces import SPLIT_SURFACES, surface_limits
from .common import V_MIN, CommonConfig, check_gain, lag_gain
from .rfcs_allocation import BoundedAllocator
from .rfcs_distributor import Distributor, compensated_commands
from .rfcs_effectiveness import FollowCheck, roll_row
from .rfcs_identification import Identifier
from .rfcs_model import GENERIC, REGRESSORS, OutputModel, initial_parameters, state_rates
from .rfcs_reference import References

MEASURED = tuple(f"{s}_m" for s in SPLIT_SURFACES)
"""The measured surface positions the law reads (eq. 23)."""
OWN_INPUT = (GENERIC.index("s"), GENERIC.index("e"), GENERIC.index("r"), GENERIC.index("a"))
"""The generic input that mainly drives each rate output alpha, q, r, p (direct lift,
elevator, rudder, roll)."""
ALLOCATOR_REGULARIZATION = 1e-3
"""Weight w of the allocator's pull towards P U_CG (``rfcs_allocation``)."""
DERIVATIVE_STEP = 1e-4
"""[s] time step of the forward difference along the model's state derivative (eq. 7b)."""
FAILED = tuple(f"{s}_failed" for s in SPLIT_SURFACES)
"""The surface failure flags (J of eq. 39 counts the healthy surfaces; the allocator's check judges the
flagged ones; a rising flag returns the identification's covariance to its start)."""


def default_thrust() -> float:
    """Thrust [N] of the data file's level trim (the alpha equation's thrust term), from the
    airframe's trim when it is bundled; 0 otherwise."""
    try:
        from ..airframe.trim import default_trim
    except ImportError:
        return 0.0
    return default_trim().thrust


@dataclass
class RFCSGains:
    """G' of eq. 8 per rate output, the attitude gains of eq. 35-36 and the reference
    filters; each field is the FMU parameter of the same name (docs/controllers.md says
    how they were chosen for the Citation)."""

    g1_alpha: float = param(-16.0, "1/s2", "G'1 of alpha (y gain)")
    g2_alpha: float = param(-8.0, "1/s", "G'2 of alpha (ydot gain)")
    g1_q: float = param(-36.0, "1/s2", "G'1 of q")
    g2_q: float = param(-12.0, "1/s", "G'2 of q")
    g1_r: float = param(-16.0, "1/s2", "G'1 of r")
    g2_r: float = param(-8.0, "1/s", "G'2 of r")
    g1_p: float = param(-36.0, "1/s2", "G'1 of p")
    g2_p: float = param(-12.0, "1/s", "G'2 of p")
    g_theta: float = param(-1.0, "1/s", "G_q of eq. 35: pitch-attitude error decay")
    g_phi: float = param(-1.0, "1/s", "G_p of eq. 36: bank-attitude error decay")
    g_v: float = param(-1.0, "1/s", "side-velocity error decay of the r* loop (eq. 13 with Y1 = v)")
    w_ref_alpha: float = param(4.0, "rad/s", "bandwidth of the alpha* filter")
    w_ref_rate: float = param(10.0, "rad/s", "bandwidth of the q*, r* and p* filters")

    def check(self) -> None:
        """Raise ValueError naming the first gain of the wrong sign (G' and G_q, G_p < 0,
        bandwidths > 0)."""
        for name in ("g1_alpha", "g2_alpha", "g1_q", "g2_q", "g1_r", "g2_r", "g1_p", "g2_p", "g_theta", "g_phi",
                     "g_v"):
            check_gain(name, getattr(self, name), sign=-1)
        for name in ("w_ref_alpha", "w_ref_rate"):
            check_gain(name, getattr(self, name), sign=1)

    @property
    def g1(self) -> tuple[float, float, float, float]:
        """Per rate output alpha, q, r, p."""
        return (self.g1_alpha, self.g1_q, self.g1_r, self.g1_p)

    @property
    def g2(self) -> tuple[float, float, float, float]:
        """Per rate output alpha, q, r, p."""
        return (self.g2_alpha, self.g2_q, self.g2_r, self.g2_p)

    @property
    def omega(self) -> tuple[float, float, float, float]:
        """Per rate output alpha, q, r, p."""
        return (self.w_ref_alpha, self.w_ref_rate, self.w_ref_rate, self.w_ref_rate)


@dataclass
class RFCSConfig:
    """Distributor, identification and switches; each field is the FMU parameter of the
    same name."""

    p_e: float = param(0.26, "rad", "P: elevator halves per unit of the symmetric-elevator input e")
    p_ed: float = param(0.0, "rad", "P: differential elevator per unit of the roll input a")
    p_s: float = param(0.325, "rad", "P: ailerons (symmetric, trailing edges down) per unit of the "
                                     "direct-lift input s")
    p_a: float = param(0.325, "rad", "P: each aileron (roll sense) per unit of the roll input a")
    p_r: float = param(0.38, "rad", "P: rudder per unit of the rudder input r")
    restructure: bool = param(True, None, "identify on line (false: parameters frozen, the paper's "
                                          "'without restructure')")
    update_interval: float = param(0.05, "s", "interval of the parameter updates ([OchiKanai1991]: 0.05 s)")
    svf_lambda: float = param(30.0, "1/s", "lambda of the state-variable filter 1/(s + lambda)")
    forgetting: float = param(0.995, "1", "RLS forgetting factor per update")
    rls_p0: float = param(1.0, "1", "initial (and largest) RLS covariance of the state parameters, per "
                                    "channel scale squared")
    rls_input_weight: float = param(0.1, "1", "covariance of the generic-input parameters relative to rls_p0")
    min_effectiveness: float = param(0.3, "1", "each channel's own generic input keeps at least this share of "
                                               "its initial effectiveness, with its sign")
    input_delay: int = param(2, None, "steps between a generic input and its effect on the measured "
                                      "motion (identification; 2 under delayed coupling)")
    limit_handling: bool = param(True, None, "with restructure: when the elevator input is beyond its travel, "
                                             "elevator held on the limit, pitch channel out of the inversion, the "
                                             "direct lift flies the flight path within s_max (alpha* := alpha); "
                                             "attitude references within attitude_band (false: the paper's law)")
    s_max: float = param(0.75, "1", "bound of the direct-lift input while it flies the flight path (the ailerons "
                                    "keep the rest of their travel for roll)")
    attitude_band: float = param(0.1, "rad", "theta* and phi* are held within this of the measured attitude "
                                             "(with limit_handling)")
    singular_cutoff: float = param(1e-3, "1", "relative singular-value cutoff of the B'_G inversion")
    measured_rates: bool = param(True, None, "ydot of the q, r and p outputs from the measured angular "
                                             "accelerations (false: from the identified model)")
    allocator: int = param(0, None, "0: fixed distributor P; 1: bounded least-squares allocation of P U_CG's "
                                    "nominal effect over the surfaces that follow their commands, at their "
                                    "estimated effectiveness (rfcs_allocation, rfcs_effectiveness)")

    def check(self) -> None:
        """Raise ValueError naming the first invalid field and its value."""
        for name in ("p_e", "p_s", "p_a", "p_r", "update_interval", "svf_lambda", "rls_p0", "singular_cutoff",
                     "rls_input_weight", "min_effectiveness", "s_max", "attitude_band"):
            check_gain(name, getattr(self, name), sign=1)
        check_gain("p_ed", self.p_ed)
        if not 0.0 < self.forgetting <= 1.0:
            raise ValueError(f"forgetting = {self.forgetting!r}: must lie in (0, 1]")
        check_gain("input_delay", self.input_delay, integer_range=(0, 20))
        check_gain("allocator", self.allocator, integer_range=(0, 1))


class RFCSLaw:
    """The restructurable law (module text). ``step`` returns the five surface commands
    [rad] in ``SPLIT_SURFACES`` order; the public state after a step is listed in
    ``fmu_rfcs``'s outputs (references, errors y and epsilon, M_r, J, generic inputs)."""

    name = "RFCS"
    reads_reset = False

    def __init__(self, gains: RFCSGains | None = None, config: RFCSConfig | None = None,
                 common: CommonConfig | None = None, aircraft: Aircraft | None = None,
                 thrust: float | None = None) -> None:
        self.gains, self.cfg = gains or RFCSGains(), config or RFCSConfig()
        self.common = common or CommonConfig()
        self.gains.check()
        self.cfg.check()
        self.common.check()
        ac = aircraft or citation()
        thrust = default_thrust() if thrust is None else thrust
        cfg = self.cfg
        self.dist = Distributor.of(cfg.p_e, cfg.p_ed, cfg.p_s, cfg.p_a, cfg.p_r, surface_limits(ac.limits))
        self.model = OutputModel(ac, thrust)
        self.T = 1.0 / ac.bandwidth
        self.time_constants = (1.0 / ac.bandwidth,) * len(SPLIT_SURFACES)
        self.eta0 = initial_parameters(ac, self.dist.axis_of_generic)
        self.follow = FollowCheck(ac, self.eta0) if cfg.allocator == 1 else None
        self.allocator = (BoundedAllocator(self.dist.lower, self.dist.upper, ALLOCATOR_REGULARIZATION,
                                           roll_row(self.follow.B))
                          if cfg.allocator == 1 else None)
        g = self.gains
        self._g1, self._g2, self._measured_rates = g.g1, g.g2, cfg.measured_rates
        self._limit_handling = cfg.limit_handling and cfg.restructure
        self.refs = References(g.omega, (g.g_theta, g.g_phi, g.g_v), ac, thrust,
                               cfg.attitude_band if self._limit_handling else math.inf)
        self._p0_scale = self._channel_scales(ac)
        self._e_limits = self._e_travel = (float(self.dist.lower[0]) / cfg.p_e, float(self.dist.upper[0]) / cfg.p_e)
        self.started = False
        self.p_c = self.q_c = self.beta_c = self.r_c = self.betadot_c = 0.0
        self.u_g = [0.0] * len(GENERIC)
        self.u_cd = [0.0] * len(SPLIT_SURFACES)
        self.y = [0.0] * len(GENERIC)
        self.m_r, self.J = 1.0, 0.0
        self.on_limit = False
        self.identifier: Identifier | None = None
        self._theta = self._phi = self._v = 0.0

    def _channel_scales(self, ac: Aircraft) -> np.ndarray:
        """RLS covariance [4 x 10]: rls_p0 over the square of the channel's scale at trim
        (filtered by the state-variable filter), so that every channel adapts alike; the
        generic inputs' parameters times rls_input_weight."""
        _, s, _ = self.model.terms(ac.trim_airspeed, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ac.trim_altitude)
        weights = np.array([1.0] * len(REGRESSORS) + [self.cfg.rls_input_weight] * len(GENERIC))
        return np.outer(self.cfg.rls_p0 / (np.asarray(s) / self.cfg.svf_lambda) ** 2, weights)

    def _floors(self) -> tuple[tuple[int, int, float], ...]:
        """(channel, column, floor) of each channel's own generic input (OWN_INPUT)."""
        n = len(REGRESSORS)
        return tuple((i, n + j, self.cfg.min_effectiveness * self.eta0[i, n + j])
                     for i, j in enumerate(OWN_INPUT))

    # ---------------------------------------------------------------- start
    def start(self, s, h: float) -> None:
        """Trimmed start: the generic inputs at the trimmed elevator, the references and the
        filters at the measured state."""
        cfg = self.cfg
        self.p_c, self.q_c, self.beta_c = s.p_ref, s.q_ref, s.beta_ref
        self.u_g = [s.de_trim / cfg.p_e, 0.0, 0.0, 0.0]
        self.u_cd = self.dist.surfaces(self.u_g)
        self.refs.start(s, self.q_c)
        k, sc, xi = self.model.terms(s.V, s.alpha, s.beta, s.p, s.q, s.r, s.phi, s.theta, s.h)
        every = max(1, round(cfg.update_interval / h))
        self.identifier = Identifier(self.eta0, self._p0_scale, cfg.forgetting, cfg.svf_lambda, every,
                                     cfg.restructure, self._floors())
        self.identifier.start(self.outputs_of(s), k, sc, xi, self.u_g)
        self._history = deque([tuple(self.u_g)] * (cfg.input_delay + 1), maxlen=cfg.input_delay + 1)
        self._failed = (False,) * len(FAILED)
        self._lag = -1.0, 0.0
        self._change = -1, 0.0
        self._command_gains = -1.0, 0.0, 0.0
        self._inverse_at = -1, [[0.0] * len(GENERIC)]
        self.started = True

    @staticmethod
    def outputs_of(s) -> tuple[float, float, float, float]:
        """The measured rate outputs Y' = [alpha, q, r, p]."""
        return s.alpha, s.q, s.r, s.p

    # ---------------------------------------------------------------- one step
    def step(self, s, t: float, h: float) -> list[float]:
        """The five surface commands [rad] from the inputs ``s`` at time t [s], step h [s]."""
        if not self.started:
            self.start(s, h)
        self._theta, self._phi, self._v = s.theta, s.phi, max(s.V, V_MIN) * math.sin(s.beta)
        self._filter_commands(s, h)
        self.refs.alpha_released = self.on_limit
        self.refs.step(s, self.p_c, self.q_c, self.beta_c, self.betadot_c, h)
        terms = self.model.terms(s.V, s.alpha, s.beta, s.p, s.q, s.r, s.phi, s.theta, s.h)
        ident = self.identifier
        failed = tuple(bool(getattr(s, f)) for f in FAILED)
        if any(now and not before for now, before in zip(failed, self._failed)):
            ident.rls.reset()     # a surface has failed: what the covariance knew of the old aircraft is stale
        self._failed = failed
        ident.step(self.outputs_of(s), *terms, self._history[0], h)
        u_cg, self.m_r = self.dist.modify(self._linearizing_command(s, terms))
        self.u_cd = self.dist.surfaces(u_cg)
        measured = [getattr(s, m) for m in MEASURED]
        if self.allocator is not None:
            self._allocate(s, terms, measured, failed)
        gain = self._lag_gain(h)
        self.u_g = [u + gain * (c - u) for u, c in zip(self.u_g, u_cg)]
        self._history.append(tuple(self.u_g))
        self.J = self.dist.usage(self.u_cd, failed)
        return compensated_commands(self.u_cd, measured, self.time_constants, self.T)

    def _allocate(self, s, terms, measured: list[float], failed: tuple[bool, ...]) -> None:
        """The allocator option: judge the failed surfaces (``FollowCheck``), allocate P U_CG
        over those that follow, at their effectiveness, and shrink the elevator input's
        travel to what the kept halves can make (for the next step's limit handling)."""
        follow = self.follow
        follow.step(*terms, (s.qdot, s.rdot, s.pdot), measured, failed)
        self.u_cd = self.allocator.allocate(np.array(self.u_cd), follow.effectiveness).tolist()
        share = self.allocator.elevator_share(follow.effectiveness)
        self._e_limits = (self._e_travel[0] * share, self._e_travel[1] * share)

    def _lag_gain(self, h: float) -> float:
        """The imaginary actuator's lag gain over h [s] (computed once per step size)."""
        if self._lag[0] != h:
            self._lag = h, lag_gain(self.T, h)
        return self._lag[1]

    def _filter_commands(self, s, h: float) -> None:
        """The first-order filters of the pilot commands (``CommonConfig``'s tau_cmd, tau_beta)."""
        if self._command_gains[0] != h:
            self._command_gains = h, lag_gain(self.common.tau_cmd, h), lag_gain(self.common.tau_beta, h)
        _, g, g_beta = self._command_gains
        self.p_c += g * (s.p_ref - self.p_c)
        self.q_c += g * (s.q_ref - self.q_c)
        self.beta_c += g_beta * (s.beta_ref - self.beta_c)
        tau = self.common.tau_beta
        self.betadot_c = (s.beta_ref - self.beta_c) / tau if tau > 0.0 else 0.0

    def _linearizing_command(self, s, terms) -> list[float]:
        """U_CG of eq. 15 from the identified model (module text), plain floats."""
        rows = self.identifier.rows
        k, scale, xi = terms
        A = state_rates(k, scale, xi, rows)
        u0, u1, u2, u3 = u_g = self.u_g
        n = len(REGRESSORS)
        model_rates = [a + sc * (row[n] * u0 + row[n + 1] * u1 + row[n + 2] * u2 + row[n + 3] * u3)
                       for a, sc, row in zip(A, scale, rows)]
        A_dot = self._model_change(s, model_rates, A, rows)
        refs = self.refs
        self.y = [m - r for m, r in zip(self.outputs_of(s), refs.y)]
        rates_now = [model_rates[0], s.qdot, s.rdot, s.pdot] if self._measured_rates else model_rates
        n0, n1, n2, n3 = ((ydd + g1 * y + g2 * (rate - yd) - a_dot) / sc
                          for ydd, g1, y, g2, rate, yd, a_dot, sc
                          in zip(refs.ydd, self._g1, self.y, self._g2, rates_now, refs.yd, A_dot, scale))
        T = self.T
        u_cg = [u + T * (m0 * n0 + m1 * n1 + m2 * n2 + m3 * n3)
                for u, (m0, m1, m2, m3) in zip(u_g, self._inverse())]
        lo, hi = self._e_limits
        self.on_limit = self._limit_handling and not lo <= u_cg[0] <= hi
        if self.on_limit:
            # the direct lift flies the flight path instead of alpha: alpha' -> q - q* (gamma' -> q*)
            n0 = (self._g2[0] * (model_rates[0] - (s.q - refs.y[1])) - A_dot[0]) / scale[0]
            u_cg = self._on_limits(u_cg[0], [n0, n1, n2, n3])
        return u_cg

    def _on_limits(self, e: float, nu: list[float]) -> list[float]:
        """U_CG with the elevator input held on its limit (the nearer one to ``e``) and the
        pitch channel left out (no input can serve it: the other channels must not be bent
        to it), the alpha, r and p channels solved for s, a, r; then, if the direct lift
        leaves +-s_max, it is held there and the alpha channel left out too, r and p solved
        for a and r (``nu``: the channels' right-hand sides divided by their scales)."""
        lo, hi = self._e_limits
        fixed = {0: min(max(e, lo), hi)}
        u_cg = self._reduced(nu, fixed, (0, 2, 3))
        s_max = self.cfg.s_max
        if abs(u_cg[1]) > s_max:
            fixed[1] = math.copysign(s_max, u_cg[1])
            u_cg = self._reduced(nu, fixed, (2, 3))
        return u_cg

    def _reduced(self, nu: list[float], fixed: dict[int, float], channels: tuple[int, ...]) -> list[float]:
        """U_CG with the generic inputs ``fixed`` (index: value) and the ``channels`` kept,
        the free inputs by guarded least squares."""
        n, T, u_g = len(REGRESSORS), self.T, self.u_g
        B = self.identifier.eta[:, n:]
        free = [j for j in range(len(GENERIC)) if j not in fixed]
        rhs = [nu[i] - sum(B[i, j] * (v - u_g[j]) / T for j, v in fixed.items()) for i in channels]
        x = solve_guarded(B[np.ix_(channels, free)], np.array(rhs), self.cfg.singular_cutoff)
        out = list(u_g)
        for j, v in fixed.items():
            out[j] = v
        for j, x_j in zip(free, x):
            out[j] = u_g[j] + T * float(x_j)
        return out

    def _inverse(self) -> list[list[float]]:
        """The guarded inverse of B'_G with its rows divided by their scales, i.e. of the
        generic-input parameters (``guarded_inverse``); they change only at an RLS update,
        so it is formed once per update."""
        ident = self.identifier
        if self._inverse_at[0] != ident.updates:
            n = len(REGRESSORS)
            self._inverse_at = ident.updates, guarded_inverse(ident.eta[:, n:], self.cfg.singular_cutoff)
        return self._inverse_at[1]

    def _model_change(self, s, model_rates: list[float], A: list[float], rows: list[list[float]]) -> list[float]:
        """A'dot: eq. 7b's dA'/dX Xdot with Xdot the identified model's own (alpha, q, r, p
        from ``model_rates``, theta and phi by kinematics; V, beta and h held), by a forward
        difference over ``DERIVATIVE_STEP``. B'_G depends on V, beta and h only (through the
        scales), so along this Xdot B'_Gdot is zero and eq. 7b's B'_Gdot U_G term drops."""
        d = DERIVATIVE_STEP
        alpha_dot, q_dot, r_dot, p_dot = model_rates
        sph, cph = math.sin(s.phi), math.cos(s.phi)
        theta_dot = s.q * cph - s.r * sph
        phi_dot = s.p + (s.q * sph + s.r * cph) * math.tan(s.theta)
        moved = self.model.terms(s.V, s.alpha + d * alpha_dot, s.beta, s.p + d * p_dot, s.q + d * q_dot,
                                 s.r + d * r_dot, s.phi + d * phi_dot, s.theta + d * theta_dot, s.h)
        return [(a1 - a0) / d for a1, a0 in zip(state_rates(*moved, rows), A)]

    # ---------------------------------------------------------------- for recording
    @property
    def epsilon(self) -> list[float]:
        """Eq. 18's identification error per channel [alpha, q, r, p] (filtered units)."""
        return self.identifier.epsilon

    @property
    def tracking(self) -> dict[str, float]:
        """The tracking errors of the controlled outputs: alpha, theta, v, phi (and q, r, p)."""
        refs = self.refs
        return {"alpha": float(self.y[0]), "q": float(self.y[1]), "r": float(self.y[2]), "p": float(self.y[3]),
                "theta": float(self._theta - refs.theta_ref), "phi": float(self._phi - refs.phi_ref),
                "v": float(self._v - refs.v_ref)}

    def parameter_change(self) -> float:
        """Largest |eta - eta0| / |eta0| over the parameters with a nonzero initial value."""
        eta0 = self.eta0
        ident = self.identifier
        if self._change[0] != ident.updates:    # the estimates move only at an update
            nz = np.abs(eta0) > 1e-9
            self._change = ident.updates, float(np.max(np.abs(ident.eta[nz] - eta0[nz]) / np.abs(eta0[nz])))
        return self._change[1]


def guarded_inverse(B: np.ndarray, cutoff: float) -> list[list[float]]:
    """B^-1, or the pseudo-inverse with singular values below ``cutoff`` times the largest
    dropped when B is near-singular (no huge command on an unreachable axis), as rows of
    floats. The law's B is B'_G with each row divided by its channel scale, so dimensionless.
    (The singular values alone first: when none is below the cutoff the plain inverse is the
    pseudo-inverse, at a sixth of its cost.)"""
    B = np.asarray(B, dtype=float)
    sigma = np.linalg.svd(B, compute_uv=False)
    if sigma[-1] > cutoff * sigma[0]:
        return np.linalg.inv(B).tolist()
    return np.linalg.pinv(B, rcond=cutoff).tolist()


def solve_guarded(B: np.ndarray, rhs: np.ndarray, cutoff: float) -> np.ndarray:
    """``guarded_inverse(B, cutoff)`` times rhs: the least-squares solution of B x = rhs
    with the cutoff."""
    return np.asarray(guarded_inverse(B, cutoff)) @ np.asarray(rhs, dtype=float)
