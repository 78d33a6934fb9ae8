"""Piecewise-linear time tables: the pilot program of ``{table = [[t, value], ...]}``."""

from __future__ import annotations

import bisect
import math

from ..errors import FtfcError
from ..timebase import TIME_EPS
from .program import Program


class Table(Program):
    """Piecewise-linear time table, held constant outside its time range.

    A repeated time is a jump: from that time on the later value applies (the right limit),
    so a step at a communication point acts at exactly that point.
    """

    def __init__(self, times: list[float], values: list[float]) -> None:
        self.times = [float(t) for t in times]
        self.vals = [float(v) for v in values]

    def __call__(self, k, t, values):
        ts, vs = self.times, self.vals
        i = bisect.bisect_right(ts, t + TIME_EPS)
        if i == 0:
            return vs[0]
        if i == len(ts):
            return vs[-1]
        t0, t1 = ts[i - 1], ts[i]
        return vs[i - 1] + (vs[i] - vs[i - 1]) * (t - t0) / (t1 - t0)


def table_from_spec(spec: dict, where: str, scale: float) -> Table:
    """A :class:`Table` from its scenario-file value (``table`` or ``table_deg`` rows, the
    values multiplied by ``scale``); ``where`` names it in errors."""
    key = "table" if "table" in spec else "table_deg"
    rows = spec[key]
    if (not isinstance(rows, list) or not rows
            or not all(isinstance(r, list) and len(r) == 2 for r in rows)):
        raise FtfcError(f"{where}.{key}: expected a list of [time, value] pairs")
    try:
        times = [float(r[0]) for r in rows]
        vals = [float(r[1]) * scale for r in rows]
    except (TypeError, ValueError):
        raise FtfcError(f"{where}.{key}: every entry must be [number, number]") from None
    if any(b < a for a, b in zip(times, times[1:])) or not all(map(math.isfinite, times + vals)):
        raise FtfcError(f"{where}.{key}: times must be finite and non-decreasing")
    return Table(times, vals)
