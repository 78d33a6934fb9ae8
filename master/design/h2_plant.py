"""The H2 landing law's plant ([Liao2005] sec. II.D): trim and numerical linearization of the
nonlinear airframe, normal and with one surface stuck.

State x_p = [u w q theta v p r phi psi P_E] (SI, rad; P_E the lateral position, east of the
runway centreline for a runway along north, the trim heading 0), inputs the five surfaces
u = [de_left de_right da_left da_right dr] (``surfaces.SPLIT_SURFACES``; [Liao2005]'s
[d_hl d_hr d_al d_ar d_r] with the elevator halves for the stabilators), disturbances the
wind in body axes w = [W_bx W_by W_bz] [m/s], outputs y = [beta hdot d_lat].

The trim is straight, wings-level flight at constant altitude (phi = 0, p = q = r = 0,
theta = alpha): six equations (udot ... rdot = 0) in alpha, beta, the axis commands de, da, dr
and the thrust. A stuck surface stays at its angle; the healthy surfaces of its axis take the
axis command by the mixer's shares, so a stuck aileron is balanced by the other aileron, the
rudder, the differential elevator and sideslip. The stuck surface's column of B is zero.

Linearization is by central differences of the airframe's own derivative and output functions
(``AirframeModel.derivatives``, ``output_values``) with a relative step; the same Jacobian with
half the step measures the truncation error, which ``Linearization.step_error`` reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ftfc_fmus.airframe.model import CROSS_EFFECTS, AirframeModel
from ftfc_fmus.common.aircraft import Aircraft
from ftfc_fmus.common.surfaces import COMMAND_SHARE, SPLIT_SURFACES, asymmetry, axis_deflections
from scipy.optimize import fsolve

STATE_NAMES = ("u", "w", "q", "theta", "v", "p", "r", "phi", "psi", "P_E")
"""[Liao2005]'s plant state x_p, in its order."""
OUTPUT_NAMES = ("beta", "hdot", "d_lat")
"""The measured outputs y the law tracks."""
DISTURBANCE_NAMES = ("W_bx", "W_by", "W_bz")
"""The wind in body axes [m/s]."""
AIRFRAME_INDEX = {"u": 0, "v": 1, "w": 2, "p": 3, "q": 4, "r": 5, "phi": 6, "theta": 7, "psi": 8, "P_E": 10}
"""Where each x_p state sits in the airframe's 12-state vector (P_E is y_e: runway along north)."""
TRIM_TOLERANCE = 1e-9
"""Largest accepted trim residual [m/s2, rad/s2]."""


@dataclass(frozen=True)
class StuckSurface:
    """One vertex fault: ``surface`` (a name of ``SPLIT_SURFACES``) held at ``angle`` [rad]."""

    surface: str
    angle: float

    @property
    def label(self) -> str:
        """A short name, e.g. ``da_left@+0.325``."""
        return f"{self.surface}@{self.angle:+.3f}"


@dataclass(frozen=True)
class TrimPoint:
    """A straight, level, wings-level equilibrium: airframe state, the five surfaces [rad],
    thrust [N], and the solved alpha, beta [rad]."""

    state: tuple[float, ...]
    surfaces: tuple[float, ...]
    thrust: float
    alpha: float
    beta: float


@dataclass(frozen=True)
class Linearization:
    """x_p' = A x_p + B u + G w, y = C x_p at one trim, and the step check."""

    trim: TrimPoint
    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    C: np.ndarray
    B_thrust: np.ndarray
    """d(x_p')/d(thrust) [per N]: the column through which the airspeed hold acts."""
    step_error: float
    """Largest |J(h) - J(h/2)| over all entries, relative to the entry's column scale."""


def design_model(ac: Aircraft) -> AirframeModel:
    """The airframe the FMU flies by default: the data file's enabled split-surface estimates."""
    cross = {n: ac.estimates[n].value for n in CROSS_EFFECTS if ac.estimates[n].enabled}
    return AirframeModel(ac, cross=cross)


def surfaces_from_axes(de: float, da: float, dr: float, stuck: StuckSurface | None) -> list[float]:
    """The five surfaces of axis commands (de, da, dr) by the mixer's shares, the stuck one
    held at its angle."""
    axis = {"de": de, "da": da, "dr": dr}
    values = [COMMAND_SHARE[s] * axis[s[:2]] for s in SPLIT_SURFACES]
    if stuck is not None:
        values[SPLIT_SURFACES.index(stuck.surface)] = stuck.angle
    return values


def level_state(V: float, alpha: float, beta: float, altitude: float) -> list[float]:
    """Airframe state of straight, wings-level flight at constant altitude (theta = alpha)."""
    return [V * math.cos(alpha) * math.cos(beta), V * math.sin(beta), V * math.sin(alpha) * math.cos(beta),
            0.0, 0.0, 0.0, 0.0, alpha, 0.0, 0.0, 0.0, -altitude]


def _derivatives(model: AirframeModel, x, surfaces, thrust: float, wind=(0.0, 0.0, 0.0)) -> list[float]:
    five = [float(s) for s in surfaces]
    return model.derivatives(x, *axis_deflections(*five), thrust, (*wind, 0.0, 0.0, 0.0),
                             asymmetry(*five[:4]))


