"""The co-simulation engine over fmpy's FMU2Slave: load, connect, initialize, step.

- Fixed communication step h; ``jacobi`` coupling (every FMU steps on the outputs of the
  previous communication point: the delayed coupling that breaks the algebraic loops) or
  ``gauss-seidel`` (FMUs step in an order given or derived from the connection graph; an FMU
  reads the fresh outputs of those before it, so only feedback edges are delayed).
  Optional per-instance integer step multiples m (multirate): such an instance steps from
  t_k over m*h when k is a multiple of m, and its outputs reach the others at t_k + m*h.
- Initialization: parameters applied, every FMU in initialization mode, outputs propagated
  through the connections and the init bindings until consistent, then all exit.
- Stepping: a plan of stages is built once; a stage gathers the inputs of its FMUs (one
  numpy take per store), pushes them (one batched fmi2Set* per FMU and type), steps them,
  pulls their outputs (one fmi2Get* per FMU and type, straight into the signal store).
  Jacobi is ONE stage holding every FMU; Gauss-Seidel is one stage per FMU, in order. That
  grouping is the whole difference between the two couplings; the loop that runs a plan is
  written once. Multirate gives one plan per phase of the step multiples; recording steps
  pull the recorded outputs too.
- Events (pilot segment changes, failure activation) fall on communication points: time is
  t0 + k*h, never accumulated.
- NaN/Inf in any signal stops the run with a message naming instance, variable and time; the
  rows recorded up to then are kept (``SimulationError.results``).

The engine is generic: it knows FMUs, connections and a pilot object, nothing of the
project's roles. The project's policy (which instance plays which role, the role checks,
"the controller first" in Gauss-Seidel, the actuators starting at the airframe's trim) is
applied by the run layer (``ftfc.run.cosimulation``).
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Callable
from ctypes import c_double, c_size_t, sizeof
from typing import Any, NamedTuple

import numpy as np

from .errors import FtfcError
from .fmu_unit import C_TYPES, FmuUnit, InPort, apply_parameters, failure_message, load_units
from .recorder import Recorder, Results, Stream, record_list
from .signals import PILOT, SignalStore, check_connection
from .ssp import System
from .timebase import check_step_size, check_stop_time, step_count

COUPLINGS = ("jacobi", "gauss-seidel")
__all__ = ["COUPLINGS", "PILOT", "CoSimulation", "Results", "SimulationError"]


class SimulationError(FtfcError):
    """A run stopped early; ``results`` holds what was recorded up to then."""

    def __init__(self, message: str, results: Results | None = None) -> None:
        super().__init__(message)
        self.results = results


def derived_order(units: list[str], edges: list[tuple[str, str]], start: list[str]) -> list[str]:
    """A stepping order: breadth-first along the connections (``edges``: source, target
    instance) from the instances ``start`` (in that order; empty: the first unit), then the
    units not reached; an edge that closes a loop back is a (delayed) feedback edge."""
    seen: list[str] = []
    queue = [n for n in start if n in units] or units[:1]
    while queue:
        n = queue.pop(0)
        if n in seen:
            continue
        seen.append(n)
        queue += [d for s, d in edges if s == n and d not in seen]
    return seen + [n for n in units if n not in seen]


class Gather(NamedTuple):
    """The inputs of a stage that one store holds (the Real ones in ``values``, the Integer
    and Boolean ones in ``ivalues``), gathered with one ``take`` into one buffer; every
    push's ctypes array is a window on it."""

    take: Callable                 # the store's take(idx, out=view): numpy.take of the inputs
    idx: Any                       # store indices of the gathered inputs (numpy array)
    view: Any                      # numpy view of the buffer the pushes' windows share


class Push(NamedTuple):
    """One batched input of a unit: its gathered values set with ``set_fn(c, vr, n, buf)``
    (fmi2Set<kind>)."""

    set_fn: Callable               # fmi2Set<kind> of the unit's library
    c: Any                         # the instance (fmi2Component)
    vr: Any                        # value references (ctypes array)
    n: c_size_t                    # number of values
    buf: Any                       # ctypes array of the values: a window on a Gather's buffer
    unit: FmuUnit                  # named in a failure message


