"""Pacing the master to the wall clock.

Point k is due at wall time ``w0 + (k - k0) h / speed`` (absolute deadlines: a late step
is caught up, never accumulated, so the clock does not drift). After point k is computed,
:meth:`Pacer.wait` sleeps until it is due; if it is already late, the lag (now - due) is
kept and a deadline counts as missed. A pause shifts the anchor by its length.
"""

from __future__ import annotations

import math
import time


class Pacer:
    """Wall-clock pacing with lag statistics; ``speed`` inf runs unpaced."""

    def __init__(self, h: float, speed: float = 1.0) -> None:
        self.speed = float(speed)
        self.period = h / speed if math.isfinite(speed) else 0.0
        self.paced = math.isfinite(speed)
        self.missed = 0
        self.worst_lag = 0.0
        self.steps = 0
        self.paused_time = 0.0
        self.w0 = self.k0 = None
        self.started = self.finished = None
        self.busy = self.busy_max = 0.0

    def start(self, k0: int = 0) -> None:
        """Anchor point ``k0`` at now."""
        self.w0 = self.started = self.finished = time.perf_counter()
        self.k0 = k0

    def wait(self, k: int) -> float:
        """Sleep until point ``k`` is due; the lag [s] (> 0: late)."""
        now = time.perf_counter()
        busy = now - self.finished          # this step's compute: from the last wake-up to now
        self.busy += busy
        self.busy_max = max(self.busy_max, busy)
        self.steps += 1
        self.finished = now
        if not self.paced:
            return 0.0
        due = self.w0 + (k - self.k0) * self.period
        lag = now - due
        if lag > 0.0:
            self.missed += 1
            self.worst_lag = max(self.worst_lag, lag)
        else:
            time.sleep(-lag)
            self.finished = time.perf_counter()
        return lag

    def paused(self, seconds: float) -> None:
        """A pause of ``seconds`` happened: shift the deadlines by it."""
        self.paused_time += seconds
        if self.w0 is not None:
            self.w0 += seconds
            self.finished += seconds

    def report(self, sim_time: float) -> dict:
        """Pacing numbers for summary.json."""
        wall = (self.finished - self.started - self.paused_time) if self.started and self.finished else 0.0
        return {"speed": self.speed, "paced": self.paced, "wall_time_flown": wall,
                "real_time_factor": sim_time / wall if wall > 0 else math.inf,
                "missed_deadlines": self.missed, "worst_lag": self.worst_lag, "steps": self.steps,
                "paused_time": self.paused_time,
                "step_compute_mean": self.busy / self.steps if self.steps else math.nan,
                "step_compute_max": self.busy_max}
