"""The reliable H2 automatic-landing law of [Liao2005] (pure model code, no FMI).

    u = u_trim + K x_a + u_fade          (eq. 26, 48; the five surfaces [rad])
    x_a = [int e_beta, edot_h, int e_lat, e_h, int e_h, x_p - x_p,trim]
    x_p = [u w q theta v p r phi psi P_E],  P_E = d_lat,  psi relative to the runway heading

with e_beta = beta_r - beta (beta_r = 0), e_h = h_ref - h_runway (= d_lon), e_lat = 0 - d_lat,
and edot_h the altitude-error rate filtered by mu / (s + mu) (eq. 21-22). K, mu, u_trim and the
trim state come from ``h2_gains.toml`` (``ftfc design h2``, bundled with the FMU).

Thrust: eq. 49's airspeed hold, written for the Citation in thrust per unit mass,

    thrust = thrust_trim + m (k_iV int(V_r - V) - k_u (u - u_trim) - k_w (w - w_trim))

(the design's trim thrust and gains, ``h2_gains.toml``: its proportional part is closed in the
design plant) with V_r the approach table's V_glide until the flare and V_flare in it.

The mode sequence (``MODES``): level until the height reference first descends, glide path
once hdot_ref < 0 (it stays on), flare below ``h_flare``
above the runway (the references h_ref, hdot_ref of the runway signals give the path; the mode
selects the airspeed reference and is an output).

Go-around (ours, not [Liao2005]; ``go_around``, off by default: the paper's law): when the approach is no longer
stabilized (before the flare the airspeed more than ``go_around_dV`` above V_glide with the
thrust at its floor: a shear the airspeed hold cannot absorb, whose path is held only by
trading it into airspeed; or alpha at the data file's
alpha_max), the law leaves the runway's path for its own reference: from the height it has,
up at ``go_around_climb`` to ``go_around_height`` above the runway, at V_glide (mode 3, held
to the end). Until it triggers the law is the paper's, bit for bit.

Engagement (the first step): the three integrators of x_a are set by least squares so that
K x_a matches the surfaces' measured deviation from trim, the filtered rate starts at the
measured error rate, the airspeed integrator so that the thrust equals the applied thrust; what
the integrators cannot match (``u_fade``) fades out with ``tau_engage``. Engaging on the glide
path therefore gives no jump in any command.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..common.aircraft import DATA_FILE, Aircraft, citation
from ..common.atmosphere import G0
from ..common.parameters import param
from ..common.surfaces import SPLIT_SURFACES, surface_limits

GAINS_FILE = Path(__file__).resolve().parent.parent / "data" / "h2_gains.toml"
"""The design's data file (``ftfc design h2`` writes it; the FMU bundles it)."""
MODES = ("level", "glide", "flare", "go_around")
"""The landing's modes, by their number in the ``mode`` output (0, 1, 2, 3)."""
GO_AROUND = MODES.index("go_around")
INTEGRATOR_COLUMNS = (0, 2, 4)
"""The columns of K of the integrators int e_beta, int e_lat, int e_h (engagement match)."""


@dataclass(frozen=True)
class H2Gains:
    """What the law takes from the design's data file."""

    K: np.ndarray
    mu: float
    surfaces: tuple[float, ...]
    state: tuple[float, ...]
    thrust: float
    airspeed: float
    k_u: float
    k_w: float
    k_iV: float


@lru_cache(maxsize=4)
def _design_data(path: Path) -> dict:
    """The parsed design file (cached: a second FMU instance in the same process, e.g. the
    standard law after the reliable one, must not read it again from the first instance's
    unpacked folder, which the importer may have removed)."""
    with open(path, "rb") as f:
        return tomllib.load(f)


def load_gains(path: Path = GAINS_FILE, law: str = "reliable") -> H2Gains:
    """The gains of ``law`` (reliable, standard or common) and the normal trim of ``path``;
    ValueError naming the file and key when one is missing."""
    data = _design_data(path)
    try:
        normal = data["vertex"][0]
        K = np.array(data["laws"][law]["K"], dtype=float)
        st = data["settings"]
        return H2Gains(K, float(st["mu"]), tuple(normal["surfaces"]), tuple(normal["state"]),
                       float(normal["thrust"]), float(st["airspeed"]), float(st["k_u"]), float(st["k_w"]),
                       float(st["k_iV"]))
    except (KeyError, IndexError) as exc:
        raise ValueError(f"{path.name}: missing {exc} (law {law!r})") from None


