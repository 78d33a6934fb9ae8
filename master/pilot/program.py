"""Pilot programs and the Pilot: p_ref, q_ref, beta_ref and thrust every step.

A pilot is one program per signal. Plain forms:

- a number: constant value (SI: rad/s, rad, N);
- ``{table = [[t, value], ...]}``: piecewise linear in time, held beyond the ends;
  ``{table_deg = ...}`` gives the values in degrees (deg/s, deg) for angle signals;
- ``"trim"`` (thrust only, the default): hold the airframe's trim thrust.

Or a list of segments (``[[pilot.segments]]``: stick tables, doublet/3211 excitation,
wings level, turns, hands off), see ``ftfc.pilot.segments``.

Programs read the time as k*h (communication point index times step), so changes fall on
exact communication points.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

SIGNALS = ("p_ref", "q_ref", "beta_ref", "thrust")
"""The pilot's outputs, in order (``contract.PILOT_TARGETS`` says where they go)."""
ANGLE_SIGNALS = ("p_ref", "q_ref", "beta_ref")
"""The pilot signals that are angles or rates (given in degrees with a ``_deg`` key)."""


class Program:
    """One pilot signal as a function of (k, t, signal vector)."""

    reads: tuple[str, ...] = ()

    def bind(self, index_of: Callable[[str], int]) -> None:
        """Resolve the indices of the signals this program reads."""
        self._idx = [index_of(n) for n in self.reads]

    def __call__(self, k: int, t: float, values: np.ndarray) -> float:  # pragma: no cover
        raise NotImplementedError


class Constant(Program):
    """A constant value."""

    def __init__(self, value: float) -> None:
        self.value = float(value)

    def __call__(self, k, t, values):
        return self.value


class HoldSignal(Program):
    """The current value of another signal (e.g. airframe.thrust_trim)."""

    def __init__(self, signal: str) -> None:
        self.reads = (signal,)

    def __call__(self, k, t, values):
        return float(values[self._idx[0]])


class Pilot:
    """The master-side pilot: one program per signal in SIGNALS.

    A program may be one signal of a joint source (an object in its ``source`` attribute
    with ``update(k, t, values)``, e.g. the segment schedule of ``ftfc.pilot.segments``): each
    source is updated once per call, before its signals are read.
    """

    signals = SIGNALS

    def __init__(self, programs: dict[str, Program]) -> None:
        self.programs = [programs[s] for s in SIGNALS]
        sources = []
        for p in self.programs:
            src = getattr(p, "source", None)
            if src is not None and all(src is not s for s in sources):
                sources.append(src)
        self.sources = sources
        # one source giving all four signals in order (a segment schedule): return its
        # ``out`` tuple directly instead of calling four one-signal programs
        whole = (len(sources) == 1 and [getattr(p, "index", None) for p in self.programs] == list(range(len(SIGNALS)))
                 and all(getattr(p, "source", None) is sources[0] for p in self.programs))
        self._whole = sources[0] if whole else None

    def bind(self, index_of: Callable[[str], int]) -> None:
        """Resolve the signals the programs read (once per run: it also resets their state)."""
        for p in self.programs:
            p.bind(index_of)

    def __call__(self, k: int, t: float, values: np.ndarray) -> tuple[float, ...]:
        """The four outputs at communication point k (t = t0 + k*h)."""
        if self._whole is not None:
            return self._whole.update(k, t, values)
        for src in self.sources:
            src.update(k, t, values)
        return tuple(p(k, t, values) for p in self.programs)


def default_programs() -> dict[str, Program]:
    """Hands off: zero rate and sideslip commands, trim thrust."""
    return {"p_ref": Constant(0.0), "q_ref": Constant(0.0), "beta_ref": Constant(0.0),
            "thrust": HoldSignal("airframe.thrust_trim")}
