"""The live pilot: one more pilot object for ``ftfc.cosim.CoSimulation``.

At communication point k >= 1 it polls its device once, shapes the deflections into
commands (``CommandShaper``) and keeps every output in ``log`` (point k's outputs at
``log[k]``), which the replay scenario is written from. At k = 0 (initialization, called
until the system is consistent) it is hands off at the airframe's trim thrust.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..pilot import SIGNALS
from .commands import CommandShaper

THRUST_TRIM = "airframe.thrust_trim"


class LivePilot:
    """Pilot commands from a device source (``poll() -> (Deflections, events)``)."""

    signals = SIGNALS

    def __init__(self, source, h: float) -> None:
        self.source = source
        self.shaper = CommandShaper(h)
        self.log: list[tuple[float, float, float, float]] = []
        self.events: set[str] = set()
        self._trim = None

    def bind(self, index_of: Callable[[str], int]) -> None:
        """Resolve the trim thrust signal; a new flight starts a new log."""
        self._trim = index_of(THRUST_TRIM)
        self.log = []
        self.events = set()

    def __call__(self, k: int, t: float, values: np.ndarray) -> tuple[float, float, float, float]:
        """The commands at point k; the device's events of this poll go to ``events``."""
        if k == 0:
            out = self.shaper.reset(float(values[self._trim]))
            self.log[:] = [out]
            return out
        deflections, events = self.source.poll()
        self.events |= events
        out = self.shaper.step(deflections)
        if k == len(self.log):
            self.log.append(out)
        else:
            self.log[k:] = [out]
        return out

    def take_events(self) -> set[str]:
        """The events since the last call (and forget them)."""
        events, self.events = self.events, set()
        return events
