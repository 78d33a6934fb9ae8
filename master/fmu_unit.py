"""One loaded FMU for the master: fmpy's FMU2Slave, its ports and its raw FMI calls.

The stepping loop calls fmi2Set*/fmi2Get*/fmi2DoStep through ctypes prototypes without
argtypes, with ctypes arguments prepared once (about 0.4 us less per call than fmpy's
converting wrappers); pythonfmu FMUs, which run in this process's Python, are called
holding the GIL. Loading checks what can be checked before any instance exists (the file,
the bundled Python modules, the model description) and frees what it made if a later FMU
fails.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from ctypes import CFUNCTYPE, PYFUNCTYPE, c_double, c_int, c_size_t, c_uint, c_void_p, cast, sizeof
from pathlib import Path
from typing import Any

import numpy as np
from fmpy.fmi2 import FMU2Slave

from .checks import check_module_clashes, read_description
from .errors import FtfcError
from .fmu_folders import extracted_folder
from .fmu_log import FmuLog

C_TYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int}
"""The ctypes type of each FMI 2 variable type (Booleans are fmi2Boolean = int)."""


class InPort:
    """Same-typed inputs of one FMU: value references, the ctypes buffer handed to
    fmi2Set*, and the indices of their sources in the signal store they are gathered from."""

    def __init__(self, kind: str, vrs: list[int], store: np.ndarray, index: list[int]) -> None:
        self.kind = kind
        self.n = len(vrs)
        self.vr = (c_uint * self.n)(*vrs)
        self.buf = (C_TYPES[kind] * self.n)()
        self.view = np.ctypeslib.as_array(self.buf)
        self.store = store
        self.index = np.array(index, dtype=np.intp)


class OutPort:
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
        size = sizeof(C_TYPES[kind])
        self.buf = (C_TYPES[kind] * self.n_all).from_buffer(store_c, start * size)


def is_pythonfmu(md) -> bool:
    """True for FMUs made with pythonfmu (they run their model in this process's Python)."""
    return (md.generationTool or "").startswith("PythonFMU")


def unconverted(cfunc, keep_gil: bool):
    """The C function with no argtypes (callers pass ctypes objects), returning an int;
    called holding the GIL if ``keep_gil`` (saves a release/re-acquire per call), else like
    fmpy (GIL released, so the FMU may run its own threads)."""
    return (PYFUNCTYPE if keep_gil else CFUNCTYPE)(c_int)(cast(cfunc, c_void_p).value)


def failure_message(what: str, log: FmuLog) -> str:
    """``what`` failed, with the FMU's own last problem message if it logged one (without
    the instance name our adapters start it with: ``what`` names the instance already)."""
    problem = log.last_problem()
    if not problem:
        return f"{what} (the FMU logged no message)"
    return f"{what}: {problem.removeprefix(log.instance + ': ')}"


def check_type(v, value, what: str) -> None:
    """Refuse a value that does not fit FMI variable ``v`` (one line naming ``what``)."""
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


class FmuUnit:
    """One instantiated FMU with its prepared ports and raw FMI calls."""

    def __init__(self, name: str, path: Path, fmu: FMU2Slave, md, unzipdir: str, log: FmuLog) -> None:
        self.name = name
        self.path = path
        self.fmu = fmu
        self.md = md
        self.unzipdir = unzipdir
        self.log = log
        self.variables = {v.name: v for v in md.modelVariables}
        self.multiple = 1
        self.inputs: list[InPort] = []
        self.outputs: list[OutPort] = []
        dll = fmu.dll
        keep_gil = is_pythonfmu(md)
        self.set = {k: unconverted(getattr(dll, f"fmi2Set{k}"), keep_gil) for k in C_TYPES}
        self.get = {k: unconverted(getattr(dll, f"fmi2Get{k}"), keep_gil) for k in C_TYPES}
        self.do_step = unconverted(dll.fmi2DoStep, keep_gil)
        self.c = c_void_p(fmu.component)

    def set_values(self, values: dict[str, float | int | bool], what: str) -> None:
        """Set named variables (parameters or inputs) one by one (initialization only)."""
        for name, value in values.items():
            v = self.variables.get(name)
            if v is None:
                raise FtfcError(f"{what}: instance {self.name} has no variable {name!r}")
            check_type(v, value, f"{what} {self.name}.{name}")
            setter = {"Real": (self.fmu.setReal, float), "Integer": (self.fmu.setInteger, int),
                      "Boolean": (self.fmu.setBoolean, bool)}.get(v.type)
            if setter is None:
                raise FtfcError(f"{what} {self.name}.{name}: type {v.type} is not supported")
            try:
                setter[0]([v.valueReference], [setter[1](value)])
            except Exception:   # fmpy raises on an error status
                raise FtfcError(failure_message(f"{what} {self.name}.{name} = {value!r}: refused by the FMU",
                                                self.log)) from None

    def pull_all(self, t: float) -> None:
        """Every output into the signal store (initialization)."""
        for port in self.outputs:
            if port.n_all:
                self.check_status(self.get[port.kind](self.c, port.vr, c_size_t(port.n_all), port.buf),
                                  f"fmi2Get{port.kind}", t)

    def push(self, t: float) -> None:
        """Every input from the signal store (initialization)."""
        for port in self.inputs:
            port.store.take(port.index, out=port.view)
            self.check_status(self.set[port.kind](self.c, port.vr, c_size_t(port.n), port.buf),
                              f"fmi2Set{port.kind}", t)

    def check_status(self, status: int, call: str, t: float) -> None:
        """Raise FtfcError with the FMU's message if ``status`` is worse than fmi2Warning."""
        if status > 1:  # fmi2OK 0, fmi2Warning 1
            raise FtfcError(failure_message(f"instance {self.name}: {call} failed with status {status} at "
                                            f"t = {t:.6g} s", self.log))

    def free(self, initialized: bool) -> None:
        """Terminate (if initialized) and free the instance and drop the library (its folder
        stays for the next flight of this process: ``fmu_folders``)."""
        try:
            if initialized:
                self.fmu.terminate()
            self.fmu.fmi2FreeInstance(self.fmu.component)
            release_pythonfmu_state(self)
            self.fmu.freeLibrary()
        except Exception:
            pass
        self.log.close()


def release_pythonfmu_state(unit: FmuUnit) -> None:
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
    if not is_pythonfmu(unit.md):
        return
    finalize = getattr(unit.fmu.dll, "finalizePythonInterpreter", None)
    if finalize is not None:
        finalize.restype = None
        finalize()                # (CDLL: the GIL is released while its worker thread stops)


def load_units(paths: dict[str, Path], start_time: float, into: dict[str, FmuUnit]) -> None:
    """Instantiate the FMU of every instance (``paths``: instance -> FMU file) into ``into``,
    after checking every file first; the caller frees ``into`` if this raises."""
    for name, path in paths.items():
        if not path.is_file():
            raise FtfcError(f"instance {name}: FMU file {path} not found (run `ftfc build`?)")
    check_module_clashes(paths)
    descriptions = {}
    for name, path in paths.items():
        try:
            md = read_description(path)
        except Exception as exc:
            raise FtfcError(f"instance {name}: {path} is not a readable FMU ({exc})") from None
        if md.coSimulation is None:
            raise FtfcError(f"instance {name}: {path} is not a co-simulation FMU")
        descriptions[name] = md
    for name, path in paths.items():
        md = descriptions[name]
        unzipdir = extracted_folder(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        log = FmuLog(name)
        try:
            fmu.instantiate(callbacks=log.callbacks, loggingOn=True)
        except Exception:
            log.close()
            raise FtfcError(failure_message(f"instance {name}: {path} failed to instantiate", log)) from None
        into[name] = FmuUnit(name, path, fmu, md, unzipdir, log)
    for unit in into.values():
        unit.fmu.setupExperiment(startTime=start_time)


def split_parameter(key: str, instances: Iterable[str]) -> tuple[str, str]:
    """(instance, variable) of a parameter name ``instance.variable``; refuse a name without
    the dot or of an instance not among ``instances`` (one line naming the parameter)."""
    inst, _, var = key.partition(".")
    if not var:
        raise FtfcError(f"parameter {key!r}: expected \"instance.variable\"")
    if inst not in instances:
        raise FtfcError(f"parameter {key!r}: unknown instance {inst!r} (instances: {', '.join(instances)})")
    return inst, var


def check_settable(inst: str, var: str, v: Any) -> None:
    """Refuse setting ``inst.var`` when its variable ``v`` (anything with a ``causality``; None:
    the instance has no such variable) is neither a parameter nor an input."""
    if v is None:
        raise FtfcError(f"parameter {inst}.{var}: instance {inst} has no variable {var!r}")
    if v.causality not in ("parameter", "input"):
        raise FtfcError(f"parameter {inst}.{var}: {v.causality} {var!r} cannot be set "
                        "(only a parameter or an input)")


def apply_parameters(units: dict[str, FmuUnit], system, overrides: dict) -> None:
    """Set the system's parameter values, then ``overrides`` ("instance.variable" = value),
    on the instantiated ``units``; refuse unknown instances and variables, outputs, and
    inputs that a connection drives (one line naming the parameter)."""
    merged: dict[str, dict] = {n: dict(c.parameters) for n, c in system.components.items()}
    for key, value in overrides.items():
        inst, var = split_parameter(key, units)
        merged[inst][var] = value
    connected_inputs = {(c[2], c[3]) for c in system.connections}
    for inst, values in merged.items():
        unit = units[inst]
        for var in values:
            check_settable(inst, var, unit.variables.get(var))
            if (inst, var) in connected_inputs:
                raise FtfcError(f"parameter {inst}.{var}: input is driven by a connection")
        unit.set_values(values, "parameter")
