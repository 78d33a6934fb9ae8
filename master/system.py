"""The project's system: its FMUs, the Citation wiring, the controllers, and its default SSP.

Which FMUs the project builds (:data:`FMUS`), which of them are controllers
(:data:`CONTROLLERS`), the default system of those FMUs with the contract's connections,
the wind instance, the parameters the master binds during initialization, the project's
Gauss-Seidel order and the default archive ``ftfc build`` writes (build/citation.ssp). The
generic system description (components, connections, SSP reading and writing) is
``ftfc.ssp``; the engine (``ftfc.cosim``) uses that and knows nothing of this module.

The default archive declares only connected variables as connectors (``ftfc.ssp``): an input
nothing feeds (airframe.thrust, the controller's pilot inputs) keeps its start value (trim
thrust, zero pilot command).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.contract import (
    CONNECTIONS,
    CONTROLLER_COMMAND_SETS,
    RUNWAY_CONNECTIONS,
    SURFACE_COMMANDS,
    THRUST_COMMAND,
    WIND_CONNECTIONS,
)
from ftfc_fmus.common.surfaces import SURFACES_OF

from .checks import read_description
from .cosim import derived_order
from .errors import FtfcError
from .ssp import Component, System, write_ssp


@dataclass(frozen=True)
class FmuSpec:
    """One FMU of the project: model identifier, adapter class and the subpackages it needs."""

    identifier: str          # model identifier = FMU file stem = adapter class name
    adapter: str             # module path inside ftfc_fmus, e.g. "airframe.fmu"
    subpackages: tuple[str, ...]  # subpackages of ftfc_fmus to bundle (common and data always)

    @property
    def package(self) -> str:
        """Unique name of the bundled package inside this FMU."""
        return f"ftfcfmu_{self.identifier.lower()}"

    @property
    def script_module(self) -> str:
        """Unique name of the pythonfmu script module of this FMU."""
        return f"{self.package}_slave"


FMUS: tuple[FmuSpec, ...] = (
    FmuSpec("Airframe", "airframe.fmu", ("airframe",)),
    FmuSpec("Actuators", "actuators.fmu", ("actuators", "airframe")),
    FmuSpec("Identifier", "identifier.fmu", ("identifier",)),
    FmuSpec("ControllerPI", "controller.fmu_pi", ("controller", "airframe")),
    FmuSpec("ControllerANDI", "controller.fmu_andi", ("controller", "airframe")),
    FmuSpec("ControllerINDI", "controller.fmu_indi", ("controller", "airframe")),
    FmuSpec("ControllerSAMI", "controller.fmu_sami", ("controller", "airframe")),
    FmuSpec("ControllerANSC", "controller.fmu_ansc", ("controller", "airframe")),
    FmuSpec("ControllerH2", "controller.fmu_h2", ("controller", "airframe")),
    FmuSpec("ControllerRFCS", "controller.fmu_rfcs", ("controller", "airframe")),
    FmuSpec("Wind", "wind.fmu", ("wind",)),
    FmuSpec("Runway", "runway.fmu", ("runway",)),
)
"""Every FMU of the project (``ftfc build`` builds them). The adapter module defines a class
named like the identifier."""

LANDING_CONTROLLERS = ("ControllerH2",)
"""Controller FMUs of the automatic landing (they fly on the runway signals): selectable by
name (:data:`PROJECT_CONTROLLERS`) but not among the rate-command laws of :data:`CONTROLLERS`."""

PROJECT_CONTROLLERS: dict[str, str] = {spec.identifier.removeprefix("Controller"): spec.identifier
                                       for spec in FMUS if spec.identifier.startswith("Controller")}
"""Every controller FMU of the project by short name (PI: ControllerPI, ..., H2: ControllerH2),
from :data:`FMUS`: what ``--controller NAME`` accepts."""

CONTROLLERS: dict[str, str] = {name: ident for name, ident in PROJECT_CONTROLLERS.items()
                               if ident not in LANDING_CONTROLLERS}
"""The rate-command laws by short name (PI, ANDI, INDI, SAMI, ANSC): a law listed there is
selectable everywhere (``--controller``, the campaign, the report)."""

COMPONENT_FMUS = {"airframe": "Airframe", "actuators": "Actuators", "identifier": "Identifier"}
"""The default system's instances other than the controller, and their FMUs."""
WIND_FMU = "Wind"
"""The FMU of the wind instance (``add_wind``)."""
RUNWAY_FMU = "Runway"
"""The FMU of the runway instance (``add_runway``)."""

INIT_BINDINGS: dict[tuple[str, str], tuple[str, str]] = {
    ("actuators", f"{s}0"): ("airframe", "de_trim") for s in SURFACES_OF["de"]
}
"""Parameters the master sets from another instance's output during initialization
(the elevator halves start at the airframe's trim)."""


def pilot_targets(system: System, targets: dict[str, tuple[str, str]]) -> dict[str, tuple[str, str]]:
    """The pilot's ``targets`` without those a connection of ``system`` feeds (airframe.thrust
    when the controller has ``thrust_cmd``)."""
    fed = {(c[2], c[3]) for c in system.connections}
    return {sig: target for sig, target in targets.items() if target not in fed}


def coupling_order(system: System, pilot_targets: dict[str, tuple[str, str]]) -> list[str]:
    """The project's Gauss-Seidel order: the pilot's commands reach the loops first (the
    controller, then the other instances the pilot feeds), then along the connections."""
    fed = {inst for inst, _ in pilot_targets.values()}
    start = [n for n in system.components if n in fed]
    if "controller" in start:
        start.remove("controller")
        start.insert(0, "controller")
    edges = [(src, dst) for src, _, dst, _ in system.connections]
    return derived_order(list(system.components), edges, start)


