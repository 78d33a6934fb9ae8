"""From normalized device deflections to the pilot's four commands in SI units.

A device gives a deflection in [-1, 1] for each of the roll, pitch and yaw axes and, if it
has one, a throttle fraction in [0, 1]. :class:`CommandShaper` turns them into p_ref, q_ref,
beta_ref [rad/s, rad/s, rad] and thrust [N] with the scripted pilot's limits
(``ftfc.pilot.segments.GAINS``): full deflection is the largest command the closed-loop pilot
gives (p_max, q_max), the throttle spans 0 to thrust_max, and every command moves at most at
the scripted pilot's rate limits (p_accel, q_accel, beta_rate, thrust_rate). The
controllers then filter p_ref, q_ref and beta_ref with their own first-order filters
(tau_cmd, tau_beta), as for the scripted pilot.
"""

from __future__ import annotations

from dataclasses import dataclass

from ftfc_fmus.common.units import DEG

from ..pilot.segments import GAINS, PilotGains

BETA_MAX = 5.0 * DEG
"""[rad] sideslip command at full pedal (twist). The scripted pilot has no sideslip limit
(it commands 0 or an excitation): this is the live pilot's own, at the size of the
scripted sideslip excitations (2 deg) with room to spare."""


@dataclass
class Deflections:
    """One reading of the device: stick deflections in [-1, 1], throttle in [0, 1] or None
    (no throttle: thrust is held, or moved by ``thrust_trim_rate`` in [-1, 1])."""

    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    throttle: float | None = None
    thrust_trim_rate: float = 0.0


def _toward(current: float, target: float, max_change: float) -> float:
    """``current`` moved toward ``target`` by at most ``max_change``."""
    return current + min(max(target - current, -max_change), max_change)


def _clip(x: float, limit: float) -> float:
    return min(max(x, -limit), limit)


class CommandShaper:
    """Deflections to (p_ref, q_ref, beta_ref, thrust) with the scripted pilot's limits."""

    def __init__(self, h: float, gains: PilotGains = GAINS) -> None:
        self.h = float(h)
        self.g = gains
        self.out = (0.0, 0.0, 0.0, 0.0)

    def reset(self, thrust: float) -> tuple[float, float, float, float]:
        """Hands off at ``thrust`` [N] (the trim thrust at the start of a flight)."""
        self.out = (0.0, 0.0, 0.0, float(thrust))
        return self.out

    def step(self, d: Deflections) -> tuple[float, float, float, float]:
        """The commands one step later for deflections ``d``."""
        g, h = self.g, self.h
        p, q, beta, thrust = self.out
        p = _toward(p, _clip(d.roll, 1.0) * g.p_max, g.p_accel * h)
        q = _toward(q, _clip(d.pitch, 1.0) * g.q_max, g.q_accel * h)
        beta = _toward(beta, _clip(d.yaw, 1.0) * BETA_MAX, g.beta_rate * h)
        if d.throttle is not None:
            target = min(max(d.throttle, 0.0), 1.0) * g.thrust_max
        else:
            target = thrust + _clip(d.thrust_trim_rate, 1.0) * g.thrust_rate * h
        thrust = min(max(_toward(thrust, target, g.thrust_rate * h), 0.0), g.thrust_max)
        # + 0.0: no negative zero reaches the controller (a replay table gives +0.0)
        self.out = (p + 0.0, q + 0.0, beta + 0.0, thrust + 0.0)
        return self.out
