"""Recording a run: the Recorder (an observer of the stepping loop) and its Results.

The recorder picks its columns from the signal store once, preallocates the whole table and
copies one row per recording step (one numpy ``take`` for the Real columns); the engine asks
it which outputs to fetch at recording steps beyond those connected.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import FtfcError
from .signals import SignalStore


@dataclass
class Results:
    """Recorded signals: ``time`` and one column per ``instance.variable``."""

    names: list[str]
    time: np.ndarray
    data: np.ndarray          # shape (len(time), len(names))
    info: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"no recorded signal {name!r}") from None

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self.names

    def structured(self) -> np.ndarray:
        """As a NumPy structured array (fmpy's result format)."""
        arr = np.zeros(len(self.time), dtype=[("time", float)] + [(n, float) for n in self.names])
        arr["time"] = self.time
        for i, n in enumerate(self.names):
            arr[n] = self.data[:, i]
        return arr


def record_list(record) -> list[str] | None:
    """A record argument as a list (None: every signal); an empty one is refused."""
    if record is None:
        return None
    record = list(record)
    if not record:
        raise FtfcError("record: an empty list of signals (None records every signal)")
    return record


class Recorder:
    """Rows of the signals ``record`` (Real ones first, then Integer/Boolean) from ``store``,
    at most ``rows`` of them."""

    def __init__(self, store: SignalStore, record: list[str], rows: int) -> None:
        unknown = [n for n in record if n not in store.index and n not in store.iindex]
        if unknown:
            raise FtfcError(f"record: unknown signal {unknown[0]!r}")
        real = [n for n in record if n in store.index]
        discrete = [n for n in record if n in store.iindex]
        self.names = real + discrete
        self.data = np.empty((rows, len(self.names)))
        self.times = np.empty(rows)
        self.row = 0
        self._store = store
        self._real = np.array([store.index[n] for n in real], dtype=np.intp)
        self._discrete = np.array([store.iindex[n] for n in discrete], dtype=np.intp)

    def row_writer(self):
        """A function ``write(t)`` storing the current values as the next row (the fast path
        the stepping loop calls: everything it needs is bound once)."""
        values, ivalues = self._store.values, self._store.ivalues
        real, discrete, data, times = self._real, self._discrete, self.data, self.times
        n_real = len(real)
        has_discrete = len(discrete) > 0
        take = values.take

        def write(t: float) -> None:
            row = self.row
            take(real, out=data[row, :n_real])
            if has_discrete:
                data[row, n_real:] = ivalues[discrete]
            times[row] = t
            self.row = row + 1

        return write

    def results(self, info: dict, copy: bool = False) -> Results:
        """The rows written so far (``copy``: detached from the recorder's table)."""
        n = self.row
        times, data = self.times[:n], self.data[:n]
        if copy:
            times, data = times.copy(), data.copy()
        return Results(list(self.names), times, data, info)
