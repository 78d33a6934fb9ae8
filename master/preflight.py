"""Checks of a run request made before any FMU is built or loaded.

On a fresh checkout nothing is built yet: a bad request (a negative stop time, a parameter
of no instance, a controller FMU that does not exist) must be one line before the build, not
after it. Everything here is known without the FMUs: the scenario, the project's system
(``ftfc.system``), and each project FMU's variables, read from its model description when
the built FMU is up to date and otherwise from its adapter class, the code the FMU is built
from (``variables_of``). A user's controller FMU is read as it is.

The engine checks all of it again when it loads the FMUs (``ftfc.fmu_unit``), with the same
messages; what needs the loaded FMUs (connections, the FMUs' own parameter checks) is left
to it.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

from .build import source_hash, stored_hash
from .checks import read_description
from .errors import FtfcError
from .fmu_unit import check_settable, check_type, split_parameter
from .scenario import Scenario
from .system import (
    COMPONENT_FMUS,
    FMUS,
    PROJECT_CONTROLLERS,
    RUNWAY_FMU,
    WIND_FMU,
    FmuSpec,
    resolve_controller,
)
from .timebase import check_step_size, check_stop_time, step_count


class Variable(NamedTuple):
    """What a check needs of an FMU variable: its FMI type and causality."""

    type: str           # Real, Integer, Boolean (the name ``check_type`` reads)
    causality: str      # parameter, input, output, local


def fmu_variables(fmu: Path) -> dict[str, Variable]:
    """The variables of an FMU file (one-line error if it is not a readable FMU)."""
    try:
        md = read_description(fmu)
    except Exception as exc:   # not a zip, no or broken modelDescription.xml
        raise FtfcError(f"{fmu}: not a readable FMU ({exc})") from None
    return {v.name: Variable(v.type, v.causality) for v in md.modelVariables}


def adapter_variables(spec: FmuSpec) -> dict[str, Variable]:
    """The variables the adapter of ``spec`` declares: an instance made in this process, as
    the FMU makes one (its model description is written from the same declarations)."""
    module = importlib.import_module(f"ftfc_fmus.{spec.adapter}")
    slave = getattr(module, spec.identifier)(instance_name=spec.identifier, resources=None)
    return {v.name: Variable(type(v).__name__, v.causality.name) for v in slave.vars.values()}


def variables_of(spec: FmuSpec, fmu_dir: Path) -> dict[str, Variable]:
    """The variables of the project FMU ``spec``: from the built FMU in ``fmu_dir`` if it is
    up to date, else from its adapter (a build would make it so)."""
    fmu = fmu_dir / f"{spec.identifier}.fmu"
    if fmu.is_file() and stored_hash(fmu) == source_hash(spec):
        return fmu_variables(fmu)
    return adapter_variables(spec)


def check_times(stop_time: float, step_size: float, start_time: float = 0.0) -> None:
    """The engine's checks of the step and the stop time (``ftfc.timebase``), made early."""
    check_step_size(step_size)
    check_stop_time(stop_time, start_time)
    step_count(stop_time, start_time, step_size)


def controller_fmu(controller: str, fmu_dir: Path) -> Path | None:
    """A controller given as an FMU path, checked to exist (None: one of
    ``PROJECT_CONTROLLERS``, which the build makes)."""
    path = resolve_controller(controller, fmu_dir)
    return None if controller in PROJECT_CONTROLLERS else path


VariableReader = Callable[[], dict[str, Variable]]


def default_system_instances(sc: Scenario, controller: str, fmu_dir: Path) -> dict[str, VariableReader]:
    """The instances of the project's default system for scenario ``sc`` flown by
    ``controller`` (a name or an FMU path), each with the reader of its variables (called
    only for an instance a parameter names: an adapter takes up to seconds to make)."""
    by_identifier = {spec.identifier: spec for spec in FMUS}
    identifiers = dict(COMPONENT_FMUS)
    if sc.wind is not None:
        identifiers["wind"] = WIND_FMU
    if sc.runway is not None:
        identifiers["runway"] = RUNWAY_FMU
    instances: dict[str, VariableReader] = {
        name: functools.partial(variables_of, by_identifier[ident], fmu_dir) for name, ident in identifiers.items()}
    path = controller_fmu(controller, fmu_dir)
    instances["controller"] = (functools.partial(fmu_variables, path) if path is not None else
                               functools.partial(variables_of, by_identifier[PROJECT_CONTROLLERS[controller]], fmu_dir))
    return instances


def check_parameters(parameters: dict[str, Any], instances: dict[str, VariableReader],
                     where: Callable[[str], str] = lambda key: "") -> None:
    """Every ``instance.variable`` of ``parameters`` names a parameter or input of an instance
    and fits its type (the engine's own checks, ``ftfc.fmu_unit``); ``where(key)`` starts the
    message (the scenario file a key comes from). An instance's variables are read once, and
    only for an instance a parameter names."""
    read: dict[str, dict[str, Variable]] = {}
    for key, value in parameters.items():
        try:
            inst, var = split_parameter(key, instances)
            if inst not in read:
                read[inst] = instances[inst]()
            v = read[inst].get(var)
            check_settable(inst, var, v)
            check_type(v, value, f"parameter {inst}.{var}")
        except FtfcError as exc:
            raise FtfcError(f"{where(key)}{exc}") from None


def check_request(sc: Scenario, *, controller: str | None, stop_time: float, step_size: float,
                  parameters: dict[str, Any], fmu_dir: Path, overrides: Iterable[str] = ()) -> None:
    """Check a flight of scenario ``sc`` in the project's default system (the one that is
    built) before anything is built: the times, the controller (``controller`` or the
    scenario's) and every parameter's instance, name and type. A key of ``parameters`` not
    among ``overrides`` (the names given on top of the scenario) came from the scenario
    file, and its error names the file."""
    check_times(stop_time, step_size)
    given = set(overrides)

    def where(key: str) -> str:
        return "" if key in given else f"{sc.source}: "

    check_parameters(parameters, default_system_instances(sc, controller or sc.controller, fmu_dir), where)
