"""The co-simulation master over fmpy's FMU2Slave.

- Fixed communication step h; ``jacobi`` coupling (every FMU steps on the outputs of the
  previous communication point: the delayed coupling that breaks the algebraic loops) or
  ``gauss-seidel`` (FMUs step in an order given or derived from the connection graph; an FMU
  reads the fresh outputs of those before it, so only feedback edges are delayed).
  Optional per-instance integer step multiples m (multirate): such an instance steps from
  t_k over m*h when k is a multiple of m, and its outputs reach the others at t_k + m*h.
- Initialization: parameters applied, every FMU in initialization mode, outputs propagated
  through the connections and the init bindings until consistent, then all exit.
- The step loop does one batched setReal/getReal (and Boolean/Integer) per FMU per step,
  calling the FMUs' C functions with ctypes arrays prepared once; connections are numpy
  index arrays into one signal vector; results go into a preallocated array.
- Events (pilot segment changes, failure activation) fall on communication points: time is
  k*h, never accumulated.
- NaN/Inf in any signal stops the run with a message naming instance, variable and time; the
  rows recorded up to then are kept (``SimulationError.results``).
"""

from __future__ import annotations

import math
import shutil
import time as _time
from collections.abc import Callable
from ctypes import CFUNCTYPE, PYFUNCTYPE, c_double, c_int, c_size_t, c_uint, c_void_p, cast, sizeof
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from .checks import check_module_clashes, check_role
from .errors import FtfcError
from .fmu_log import FmuLog
from .system import INIT_BINDINGS, System

COUPLINGS = ("jacobi", "gauss-seidel")
PILOT = "pilot"
_C_TYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int}


class SimulationError(FtfcError):
    """A run stopped early; ``results`` holds what was recorded up to then."""

    def __init__(self, message: str, results: Results | None = None) -> None:
        super().__init__(message)
        self.results = results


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


class _InPort:
    """Same-typed inputs of one FMU: value references, the ctypes buffer handed to
    fmi2Set*, and the indices of their sources in the signal store they are gathered from."""

    def __init__(self, kind: str, vrs: list[int], store: np.ndarray, index: list[int]) -> None:
        self.kind = kind
        self.n = len(vrs)
        self.vr = (c_uint * self.n)(*vrs)
        self.buf = (_C_TYPES[kind] * self.n)()
        self.view = np.ctypeslib.as_array(self.buf)
        self.store = store
        self.index = np.array(index, dtype=np.intp)


class _OutPort:
    """Same-typed outputs of one FMU: connected ones first, then the other recorded ones, then
    the rest. fmi2Get* writes straight into the signal store: the buffer is a window on it,
    read for ``n_connected`` values each step, ``n_recorded`` at recording steps and
    ``n_all`` in initialization."""

    def __init__(self, kind: str, vrs: list[int], n_connected: int, store_c, start: int,
                 n_recorded: int | None = None) -> None:
        self.kind = kind
        self.n_all = len(vrs)
        self.n_connected = n_connected
        self.n_recorded = self.n_all if n_recorded is None else n_recorded
        self.vr = (c_uint * self.n_all)(*vrs)
        size = sizeof(_C_TYPES[kind])
        self.buf = (_C_TYPES[kind] * self.n_all).from_buffer(store_c, start * size)


class _Unit:
    """One instantiated FMU with its prepared ports."""

    def __init__(self, name: str, path: Path, fmu: FMU2Slave, md, unzipdir: str, log: FmuLog) -> None:
        self.name = name
        self.path = path
        self.fmu = fmu
        self.md = md
        self.unzipdir = unzipdir
        self.log = log
        self.variables = {v.name: v for v in md.modelVariables}
        self.multiple = 1
        self.inputs: list[_InPort] = []
        self.outputs: list[_OutPort] = []
        dll = fmu.dll
        keep_gil = _keeps_gil(md)
        # fmi2Set*/Get*/DoStep through prototypes without argtypes: callers pass ctypes
        # objects (``c``, c_size_t counts, c_double times), so no per-argument conversion
        # (about 0.4 us less per call than fmpy's converting wrappers)
        self.set = {k: _unconverted(getattr(dll, f"fmi2Set{k}"), keep_gil) for k in _C_TYPES}
        self.get = {k: _unconverted(getattr(dll, f"fmi2Get{k}"), keep_gil) for k in _C_TYPES}
        self.do_step = _unconverted(dll.fmi2DoStep, keep_gil)
        self.c = c_void_p(fmu.component)

    def set_values(self, values: dict[str, float | int | bool], what: str) -> None:
        """Set named variables (parameters or inputs) one by one (initialization only)."""
        for name, value in values.items():
            v = self.variables.get(name)
            if v is None:
                raise FtfcError(f"{what}: instance {self.name} has no variable {name!r}")
            _check_type(v, value, f"{what} {self.name}.{name}")
            setter = {"Real": (self.fmu.setReal, float), "Integer": (self.fmu.setInteger, int),
                      "Boolean": (self.fmu.setBoolean, bool)}.get(v.type)
            if setter is None:
                raise FtfcError(f"{what} {self.name}.{name}: type {v.type} is not supported")
            try:
                setter[0]([v.valueReference], [setter[1](value)])
            except Exception:   # fmpy raises on an error status
                raise FtfcError(_failure(f"{what} {self.name}.{name} = {value!r}: refused by the FMU",
                                         self.log)) from None


