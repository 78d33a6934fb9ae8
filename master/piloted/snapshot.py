"""The shared snapshot between the simulation and the cockpit window's process.

The simulation writes the signals the cockpit shows into one shared array of doubles after
every communication step (a seqlock: the counter is odd while it writes, so the reader
retries instead of drawing a torn frame); the window process writes back the key states
(``devices.HELD_KEYS`` then the ``devices.EVENTS`` counters) and its frame statistics.
"""

from __future__ import annotations

import math
import multiprocessing as mp

from .devices import EVENTS, HELD_KEYS

CHANNELS = ("X", "Y", "Z", "L", "M", "N")
SIGNALS = ("airframe.phi", "airframe.theta", "airframe.psi", "airframe.h", "airframe.V", "airframe.alpha",
           "airframe.beta", "airframe.p", "airframe.q", "airframe.r", "airframe.u", "airframe.v", "airframe.w",
           "pilot.p_ref", "pilot.q_ref", "pilot.beta_ref", "pilot.thrust",
           "controller.de_cmd", "controller.da_cmd", "controller.dr_cmd",
           "actuators.de", "actuators.da", "actuators.dr", "actuators.failed", "identifier.fault_detected")
"""Signals of the system the cockpit shows (a missing one shows as NaN)."""
META = ("t", "paused", "lag", "missed", "switch_time", "failure_time", "done",
        *(f"reset_time_{c}" for c in CHANNELS), *(f"resets_{c}" for c in CHANNELS))
"""Flight state the simulation adds: times [s] (NaN: not yet), counts, flags."""
FIELDS = SIGNALS + META
SLOT = {name: i for i, name in enumerate(FIELDS)}
STATS = ("frames", "fps", "draw_time")


class Snapshot:
    """Shared memory for one flight: ``data`` (FIELDS), ``keys`` and ``stats``."""

    def __init__(self, ctx=None) -> None:
        ctx = ctx or mp.get_context("spawn")
        self.seq = ctx.Value("q", 0, lock=False)
        self.data = ctx.Array("d", [math.nan] * len(FIELDS), lock=False)
        self.keys = ctx.Array("i", len(HELD_KEYS) + len(EVENTS), lock=False)
        self.stats = ctx.Array("d", len(STATS), lock=False)

    def write(self, values: dict[str, float]) -> None:
        """Write some fields (simulation side)."""
        self.seq.value += 1
        for name, v in values.items():
            self.data[SLOT[name]] = v
        self.seq.value += 1

    def write_all(self, row: list[float]) -> None:
        """Write every field in FIELDS order."""
        self.seq.value += 1
        self.data[:] = row
        self.seq.value += 1

    def read(self) -> dict[str, float]:
        """A consistent copy of every field (window side)."""
        for _ in range(100):
            s = self.seq.value
            if s % 2 == 0:
                row = self.data[:]
                if self.seq.value == s:
                    return dict(zip(FIELDS, row))
        return dict(zip(FIELDS, self.data[:]))
