"""Base class of every FTFC pythonfmu adapter.

It adds what pythonfmu 0.7 lacks and every FMU of the project needs:

- variables declared with a unit and a description in one call (``real``, ``integer``,
  ``boolean``); the model description then carries ``unit`` attributes, a UnitDefinitions
  section, honest output dependencies (co-simulation outputs change only in doStep, so no
  output depends directly on an input) and InitialUnknowns;
- ``canGetAndSetFMUstate`` with the WHOLE instance state saved and restored (hidden model
  state such as integrators, filters, RLS covariances included), not only registered
  variables;
- initialization that runs the subclass's ``initialize()`` when the FMU enters
  initialization mode and again whenever a parameter changes in initialization mode, so
  outputs read in initialization mode are already consistent (trimmed start); an invalid
  parameter raises ``ParameterError``, whose message names the variable and value; pythonfmu
  returns it to the importer as fmi2Fatal with that message in the log;
- fast batched get/set (one attribute lookup per value reference, no per-call type search).

No physics lives here or in any adapter: adapters copy inputs in, call the model, copy
outputs out.
"""

from __future__ import annotations

import copy
import ctypes
import functools
import operator
import traceback
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from .contract import DISCRETE, SIGNALS
from .parameters import Param

# Base-unit exponents (kg, m, s, A, K, mol, cd, rad) and factor of every unit the project uses.
UNITS: dict[str, dict[str, float]] = {
    "1": {},
    "m": {"m": 1},
    "m2": {"m": 2},
    "s": {"s": 1},
    "1/h": {"s": -1, "factor": 1.0 / 3600.0},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "kg/m3": {"kg": 1, "m": -3},
    "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "g": {"m": 1, "s": -2, "factor": 9.80665},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
}

_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}


class ParameterError(ValueError):
    """An FMU parameter has an invalid value; the message names the parameter and value."""


def _balance_pythonfmu_release(slave: Fmi2Slave) -> None:
    """Take one extra reference to the instance, its class and its log queue.

    pythonfmu 0.7's native layer releases (Py_DECREF) those three objects once when a Python
    exception reaches it and again when the instance is freed, without forgetting them in
    between: the second release frees live objects and corrupts the heap (crashes later, at
    random places). Called just before an exception leaves the adapter, this makes the two
    releases balance. Called when no FMI importer is involved (a test driving the adapter
    directly), it only leaks three references.
    """
    for obj in (slave, type(slave), slave.log_queue):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))


def _list_getter(names: list[str]):
    """A function of a dict returning the values of ``names`` as a list (pythonfmu's native
    layer reads get_* results as a list)."""
    if not names:
        return lambda d: []
    getter = operator.itemgetter(*names)
    if len(names) == 1:
        return lambda d: [getter(d)]
    return lambda d: list(getter(d))


def _balance_once(slave: Fmi2Slave, exc: BaseException) -> None:
    """Balance pythonfmu's release (above) for ``exc`` unless that was done already: the
    exception is tagged, so an exception passing through nested entry points (a subclass
    calling super()) or raised by ``_check``/``_refresh`` inside one is balanced once.

    It is also logged once, as an error naming its type, message and where it was raised:
    pythonfmu's own report names at most the exception's repr, never the place, and for an
    exception in initialization mode it read "unknown error"."""
    if not getattr(exc, "_ftfc_balanced", False):
        _balance_pythonfmu_release(slave)
        exc._ftfc_balanced = True
        if not getattr(exc, "_ftfc_logged", False):
            exc._ftfc_logged = True
            where = ""
            frames = traceback.extract_tb(exc.__traceback__)
            if frames:
                last = frames[-1]
                where = f" (in {Path(last.filename).name}:{last.lineno}, {last.name})"
            slave.log(f"{slave.instance_name}: {type(exc).__name__}: {exc}{where}", Fmi2Status.error)