@dataclass
class H2Config:
    """The law's FMU parameters (each field the parameter of the same name)."""

    law: int = param(0, None, "gains of the design file: 0 reliable (Theorem 4.1), 1 standard H2, 2 common "
                              "Lyapunov (Lemma 4.1)")
    h_flare: float = param(12.0, "m", "height above the runway below which the flare mode (V_flare) is on")
    tau_engage: float = param(2.0, "s", "time constant with which the engagement residual fades out")
    tau_path: float = param(3.0, "s", "time constant of the low pass on the path angle that shifts the pitch "
                                      "reference (trim pitch + path angle)")
    go_around: bool = param(False, None, "go around when the approach is not stabilized (ours, not [Liao2005]): "
                                         "before the flare the airspeed go_around_dV above V_glide with the thrust at "
                                         "its floor, or alpha at alpha_max (false, the default: the paper's law)")
    go_around_dV: float = param(5.0, "m/s", "airspeed excess over V_glide (with the thrust at its floor, before the "
                                            "flare) that starts the go-around")
    go_around_climb: float = param(6.0, "m/s", "climb rate of the go-around's height reference")
    go_around_height: float = param(300.0, "m", "height above the runway at which the go-around levels off")
    scaled_side_velocity: bool = param(True, None, "feed back x_p's side velocity v scaled by the design airspeed "
                                                    "over the airspeed (ours, not [Liao2005]: keeps the lateral loop "
                                                    "stable away from the design airspeed; false: v as designed)")

    def check(self) -> None:
        """Raise ValueError naming the first invalid field."""
        if self.law not in (0, 1, 2):
            raise ValueError(f"law = {self.law!r}: must be 0, 1 or 2")
        for name in ("h_flare", "tau_engage", "tau_path", "go_around_dV", "go_around_climb", "go_around_height"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} = {value!r}: must be finite and >= 0")


LAW_NAMES = ("reliable", "standard", "common")
"""The design file's laws by the ``law`` parameter."""


def approach_speeds(aircraft: Aircraft) -> tuple[float, float]:
    """(V_glide, V_flare) [m/s] of the data file's ``[approach]`` table (``aircraft.approach``)."""
    try:
        return float(aircraft.approach["V_glide"]), float(aircraft.approach["V_flare"])
    except KeyError as exc:
        raise ValueError(f"{DATA_FILE.name}: [approach] has no {exc}") from None


def path_angle(hdot_ref: float, V: float) -> float:
    """[rad] the reference's flight-path angle asin(hdot_ref / V) (negative descending)."""
    return math.asin(max(-1.0, min(1.0, hdot_ref / max(V, 1.0))))


def vertical_speed(u: float, v: float, w: float, phi: float, theta: float) -> float:
    """hdot [m/s] from the body velocity and attitude (the NED kinematics' -z_d rate)."""
    return u * math.sin(theta) - v * math.sin(phi) * math.cos(theta) - w * math.cos(phi) * math.cos(theta)


