"""Pilot segments: stick tables, identification excitation and the closed-loop tasks a pilot flies.

A scenario's ``[[pilot.segments]]`` list (read by ``ftfc.pilot.parse``) becomes one
:class:`SegmentSchedule` that produces all four pilot signals (p_ref, q_ref, beta_ref,
thrust) at every communication point. Each
segment starts at its ``start`` time and runs until the next one starts (or the end of the
run); before the first segment the pilot is hands off at trim thrust. The active segment is
chosen from the communication-point time t = t0 + k*h (never accumulated time) with
``TIME_EPS``, so segment changes and excitation pulse edges fall on exact communication
points.

Segment types (docs/scenarios.md has the file syntax):

- ``stick``: direct stick, each signal a plain program (number or table) with times counted
  from the segment start; a rate or sideslip not given is 0, a thrust not given is held.
- ``doublet`` and ``3211``: excitation on one axis (p, q or beta) with a given amplitude and
  pulse width w: doublet +A for w then -A for w; 3211 +A for 3w, -A for 2w, +A for w, -A for
  w. The excited axis carries exactly that shape; the other axes are flown by the segment's
  ``base``: "hands_off" (zero commands, thrust held) or "wings_level" (the wings-level,
  altitude and airspeed hold below). When the shape has ended, the base flies every axis.
- ``wings_level``: hold zero bank and the assigned altitude (and airspeed, if assigned).
- ``turn``: roll in to the bank angle toward the target heading, hold it, roll out
  proportionally to the heading still to go, then hold the heading, altitude and airspeed.
- ``hands_off``: p_ref = q_ref = beta_ref = 0, thrust held at its last value; no feedback.
- ``approach`` (a scenario with a ``[runway]``): the runway's height reference (level, the
  glide path), the flare and the localizer, with the airspeed on the throttle
  (``ftfc.pilot.approach``).

The closed-loop pilot (one set of gains, :data:`GAINS`, the same for every controller) flies
the rate-command system as a pilot does:

    phi_cmd = clip(k_psi * heading_to_go, +-bank)                    (turn; 0 for wings level)
    p_ref   = clip(k_phi * (phi_cmd - phi), +-p_max)
    q_ref   = q_turn + clip(k_h * (h_cmd - h) - k_hdot * hdot, +-q_max) / max(cos(phi), 0.5)
    q_turn  = g sin(phi) tan(phi) cos(theta) / V                     (level-turn pitch rate)
    beta_ref = 0
    thrust  = T_0 + k_V * (V_cmd - V) + ki_V * integral(V_cmd - V)   (if an airspeed is assigned)

with hdot = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta) from the body
velocities. Every closed-loop output moves from the previous pilot output at most at its rate
limit (p_accel, q_accel, beta_rate, thrust_rate): smooth, human-like commands. The heading
still to go is tracked by summing wrapped heading increments, so the turn direction and the
wrap-around at +-180 deg are unambiguous.

The assigned altitude and airspeed are the pilot's intent: a segment's ``altitude`` or
``airspeed`` sets them and they carry over to later segments; without an assigned altitude the
first closed-loop segment holds the altitude at its start; without an assigned airspeed the
thrust is held. The airspeed loop starts bumpless (at the thrust then applied) at every
segment entry.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from ftfc_fmus.common.atmosphere import G0
from ftfc_fmus.common.units import DEG
from ftfc_fmus.runway.model import GlidePath

from ..timebase import TIME_EPS
from .approach import (
    APPROACH_READS,
    approach_airspeeds,
    bank_command,
    pitch_command,
    thrust_feedforward,
    thrust_floor,
)
from .program import SIGNALS, Program


@dataclass(frozen=True)
class PilotGains:
    """The closed-loop pilot's gains and limits (SI units; one set for every controller)."""

    k_phi: float = 1.0
    """[1/s] roll-rate command per rad of bank error."""
    p_max: float = 10.0 * DEG
    """[rad/s] largest roll-rate command of the bank loop (the roll-in rate)."""
    p_accel: float = 20.0 * DEG
    """[rad/s2] rate limit of the closed-loop roll-rate command."""
    k_psi: float = 2.0
    """[1] bank command per rad of heading still to go: the roll-out starts bank/k_psi before
    the target heading, half the bank angle (15 deg at 30 deg bank), the pilot's rule of thumb."""
    bank_max: float = 60.0 * DEG
    """[rad] largest bank angle a turn segment may ask for."""
    k_h: float = 0.001
    """[rad/s per m] pitch-rate command per m of altitude error."""
    k_hdot: float = 0.005
    """[rad/s per m/s] pitch-rate command per m/s of climb rate (damping)."""
    q_max: float = 2.0 * DEG
    """[rad/s] limit of the altitude loop's pitch-rate command (the turn term comes on top)."""
    q_accel: float = 5.0 * DEG
    """[rad/s2] rate limit of the closed-loop pitch-rate command."""
    beta_rate: float = 5.0 * DEG
    """[rad/s] rate limit of the closed-loop sideslip command (which is 0)."""
    k_V: float = 300.0
    """[N per m/s] thrust per m/s of airspeed error."""
    ki_V: float = 30.0
    """[N per m] thrust per m of integrated airspeed error."""
    thrust_max: float = 12000.0
    """[N] the pilot's throttle stop (the data file has no engine model; about the Citation's
    two JT15D engines at 2000 m)."""
    thrust_rate: float = 2000.0
    """[N/s] rate limit of the thrust command."""


