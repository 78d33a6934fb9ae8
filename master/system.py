"""The co-simulation system: components (FMU instances), connections, parameters, experiment.

A system is read from, or written to, an SSP archive (System Structure and Parameterization,
SSP 1.0): SystemStructure.ssd with components, connectors, connections, parameter values
and the default experiment, the FMUs under resources/. ``ftfc build`` writes the project's
default system to build/citation.ssp; the master runs any such archive.

Only connected variables are declared as SSD connectors: importers such as fmpy.ssp set every
input connector each step, so an input nothing feeds (airframe.thrust, the controller's pilot
inputs) is left out and keeps its start value (trim thrust, zero pilot command).
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

from fmpy import read_model_description
from ftfc_fmus.common.contract import CONNECTIONS, ROLES, WIND_CONNECTIONS

from .build import FMUS, replaced_atomically
from .errors import FtfcError

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
CONTROLLERS: dict[str, str] = {spec.identifier.removeprefix("Controller"): spec.identifier
                               for spec in FMUS if spec.identifier.startswith("Controller")}
"""The project's controller FMUs by short name (PI: ControllerPI, ...), from ``build.FMUS``:
a law listed there is selectable everywhere (``--controller``, the campaign, the report)."""

COMPONENT_FMUS = {"airframe": "Airframe", "actuators": "Actuators", "identifier": "Identifier"}

INIT_BINDINGS: dict[tuple[str, str], tuple[str, str]] = {
    ("actuators", "de0"): ("airframe", "de_trim"),
}
"""Parameters the master sets from another instance's output during initialization
(the actuators start at the airframe's trim)."""


@dataclass
class Component:
    """One FMU instance of the system."""

    name: str
    fmu: Path
    parameters: dict[str, float | int | bool] = field(default_factory=dict)

    @property
    def role(self) -> str | None:
        """The contract role (airframe, actuators, identifier, controller) or None."""
        return self.name if self.name in ROLES else None


@dataclass
class System:
    """Components, connections (src, src_var, dst, dst_var) and the default experiment."""

    name: str
    components: dict[str, Component]
    connections: list[tuple[str, str, str, str]]
    start_time: float = 0.0
    stop_time: float = 300.0
    step_size: float = 0.01
    source: Path | None = None


def coupling_order(system: System, pilot_targets: dict[str, tuple[str, str]]) -> list[str]:
    """The project's Gauss-Seidel order: the pilot's commands reach the loops first (the
    controller, then the other instances the pilot feeds), then along the connections."""
    from .cosim import derived_order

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
    from ftfc_fmus.airframe.trim import default_trim
    from ftfc_fmus.common.aircraft import citation

    ac = citation()
    t = default_trim()
    return {"airframe": {"h0": ac.trim_altitude, "V0": ac.trim_airspeed, "psi0": ac.trim_heading},
            "actuators": {"de0": t.de, "failure_mode": 0, "failure_time": -1.0}}


def add_wind(system: System, fmu_dir: Path) -> None:
    """Give a system the wind instance (Wind.fmu from ``fmu_dir``) and its connections to the
    airframe (``contract.WIND_CONNECTIONS``); without it the airframe flies in still air."""
    if "wind" in system.components:
        return
    if "airframe" not in system.components:
        raise FtfcError(f"system {system.name}: a wind needs an instance 'airframe' to blow on")
    system.components["wind"] = Component("wind", fmu_dir / "Wind.fmu")
    system.connections = list(system.connections) + list(WIND_CONNECTIONS)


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
    """Path of a controller given by short name (PI, ANDI, INDI) or as a path to an FMU."""
    if controller in CONTROLLERS:
        return fmu_dir / f"{CONTROLLERS[controller]}.fmu"
    path = Path(controller)
    if path.suffix.lower() != ".fmu":
        raise FtfcError(f"controller {controller!r}: neither one of {', '.join(CONTROLLERS)} nor an .fmu path")
    return path


def prune_connections(system: System) -> None:
    """Drop connections to controller inputs the controller FMU does not have.

    A controller may read any subset of the contract's inputs (a variable named like a
    contract input that is a parameter, e.g. INDI's fixed derivatives, is not fed); every
    other connection must exist on both ends (checked later by the master).
    """
    ctrl = system.components.get("controller")
    if ctrl is None or not ctrl.fmu.is_file():
        return
    try:
        md = read_model_description(str(ctrl.fmu), validate=False)
    except Exception as exc:   # not a zip, no or broken modelDescription.xml
        raise FtfcError(f"controller FMU {ctrl.fmu}: not a readable FMU ({exc})") from None
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    system.connections = [c for c in system.connections if not (c[2] == "controller" and c[3] not in inputs)]


# ---------------------------------------------------------------- SSP writing
def _ssd_tree(system: System, sources: dict[str, str]) -> ET.ElementTree:
    ET.register_namespace("ssd", SSD_NS)
    ET.register_namespace("ssc", SSC_NS)
    ET.register_namespace("ssv", SSV_NS)
    root = ET.Element(f"{{{SSD_NS}}}SystemStructureDescription", {"version": "1.0", "name": system.name})
    sys_el = ET.SubElement(root, f"{{{SSD_NS}}}System", {"name": system.name})
    elements = ET.SubElement(sys_el, f"{{{SSD_NS}}}Elements")
    for comp in system.components.values():
        md = read_model_description(str(comp.fmu), validate=False)
        variables = {v.name: v for v in md.modelVariables}
        c_el = ET.SubElement(elements, f"{{{SSD_NS}}}Component", {
            "name": comp.name, "type": "application/x-fmu-sharedlibrary", "source": sources[comp.name]})
        used = [(c[1], "output") for c in system.connections if c[0] == comp.name]
        used += [(c[3], "input") for c in system.connections if c[2] == comp.name]
        seen = set()
        connectors = ET.SubElement(c_el, f"{{{SSD_NS}}}Connectors")
        for name, kind in used:
            if name in seen:
                continue
            seen.add(name)
            v = variables[name]
            conn = ET.SubElement(connectors, f"{{{SSD_NS}}}Connector", {"name": name, "kind": kind})
            attrib = {"unit": v.unit} if v.type == "Real" and v.unit else {}
            ET.SubElement(conn, f"{{{SSC_NS}}}{v.type}", attrib)
        if comp.parameters:
            pb = ET.SubElement(ET.SubElement(c_el, f"{{{SSD_NS}}}ParameterBindings"),
                               f"{{{SSD_NS}}}ParameterBinding")
            pv = ET.SubElement(pb, f"{{{SSD_NS}}}ParameterValues")
            ps = ET.SubElement(pv, f"{{{SSV_NS}}}ParameterSet", {"version": "1.0", "name": f"{comp.name}_defaults"})
            params = ET.SubElement(ps, f"{{{SSV_NS}}}Parameters")
            for pname, value in comp.parameters.items():
                p_el = ET.SubElement(params, f"{{{SSV_NS}}}Parameter", {"name": pname})
                kind = variables[pname].type
                text = str(value).lower() if kind == "Boolean" else repr(value)
                ET.SubElement(p_el, f"{{{SSV_NS}}}{kind}", {"value": text})
    conns = ET.SubElement(sys_el, f"{{{SSD_NS}}}Connections")
    for src, svar, dst, dvar in system.connections:
        ET.SubElement(conns, f"{{{SSD_NS}}}Connection", {
            "startElement": src, "startConnector": svar, "endElement": dst, "endConnector": dvar})
    ET.SubElement(root, f"{{{SSD_NS}}}DefaultExperiment",
                  {"startTime": repr(system.start_time), "stopTime": repr(system.stop_time)})
    ET.indent(root)
    return ET.ElementTree(root)


def write_ssp(system: System, path: Path) -> Path:
    """Write ``system`` as an SSP archive (FMUs copied under resources/)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    sources = {name: f"resources/{comp.fmu.name}" for name, comp in system.components.items()}
    tree = _ssd_tree(system, sources)
    with replaced_atomically(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        with zf.open("SystemStructure.ssd", "w") as f:
            tree.write(f, encoding="UTF-8", xml_declaration=True)
        for name, comp in system.components.items():
            zf.write(comp.fmu, sources[name])
    return path


# ---------------------------------------------------------------- SSP reading
def _value(el: ET.Element) -> float | int | bool:
    kind = el.tag.split("}")[1]
    text = el.get("value")
    if kind == "Boolean":
        return text in ("true", "1")
    if kind in ("Integer", "Enumeration"):
        return int(text)
    return float(text)


def read_ssp(path: Path, cache_dir: Path | None = None) -> System:
    """Read an SSP archive; its FMUs are extracted under ``cache_dir`` (default: a temp dir
    keyed by the archive's content, reused between runs)."""
    path = Path(path)
    if not path.is_file():
        raise FtfcError(f"{path}: no such system file")
    try:
        zf = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise FtfcError(f"{path}: not an SSP archive (not a zip file)") from None
    with zf:
        try:
            root = ET.fromstring(zf.read("SystemStructure.ssd"))
        except KeyError:
            raise FtfcError(f"{path}: no SystemStructure.ssd in the archive") from None
        except ET.ParseError as exc:
            raise FtfcError(f"{path}: SystemStructure.ssd: {exc}") from None
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        base = cache_dir or Path(tempfile.gettempdir()) / "ftfc_ssp" / digest
        ns = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS}
        sys_el = root.find("ssd:System", ns)
        if sys_el is None:
            raise FtfcError(f"{path}: SystemStructure.ssd has no System element")
        comps: dict[str, Component] = {}
        for c in sys_el.findall("ssd:Elements/ssd:Component", ns):
            source = c.get("source", "")
            target = base / source
            if not target.is_file():
                target.parent.mkdir(parents=True, exist_ok=True)
                try:
                    with zf.open(source) as src, open(target.with_suffix(".part"), "wb") as dst:
                        shutil.copyfileobj(src, dst)
                except KeyError:
                    raise FtfcError(f"{path}: component {c.get('name')}: {source} not in the archive") from None
                target.with_suffix(".part").replace(target)
            params = {}
            for p in c.findall("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/"
                               "ssv:ParameterSet/ssv:Parameters/ssv:Parameter", ns):
                params[p.get("name")] = _value(list(p)[0])
            comps[c.get("name")] = Component(c.get("name"), target, params)
        conns = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                 for c in sys_el.findall("ssd:Connections/ssd:Connection", ns)]
        exp = root.find("ssd:DefaultExperiment", ns)
        system = System(root.get("name", path.stem), comps, conns, source=path)
        if exp is not None:
            system.start_time = float(exp.get("startTime", 0.0))
            system.stop_time = float(exp.get("stopTime", system.stop_time))
        return system