def _is_pythonfmu(md) -> bool:
    """True for FMUs made with pythonfmu (they run their model in this process's Python)."""
    return (md.generationTool or "").startswith("PythonFMU")


def _keeps_gil(md) -> bool:
    """True for FMUs that run their model in this process's Python (pythonfmu): calling them
    without releasing the GIL saves a release/re-acquire per call; any other FMU is called
    like fmpy does (GIL released, so it may run its own threads)."""
    return _is_pythonfmu(md)


def _release_pythonfmu_state(unit: _Unit) -> None:
    """Drop a pythonfmu library's process-wide interpreter state now (its exported
    ``finalizePythonInterpreter``), after its instance is freed.

    pythonfmu 0.7 keeps that state in a function-static shared_ptr which the C++ exit
    handlers destroy at process exit; the library's destructor then resets the destroyed
    shared_ptr again and releases its control block a second time (valgrind: an invalid
    read in finalizePythonInterpreter of a block freed at exit). Usually harmless, now and
    then "corrupted double-linked list" and an abort after the program's last line. Reset
    here, the shared_ptr is empty when the exit handlers and the destructor see it. A live
    instance keeps its own reference, so resetting early never pulls the state from under
    one."""
    if not _is_pythonfmu(unit.md):
        return
    finalize = getattr(unit.fmu.dll, "finalizePythonInterpreter", None)
    if finalize is not None:
        finalize.restype = None
        finalize()                # (CDLL: the GIL is released while its worker thread stops)


def _unconverted(cfunc, keep_gil: bool):
    """The C function with no argtypes (callers pass ctypes objects), returning an int;
    called holding the GIL if ``keep_gil`` (saves a release/re-acquire per call), else like
    fmpy (GIL released)."""
    return (PYFUNCTYPE if keep_gil else CFUNCTYPE)(c_int)(cast(cfunc, c_void_p).value)


def _record_list(record) -> list[str] | None:
    """A record argument as a list (None: every signal); an empty one is refused."""
    if record is None:
        return None
    record = list(record)
    if not record:
        raise FtfcError("record: an empty list of signals (None records every signal)")
    return record


def _check_type(v, value, what: str) -> None:
    if v.type == "Real":
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        expect = "a finite number"
    elif v.type == "Integer":
        ok = isinstance(value, int) and not isinstance(value, bool)
        expect = "an integer"
    else:
        ok = isinstance(value, bool)
        expect = "true or false"
    if not ok:
        raise FtfcError(f"{what} = {value!r}: expected {expect} ({v.type} variable)")


def _failure(what: str, log: FmuLog) -> str:
    """``what`` failed, with the FMU's own last problem message if it logged one (without
    the instance name our adapters start it with: ``what`` names the instance already)."""
    problem = log.last_problem()
    if not problem:
        return f"{what} (the FMU logged no message)"
    return f"{what}: {problem.removeprefix(log.instance + ': ')}"


def _status_ok(status: int, unit: _Unit, call: str, t: float) -> None:
    if status > 1:  # fmi2OK 0, fmi2Warning 1
        raise FtfcError(_failure(f"instance {unit.name}: {call} failed with status {status} at t = {t:.6g} s",
                                 unit.log))


