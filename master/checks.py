"""Checks made before any FMU is loaded: bundled Python modules and interface roles.

The module check is the engine's (any pythonfmu FMU can clash); the role checks are the
project's policy, applied by the run layer (``ftfc.run.cosimulation``) to a system whose
instances are named by role (airframe, actuators, identifier, controller).
"""

from __future__ import annotations

import functools
import hashlib
import zipfile
from pathlib import Path

from fmpy import read_model_description
from ftfc_fmus.common.contract import CONTROLLER_COMMAND_SETS, ROLES

from .errors import FtfcError

REQUIRED_OUTPUTS = {
    "airframe": ROLES["airframe"][1],
    "actuators": ("de", "da", "dr", "de_m", "da_m", "dr_m"),
    "identifier": (),
    "controller": (),
    "wind": ROLES["wind"][1],
}
"""Outputs an FMU must have to serve a role (a controller: one of ``CONTROLLER_COMMAND_SETS``,
checked by ``check_role``)."""


def read_description(path: Path):
    """The model description of the FMU file ``path`` (fmpy's, not validated), read once per
    version of the file in a process: a run's preflight, role checks and engine each ask for
    it, and a campaign for every run. Cached by the resolved path, the modification time and
    the size (a rebuilt FMU is read anew); the callers only read it."""
    path = Path(path).resolve()
    stat = path.stat()
    return _read_description(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=64)
def _read_description(path: str, mtime_ns: int, size: int):
    return read_model_description(path, validate=False)


def bundled_modules(fmu: Path) -> dict[str, str]:
    """Top-level Python modules and packages under resources/ of a pythonfmu FMU, with a hash
    of their content (all files of a package)."""
    hashes: dict[str, hashlib._Hash] = {}
    with zipfile.ZipFile(fmu) as zf:
        for name in sorted(zf.namelist()):
            parts = name.split("/")
            if parts[0] != "resources" or len(parts) < 2 or name.endswith("/"):
                continue
            if len(parts) == 2 and not parts[1].endswith(".py"):
                continue
            if "__pycache__" in parts:
                continue
            top = parts[1].removesuffix(".py") if len(parts) == 2 else parts[1]
            h = hashes.setdefault(top, hashlib.sha256())
            h.update("/".join(parts[2:]).encode())
            h.update(zf.read(name))
    return {k: v.hexdigest() for k, v in hashes.items()}


def check_module_clashes(fmus: dict[str, Path]) -> None:
    """Refuse two FMUs that bundle same-named Python modules with different content.

    pythonfmu imports through Python's module cache: the second FMU would silently run the
    first one's code.
    """
    owner: dict[str, tuple[str, str]] = {}
    for instance, path in fmus.items():
        try:
            modules = bundled_modules(path)
        except zipfile.BadZipFile:
            raise FtfcError(f"instance {instance}: {path} is not an FMU (not a zip file)") from None
        for module, digest in modules.items():
            if module in owner and owner[module][1] != digest:
                other, _ = owner[module]
                raise FtfcError(
                    f"{fmus[other].name} ({other}) and {path.name} ({instance}) bundle different Python "
                    f"modules named {module!r}: pythonfmu would run one FMU's code for both; rename one")
            owner.setdefault(module, (instance, digest))


def check_role(instance: str, path: Path, md=None) -> None:
    """An FMU used for a role has every output the role requires (one-line error otherwise);
    ``md``: its model description if it has been read already."""
    role = instance if instance in REQUIRED_OUTPUTS else None
    if role is None:
        return
    if md is None:
        md = read_description(path)
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    missing = [name for name in REQUIRED_OUTPUTS[role] if name not in outputs]
    if role == "controller" and not any(set(c) <= outputs for c in CONTROLLER_COMMAND_SETS):
        missing = [name for name in CONTROLLER_COMMAND_SETS[0] if name not in outputs]
    if missing:
        raise FtfcError(f"{role} FMU {path}: missing required output {missing[0]}"
                        + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""))


def _description(path: Path):
    """The model description of an FMU file, or None if it cannot be read (the engine says
    why when it loads the file)."""
    try:
        return read_description(path)
    except Exception:
        return None


def check_roles(components: dict[str, Path], connections: list[tuple[str, str, str, str]],
                pilot_targets: dict[str, tuple[str, str]], set_by_name: set[tuple[str, str]]) -> None:
    """Every FMU serving a role has the role's required outputs, and no role FMU has an
    input outside the contract that nothing feeds (a connection, the pilot or a parameter
    value in ``set_by_name``, as (instance, variable))."""
    descriptions = {name: _description(path) for name, path in components.items() if path.is_file()}
    fed = {(c[2], c[3]) for c in connections} | set(pilot_targets.values()) | set_by_name
    for name, md in descriptions.items():
        if md is None or name not in ROLES:
            continue
        check_role(name, components[name], md)
        allowed = set(ROLES[name][0])
        for v in md.modelVariables:
            if v.causality == "input" and v.name not in allowed and (name, v.name) not in fed:
                raise FtfcError(f"{name} FMU {components[name]}: input {v.name!r} is outside the contract "
                                "and nothing feeds it")
