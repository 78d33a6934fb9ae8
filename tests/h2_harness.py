"""A straight-in approach flown by ControllerH2's law on the nonlinear airframe (no FMI).

Runway along north with its threshold at ``threshold`` [m] north of the start; the glide
path's height reference h_ref = min(h0, tan(gamma) (threshold - x_n)); d_lat = y_e, h_runway
= h (the runway at sea level). Each 0.01 s step the law reads the state at t, the five servos
(first order, the data file's bandwidth, position limits) step on its commands, the airframe
steps on the servos' positions (RK4); a stuck surface holds its angle from ``stuck_time``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.surfaces import SPLIT_SURFACES, asymmetry, axis_deflections, surface_limits


@dataclass
class Inputs:
    """The law's inputs by their contract names."""

    u: float = 0.0
    v: float = 0.0
    w: float = 0.0
    p: float = 0.0
    q: float = 0.0
    r: float = 0.0
    phi: float = 0.0
    theta: float = 0.0
    psi: float = 0.0
    V: float = 0.0
    alpha: float = 0.0
    beta: float = 0.0
    thrust_applied: float = 0.0
    x_runway: float = 0.0
    d_lat: float = 0.0
    h_runway: float = 0.0
    h_ref: float = 0.0
    hdot_ref: float = 0.0
    heading_runway: float = 0.0


def fly_approach(law, model, x0, surfaces0, thrust0, duration: float, threshold: float, gamma: float,
                 stuck: tuple[str, float] | None = None, stuck_time: float = 0.0, h: float = 0.01):
    """Fly and return (times, states, d_lon, surfaces) arrays."""
    ac = citation()
    lim = surface_limits(ac.limits)
    lo = np.array([lim[s][0] for s in SPLIT_SURFACES])
    hi = np.array([lim[s][1] for s in SPLIT_SURFACES])
    g = 1.0 - math.exp(-h * ac.bandwidth)
    x, servo, thrust = list(x0), np.array(surfaces0, dtype=float), thrust0
    h0 = -x0[11]
    s = Inputs()
    rows = []
    for k in range(int(round(duration / h))):
        t = k * h
        out = model.outputs(x, *axis_deflections(*servo), thrust, asym=asymmetry(*servo[:4]))
        (s.u, s.v, s.w, s.p, s.q, s.r, s.phi, s.theta, s.psi) = x[:9]
        s.V, s.alpha, s.beta, s.thrust_applied = out["V"], out["alpha"], out["beta"], thrust
        for name, value in zip(SPLIT_SURFACES, servo):
            setattr(s, f"{name}_m", float(value))
        s.x_runway, s.d_lat, s.h_runway = x[9] - threshold, x[10], -x[11]
        on_path = math.tan(gamma) * (threshold - x[9])
        s.h_ref = min(h0, on_path)
        s.hdot_ref = -math.tan(gamma) * out["V_ground"] if on_path < h0 else 0.0
        rows.append([t, *x, s.h_ref - s.h_runway, *servo])
        cmd, thrust = law.step(s, t, h)
        servo = np.clip(servo + g * (np.asarray(cmd) - servo), lo, hi)
        if stuck is not None and t >= stuck_time:
            servo[SPLIT_SURFACES.index(stuck[0])] = stuck[1]
        x = model.step(x, *axis_deflections(*servo), thrust, h, asym=asymmetry(*servo[:4]))
    return np.array(rows)
