"""Dryden turbulence of MIL-F-8785C: scales, intensities and exactly discretized shaping filters.

Pure model code (math only, no FMI). Units SI inside; the standard's feet appear only in the
constants below. Heights are above ground level (AGL).

Scales and intensities (MIL-F-8785C 3.7.2.3, h in ft):

* below 1000 ft: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, sigma_w = 0.1 W20,
  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4 (W20: wind speed at 20 ft, 15 / 30 /
  45 kt for light / moderate / severe); h is clamped to 10 ft below (the low-altitude model
  is not defined at the ground: L_w -> 0);
* above 2000 ft: L_u = L_v = L_w = 1750 ft, sigma_u = sigma_v = sigma_w from the
  probability-of-exceedance table (MIL-F-8785C fig. 7; light 1e-2, moderate 1e-3, severe 1e-5);
* between: every scale and intensity linear in h between its values at 1000 and 2000 ft.

Shaping filters, time constant tau = L / V (frozen field, airspeed V), each producing a
unit-variance signal y that is scaled by sigma(h) at the output (so the intensity follows
the altitude without jumps):

* u (first order, 1 / (1 + tau s)): y_{k+1} = a y_k + sqrt(1 - a^2) n_k, a = exp(-dt/tau)
  (the zero-order-hold discretization normalised to unit variance, which is also the exact
  sampling of the continuous process);
* v, w ((1 + sqrt(3) tau s) / (1 + tau s)^2): two cascaded lags x1, x2 and
  y = sqrt(3) x1 + (1 - sqrt(3)) x2; the white noise is held over the step (zero-order
  hold), the transition is exact (matrix exponential in closed form) and the noise gain
  makes the stationary variance of y exactly 1 (discrete Lyapunov equation, closed form);
* p_g (first order, tau_p = 4 b / (pi V)) with sigma_p^2 = 0.8 pi^2 sigma_w^2
  (pi L_w / 4 b)^(1/3) / (8 b L_w), the integral of the MIL-F-8785C spectrum;
* q_g = -(s / V) / (1 + tau_q s) w_g and r_g = +(s / V) / (1 + tau_r s) v_g (tau_q = 4b/(pi V),
  tau_r = 3b/(pi V)), written as q_g = (pi / 4b) (lag_q(w_g) - w_g) and
  r_g = (pi / 3b) (v_g - lag_r(v_g)): a lag of the (unit) w or v signal, discretized exactly
  for an input linear between the samples (first-order hold).
"""

from __future__ import annotations

import math
from bisect import bisect_left
from typing import NamedTuple

FT = 0.3048
"""metres per foot"""
KT = 1852.0 / 3600.0
"""m/s per knot"""

LOW_ALTITUDE_TOP = 1000.0 * FT
HIGH_ALTITUDE_BOTTOM = 2000.0 * FT
HIGH_ALTITUDE_SCALE = 1750.0 * FT
MIN_HEIGHT = 10.0 * FT
"""Below 10 ft AGL the scales and intensities are those of 10 ft."""

INTENSITY_NAMES = {1: "light", 2: "moderate", 3: "severe"}
W20_OF_INTENSITY = {1: 15.0 * KT, 2: 30.0 * KT, 3: 45.0 * KT}
"""Wind speed at 20 ft [m/s] of the low-altitude model (MIL-F-8785C fig. 11)."""

POE_ALTITUDES_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0,
                    55000.0, 65000.0, 75000.0, 80000.0)