def default_system(fmu_dir: Path, controller: str = "PI") -> System:
    """The project's Citation system from the FMUs in ``fmu_dir``."""
    comps = {name: Component(name, fmu_dir / f"{ident}.fmu") for name, ident in COMPONENT_FMUS.items()}
    comps["controller"] = Component("controller", resolve_controller(controller, fmu_dir))
    return System("citation", comps, list(CONNECTIONS))


def default_parameters() -> dict[str, dict[str, float | int | bool]]:
    """Parameter values written into the default SSP: the data file's trim condition, the
    actuators started at that trim, no failure."""
    # late: the trim needs scipy.optimize (seconds to import), which ``ftfc --help`` and the
    # CLI's start (CONTROLLERS) should not pay
    from ftfc_fmus.airframe.trim import default_trim

    ac = citation()
    t = default_trim()
    return {"airframe": {"h0": ac.trim_altitude, "V0": ac.trim_airspeed, "psi0": ac.trim_heading},
            "actuators": {**{f"{s}0": t.de for s in SURFACES_OF["de"]}, "failure_mode": 0, "failure_time": -1.0}}


def add_wind(system: System, fmu_dir: Path) -> None:
    """Give a system the wind instance (Wind.fmu from ``fmu_dir``) and its connections to the
    airframe (``contract.WIND_CONNECTIONS``); without it the airframe flies in still air."""
    if "wind" in system.components:
        return
    if "airframe" not in system.components:
        raise FtfcError(f"system {system.name}: a wind needs an instance 'airframe' to blow on")
    system.components["wind"] = Component("wind", fmu_dir / f"{WIND_FMU}.fmu")
    system.connections = list(system.connections) + list(WIND_CONNECTIONS)


def add_runway(system: System, fmu_dir: Path) -> None:
    """Give a system the runway instance (Runway.fmu from ``fmu_dir``) reading the airframe
    (``contract.RUNWAY_CONNECTIONS``); a system without it flies no approach."""
    if "runway" in system.components:
        return
    if "airframe" not in system.components:
        raise FtfcError(f"system {system.name}: a runway needs an instance 'airframe' to land")
    system.components["runway"] = Component("runway", fmu_dir / f"{RUNWAY_FMU}.fmu")
    system.connections = list(system.connections) + list(RUNWAY_CONNECTIONS)


def write_default_ssp(fmu_dir: Path, path: Path, controller: str = "PI", wind: bool = False) -> Path:
    """Write the project's default system (``ftfc build`` puts it at build/citation.ssp), with
    ``wind`` the same system with the wind instance (build/citation-wind.ssp; the Wind FMU's
    defaults are still air: set its parameters to blow)."""
    system = default_system(fmu_dir, controller)
    if wind:
        add_wind(system, fmu_dir)
        system.name = "citation-wind"
    prune_connections(system)
    for name, params in default_parameters().items():
        system.components[name].parameters.update(params)
    return write_ssp(system, path)


def resolve_controller(controller: str, fmu_dir: Path) -> Path:
    """Path of a controller given by short name (a key of :data:`PROJECT_CONTROLLERS`) or as a path
    to an FMU (which must exist; the project's are built into ``fmu_dir``)."""
    if controller in PROJECT_CONTROLLERS:
        return fmu_dir / f"{PROJECT_CONTROLLERS[controller]}.fmu"
    path = Path(controller)
    if path.suffix.lower() != ".fmu":
        raise FtfcError(f"controller {controller!r}: neither one of {', '.join(PROJECT_CONTROLLERS)} "
                        "nor an .fmu path")
    if not path.is_file():
        raise FtfcError(f"controller FMU {path}: no such file")
    return path


def prune_connections(system: System) -> None:
    """Fit the connections to the controller FMU: drop those to controller inputs and from
    controller outputs it does not have, and set the actuators' ``surface_commands`` when it
    commands the five surfaces rather than the three axes.

    A controller may read any subset of the contract's inputs (a variable named like a
    contract input that is a parameter, e.g. INDI's fixed derivatives, is not fed) and must
    provide one of ``CONTROLLER_COMMAND_SETS`` (``checks.check_role`` says which it lacks); its optional
    ``thrust_cmd`` output, when present, drives airframe.thrust (``pilot_targets``); every other
    connection must exist on both ends (checked later by the master).
    """
    ctrl = system.components.get("controller")
    if ctrl is None or not ctrl.fmu.is_file():
        return
    try:
        md = read_description(ctrl.fmu)
    except Exception as exc:   # not a zip, no or broken modelDescription.xml
        raise FtfcError(f"controller FMU {ctrl.fmu}: not a readable FMU ({exc})") from None
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    # neither set complete: keep the axis commands, whose absence the role check reports
    commands = next((set(c) for c in reversed(CONTROLLER_COMMAND_SETS) if set(c) <= outputs),
                    set(CONTROLLER_COMMAND_SETS[0]))
    given = commands | ({THRUST_COMMAND} & outputs)     # thrust_cmd: optional (ControllerH2)
    system.connections = [c for c in system.connections
                          if not (c[2] == "controller" and c[3] not in inputs)
                          and not (c[0] == "controller" and c[1] not in given)]
    actuators = system.components.get("actuators")
    if actuators is not None and commands == set(SURFACE_COMMANDS):
        actuators.parameters["surface_commands"] = True