GAINS = PilotGains()
"""The pilot of every scenario (documented in docs/scenarios.md)."""

AXES = {"p": 0, "q": 1, "beta": 2}
"""Excitation axes and the index of the pilot signal they drive (p_ref, q_ref, beta_ref)."""
PULSES: dict[str, tuple[tuple[int, int], ...]] = {
    "doublet": ((1, 1), (1, -1)),
    "3211": ((3, 1), (2, -1), (1, 1), (1, -1)),
}
"""Excitation shapes: (length in pulse widths, sign) per pulse."""
EXCITATIONS = tuple(PULSES)
CLOSED_LOOP = ("wings_level", "turn", "approach")
SEGMENT_TYPES = ("stick",) + EXCITATIONS + CLOSED_LOOP + ("hands_off",)
BASES = ("hands_off", "wings_level")
DIRECTIONS = ("shortest", "right", "left")
READS = ("airframe.phi", "airframe.theta", "airframe.psi", "airframe.h", "airframe.V",
         "airframe.u", "airframe.v", "airframe.w")
"""Airframe outputs the closed-loop pilot reads."""
THRUST_TRIM = "airframe.thrust_trim"
"""The thrust before the first evaluation (the airframe's trim thrust)."""


def wrap(angle: float) -> float:
    """An angle [rad] wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def excitation_value(kind: str, amplitude: float, width: float, tau: float) -> float | None:
    """The excitation ``kind`` (doublet, 3211) at ``tau`` [s] after its start, or None once it
    has ended. A pulse edge at n*width counts as reached within TIME_EPS."""
    return pulse_value(pulse_table(kind, amplitude, width), tau)


def pulse_table(kind: str, amplitude: float, width: float) -> tuple[tuple[float, float], ...]:
    """The pulses of an excitation as (the time [s] after its start at which the pulse has
    ended, less TIME_EPS; the pulse's value): what :func:`pulse_value` reads."""
    table, edge = [], 0
    for length, sign in PULSES[kind]:
        edge += length
        table.append((edge * width - TIME_EPS, sign * amplitude))
    return tuple(table)


def pulse_value(table: tuple[tuple[float, float], ...], tau: float) -> float | None:
    """The value of the excitation of ``table`` (:func:`pulse_table`) at ``tau`` [s] after its
    start, or None once it has ended."""
    for end, value in table:
        if tau < end:
            return value
    return None


def excitation_duration(kind: str, width: float) -> float:
    """Length [s] of an excitation of pulse width ``width``: 2 w (doublet), 7 w (3211)."""
    return sum(n for n, _ in PULSES[kind]) * width


def _clip(x: float, limit: float) -> float:
    return -limit if x < -limit else limit if x > limit else x


def _toward(previous: float, target: float, step: float) -> float:
    """``target``, but at most ``step`` away from ``previous``."""
    d = target - previous
    return previous + (-step if d < -step else step if d > step else d)


@dataclass
class Segment:
    """One checked pilot segment (SI units, radians)."""

    kind: str
    start: float
    axis: int = 0
    amplitude: float = 0.0
    width: float = 0.0
    base: str = "hands_off"
    altitude: float | None = None
    airspeed: float | None = None
    heading: float | None = None
    heading_change: float | None = None
    direction: str = "shortest"
    bank: float = 0.0
    flare_airspeed: float | None = None
    glide_path: GlidePath | None = None
    programs: dict[str, Program] = field(default_factory=dict)

    @property
    def closed_loop(self) -> bool:
        """Whether this segment flies feedback tasks (reads the airframe)."""
        return self.kind in CLOSED_LOOP or (self.kind in EXCITATIONS and self.base == "wings_level")


@dataclass
class _State:
    """What the pilot remembers from one communication point to the next."""

    t: float | None = None
    out: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    segment: int = -1
    alt_target: float | None = None
    V_target: float | None = None
    thrust_base: float = 0.0
    thrust_int: float = 0.0
    psi_prev: float = 0.0
    turned: float = 0.0
    to_go0: float = 0.0
    path_prev: tuple[float, float] | None = None

    def copy(self) -> _State:
        """A shallow copy (every field is immutable; several times faster than copy.copy)."""
        new = _State.__new__(_State)
        new.__dict__.update(self.__dict__)
        return new


class SegmentSchedule:
    """All four pilot signals from a list of segments (a joint source of programs).

    ``update(k, t, values)`` evaluates the schedule at communication point k (t = t0 + k*h);
    calling it again at the same k (the master's initialization iterations) recomputes from
    the state of the previous point, so repeated calls are harmless. ``bind`` resolves the
    signals read and resets the state: one bind per run.
    """

    def __init__(self, segments: list[Segment], gains: PilotGains = GAINS) -> None:
        self.segments = list(segments)
        self.starts = [s.start for s in self.segments]
        self.gains = gains
        self.closed_loop = any(s.closed_loop for s in self.segments)
        approach = any(s.kind == "approach" for s in self.segments)
        self.reads = (THRUST_TRIM,) + (READS if self.closed_loop else ()) + (APPROACH_READS if approach else ())
        self.out = (0.0, 0.0, 0.0, 0.0)
        self._outputs = [self._output_function(seg) for seg in self.segments]
        self._reset()

    def _output_function(self, seg: Segment) -> Callable[..., tuple[float, float, float, float]]:
        """The function giving ``seg``'s four outputs, ``f(st, t, dt, y, values)``: chosen by
        the segment's type once, with what the segment fixes (an excitation's pulse table)."""
        if seg.kind in EXCITATIONS:
            return functools.partial(self._excitation, seg, pulse_table(seg.kind, seg.amplitude, seg.width))
        method = {"hands_off": self._hands_off, "stick": self._stick, "wings_level": self._wings_level,
                  "approach": self._fly_approach, "turn": self._turn}[seg.kind]
        return functools.partial(method, seg)

    def _reset(self) -> None:
        self._k: int | None = None
        self._committed = _State()
        self._work = _State()

    def bind(self, index_of: Callable[[str], int]) -> None:
        """Resolve the signals read (airframe outputs) and start afresh."""
        self._idx = np.array([index_of(n) for n in self.reads], dtype=np.intp)
        self._short = [n.partition(".")[2] for n in self.reads]
        for seg in self.segments:
            for prog in seg.programs.values():
                prog.bind(index_of)
        self._reset()

    def update(self, k: int, t: float, values: np.ndarray) -> tuple[float, float, float, float]:
        """Evaluate at communication point k; the result is also kept in ``out``."""
        if k != self._k:
            if self._k is not None:
                self._committed = self._work
            self._k = k
        st = self._committed.copy()
        self.out = self._evaluate(st, t, values)
        self._work = st
        return self.out

    # ------------------------------------------------------------------ evaluation
    def _read(self, values: np.ndarray) -> dict[str, float]:
        return dict(zip(self._short, values.take(self._idx).tolist()))

    def _evaluate(self, st: _State, t: float, values: np.ndarray) -> tuple[float, float, float, float]:
        y = self._read(values)
        if st.t is None:
            st.out = (0.0, 0.0, 0.0, y["thrust_trim"])
        dt = 0.0 if st.t is None else t - st.t
        i = bisect.bisect_right(self.starts, t + TIME_EPS) - 1
        if i != st.segment:
            self._enter(st, i, y)
        if i < 0:
            out = (0.0, 0.0, 0.0, st.out[3])
        else:
            out = self._outputs[i](st, t, dt, y, values)
        st.t = t
        st.out = out
        return out

    def _enter(self, st: _State, i: int, y: dict[str, float]) -> None:
        st.segment = i
        if i < 0:
            return
        seg = self.segments[i]
        if seg.altitude is not None:
            st.alt_target = seg.altitude
        if seg.airspeed is not None:
            st.V_target = seg.airspeed
        if not seg.closed_loop:
            return
        if seg.kind == "approach":
            st.path_prev = None
            if st.V_target is None:
                st.V_target = approach_airspeeds()[0]
        if st.alt_target is None:
            st.alt_target = y["h"]
        if st.V_target is not None:
            st.thrust_base = st.out[3] - self.gains.k_V * (st.V_target - y["V"])
            st.thrust_int = 0.0
        if seg.kind == "turn":
            psi = y["psi"]
            st.psi_prev = psi
            st.turned = 0.0
            if seg.heading_change is not None:
                st.to_go0 = seg.heading_change
            else:
                d = wrap(seg.heading - psi)
                if seg.direction == "right":
                    d = d % (2.0 * math.pi)
                elif seg.direction == "left":
                    d = -((-d) % (2.0 * math.pi))
                st.to_go0 = d

    def _hands_off(self, seg: Segment, st: _State, t: float, dt: float, y: dict[str, float],
                   values: np.ndarray) -> tuple[float, float, float, float]:
        return (0.0, 0.0, 0.0, st.out[3])

    def _stick(self, seg: Segment, st: _State, t: float, dt: float, y: dict[str, float],
               values: np.ndarray) -> tuple[float, float, float, float]:
        tau = t - seg.start
        out = [0.0, 0.0, 0.0, st.out[3]]
        for j, name in enumerate(SIGNALS):
            prog = seg.programs.get(name)
            if prog is not None:
                out[j] = float(prog(0, tau, values))
        return (out[0], out[1], out[2], out[3])

    def _wings_level(self, seg: Segment, st: _State, t: float, dt: float, y: dict[str, float],
                     values: np.ndarray) -> tuple[float, float, float, float]:
        return self._fly(st, dt, y, 0.0)

    def _turn(self, seg: Segment, st: _State, t: float, dt: float, y: dict[str, float],
              values: np.ndarray) -> tuple[float, float, float, float]:
        dpsi = wrap(y["psi"] - st.psi_prev)
        st.psi_prev = y["psi"]
        st.turned += dpsi
        phi_cmd = _clip(self.gains.k_psi * (st.to_go0 - st.turned), seg.bank)
        return self._fly(st, dt, y, phi_cmd)

    def _excitation(self, seg: Segment, pulses: tuple[tuple[float, float], ...], st: _State, t: float, dt: float,
                    y: dict[str, float], values: np.ndarray) -> tuple[float, float, float, float]:
        """A doublet or 3211 on its axis (``pulses``: :func:`pulse_table`), the base on the others."""
        shape = pulse_value(pulses, t - seg.start)
        if seg.base == "wings_level":
            out = list(self._fly(st, dt, y, 0.0))
        else:
            out = [0.0, 0.0, 0.0, st.out[3]]
        if shape is not None:
            out[seg.axis] = shape
        return (out[0], out[1], out[2], out[3])

    def _fly_approach(self, seg: Segment, st: _State, t: float, dt: float, y: dict[str, float],
                      values: np.ndarray) -> tuple[float, float, float, float]:
        """The approach: glide path, flare, localizer and autothrottle (``pilot.approach``)."""
        if y["h_ref"] < seg.glide_path.flare_height:
            st.V_target = seg.flare_airspeed if seg.flare_airspeed is not None else approach_airspeeds()[1]
        q_path, st.path_prev = pitch_command(y, seg.glide_path, st.path_prev, dt)
        return self._fly(st, dt, y, bank_command(y), q_path, thrust_floor(),
                         thrust_feedforward(st.path_prev[0], y["V"]))

    def _fly(self, st: _State, dt: float, y: dict[str, float], phi_cmd: float, q_path: float | None = None,
             thrust_min: float = 0.0, thrust_ff: float = 0.0) -> tuple[float, float, float, float]:
        """The closed-loop pilot: bank, altitude and airspeed holds (module docstring);
        ``q_path`` replaces the altitude hold's pitch-rate command (the approach),
        ``thrust_min`` is the throttle's lowest command and ``thrust_ff`` a feed-forward added
        to the airspeed law's thrust."""
        g = self.gains
        phi, theta, V = y["phi"], y["theta"], max(y["V"], 1.0)
        p_des = _clip(g.k_phi * (phi_cmd - phi), g.p_max)
        sphi, cphi = math.sin(phi), math.cos(phi)
        sth, cth = math.sin(theta), math.cos(theta)
        hdot = y["u"] * sth - y["v"] * sphi * cth - y["w"] * cphi * cth
        phi_t = _clip(phi, g.bank_max)
        q_turn = G0 * math.sin(phi_t) * math.tan(phi_t) * cth / V
        q_alt = _clip(g.k_h * (st.alt_target - y["h"]) - g.k_hdot * hdot, g.q_max) if q_path is None else q_path
        q_des = q_turn + q_alt / max(cphi, 0.5)
        p0, q0, b0, thrust0 = st.out
        p = _toward(p0, p_des, g.p_accel * dt)
        q = _toward(q0, q_des, g.q_accel * dt)
        beta = _toward(b0, 0.0, g.beta_rate * dt)
        thrust = thrust0
        if st.V_target is not None:
            e = st.V_target - y["V"]
            want = st.thrust_base + g.k_V * e + g.ki_V * st.thrust_int
            if thrust_ff:
                want += thrust_ff
            limited = min(max(want, thrust_min), g.thrust_max)
            if not ((want >= g.thrust_max and e > 0.0) or (want <= thrust_min and e < 0.0)):
                st.thrust_int += e * dt
            thrust = _toward(thrust0, limited, g.thrust_rate * dt)
        return (p, q, beta, thrust)


class SegmentSignal(Program):
    """One signal of a :class:`SegmentSchedule`; the Pilot updates the schedule (``source``)
    once per communication point before reading its signals."""

    def __init__(self, source: SegmentSchedule, index: int) -> None:
        self.source = source
        self.index = index

    def bind(self, index_of: Callable[[str], int]) -> None:
        self.source.bind(index_of)

    def __call__(self, k: int, t: float, values: np.ndarray) -> float:
        return self.source.out[self.index]