POE_SIGMA_FT_S = {
    # probability of exceedance -> sigma [ft/s] at POE_ALTITUDES_FT (MIL-F-8785C fig. 7)
    1e-2: (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    1e-3: (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    1e-5: (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
}
EXCEEDANCE_OF_INTENSITY = {1: 1e-2, 2: 1e-3, 3: 1e-5}

SQRT3 = math.sqrt(3.0)
DRYDEN2_C1 = SQRT3
DRYDEN2_C2 = 1.0 - SQRT3
"""y = C1 x1 + C2 x2 realises (1 + sqrt(3) tau s) / (1 + tau s)^2 with two cascaded lags."""


class Scales(NamedTuple):
    """Turbulence scale lengths [m] and intensities [m/s] at one height."""

    L_u: float
    L_v: float
    L_w: float
    sigma_u: float
    sigma_v: float
    sigma_w: float


_new_tuple = tuple.__new__


def _scales(L_u: float, L_v: float, L_w: float, sigma_u: float, sigma_v: float, sigma_w: float) -> Scales:
    """A Scales built at tuple speed (the NamedTuple constructor is a Python-level call)."""
    return _new_tuple(Scales, (L_u, L_v, L_w, sigma_u, sigma_v, sigma_w))


def _table(h: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Linear interpolation in a table, held constant outside it."""
    i = bisect_left(xs, h)
    if i == 0:
        return ys[0]
    if i == len(xs):
        return ys[-1]
    f = (h - xs[i - 1]) / (xs[i] - xs[i - 1])
    return ys[i - 1] + f * (ys[i] - ys[i - 1])


def high_altitude_sigma(h: float, exceedance: float) -> float:
    """sigma [m/s] at height h [m] from the exceedance table (same value for u, v, w)."""
    return FT * _table(h / FT, POE_ALTITUDES_FT, POE_SIGMA_FT_S[exceedance])


def low_altitude_scales(h: float, W20: float) -> Scales:
    """MIL-F-8785C low-altitude scales and intensities at height h [m] (clamped to 10 ft)."""
    h_ft = max(h, MIN_HEIGHT) / FT
    k = 0.177 + 0.000823 * h_ft
    L_uv = FT * h_ft / k ** 1.2
    sigma_w = 0.1 * W20
    sigma_uv = sigma_w / k ** 0.4
    return _scales(L_uv, L_uv, FT * h_ft, sigma_uv, sigma_uv, sigma_w)


def scales(h: float, W20: float, exceedance: float) -> Scales:
    """Scales and intensities at height h [m] AGL: low-altitude model below 1000 ft,
    1750 ft and the exceedance table above 2000 ft, linear in h between."""
    if h <= LOW_ALTITUDE_TOP:
        return low_altitude_scales(h, W20)
    high_sigma = high_altitude_sigma(max(h, HIGH_ALTITUDE_BOTTOM), exceedance)
    if h >= HIGH_ALTITUDE_BOTTOM:
        return _scales(HIGH_ALTITUDE_SCALE, HIGH_ALTITUDE_SCALE, HIGH_ALTITUDE_SCALE,
                       high_sigma, high_sigma, high_sigma)
    # at 1000 ft the low-altitude model is isotropic: L = 1000 ft, sigma = sigma_w = 0.1 W20
    f = (h - LOW_ALTITUDE_TOP) / (HIGH_ALTITUDE_BOTTOM - LOW_ALTITUDE_TOP)
    L = LOW_ALTITUDE_TOP + f * (HIGH_ALTITUDE_SCALE - LOW_ALTITUDE_TOP)
    sigma_low = 0.1 * W20
    sigma = sigma_low + f * (high_sigma - sigma_low)
    return _scales(L, L, L, sigma, sigma, sigma)


def sigma_p(sigma_w: float, L_w: float, span: float) -> float:
    """Standard deviation [rad/s] of p_g: the integral of the MIL-F-8785C spectrum
    Phi_p(Omega) = sigma_w^2 / L_w 0.8 (pi L_w / 4b)^(1/3) / (1 + (4 b Omega / pi)^2)."""
    return sigma_w * math.sqrt(0.8 * (math.pi * L_w / (4.0 * span)) ** (1.0 / 3.0)
                               * math.pi ** 2 / (8.0 * span * L_w))


# ---------------------------------------------------------------- discretization at step dt
# Each function takes eps = dt / tau and em = 1 - exp(-eps) = -expm1(-eps) (computed once
# per time constant by the caller; em keeps its precision for small eps).
def lag(eps: float, em: float) -> tuple[float, float]:
    """(a, b) of the unit-variance first-order Gauss-Markov step y' = a y + b n."""
    return 1.0 - em, math.sqrt(em * (2.0 - em))


STATIONARY_DRYDEN2 = (0.5, 0.25, 0.25)
"""(P11, P12, P22) of the continuous two-lag realisation scaled to var(y) = 1: the
covariance a stationary start draws (x1, x2) from."""


def dryden2(eps: float, em: float) -> tuple[float, float, float, float]:
    """Step of the two-lag realisation of (1 + sqrt(3) tau s) / (1 + tau s)^2 with the white
    noise held over dt: x1' = a x1 + g1 n, x2' = a x2 + e x1 + g2 n (e = a dt / tau),
    y = C1 x1 + C2 x2, the noise gain scaled so that var(y) = 1 in the stationary state.

    Returns (a, e, g1, g2).
    """
    a = 1.0 - em
    e = eps * a
    gamma1, gamma2 = em, em - e
    d = em * (2.0 - em)      # 1 - a^2
    # stationary covariance for unit noise (discrete Lyapunov P = F P F^T + G G^T, F lower triangular)
    P11 = gamma1 * gamma1 / d
    P12 = (e * a * P11 + gamma1 * gamma2) / d
    P22 = (e * e * P11 + 2.0 * e * a * P12 + gamma2 * gamma2) / d
    var_y = DRYDEN2_C1 * DRYDEN2_C1 * P11 + 2.0 * DRYDEN2_C1 * DRYDEN2_C2 * P12 + DRYDEN2_C2 * DRYDEN2_C2 * P22
    s = 1.0 / math.sqrt(var_y)
    return a, e, gamma1 * s, gamma2 * s


def first_order_hold_lag(eps: float, em: float) -> tuple[float, float, float]:
    """(a, b0, b1) of the exact step of tau z' = -z + y for y linear between y_k and y_{k+1}:
    z_{k+1} = a z_k + b0 y_k + b1 y_{k+1}."""
    a = 1.0 - em
    k = em / eps     # (tau / dt) (1 - a)
    return a, k - a, 1.0 - k


# ---------------------------------------------------------------- theory (for checks and docs)
def spectrum(f, sigma: float, L: float, V: float, axis: str):
    """One-sided power spectral density [(m/s)^2/Hz] at frequency f [Hz] (float or numpy array)
    of the MIL-F-8785C Dryden u (``axis`` "u") or v, w ("v", "w") turbulence seen at airspeed
    V: the spatial spectrum Phi(Omega) at Omega = 2 pi f / V, times 2 pi / V."""
    Omega_L = 2.0 * math.pi * f / V * L
    if axis == "u":
        phi = sigma ** 2 * 2.0 * L / math.pi / (1.0 + Omega_L ** 2)
    else:
        phi = sigma ** 2 * L / math.pi * (1.0 + 3.0 * Omega_L ** 2) / (1.0 + Omega_L ** 2) ** 2
    return phi * 2.0 * math.pi / V