def _guarded(method):
    """Wrap an adapter entry point so an exception escaping to pythonfmu is balanced, once
    (see ``_balance_once``). No bookkeeping on the normal path: a try block costs nothing
    in CPython 3.11 until something is raised."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except BaseException as exc:
            _balance_once(self, exc)
            raise

    wrapper._ftfc_guarded = True
    return wrapper


_ENTRY_POINTS = ("do_step", "setup_experiment", "enter_initialization_mode", "exit_initialization_mode",
                 "terminate", "_get_fmu_state", "_set_fmu_state")
"""Wrapped entry points; get_*/set_* (called several times per step) are not wrapped, their
only exception, a wrong value reference or type, balances itself in ``_check``."""


class ComponentSlave(Fmi2Slave):
    """pythonfmu slave with units, honest model structure and full state save/restore.

    Subclasses declare variables in ``__init__`` with ``real``/``integer``/``boolean`` and
    implement ``initialize()`` (validate parameters, build the model, set initial outputs)
    and ``do_step``.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in _ENTRY_POINTS:
            method = cls.__dict__.get(name)
            if method is not None and not getattr(method, "_ftfc_guarded", False):
                setattr(cls, name, _guarded(method))

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._names: list[str] = []
        self._types: dict[str, set[int]] = {"Real": set(), "Integer": set(), "Boolean": set()}
        self._parameter_vrs: set[int] = set()
        self._in_init = False
        self._dirty = False
        self._initialized = False
        self._explicitly_set: set[str] = set()
        # the last get_*/set_* request per type: (value references, getter / names)
        self._get_requests: dict[str, tuple[list[int], Any]] = {}
        self._set_requests: dict[str, tuple[list[int], list[str]]] = {}

    # ---------------------------------------------------------------- declaration
    def _declare(self, kind: type, name: str, start: Any, causality: str, description: str,
                 unit: str | None, tunable: bool) -> None:
        if not description:
            raise ValueError(f"variable {name!r} needs a description")
        setattr(self, name, start)
        caus = _CAUSALITY[causality]
        kwargs: dict[str, Any] = {"causality": caus, "description": description}
        if caus == Fmi2Causality.parameter:
            kwargs["variability"] = Fmi2Variability.tunable if tunable else Fmi2Variability.fixed
        elif kind is Real:
            kwargs["variability"] = Fmi2Variability.continuous
        else:
            kwargs["variability"] = Fmi2Variability.discrete
        var = kind(name, **kwargs)
        self.register_variable(var)
        vr = var.value_reference
        self._names.append(name)
        self._types[kind.__name__].add(vr)
        if caus == Fmi2Causality.parameter:
            self._parameter_vrs.add(vr)
        if kind is Real:
            if unit not in UNITS:
                raise ValueError(f"variable {name!r}: unit {unit!r} is not in UNITS")
            self._units[name] = unit

    def real(self, name: str, start: float, causality: str, unit: str, description: str,
             tunable: bool = False) -> None:
        """Declare a Real variable with its unit (a key of ``UNITS``) and description."""
        self._declare(Real, name, float(start), causality, description, unit, tunable)

    def integer(self, name: str, start: int, causality: str, description: str,
                tunable: bool = False) -> None:
        """Declare an Integer variable."""
        self._declare(Integer, name, int(start), causality, description, None, tunable)

    def boolean(self, name: str, start: bool, causality: str, description: str,
                tunable: bool = False) -> None:
        """Declare a Boolean variable."""
        self._declare(Boolean, name, bool(start), causality, description, None, tunable)

    def declare_parameters(self, table: dict[str, Param]) -> None:
        """Declare every parameter of a table (``parameters.Param`` rows, e.g. from
        ``parameters.parameters_of(SomeConfig)``), in table order."""
        for name, (kind, default, unit, text) in table.items():
            if kind == "Real":
                self.real(name, default, "parameter", unit, text)
            elif kind == "Integer":
                self.integer(name, default, "parameter", text)
            elif kind == "Boolean":
                self.boolean(name, default, "parameter", text)
            else:
                raise ValueError(f"parameter {name!r}: unknown FMI type {kind!r}")

    def signal(self, name: str, causality: str, start: float | int | bool = 0.0) -> None:
        """Declare a signal of the contract (``contract.SIGNALS``/``DISCRETE``) by name:
        type, unit and description come from the contract."""
        if name in SIGNALS:
            unit, text = SIGNALS[name]
            self.real(name, start, causality, unit, text)
        else:
            kind, text = DISCRETE[name]
            if kind == "Boolean":
                self.boolean(name, bool(start), causality, text)
            else:
                self.integer(name, int(start), causality, text)

    # ---------------------------------------------------------------- life cycle
    def initialize(self) -> None:
        """Validate parameters, build the model and set the initial outputs (override)."""

    def was_set(self, name: str) -> bool:
        """True if the importer set variable ``name`` before initialization finished."""
        return name in self._explicitly_set

    def _run_initialize(self) -> None:
        try:
            self.initialize()
        except ParameterError as exc:
            self.log(f"{self.instance_name}: {exc}", Fmi2Status.error)
            exc._ftfc_logged = True     # the message says it all: no type and place added
            raise
        self._dirty = False
        self._initialized = True

    def enter_initialization_mode(self) -> None:
        self._in_init = True
        self._run_initialize()

    def exit_initialization_mode(self) -> None:
        if self._dirty or not self._initialized:
            self._run_initialize()
        self._in_init = False

    # ---------------------------------------------------------------- batched get/set
    def _check(self, kind: str, vrs: list[int]) -> None:
        if not self._types[kind].issuperset(vrs):
            exc = TypeError(f"{self.instance_name}: value references {list(vrs)} are not all {kind}")
            _balance_once(self, exc)    # get_*/set_* are not wrapped: balance here
            raise exc

    def _refresh(self) -> None:
        if self._in_init and self._dirty:
            try:
                self._run_initialize()
            except BaseException as exc:
                _balance_once(self, exc)
                raise

    def _getter(self, kind: str, vrs: list[int]):
        """The function serving a get_* request: a master asks for the same value
        references every step, so a request is checked and turned into one itemgetter the
        first time, and reused while it repeats."""
        request = self._get_requests.get(kind)
        if request is None or vrs != request[0]:
            self._check(kind, vrs)
            request = self._get_requests[kind] = (list(vrs), _list_getter([self._names[vr] for vr in vrs]))
        if self._dirty:
            self._refresh()
        return request[1]

    def get_real(self, vrs: list[int]) -> list[float]:
        # the request of every step (a master asks for the same Reals each time) served here,
        # without the call of _getter: about 0.3-0.6 us less per call through pythonfmu
        request = self._get_requests.get("Real")
        if request is None or self._dirty or vrs != request[0]:
            return self._getter("Real", vrs)(self.__dict__)
        return request[1](self.__dict__)  # adapters store Python or numpy floats

    def get_integer(self, vrs: list[int]) -> list[int]:
        return list(map(int, self._getter("Integer", vrs)(self.__dict__)))

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return list(map(bool, self._getter("Boolean", vrs)(self.__dict__)))

    def _set(self, kind: str, vrs: list[int], values: list[Any], cast: type) -> None:
        request = self._set_requests.get(kind)
        if request is None or vrs != request[0]:   # checked once while the request repeats
            self._check(kind, vrs)
            request = self._set_requests[kind] = (list(vrs), [self._names[vr] for vr in vrs])
        # pythonfmu hands Reals over as Python floats already: only Integers and Booleans are cast
        self.__dict__.update(zip(request[1], values if cast is float else map(cast, values)))
        if not self._initialized:
            self._explicitly_set.update(request[1])
        if self._in_init and not self._parameter_vrs.isdisjoint(vrs):
            self._dirty = True

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        # stepping (initialized, not in initialization mode), the request of every step is
        # stored here without the bookkeeping of _set: about 0.7 us less per call
        request = self._set_requests.get("Real")
        if request is None or self._in_init or not self._initialized or vrs != request[0]:
            self._set("Real", vrs, values, float)
        else:
            self.__dict__.update(zip(request[1], values))  # pythonfmu hands Python floats over

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set("Integer", vrs, values, int)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set("Boolean", vrs, values, bool)

    # ---------------------------------------------------------------- FMU state
    _NOT_STATE = ("vars", "log_queue", "_get_requests", "_set_requests")

    def _get_fmu_state(self) -> dict[str, Any]:
        """Deep copy of the whole instance state (variables and hidden model state)."""
        return copy.deepcopy({k: v for k, v in self.__dict__.items() if k not in self._NOT_STATE})

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        self.__dict__.update(copy.deepcopy(state))

    # ---------------------------------------------------------------- model description
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:  # noqa: B006 (pythonfmu signature)
        root = super().to_xml(model_options)
        cosim = root.find("CoSimulation")
        cosim.set("canGetAndSetFMUstate", "true")
        # Unit attributes and UnitDefinitions (placed right after CoSimulation, as the schema wants).
        used: set[str] = set()
        for sv in root.find("ModelVariables"):
            unit = self._units.get(sv.get("name"))
            if unit is not None:
                sv.find("Real").set("unit", unit)
                used.add(unit)
        unit_defs = Element("UnitDefinitions")
        for unit in sorted(used):
            u = SubElement(unit_defs, "Unit", {"name": unit})
            exps = UNITS[unit]
            attrib = {k: str(int(v)) for k, v in exps.items() if k != "factor"}
            if "factor" in exps:
                attrib["factor"] = repr(exps["factor"])
            SubElement(u, "BaseUnit", attrib)
        root.insert(list(root).index(cosim) + 1, unit_defs)
        # Honest model structure: outputs change only in doStep (no direct feedthrough);
        # in initialization the outputs are computed from the parameters.
        structure = root.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        output_idx = [str(i + 1) for i, v in enumerate(self.vars.values())
                      if v.causality == Fmi2Causality.output]
        param_idx = " ".join(str(i + 1) for i, v in enumerate(self.vars.values())
                             if v.causality == Fmi2Causality.parameter)
        if output_idx:
            outputs = SubElement(structure, "Outputs")
            for idx in output_idx:
                SubElement(outputs, "Unknown", {"index": idx, "dependencies": ""})
            initial = SubElement(structure, "InitialUnknowns")
            for idx in output_idx:
                SubElement(initial, "Unknown", {"index": idx, "dependencies": param_idx})
        return root


for _name in _ENTRY_POINTS:  # the base class's own entry points
    if _name in ComponentSlave.__dict__:
        setattr(ComponentSlave, _name, _guarded(ComponentSlave.__dict__[_name]))
del _name