class CoSimulation:
    """Load, connect, initialize and step the FMUs of a system.

    ``pilot`` is an object with ``signals`` (names of its outputs, e.g. p_ref, q_ref,
    beta_ref, thrust), ``bind(index_of)`` (resolve the signals it reads) and
    ``__call__(k, t, values) -> tuple`` giving its outputs at communication point k.
    """

    def __init__(self, system: System, step_size: float = 0.01, coupling: str = "jacobi",
                 order: list[str] | None = None, multirate: dict[str, int] | None = None,
                 parameters: dict[str, float | int | bool] | None = None, pilot=None,
                 pilot_targets: dict[str, tuple[str, str]] | None = None,
                 record: list[str] | None = None) -> None:
        if not (isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size > 0):
            raise FtfcError(f"step size {step_size!r}: must be a positive finite number of seconds")
        if coupling not in COUPLINGS:
            raise FtfcError(f"coupling {coupling!r}: must be one of {', '.join(COUPLINGS)}")
        self.system = system
        self.h = float(step_size)
        self.coupling = coupling
        self.pilot = pilot
        self.pilot_targets = dict(pilot_targets or {})
        self.record = _record_list(record)
        self.units: dict[str, _Unit] = {}
        self.initialized = False
        try:
            self._load()
            self._apply_parameters(parameters or {}, system)
            self._connect()
            self._set_multirate(multirate or {})
            self.order = self._order(order)
        except BaseException:
            # nobody gets this object to close: free the instances loaded so far (left to the
            # interpreter's exit, pythonfmu instances corrupted the heap) and their folders
            self.close()
            raise
        self.t0 = system.start_time
        self.k = 0

    # ------------------------------------------------------------------ loading
    def _load(self) -> None:
        paths = {}
        for name, comp in self.system.components.items():
            if not comp.fmu.is_file():
                raise FtfcError(f"instance {name}: FMU file {comp.fmu} not found (run `ftfc build`?)")
            paths[name] = comp.fmu
        check_module_clashes(paths)
        for name, path in paths.items():
            try:
                md = read_model_description(str(path), validate=False)
            except Exception as exc:
                raise FtfcError(f"instance {name}: {path} is not a readable FMU ({exc})") from None
            if md.coSimulation is None:
                raise FtfcError(f"instance {name}: {path} is not a co-simulation FMU")
            check_role(name, path)
        for name, path in paths.items():
            md = read_model_description(str(path), validate=False)
            unzipdir = extract(str(path))
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            log = FmuLog(name)
            try:
                fmu.instantiate(callbacks=log.callbacks, loggingOn=True)
            except Exception:
                log.close()
                shutil.rmtree(unzipdir, ignore_errors=True)
                raise FtfcError(_failure(f"instance {name}: {path} failed to instantiate", log)) from None
            self.units[name] = _Unit(name, path, fmu, md, unzipdir, log)
        for unit in self.units.values():
            unit.fmu.setupExperiment(startTime=self.system.start_time)

    def _apply_parameters(self, overrides: dict, system: System) -> None:
        merged: dict[str, dict] = {n: dict(c.parameters) for n, c in system.components.items()}
        for key, value in overrides.items():
            inst, _, var = key.partition(".")
            if not var:
                raise FtfcError(f"parameter {key!r}: expected \"instance.variable\"")
            if inst not in self.units:
                raise FtfcError(f"parameter {key!r}: unknown instance {inst!r} "
                                f"(instances: {', '.join(self.units)})")
            merged[inst][var] = value
        connected_inputs = {(c[2], c[3]) for c in system.connections}
        for inst, values in merged.items():
            unit = self.units[inst]
            for var in values:
                v = unit.variables.get(var)
                if v is None:
                    raise FtfcError(f"parameter {inst}.{var}: instance {inst} has no variable {var!r}")
                if v.causality not in ("parameter", "input"):
                    raise FtfcError(f"parameter {inst}.{var}: a {v.causality} cannot be set")
                if (inst, var) in connected_inputs:
                    raise FtfcError(f"parameter {inst}.{var}: input is driven by a connection")
            unit.set_values(values, "parameter")

    # ------------------------------------------------------------------ wiring
    def _connect(self) -> None:
        connections = list(self.system.connections)
        pilot_signals = list(self.pilot.signals) if self.pilot else []
        for sig, (inst, var) in self.pilot_targets.items():
            if sig in pilot_signals and inst in self.units and var in self.units[inst].variables:
                connections.append((PILOT, sig, inst, var))
        self.edges: list[tuple[str, str]] = []
        for src, svar, dst, dvar in connections:
            self._check_connection(src, svar, dst, dvar)
        self._check_unfed_inputs(connections)
        connected = {(src, svar) for src, svar, _, _ in connections}
        # The signals the pilot reads (closed-loop tasks: phi, psi, h, V, ...) are fetched
        # every step like connected ones, whatever is recorded.
        if self.pilot:
            reads: list[str] = []
            self.pilot.bind(lambda name: reads.append(name) or 0)
            connected.update(tuple(name.split(".", 1)) for name in reads if "." in name)
        recorded = None if self.record is None else set(self.record)

        def wanted(inst: str, var: str) -> bool:
            return recorded is None or f"{inst}.{var}" in recorded

        # Signal stores: Real signals in `values`, Integer/Boolean in `ivalues`. Each FMU's
        # outputs of one type form a contiguous block, connected ones first, so fmi2Get*
        # writes straight into the store (no copy).
        blocks: list[tuple[_Unit, str, list]] = []
        n_real = n_int = 0
        for unit in self.units.values():
            for kind in ("Real", "Integer", "Boolean"):
                outs = [v for v in unit.md.modelVariables if v.causality == "output" and v.type == kind]
                outs.sort(key=lambda v, u=unit.name: 0 if (u, v.name) in connected else 1 if wanted(u, v.name) else 2)
                if outs:
                    blocks.append((unit, kind, outs))
                    if kind == "Real":
                        n_real += len(outs)
                    else:
                        n_int += len(outs)
        n_real += len(pilot_signals)
        self._values_c = (c_double * max(1, n_real))()
        self._ivalues_c = (c_int * max(1, n_int))()
        self.values = np.ctypeslib.as_array(self._values_c)[:n_real]
        self.ivalues = np.ctypeslib.as_array(self._ivalues_c)[:n_int]
        self.names: list[str] = []
        self.inames: list[str] = []
        self.index: dict[str, int] = {}
        self.iindex: dict[str, int] = {}
        for unit, kind, outs in blocks:
            names, index, store_c = ((self.names, self.index, self._values_c) if kind == "Real"
                                     else (self.inames, self.iindex, self._ivalues_c))
            start = len(names)
            for v in outs:
                index[f"{unit.name}.{v.name}"] = len(names)
                names.append(f"{unit.name}.{v.name}")
            n_con = sum((unit.name, v.name) in connected for v in outs)
            n_rec = sum((unit.name, v.name) in connected or wanted(unit.name, v.name) for v in outs)
            unit.outputs.append(_OutPort(kind, [v.valueReference for v in outs], n_con, store_c, start, n_rec))
        for sig in pilot_signals:
            self.index[f"{PILOT}.{sig}"] = len(self.names)
            self.names.append(f"{PILOT}.{sig}")
        for unit in self.units.values():
            for kind in ("Real", "Integer", "Boolean"):
                ins = [(self.units[dst].variables[dvar].valueReference, src, svar)
                       for src, svar, dst, dvar in connections
                       if dst == unit.name and self.units[dst].variables[dvar].type == kind]
                if not ins:
                    continue
                store, index = (self.values, self.index) if kind == "Real" else (self.ivalues, self.iindex)
                unit.inputs.append(_InPort(kind, [vr for vr, _, _ in ins], store,
                                           [index[f"{src}.{svar}"] for _, src, svar in ins]))
        self.pilot_index = np.array([self.index[f"{PILOT}.{s}"] for s in pilot_signals], dtype=np.intp)
        if self.pilot:
            self.pilot.bind(self.index_of)

    def _check_connection(self, src: str, svar: str, dst: str, dvar: str) -> None:
        where = f"connection {src}.{svar} -> {dst}.{dvar}"
        if dst not in self.units:
            raise FtfcError(f"{where}: unknown instance {dst!r}")
        dv = self.units[dst].variables.get(dvar)
        if dv is None or dv.causality != "input":
            raise FtfcError(f"{where}: {dst} has no input {dvar!r}")
        if src == PILOT:
            if dv.type != "Real":
                raise FtfcError(f"{where}: the pilot feeds Real inputs only")
            return
        if src not in self.units:
            raise FtfcError(f"{where}: unknown instance {src!r}")
        sv = self.units[src].variables.get(svar)
        if sv is None or sv.causality != "output":
            raise FtfcError(f"{where}: {src} has no output {svar!r}")
        if sv.type != dv.type and not {sv.type, dv.type} <= {"Integer", "Boolean"}:
            raise FtfcError(f"{where}: types differ ({sv.type} -> {dv.type})")
        # Both ends declare a unit and they differ: refused. A variable without a unit (plain
        # pythonfmu 0.7 cannot declare one) is taken as compatible.
        if sv.type == "Real" and sv.unit and dv.unit and sv.unit != dv.unit:
            raise FtfcError(f"{where}: units differ ({sv.unit} -> {dv.unit})")
        self.edges.append((src, dst))

    def _check_unfed_inputs(self, connections) -> None:
        """A role FMU must not have an input outside the contract that nothing feeds."""
        from ftfc_fmus.common.contract import ROLES

        fed = {(c[2], c[3]) for c in connections}
        overrides = {(n, k) for n, c in self.system.components.items() for k in c.parameters}
        for name, unit in self.units.items():
            if name not in ROLES:
                continue
            allowed = set(ROLES[name][0])
            for v in unit.md.modelVariables:
                if (v.causality == "input" and v.name not in allowed and (name, v.name) not in fed
                        and (name, v.name) not in overrides):
                    raise FtfcError(f"{name} FMU {unit.path}: input {v.name!r} is outside the contract "
                                    "and nothing feeds it")

    def index_of(self, name: str) -> int:
        """Index of Real signal ``instance.variable`` in the signal vector ``values``."""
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

    def _set_multirate(self, multirate: dict[str, int]) -> None:
        for name, m in multirate.items():
            if name not in self.units:
                raise FtfcError(f"multirate: unknown instance {name!r}")
            if not isinstance(m, int) or isinstance(m, bool) or m < 1:
                raise FtfcError(f"multirate.{name} = {m!r}: must be a positive integer")
            self.units[name].multiple = m

    def _order(self, order: list[str] | None) -> list[str]:
        if order is not None:
            unknown = [n for n in order if n not in self.units]
            if unknown or sorted(order) != sorted(self.units):
                raise FtfcError(f"order {order}: must list every instance once ({', '.join(self.units)})")
            return list(order)
        # Derived order: start from the instances the pilot feeds, then follow connections
        # breadth-first; whatever closes a loop back is a (delayed) feedback edge.
        fed_by_pilot = [inst for s, (inst, _) in self.pilot_targets.items() if inst in self.units]
        start = [n for n in self.units if n in fed_by_pilot] or list(self.units)[:1]
        seen: list[str] = []
        queue = sorted(set(start), key=list(self.units).index)
        if "controller" in queue:  # the pilot's commands reach the loops first
            queue.remove("controller")
            queue.insert(0, "controller")
        while queue:
            n = queue.pop(0)
            if n in seen:
                continue
            seen.append(n)
            queue += [d for s, d in self.edges if s == n and d not in seen]
        return seen + [n for n in self.units if n not in seen]

    # ------------------------------------------------------------------ exchange
    def _pull(self, unit: _Unit, t: float) -> None:
        """Every output of ``unit`` into the signal store (initialization)."""
        for port in unit.outputs:
            if port.n_all:
                _status_ok(unit.get[port.kind](unit.c, port.vr, c_size_t(port.n_all), port.buf), unit,
                           f"fmi2Get{port.kind}", t)

    def _push(self, unit: _Unit, t: float) -> None:
        for port in unit.inputs:
            port.store.take(port.index, out=port.view)
            _status_ok(unit.set[port.kind](unit.c, port.vr, c_size_t(port.n), port.buf), unit, f"fmi2Set{port.kind}", t)

    def _pilot(self, k: int, t: float) -> None:
        if self.pilot is not None:
            self.values[self.pilot_index] = self.pilot(k, t, self.values)

    # ------------------------------------------------------------------ initialization
    def initialize(self, max_iterations: int = 20) -> None:
        """Enter initialization mode, propagate outputs until consistent, exit."""
        t0 = self.t0
        for unit in self.units.values():
            try:
                unit.fmu.enterInitializationMode()
            except Exception:
                raise FtfcError(_failure(f"instance {unit.name}: initialization failed", unit.log)) from None
        previous = None
        for _ in range(max_iterations):
            for unit in self.units.values():
                self._pull(unit, t0)
            for (inst, par), (src, svar) in INIT_BINDINGS.items():
                if inst in self.units and src in self.units and par in self.units[inst].variables:
                    value = self.values[self.index[f"{src}.{svar}"]]
                    v = self.units[inst].variables[par]
                    self.units[inst].fmu.setReal([v.valueReference], [float(value)])
            self._pilot(0, t0)
            for unit in self.units.values():
                self._push(unit, t0)
            current = (self.values.copy(), self.ivalues.copy())
            if previous is not None and all(np.array_equal(a, b) for a, b in zip(previous, current)):
                break
            previous = current
        else:
            raise FtfcError(f"initialization did not converge in {max_iterations} iterations")
        for unit in self.units.values():
            try:
                unit.fmu.exitInitializationMode()
            except Exception:
                raise FtfcError(_failure(f"instance {unit.name}: exitInitializationMode failed", unit.log)) from None
            self._pull(unit, t0)
        self._pilot(0, t0)
        self.initialized = True

    # ------------------------------------------------------------------ stepping
    def run(self, stop_time: float, record: list[str] | None = None, record_every: int = 1,
            progress: Callable[[float], None] | None = None,
            on_step: Callable[[int, float], bool | None] | None = None) -> Results:
        """Step from the start time to ``stop_time``; record ``record`` (default: every
        signal, Real ones first) every ``record_every`` steps.

        ``on_step(k, t)``, if given, is called after every communication step, once the
        outputs and the pilot of point k (time t) are in the signal store and the row is
        recorded: a live pilot paces the run to the wall clock there. If it returns False
        the run ends at t (``info["ended_early"]`` is t)."""
        if not (isinstance(stop_time, (int, float)) and math.isfinite(stop_time) and stop_time > self.t0):
            raise FtfcError(f"stop time {stop_time!r}: must be a finite time after the start time {self.t0}")
        if not self.initialized:
            self.initialize()
        h, t0 = self.h, self.t0
        n_steps = int(round((stop_time - t0) / h))
        if n_steps < 1 or abs(t0 + n_steps * h - stop_time) > 1e-9 * max(1.0, abs(stop_time)):
            raise FtfcError(f"stop time {stop_time:g} s: not a whole number of {h:g} s steps after the start "
                            f"time {t0:g} s")
        record = _record_list(record)
        if record is None:
            record = self.record if self.record is not None else self.names + self.inames
        elif self.record is not None and not set(record) <= set(self.record):
            raise FtfcError("record: signals beyond those given when the master was made")
        unknown = [n for n in record if n not in self.index and n not in self.iindex]
        if unknown:
            raise FtfcError(f"record: unknown signal {unknown[0]!r}")
        real_rec = [n for n in record if n in self.index]
        int_rec = [n for n in record if n in self.iindex]
        rec_names = real_rec + int_rec
        r_idx = np.array([self.index[n] for n in real_rec], dtype=np.intp)
        i_idx = np.array([self.iindex[n] for n in int_rec], dtype=np.intp)
        n_r = len(r_idx)
        n_rec = n_steps // record_every + 1
        data = np.empty((n_rec, len(rec_names)))
        times = np.empty(n_rec)
        values, ivalues = self.values, self.ivalues

        def store_row(row: int) -> None:
            values.take(r_idx, out=data[row, :n_r])
            if int_rec:
                data[row, n_r:] = ivalues[i_idx]

        store_row(0)
        times[0] = t0
        row = 1
        order = self.order if self.coupling == "gauss-seidel" else list(self.units)
        ops = []
        for name in order:
            u = self.units[name]
            push = [(p.store.take, p.index, p.view, u.set[p.kind], p.vr, c_size_t(p.n), p.buf)
                    for p in u.inputs]
            pull_all = [(u.get[p.kind], p.vr, c_size_t(p.n_recorded), p.buf) for p in u.outputs if p.n_recorded]
            pull_con = [(u.get[p.kind], p.vr, c_size_t(p.n_connected), p.buf) for p in u.outputs
                        if p.n_connected]
            ops.append((u, u.c, push, u.do_step, pull_con, pull_all, u.multiple, c_double(h * u.multiple)))
        multirate = any(op[6] > 1 for op in ops)
        jacobi = self.coupling == "jacobi"
        pilot = self._pilot
        wall0 = _time.perf_counter()
        report_every = max(1, n_steps // 100)
        failed = None
        for k in range(n_steps):
            t = t0 + k * h
            t_next = t0 + (k + 1) * h
            ct = c_double(t)
            recording = (k + 1) % record_every == 0
            if multirate:
                starting = [op for op in ops if k % op[6] == 0]
                ending = [op for op in ops if (k + 1) % op[6] == 0]
            else:
                starting = ending = ops
            if jacobi:
                for u, c, push, _, _, _, _, _ in starting:
                    for gather, idx, view, set_fn, vr, n, buf in push:
                        gather(idx, out=view)
                        if set_fn(c, vr, n, buf) > 1:
                            failed = (u, "fmi2Set", t)
                for u, c, _, do_step, _, _, _, ch in starting:
                    if do_step(c, ct, ch, 1) > 1:
                        failed = (u, "fmi2DoStep", t)
                for u, c, _, _, pull_con, pull_all, m, _ in ending:
                    for get_fn, vr, n, buf in (pull_all if recording or m > 1 else pull_con):
                        if get_fn(c, vr, n, buf) > 1:
                            failed = (u, "fmi2Get", t_next)
            else:
                for op in ops:
                    u, c, push, do_step, pull_con, pull_all, m, ch = op
                    if op in starting:
                        for gather, idx, view, set_fn, vr, n, buf in push:
                            gather(idx, out=view)
                            if set_fn(c, vr, n, buf) > 1:
                                failed = (u, "fmi2Set", t)
                        if do_step(c, ct, ch, 1) > 1:
                            failed = (u, "fmi2DoStep", t)
                    if op in ending:
                        for get_fn, vr, n, buf in (pull_all if recording or m > 1 else pull_con):
                            if get_fn(c, vr, n, buf) > 1:
                                failed = (u, "fmi2Get", t_next)
            if failed is not None:
                u, call, at = failed
                message = _failure(f"instance {u.name}: {call}* failed at t = {at:.6g} s", u.log)
                raise SimulationError(message, self._partial(rec_names, times, data, row, stop_time, wall0, message))
            pilot(k + 1, t_next)
            if not math.isfinite(values.sum()):
                bad = self.names[int(np.flatnonzero(~np.isfinite(values))[0])]
                inst, _, var = bad.partition(".")
                message = f"non-finite value in instance {inst}, variable {var} at t = {t_next:.6g} s"
                raise SimulationError(message, self._partial(rec_names, times, data, row, stop_time, wall0, message))
            self.k = k + 1
            if recording:
                store_row(row)
                times[row] = t_next
                row += 1
            if progress is not None and (k + 1) % report_every == 0:
                progress((k + 1) / n_steps)
            if on_step is not None and on_step(k + 1, t_next) is False:
                info = self._info(stop_time, wall0, row)
                info["ended_early"] = t_next
                return Results(rec_names, times[:row], data[:row], info)
        return Results(rec_names, times[:row], data[:row], self._info(stop_time, wall0, row))

    def _partial(self, names, times, data, row, stop_time, wall0, message) -> Results:
        return Results(names, times[:row].copy(), data[:row].copy(), self._info(stop_time, wall0, row, message))

    def _info(self, stop_time: float, wall0: float, rows: int, stopped: str | None = None) -> dict:
        wall = _time.perf_counter() - wall0
        sim = (self.k if stopped is None else max(rows - 1, 0)) * self.h
        info = {"coupling": self.coupling, "step_size": self.h, "start_time": self.t0, "stop_time": stop_time,
                "order": self.order if self.coupling == "gauss-seidel" else list(self.units),
                "multirate": {n: u.multiple for n, u in self.units.items()},
                "wall_time": wall, "real_time_factor": sim / wall if wall > 0 else math.inf,
                "fmus": {n: str(u.path) for n, u in self.units.items()}}
        if stopped:
            info["stopped"] = stopped
        return info

    def messages(self) -> list[str]:
        """Every FMU log message kept so far, ``instance [Status] text``, instance by instance."""
        return [line for unit in self.units.values() for line in unit.log.lines()]

    # ------------------------------------------------------------------ teardown
    def close(self) -> None:
        """Terminate and free every FMU and remove the extracted folders."""
        for unit in self.units.values():
            try:
                if self.initialized:
                    unit.fmu.terminate()
                unit.fmu.fmi2FreeInstance(unit.fmu.component)
                _release_pythonfmu_state(unit)
                unit.fmu.freeLibrary()
            except Exception:
                pass
            unit.log.close()
            shutil.rmtree(unit.unzipdir, ignore_errors=True)
        self.units = {}

    def __enter__(self) -> CoSimulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

