"""The master's signal store: every output of every FMU (and the pilot's) in two flat arrays.

Real signals live in ``values`` (a ctypes double array seen as numpy), Integer and Boolean
ones in ``ivalues``. Each FMU's outputs of one type form a contiguous block, connected ones
first, then the recorded ones, then the rest, so one fmi2Get* per FMU and type writes straight
into the store; each FMU's inputs are gathered from it with one numpy ``take``. A connection
is checked when the store is built: both ends exist, the right causality, the same type
(Integer and Boolean mix), the same unit where both declare one.
"""

from __future__ import annotations

from ctypes import c_double, c_int

import numpy as np

from .errors import FtfcError
from .fmu_unit import FmuUnit, InPort, OutPort

PILOT = "pilot"
"""Instance name of the master-side pilot's signals (``pilot.p_ref`` ...)."""
KINDS = ("Real", "Integer", "Boolean")

Connection = tuple[str, str, str, str]


def check_connection(units: dict[str, FmuUnit], src: str, svar: str, dst: str, dvar: str) -> None:
    """Refuse a connection whose ends do not exist or do not fit (one line naming it)."""
    where = f"connection {src}.{svar} -> {dst}.{dvar}"
    if dst not in units:
        raise FtfcError(f"{where}: unknown instance {dst!r}")
    dv = units[dst].variables.get(dvar)
    if dv is None or dv.causality != "input":
        raise FtfcError(f"{where}: {dst} has no input {dvar!r}")
    if src == PILOT:
        if dv.type != "Real":
            raise FtfcError(f"{where}: the pilot feeds Real inputs only")
        return
    if src not in units:
        raise FtfcError(f"{where}: unknown instance {src!r}")
    sv = units[src].variables.get(svar)
    if sv is None or sv.causality != "output":
        raise FtfcError(f"{where}: {src} has no output {svar!r}")
    if sv.type != dv.type and not {sv.type, dv.type} <= {"Integer", "Boolean"}:
        raise FtfcError(f"{where}: types differ ({sv.type} -> {dv.type})")
    # Both ends declare a unit and they differ: refused. A variable without a unit (plain
    # pythonfmu 0.7 cannot declare one) is taken as compatible.
    if sv.type == "Real" and sv.unit and dv.unit and sv.unit != dv.unit:
        raise FtfcError(f"{where}: units differ ({sv.unit} -> {dv.unit})")


class SignalStore:
    """``values``/``ivalues`` with ``names``/``inames`` and ``index``/``iindex`` by
    ``instance.variable``; building it gives every unit its in- and out-ports.

    ``fetched``: (instance, variable) outputs read every step besides the connected ones
    (what the pilot reads); ``recorded``: the signals to record (None: all).
    """

    def __init__(self, units: dict[str, FmuUnit], connections: list[Connection], pilot_signals: list[str],
                 fetched: set[tuple[str, str]], recorded: set[str] | None) -> None:
        connected = {(src, svar) for src, svar, _, _ in connections} | fetched

        def rank(unit: str, var: str) -> int:
            if (unit, var) in connected:
                return 0
            return 1 if recorded is None or f"{unit}.{var}" in recorded else 2

        blocks = []
        counts = {"Real": 0, "Integer": 0}
        for unit in units.values():
            for kind in KINDS:
                outs = [v for v in unit.md.modelVariables if v.causality == "output" and v.type == kind]
                outs.sort(key=lambda v, u=unit.name: rank(u, v.name))
                if outs:
                    blocks.append((unit, kind, outs))
                    counts["Real" if kind == "Real" else "Integer"] += len(outs)
        n_real = counts["Real"] + len(pilot_signals)
        n_int = counts["Integer"]
        self._values_c = (c_double * max(1, n_real))()
        self._ivalues_c = (c_int * max(1, n_int))()
        self.values = np.ctypeslib.as_array(self._values_c)[:n_real]
        self.ivalues = np.ctypeslib.as_array(self._ivalues_c)[:n_int]
        self.names: list[str] = []
        self.inames: list[str] = []
        self.index: dict[str, int] = {}
        self.iindex: dict[str, int] = {}
        for unit, kind, outs in blocks:
            self._add_block(unit, kind, outs, rank)
        self.pilot_slice = slice(len(self.names), len(self.names) + len(pilot_signals))
        """Where the pilot's signals are in ``values``: one block, after every FMU's outputs."""
        for sig in pilot_signals:
            self.index[f"{PILOT}.{sig}"] = len(self.names)
            self.names.append(f"{PILOT}.{sig}")
        for unit in units.values():
            self._add_inputs(units, unit, connections)

    def _add_block(self, unit: FmuUnit, kind: str, outs: list, rank) -> None:
        names, index, store_c = ((self.names, self.index, self._values_c) if kind == "Real"
                                 else (self.inames, self.iindex, self._ivalues_c))
        start = len(names)
        for v in outs:
            index[f"{unit.name}.{v.name}"] = len(names)
            names.append(f"{unit.name}.{v.name}")
        ranks = [rank(unit.name, v.name) for v in outs]
        n_con = ranks.count(0)
        n_rec = n_con + ranks.count(1)
        unit.outputs.append(OutPort(kind, [v.valueReference for v in outs], n_con, store_c, start, n_rec))

    def _add_inputs(self, units: dict[str, FmuUnit], unit: FmuUnit, connections: list[Connection]) -> None:
        for kind in KINDS:
            ins = [(unit.variables[dvar].valueReference, src, svar)
                   for src, svar, dst, dvar in connections
                   if dst == unit.name and unit.variables[dvar].type == kind]
            if not ins:
                continue
            store, index = (self.values, self.index) if kind == "Real" else (self.ivalues, self.iindex)
            unit.inputs.append(InPort(kind, [vr for vr, _, _ in ins], store,
                                      [index[f"{src}.{svar}"] for _, src, svar in ins]))

    def index_of(self, name: str) -> int:
        """Index of Real signal ``instance.variable`` in ``values``."""
        try:
            return self.index[name]
        except KeyError:
            raise FtfcError(f"unknown signal {name!r} (a Real output of an instance or pilot.*)") from None

    def value(self, name: str) -> float:
        """Current value of any signal (Real, Integer or Boolean) by name."""
        if name in self.index:
            return float(self.values[self.index[name]])
        if name in self.iindex:
            return float(self.ivalues[self.iindex[name]])
        raise FtfcError(f"unknown signal {name!r}")