def trim_point(model: AirframeModel, altitude: float, airspeed: float,
               stuck: StuckSurface | None = None) -> TrimPoint:
    """Solve udot = vdot = wdot = pdot = qdot = rdot = 0 for (alpha, beta, de, da, dr, thrust).

    Raises ValueError naming the condition and the fault when no trim is found.
    """
    def residual(z):
        alpha, beta, de, da, dr, thrust = z
        x = level_state(airspeed, alpha, beta, altitude)
        d = _derivatives(model, x, surfaces_from_axes(de, da, dr, stuck), thrust)
        return [d[0], d[1], d[2], d[3] * 10.0, d[4] * 10.0, d[5] * 10.0]

    z0 = [0.1, 0.0, 0.0, 0.0, 0.0, 3000.0]
    sol = fsolve(residual, z0, xtol=1e-12, maxfev=4000)
    error = max(abs(v) for v in residual(sol))
    name = stuck.label if stuck else "normal"
    if not error < TRIM_TOLERANCE:
        raise ValueError(f"no trim at {altitude:g} m / {airspeed:g} m/s ({name}): residual {error:.2e}")
    alpha, beta, de, da, dr, thrust = (float(v) for v in sol)
    return TrimPoint(tuple(level_state(airspeed, alpha, beta, altitude)),
                     tuple(surfaces_from_axes(de, da, dr, stuck)), thrust, alpha, beta)


def _plant_outputs(model: AirframeModel, x, surfaces, thrust: float, wind) -> np.ndarray:
    """(x_p', y) at airframe state x: the ten x_p derivatives and beta, hdot, d_lat."""
    d = _derivatives(model, x, surfaces, thrust, wind)
    body = model.body_wind(x, (*wind, 0.0, 0.0, 0.0))
    u, v, w = x[0] - body[0], x[1] - body[1], x[2] - body[2]
    beta = math.asin(v / math.sqrt(u * u + v * v + w * w))
    xdot = [d[AIRFRAME_INDEX[n]] for n in STATE_NAMES]
    return np.array([*xdot, beta, -d[11], x[10]])


def _jacobian(f, z0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    cols = []
    for k in range(len(z0)):
        dz = np.zeros(len(z0))
        dz[k] = steps[k]
        cols.append((f(z0 + dz) - f(z0 - dz)) / (2.0 * steps[k]))
    return np.column_stack(cols)


def linearize(model: AirframeModel, tp: TrimPoint, stuck: StuckSurface | None,
              relative_step: float, wind_down: float = 0.0) -> Linearization:
    """The plant at trim ``tp`` by central differences (module docstring); the stuck surface's
    column of B is zero. ``relative_step``: the step of each variable relative to its scale
    (V for velocities and wind, 1 rad for angles and rates, 100 m for P_E, 1 rad per surface).
    ``wind_down`` [m/s, NED down positive: an updraft is negative]: a steady vertical wind the
    trim flies in (``tp`` is air-relative; the state is then the air-relative velocity plus the
    wind): the attitude then turns the wind into the body axes, a sideslip of about
    -wind_down phi / V per bank angle, which the still-air model does not have."""
    base_wind = np.array([0.0, 0.0, wind_down])
    x0 = list(tp.state)
    x0[:3] = np.add(x0[:3], model.body_wind(tp.state, (*base_wind, 0.0, 0.0, 0.0))).tolist()
    V = tp.state[0] ** 2 + tp.state[1] ** 2 + tp.state[2] ** 2
    scale = {"u": V ** 0.5, "v": V ** 0.5, "w": V ** 0.5, "P_E": 100.0}
    R_bn = np.column_stack([model.body_wind(tp.state, (*e, 0.0, 0.0, 0.0)) for e in np.eye(3)])  # NED -> body
    R_nb = R_bn.T
    z0 = np.concatenate([np.zeros(len(STATE_NAMES)), np.array(tp.surfaces), np.zeros(3), [tp.thrust]])
    n, m = len(STATE_NAMES), len(SPLIT_SURFACES)

    def f(z):
        x = list(x0)
        for k, name in enumerate(STATE_NAMES):
            x[AIRFRAME_INDEX[name]] += z[k]
        return _plant_outputs(model, x, z[n:n + m], z[-1], base_wind + R_nb @ z[n + m:n + m + 3])

    steps_of = np.array([scale.get(s, 1.0) for s in STATE_NAMES] + [1.0] * m + [V ** 0.5] * 3 + [tp.thrust])
    J = _jacobian(f, z0, relative_step * steps_of)
    J_half = _jacobian(f, z0, 0.5 * relative_step * steps_of)
    error = float(np.max(np.abs(J - J_half) * steps_of / np.maximum(np.max(np.abs(J) * steps_of, axis=1,
                                                                            keepdims=True), 1e-300)))
    # y = C x_p as in [Liao2005] eq. 17: the air-relative beta's direct wind term is left out
    A, B, G, C = J[:n, :n], J[:n, n:n + m].copy(), J[:n, n + m:n + m + 3], J[n:, :n]
    if stuck is not None:
        B[:, SPLIT_SURFACES.index(stuck.surface)] = 0.0
    return Linearization(tp, A, B, G, C, J[:n, -1], error)