class Step(NamedTuple):
    """One unit's fmi2DoStep over its communication step ``ch`` (h times its multiple)."""

    do_step: Callable
    c: Any
    ch: c_double
    unit: FmuUnit


class Pull(NamedTuple):
    """One batched output of a unit: ``get_fn(c, vr, n, buf)`` (fmi2Get<kind>) straight into
    the store's buffer."""

    get_fn: Callable
    c: Any
    vr: Any
    n: c_size_t
    buf: Any
    unit: FmuUnit


class Stage(NamedTuple):
    """The prepared FMI calls of the units of one stage: every gather, every push, then every
    step, then every pull."""

    gathers: list[Gather]
    pushes: list[Push]
    steps: list[Step]
    pulls: list[Pull]


class PhasePlan(NamedTuple):
    """The stages of one phase of the step multiples: of a plain step and of a recording step
    (which pulls the recorded outputs too)."""

    plain: list[Stage]
    recording: list[Stage]


def _inputs(units: list[FmuUnit]) -> tuple[list[Gather], list[Push]]:
    """The input ports of ``units`` as one gather per store and one push per port (its
    values a window on the gathered buffer): one ``take`` per store and step instead of one
    per port. Each unit still gets its own fmi2Set calls, in its ports' order."""
    by_store: dict[int, list[tuple[FmuUnit, InPort]]] = {}
    for u in units:
        for p in u.inputs:
            by_store.setdefault(id(p.store), []).append((u, p))
    gathers, pushes = [], []
    for ports in by_store.values():
        ctype = C_TYPES[ports[0][1].kind]     # Integer and Boolean ports are both fmi2Integer/int
        buf = (ctype * sum(p.n for _, p in ports))()
        offset = 0
        for u, p in ports:
            window = (ctype * p.n).from_buffer(buf, offset * sizeof(ctype))
            pushes.append(Push(u.set[p.kind], u.c, p.vr, c_size_t(p.n), window, u))
            offset += p.n
        index = np.concatenate([p.index for _, p in ports])
        gathers.append(Gather(ports[0][1].store.take, index, np.ctypeslib.as_array(buf)))
    return gathers, pushes


def _stage(units: list[FmuUnit], h: float, starting: set[str], ending: set[str], recording: bool) -> Stage:
    """The prepared FMI calls of ``units`` that start a step (gather, push, step) or end one
    (pull) at this phase."""
    gathers, pushes = _inputs([u for u in units if u.name in starting])
    steps = [Step(u.do_step, u.c, c_double(h * u.multiple), u) for u in units if u.name in starting]
    pulls = []
    for u in units:
        if u.name in ending:
            for p in u.outputs:
                n = p.n_recorded if recording or u.multiple > 1 else p.n_connected
                if n:
                    pulls.append(Pull(u.get[p.kind], u.c, p.vr, c_size_t(n), p.buf, u))
    return Stage(gathers, pushes, steps, pulls)


def build_plans(units: list[FmuUnit], coupling: str, h: float) -> list[PhasePlan]:
    """The stepping plans, one per phase of the step multiples (one without multirate); a
    plan's stages hold every unit (Jacobi, one stage) or one unit each in the given order
    (Gauss-Seidel)."""
    period = math.lcm(*[u.multiple for u in units])
    groups = [units] if coupling == "jacobi" else [[u] for u in units]
    plans = []
    for phase in range(period):
        starting = {u.name for u in units if phase % u.multiple == 0}
        ending = {u.name for u in units if (phase + 1) % u.multiple == 0}
        plans.append(PhasePlan(*([_stage(g, h, starting, ending, recording) for g in groups]
                                 for recording in (False, True))))
    return plans


def unnamed_plans(plans: list[PhasePlan]) -> list[tuple[list[tuple], list[tuple]]]:
    """The plans with every named tuple made a plain tuple, for the stepping loop: CPython
    unpacks an exact tuple in one instruction but a tuple subclass through its iterator (a
    loop unpacking the plan's named tuples measured twice as slow as one unpacking tuples)."""
    def plain(stage: Stage) -> tuple[list[tuple], ...]:
        return tuple([tuple(call) for call in calls] for calls in stage)

    return [([plain(s) for s in plan.plain], [plain(s) for s in plan.recording]) for plan in plans]