class H2Law:
    """u = u_trim + K x_a on the five surfaces, eq. 49's thrust, the landing's modes."""

    name = "H2"

    def __init__(self, config: H2Config | None = None, aircraft: Aircraft | None = None,
                 gains: H2Gains | None = None) -> None:
        self.config = config or H2Config()
        self.config.check()
        self.aircraft = aircraft or citation()
        self.V_glide, self.V_flare = approach_speeds(self.aircraft)
        self.thrust_floor = -self.aircraft.approach["speed_brake_drag"]
        self.gains = gains or load_gains(law=LAW_NAMES[self.config.law])
        limits = surface_limits(self.aircraft.limits)
        self.lo = np.array([limits[s][0] for s in SPLIT_SURFACES])
        self.hi = np.array([limits[s][1] for s in SPLIT_SURFACES])
        self.started = False
        self.x_a = np.zeros(self.gains.K.shape[1])
        self.u_fade = np.zeros(len(SPLIT_SURFACES))
        self.i_V = 0.0
        self.mode = 0
        self.surfaces = np.array(self.gains.surfaces)
        self.thrust = self.gains.thrust
        self.gamma_f = 0.0
        self.runway_heading = 0.0
        """[rad] the runway's heading: psi - heading_runway at engagement (the runway's own
        signal; psi of x_p is taken relative to it)."""
        self.go_around_start: tuple[float, float] | None = None
        """(time [s], height above the runway [m]) at which the go-around began; None before."""

    def plant_deviation(self, s) -> np.ndarray:
        """x_p - x_p,trim from the inputs ``s`` (runway-relative psi and P_E = d_lat; theta
        against the trim pitch plus the path angle, ``path_angle``)."""
        x0 = self.gains.state
        dpsi = math.remainder(s.psi - self.runway_heading - x0[8], math.tau)
        dtheta = s.theta - x0[7] - self.gamma_f
        dv = s.v - x0[1]
        if self.config.scaled_side_velocity and s.V > 0.0:
            dv *= self.gains.airspeed / s.V
        return np.array([s.u - x0[0], s.w - x0[2], s.q, dtheta, dv, s.p, s.r, s.phi, dpsi, s.d_lat])

    def _mode(self, s) -> int:
        if self.go_around_start is not None:
            return GO_AROUND
        if s.h_runway < self.config.h_flare:
            return 2
        return 1 if (self.mode >= 1 or s.hdot_ref < 0.0) else 0

    def engage(self, s, x_p: np.ndarray) -> None:
        """Bumpless start (module docstring)."""
        e_h = s.h_ref - s.h_runway
        self.x_a[:] = 0.0
        self.x_a[1] = s.hdot_ref - vertical_speed(s.u, s.v, s.w, s.phi, s.theta)
        self.x_a[3] = e_h
        self.x_a[5:] = x_p
        measured = np.array([getattr(s, f"{n}_m") for n in SPLIT_SURFACES]) - np.array(self.gains.surfaces)
        K = self.gains.K
        rest = measured - K @ self.x_a
        cols = list(INTEGRATOR_COLUMNS)
        ints, *_ = np.linalg.lstsq(K[:, cols], rest, rcond=None)
        self.x_a[cols] = ints
        self.u_fade = measured - K @ self.x_a
        g, m = self.gains, self.aircraft.mass
        held = s.thrust_applied - self._thrust_without_integral(s, s.hdot_ref)
        self.i_V = held / (m * g.k_iV) if g.k_iV > 0.0 else 0.0
        self.mode = self._mode(s)
        self.started = True

    def unstabilized(self, s) -> bool:
        """Whether the approach is no longer stabilized (module docstring): before the flare,
        the airspeed more than ``go_around_dV`` above V_glide with the last thrust command at its
        floor; in any mode, alpha at alpha_max. (In the flare the airspeed reference drops to
        V_flare, so its excess says nothing of a shear.)"""
        overspeed = (self.mode != 2 and self.thrust <= self.thrust_floor
                     and s.V > self.V_glide + self.config.go_around_dV)
        return overspeed or s.alpha >= self.aircraft.alpha_max

    def references(self, s, t: float) -> tuple[float, float]:
        """(h_ref [m], hdot_ref [m/s]) the law tracks: the runway's path, or after a go-around
        began the climb from its height at ``go_around_climb`` to ``go_around_height``."""
        if self.go_around_start is None:
            return s.h_ref, s.hdot_ref
        t0, h0 = self.go_around_start
        c = self.config
        top = max(h0, c.go_around_height)
        h_ref = h0 + c.go_around_climb * (t - t0)
        return (h_ref, c.go_around_climb) if h_ref < top else (top, 0.0)

    def step(self, s, t: float, h: float) -> tuple[np.ndarray, float]:
        """The five surface commands [rad] and the thrust command [N] for the step h [s]."""
        if not self.started:
            self.gamma_f = path_angle(s.hdot_ref, s.V)
            self.runway_heading = math.remainder(s.psi - s.heading_runway, math.tau)
            self.engage(s, self.plant_deviation(s))
        elif self.go_around_start is None and self.config.go_around and self.unstabilized(s):
            self.go_around_start = (t, s.h_runway)
        h_ref, hdot_ref = self.references(s, t)
        x_p = self.plant_deviation(s)
        g = self.gains
        self.mode = self._mode(s)
        hdot = vertical_speed(s.u, s.v, s.w, s.phi, s.theta)
        e_h = h_ref - s.h_runway
        x = self.x_a
        x[5:] = x_p
        x[3] = e_h
        u = np.array(g.surfaces) + g.K @ x + self.u_fade
        self.surfaces = np.minimum(np.maximum(u, self.lo), self.hi)
        # integrate after the command (the command uses the states at t): eq. 22, int e
        x[0] += -s.beta * h
        x[1] += h * g.mu * ((hdot_ref - hdot) - x[1])
        x[2] += -s.d_lat * h
        x[4] += e_h * h
        tau = self.config.tau_path
        self.gamma_f += (path_angle(hdot_ref, s.V) - self.gamma_f) * (1.0 - math.exp(-h / tau) if tau > 0.0 else 1.0)
        self.u_fade *= math.exp(-h / self.config.tau_engage) if self.config.tau_engage > 0.0 else 0.0
        self.thrust = self._thrust(s, h, hdot_ref)
        return self.surfaces, self.thrust

    def _thrust_without_integral(self, s, hdot_ref: float) -> float:
        """[N] eq. 49 without its integral: the trim thrust, the weight's component along the
        reference path (m g sin gamma_r, gamma_r of ``hdot_ref`` [m/s]) and the proportional
        feedback on u and w."""
        g, x0, m = self.gains, self.gains.state, self.aircraft.mass
        return (g.thrust + m * G0 * math.sin(path_angle(hdot_ref, s.V))
                - m * (g.k_u * (s.u - x0[0]) + g.k_w * (s.w - x0[2])))

    def _thrust(self, s, h: float, hdot_ref: float) -> float:
        """[N] eq. 49's airspeed hold, at least ``thrust_floor`` (the speed brakes), its integral
        held while the floor limits it and the airspeed is above V_r."""
        V_r = self.V_flare if self.mode == 2 else self.V_glide
        want = self._thrust_without_integral(s, hdot_ref) + self.aircraft.mass * self.gains.k_iV * self.i_V
        error = V_r - s.V
        if not (want <= self.thrust_floor and error < 0.0):
            self.i_V += error * h
        return max(want, self.thrust_floor)
