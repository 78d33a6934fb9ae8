"""Recording a run: the Recorder (an observer of the stepping loop) and its Results.

The recorder picks its columns from the signal store once, preallocates its table and copies
one row per recording step (one numpy ``take`` for the Real columns); the engine asks it which
outputs to fetch at recording steps beyond those connected. A long run given a ``stream``
(``ftfc.results.ResultStream``) keeps only a block of rows in memory and hands each full block
to the stream, which writes it to disk (:data:`STREAM_BYTES`, :func:`block_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from .errors import FtfcError
from .signals import SignalStore

STREAM_BYTES = 64 * 2**20
"""A table larger than this (rows x (columns + 1) x 8 bytes) streams when a stream is given."""
BLOCK_BYTES = 16 * 2**20
"""The size of one streamed block of rows."""


@dataclass
class Results:
    """Recorded signals: ``time`` and one column per ``instance.variable``, with each
    column's unit and description (from the FMUs' model descriptions) where known.
    ``stored``: the file the rows were streamed to (then ``data`` holds only the columns the
    stream kept, see ``ftfc.results.ResultStream``)."""

    names: list[str]
    time: np.ndarray
    data: np.ndarray          # shape (len(time), len(names))
    info: dict = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    descriptions: dict[str, str] = field(default_factory=dict)
    stored: Path | None = None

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

    def select(self, columns: list[str] | None) -> Results:
        """The same results with only ``columns`` (those recorded, in the recorded order;
        None: all)."""
        if columns is None:
            return self
        wanted = set(columns)
        keep = [i for i, n in enumerate(self.names) if n in wanted]
        names = [self.names[i] for i in keep]
        return Results(names, self.time, self.data[:, keep], self.info, self.units, self.descriptions, self.stored)


class Stream(Protocol):
    """Where a long run's rows go (``ftfc.results.ResultStream``): opened with the columns and
    the most rows there can be, handed full blocks, finished into the run's Results."""

    def open(self, names: list[str], units: dict[str, str], descriptions: dict[str, str], rows: int) -> None: ...

    def append(self, time: np.ndarray, block: np.ndarray) -> None: ...

    def finish(self, info: dict) -> Results: ...


def block_rows(columns: int) -> int:
    """Rows of one streamed block of ``columns`` signals (:data:`BLOCK_BYTES`)."""
    return max(1, BLOCK_BYTES // (8 * (columns + 1)))


def record_list(record) -> list[str] | None:
    """A record argument as a list (None: every signal); an empty one is refused."""
    if record is None:
        return None
    record = list(record)
    if not record:
        raise FtfcError("record: an empty list of signals (None records every signal)")
    return record


def contiguous_run(store: np.ndarray, index: np.ndarray) -> np.ndarray | None:
    """``store[index]`` as a view of ``store`` when ``index`` is one ascending run of
    neighbours (``[5, 6, 7]``), else None."""
    if len(index) == 0 or not (np.diff(index) == 1).all():
        return None
    return store[index[0]:index[-1] + 1]


class Recorder:
    """Rows of the signals ``record`` (Real ones first, then Integer/Boolean) from ``store``,
    at most ``rows`` of them; ``meta``: (unit, description) by signal. With a ``stream`` and
    more than :data:`STREAM_BYTES` of rows, blocks of rows go to the stream as they fill."""

    def __init__(self, store: SignalStore, record: list[str], rows: int,
                 meta: dict[str, tuple[str, str]] | None = None, stream: Stream | None = None) -> None:
        unknown = [n for n in record if n not in store.index and n not in store.iindex]
        if unknown:
            raise FtfcError(f"record: unknown signal {unknown[0]!r}")
        real = [n for n in record if n in store.index]
        discrete = [n for n in record if n in store.iindex]
        self.names = real + discrete
        meta = meta or {}
        self.units = {n: meta[n][0] for n in ["time", *self.names] if n in meta}
        self.descriptions = {n: meta[n][1] for n in ["time", *self.names] if n in meta}
        long_run = rows * (len(self.names) + 1) * 8 > STREAM_BYTES
        self.stream = stream if long_run else None
        capacity = rows if self.stream is None else min(rows, block_rows(len(self.names)))
        self.data = np.empty((capacity, len(self.names)))
        self.times = np.empty(capacity)
        self.row = 0            # rows in the table (the current block when streaming)
        self.flushed = 0        # rows already handed to the stream
        if self.stream is not None:
            self.stream.open(list(self.names), self.units, self.descriptions, rows)
        self._store = store
        self._real = np.array([store.index[n] for n in real], dtype=np.intp)
        self._discrete = np.array([store.iindex[n] for n in discrete], dtype=np.intp)

    @property
    def count(self) -> int:
        """Rows recorded so far (streamed ones included)."""
        return self.flushed + self.row

    def _flush(self) -> None:
        """Hand the rows of the current block to the stream and start a new block."""
        if self.row:
            self.stream.append(self.times[:self.row], self.data[:self.row])
        self.flushed += self.row
        self.row = 0

    def row_writer(self):
        """A function ``write(t)`` storing the current values as the next row (the fast path
        the stepping loop calls: everything it needs is bound once). Columns that are one
        contiguous run of the store (every Real signal, as a run recording all of them has)
        are copied from a view of it, cheaper than a ``take``."""
        values, ivalues = self._store.values, self._store.ivalues
        real, discrete, data, times = self._real, self._discrete, self.data, self.times
        real_run, discrete_run = contiguous_run(values, real), contiguous_run(ivalues, discrete)
        n_real = len(real)
        has_discrete = len(discrete) > 0
        take = values.take
        capacity = len(times) if self.stream is not None else -1

        def write(t: float) -> None:
            row = self.row
            if row == capacity:
                self._flush()
                row = 0
            if real_run is not None:
                data[row, :n_real] = real_run
            else:
                take(real, out=data[row, :n_real])
            if has_discrete:
                data[row, n_real:] = ivalues[discrete] if discrete_run is None else discrete_run
            times[row] = t
            self.row = row + 1

        return write

    def results(self, info: dict, copy: bool = False) -> Results:
        """The rows written so far (``copy``: detached from the recorder's table); a streamed
        run's are finished by the stream (its file written, the columns it keeps read back)."""
        if self.stream is not None:
            self._flush()
            stream, self.stream = self.stream, None
            return stream.finish(info)
        n = self.row
        times, data = self.times[:n], self.data[:n]
        if copy:
            times, data = times.copy(), data.copy()
        return Results(list(self.names), times, data, info, dict(self.units), dict(self.descriptions))
