"""Level, wings-level trim of the airframe model (scipy root finding)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from scipy.optimize import fsolve

from ..common.aircraft import citation
from .model import AirframeModel, state_from_trim

RESIDUAL_CONVERGED = 1e-12
"""Largest |udot|, |wdot| [m/s2], |qdot| [rad/s2] accepted as a trim when fsolve reports no
progress rather than convergence."""


class TrimError(ValueError):
    """No valid trim exists; the message gives the numbers."""


@dataclass(frozen=True)
class Trim:
    """Trimmed level flight: angle of attack = pitch [rad], elevator [rad], thrust [N]."""

    altitude: float
    airspeed: float
    alpha: float
    de: float
    thrust: float

    def state(self, psi: float = 0.0) -> list[float]:
        """The 12-element state of this trim at heading psi [rad]."""
        return state_from_trim(self.airspeed, self.alpha, self.altitude, psi)


def trim(model: AirframeModel, altitude: float, airspeed: float) -> Trim:
    """Solve udot = wdot = qdot = 0 for (alpha, de, thrust) in level flight.

    Raises TrimError when the condition is outside the model's envelope, the solver does
    not converge, the trim needs negative thrust or an elevator beyond its limits.
    """
    ac = model.aircraft
    lo, hi = ac.altitude_range
    if not lo <= altitude <= hi:
        raise TrimError(f"altitude {altitude:g} m outside the model range [{lo:g}, {hi:g}] m")
    if not 0.0 < airspeed < math.inf:
        raise TrimError(f"airspeed {airspeed:g} m/s must be positive and finite")

    def residual(z):
        alpha, de, thrust = z
        x = state_from_trim(airspeed, alpha, altitude)
        d = model.derivatives(x, de, 0.0, 0.0, thrust)
        return [d[0], d[2], d[4]]

    sol, info, ier, msg = fsolve(residual, [0.05, 0.0, 3000.0], full_output=True, xtol=1e-13)
    alpha, de, thrust = (float(v) for v in sol)
    error = max(abs(v) for v in residual(sol))
    # Converged is judged by the residual: near 3000 N of thrust, xtol 1e-13 asks for more
    # than double precision gives, and fsolve then stops with "not making good progress"
    # (ier 5) at a residual of 1e-15 (e.g. 1412.64 m / 90.05 m/s).
    if error > (1e-6 if ier == 1 else RESIDUAL_CONVERGED):
        reason = " ".join(msg.split())    # scipy's message spans lines; errors are one line
        raise TrimError(f"no trim at {altitude:g} m / {airspeed:g} m/s: solver did not converge ({reason})")
    if alpha > ac.alpha_max:
        raise TrimError(f"airspeed {airspeed:g} m/s at {altitude:g} m is below stall: trim alpha "
                        f"{alpha:.3f} rad exceeds alpha_max {ac.alpha_max:g} rad")
    de_lo, de_hi = ac.limits["de"]
    if not de_lo <= de <= de_hi:
        raise TrimError(f"trim at {altitude:g} m / {airspeed:g} m/s needs elevator {de:.3f} rad, "
                        f"outside [{de_lo:g}, {de_hi:g}] rad")
    if thrust < 0.0:
        raise TrimError(f"trim at {altitude:g} m / {airspeed:g} m/s needs negative thrust {thrust:.0f} N")
    return Trim(altitude, airspeed, alpha, de, thrust)


def crab_heading(track: float, airspeed: float, wind_n: float, wind_e: float) -> float:
    """[rad] The heading whose level air velocity (``airspeed`` [m/s], no sideslip) plus the
    horizontal wind (``wind_n``, ``wind_e`` [m/s]: the air over the ground) points along
    ``track`` [rad]: track - asin(w_cross / airspeed), w_cross the wind's component to the
    right of the track (the aircraft crabbed into the wind, drifting neither way).

    Raises TrimError when the cross wind is not below the airspeed."""
    cross = -wind_n * math.sin(track) + wind_e * math.cos(track)
    if not abs(cross) < airspeed:
        raise TrimError(f"cross wind {cross:g} m/s is not below the airspeed {airspeed:g} m/s: no crab angle")
    return track - math.asin(cross / airspeed)


@functools.lru_cache(maxsize=1)
def default_trim() -> Trim:
    """The level trim of the data file's aircraft at its default altitude and airspeed
    (``trim_altitude``, ``trim_airspeed``), solved once per process (``Trim`` is frozen)."""
    ac = citation()
    return trim(AirframeModel(ac), ac.trim_altitude, ac.trim_airspeed)
