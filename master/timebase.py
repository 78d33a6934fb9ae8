"""The master's time base: communication points t_k = t0 + k h, never accumulated time."""

from __future__ import annotations

TIME_EPS = 1e-9
"""[s] a time within this of a table, segment, failure or window time counts as reached
(the rounding of t0 + k h)."""


def whole_steps(duration: float, h: float) -> int | None:
    """The number of steps of ``h`` in ``duration`` [s], or None if it is not a whole number
    (relative tolerance 1e-9)."""
    n = int(round(duration / h))
    if abs(n * h - duration) > 1e-9 * max(1.0, abs(duration)):
        return None
    return n