class CoSimulation:
    """Load, connect, initialize and step the FMUs of a system.

    ``pilot`` is an object with ``signals`` (names of its outputs, e.g. p_ref, q_ref,
    beta_ref, thrust), ``bind(index_of)`` (resolve the signals it reads) and
    ``__call__(k, t, values) -> tuple`` giving its outputs at communication point k;
    ``pilot_targets`` maps its signals to the inputs they feed (``instance, variable``).
    ``init_bindings`` maps (instance, parameter) to the (instance, output) whose value it
    takes during initialization. ``order`` is the Gauss-Seidel stepping order (default:
    :func:`derived_order` from the instances the pilot feeds).
    """

    def __init__(self, system: System, step_size: float = 0.01, coupling: str = "jacobi",
                 order: list[str] | None = None, multirate: dict[str, int] | None = None,
                 parameters: dict[str, float | int | bool] | None = None, pilot=None,
                 pilot_targets: dict[str, tuple[str, str]] | None = None,
                 record: list[str] | None = None,
                 init_bindings: dict[tuple[str, str], tuple[str, str]] | None = None) -> None:
        check_step_size(step_size)
        if coupling not in COUPLINGS:
            raise FtfcError(f"coupling {coupling!r}: must be one of {', '.join(COUPLINGS)}")
        self.system = system
        self.h = float(step_size)
        self.coupling = coupling
        self.pilot = pilot
        self.pilot_targets = dict(pilot_targets or {})
        self.init_bindings = dict(init_bindings or {})
        self.record = record_list(record)
        self.units: dict[str, FmuUnit] = {}
        self.initialized = False
        try:
            load_units({name: comp.fmu for name, comp in system.components.items()}, system.start_time,
                       self.units)
            self._apply_parameters(parameters or {})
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

    # ------------------------------------------------------------------ set-up
    def _apply_parameters(self, overrides: dict) -> None:
        apply_parameters(self.units, self.system, overrides)

    def connections(self) -> list[tuple[str, str, str, str]]:
        """The system's connections plus the pilot's (to the targets that exist)."""
        connections = list(self.system.connections)
        pilot_signals = list(self.pilot.signals) if self.pilot else []
        for sig, (inst, var) in self.pilot_targets.items():
            if sig in pilot_signals and inst in self.units and var in self.units[inst].variables:
                connections.append((PILOT, sig, inst, var))
        return connections

    def _connect(self) -> None:
        connections = self.connections()
        for c in connections:
            check_connection(self.units, *c)
        self.edges = [(src, dst) for src, _, dst, _ in connections if src != PILOT]
        # the signals the pilot reads (closed-loop tasks: phi, psi, h, V, ...) are fetched
        # every step like connected ones, whatever is recorded
        fetched: set[tuple[str, str]] = set()
        if self.pilot:
            reads: list[str] = []
            self.pilot.bind(lambda name: reads.append(name) or 0)
            fetched = {tuple(name.split(".", 1)) for name in reads if "." in name}
        store = SignalStore(self.units, connections, list(self.pilot.signals) if self.pilot else [], fetched,
                            None if self.record is None else set(self.record))
        self.store = store
        self.values, self.ivalues = store.values, store.ivalues
        self.names, self.inames = store.names, store.inames
        self.index, self.iindex = store.index, store.iindex
        self.pilot_slice = store.pilot_slice
        if self.pilot:
            self.pilot.bind(store.index_of)

    def index_of(self, name: str) -> int:
        """Index of Real signal ``instance.variable`` in the signal vector ``values``."""
        return self.store.index_of(name)

    def value(self, name: str) -> float:
        """Current value of any signal (Real, Integer or Boolean) by name."""
        return self.store.value(name)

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
        fed_by_pilot = {inst for inst, _ in self.pilot_targets.values()}
        return derived_order(list(self.units), self.edges, [n for n in self.units if n in fed_by_pilot])

    # ------------------------------------------------------------------ initialization
    def _pilot(self, k: int, t: float) -> None:
        if self.pilot is not None:
            self.values[self.pilot_slice] = self.pilot(k, t, self.values)

    def _apply_init_bindings(self) -> None:
        for (inst, par), (src, svar) in self.init_bindings.items():
            if inst in self.units and src in self.units and par in self.units[inst].variables:
                value = self.values[self.index[f"{src}.{svar}"]]
                v = self.units[inst].variables[par]
                self.units[inst].fmu.setReal([v.valueReference], [float(value)])

    def initialize(self, max_iterations: int = 20) -> None:
        """Enter initialization mode, propagate outputs until consistent, exit."""
        t0 = self.t0
        for unit in self.units.values():
            try:
                unit.fmu.enterInitializationMode()
            except Exception:
                raise FtfcError(failure_message(f"instance {unit.name}: initialization failed", unit.log)) from None
        previous = None
        for _ in range(max_iterations):
            for unit in self.units.values():
                unit.pull_all(t0)
            self._apply_init_bindings()
            self._pilot(0, t0)
            for unit in self.units.values():
                unit.push(t0)
            current = (self.values.copy(), self.ivalues.copy())
            if previous is not None and all((a == b).all() for a, b in zip(previous, current)):
                break
            previous = current
        else:
            raise FtfcError(f"initialization did not converge in {max_iterations} iterations")
        for unit in self.units.values():
            try:
                unit.fmu.exitInitializationMode()
            except Exception:
                raise FtfcError(failure_message(f"instance {unit.name}: exitInitializationMode failed",
                                                unit.log)) from None
            unit.pull_all(t0)
        self._pilot(0, t0)
        self.initialized = True

    # ------------------------------------------------------------------ stepping
    def plans(self) -> list[PhasePlan]:
        """The stepping plans of this system (see :func:`build_plans`)."""
        names = self.order if self.coupling == "gauss-seidel" else list(self.units)
        return build_plans([self.units[n] for n in names], self.coupling, self.h)

    def _recorder(self, record: list[str] | None, rows: int, stream: Stream | None) -> Recorder:
        record = record_list(record)
        if record is None:
            record = self.record if self.record is not None else self.names + self.inames
        elif self.record is not None and not set(record) <= set(self.record):
            raise FtfcError("record: signals beyond those given when the master was made")
        return Recorder(self.store, record, rows, signal_metadata(self, record), stream)

    def run(self, stop_time: float, record: list[str] | None = None, record_every: int = 1,
            progress: Callable[[float], None] | None = None,
            on_step: Callable[[int, float], bool | None] | None = None, stream: Stream | None = None) -> Results:
        """Step from the start time to ``stop_time``; record ``record`` (default: every
        signal, Real ones first) every ``record_every`` steps. ``on_step(k, t)`` is called
        after every step, once the outputs and the pilot of point k (time t) are in the store
        and the row is recorded (a live pilot paces the run there); if it returns False the
        run ends at t (``info["ended_early"]`` is t). ``stream``: where a long run's rows go
        block by block (``recorder.Recorder``); then the Results are the stream's."""
        check_stop_time(stop_time, self.t0)
        if not self.initialized:
            self.initialize()
        h, t0 = self.h, self.t0
        n_steps = step_count(stop_time, t0, h)
        recorder = self._recorder(record, n_steps // record_every + 1, stream)
        write_row = recorder.row_writer()
        write_row(t0)
        plans = unnamed_plans(self.plans())
        period = len(plans)
        pilot, all_finite = self._pilot, finite_check(self.values)
        wall0 = _time.perf_counter()
        report_every = max(1, n_steps // 100)
        failed = None
        for k in range(n_steps):
            t = t0 + k * h
            t_next = t0 + (k + 1) * h
            ct = c_double(t)
            recording = (k + 1) % record_every == 0
            # plain tuples (unnamed_plans), unpacked: the fastest access CPython has
            for gathers, pushes, steps, pulls in plans[k % period][recording]:
                for take, idx, view in gathers:
                    take(idx, out=view)
                for set_fn, c, vr, n, buf, u in pushes:
                    if set_fn(c, vr, n, buf) > 1:
                        failed = (u, "fmi2Set", t)
                for do_step, c, ch, u in steps:
                    if do_step(c, ct, ch, 1) > 1:
                        failed = (u, "fmi2DoStep", t)
                for get_fn, c, vr, n, buf, u in pulls:
                    if get_fn(c, vr, n, buf) > 1:
                        failed = (u, "fmi2Get", t_next)
            if failed is not None:
                u, call, at = failed
                self._stop(failure_message(f"instance {u.name}: {call}* failed at t = {at:.6g} s", u.log),
                           stop_time, wall0, recorder)
            pilot(k + 1, t_next)
            if not all_finite():
                self._stop(non_finite_message(self.store, t_next), stop_time, wall0, recorder)
            self.k = k + 1
            if recording:
                write_row(t_next)
            if progress is not None and (k + 1) % report_every == 0:
                progress((k + 1) / n_steps)
            if on_step is not None and on_step(k + 1, t_next) is False:
                info = run_info(self, stop_time, wall0, recorder.count)
                info["ended_early"] = t_next
                return recorder.results(info)
        return recorder.results(run_info(self, stop_time, wall0, recorder.count))

    def _stop(self, message: str, stop_time: float, wall0: float, recorder: Recorder) -> None:
        """End the run with SimulationError, keeping the rows recorded up to now."""
        info = run_info(self, stop_time, wall0, recorder.count, message)
        raise SimulationError(message, recorder.results(info, copy=True))

    def messages(self) -> list[str]:
        """Every FMU log message kept so far, ``instance [Status] text``, instance by instance."""
        return [line for unit in self.units.values() for line in unit.log.lines()]

    # ------------------------------------------------------------------ teardown
    def close(self) -> None:
        """Terminate and free every FMU and remove the extracted folders."""
        for unit in self.units.values():
            unit.free(self.initialized)
        self.units = {}

    def __enter__(self) -> CoSimulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def signal_metadata(sim: CoSimulation, names: list[str]) -> dict[str, tuple[str, str]]:
    """(unit, description) of each signal from the model descriptions (a pilot signal:
    those of the input it feeds; ``time``: seconds); "" where none is declared."""
    meta = {"time": ("s", "simulation time")}
    for name in names:
        inst, _, var = name.partition(".")
        if inst == PILOT and var in sim.pilot_targets:
            inst, var = sim.pilot_targets[var]
        v = sim.units[inst].variables.get(var) if inst in sim.units else None
        if v is not None:
            meta[name] = (v.unit or "", v.description or "")
    return meta


def finite_check(values: np.ndarray) -> Callable[[], bool]:
    """A function telling whether every item of ``values`` is finite now: the dot product
    with zeros is 0 when every item is finite and NaN when one is NaN or infinite (0 * inf is
    NaN), so one BLAS call answers it (cheaper than a sum, which could also overflow). The
    "invalid value" warning numpy gives for 0 * inf is ignored for this module's dot only
    (the run stops with its own message)."""
    warnings.filterwarnings("ignore", "invalid value encountered in dot", RuntimeWarning, __name__)
    dot, zeros, isfinite = values.dot, np.zeros(len(values)), math.isfinite
    return lambda: isfinite(dot(zeros))


def non_finite_message(store: SignalStore, t: float) -> str:
    """The one-line message naming the first non-finite Real signal at time t."""
    bad = next(n for n, x in zip(store.names, store.values.tolist()) if not math.isfinite(x))
    inst, _, var = bad.partition(".")
    return f"non-finite value in instance {inst}, variable {var} at t = {t:.6g} s"


def run_info(sim: CoSimulation, stop_time: float, wall0: float, rows: int, stopped: str | None = None) -> dict:
    """What summary.json says about a run: coupling, step, order, multirate, wall time and
    real-time factor, the FMU files, and why it stopped early (``stopped``)."""
    wall = _time.perf_counter() - wall0
    sim_time = (sim.k if stopped is None else max(rows - 1, 0)) * sim.h
    info = {"coupling": sim.coupling, "step_size": sim.h, "start_time": sim.t0, "stop_time": stop_time,
            "order": sim.order if sim.coupling == "gauss-seidel" else list(sim.units),
            "multirate": {n: u.multiple for n, u in sim.units.items()},
            "wall_time": wall, "real_time_factor": sim_time / wall if wall > 0 else math.inf,
            "fmus": {n: str(u.path) for n, u in sim.units.items()}}
    if stopped:
        info["stopped"] = stopped
    return info
