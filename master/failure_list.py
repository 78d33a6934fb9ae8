"""A scenario's list of failures (``[[failure]]``): surfaces and structural damage.

Each entry of the list is one failure with its own time and parameters:

* a surface failure: ``surface`` (one of ``SPLIT_SURFACES``: de_left, de_right, da_left,
  da_right, dr; or a whole axis, elevator, aileron or rudder, which means the failure of the
  one-surface model, as in a ``[failure]`` table), ``mode`` and the keys of a ``[failure]``
  table (offset, share, factor, time, trigger, the mode options). On one surface a hardover
  defaults to ``share`` 0: the surface stuck at ``offset``.
* a structural damage: ``damage`` (vertical_tail, htail_left, htail_right), ``fraction``
  (of the part lost, default 1: all of it) and ``time``.

Contradictions are one-line errors naming the file and the entries: two failures on one
surface (an axis counts as both its surfaces), two damages of one part, a surface or part
that does not exist. The entries become the actuators' per-surface failure parameters
(``<surface>_failure_mode``, ...) and the airframe's damage parameters (``damage_<part>``,
``damage_<part>_time``).
"""

from __future__ import annotations

from typing import Any

from ftfc_fmus.actuators.failures import (
    FAILURE_MODE_NAMES,
    SURFACE_FAILURE_FIELDS,
    SURFACE_NAMES,
    FailureConfig,
    SurfaceFailure,
    split_failure,
)
from ftfc_fmus.common.aircraft import SURFACES
from ftfc_fmus.common.surfaces import SPLIT_SURFACES, SURFACES_OF

from .errors import FtfcError

FAILURE_PREFIXED = ("mode", "surface", "offset", "share", "factor", "time")
"""Keys of a failure that are FMU parameters ``failure_<key>``."""
FAILURE_OPTIONS = ("lock_at_angle", "lock_angle", "runaway_rate", "float_gain", "float_share")
"""Keys of a failure that are FMU parameters of the same name (mode options)."""
TRIGGERS = ("time", "switch")
"""What fires a failure: its ``time``, or the pilot's switch in ``ftfc fly`` (no time)."""
SURFACE_KEYS = {*FAILURE_PREFIXED, *FAILURE_OPTIONS, "trigger"}
DAMAGE_KEYS = {"damage", "fraction", "time"}
SURFACE_CHOICES = (*SPLIT_SURFACES, *SURFACE_NAMES)
"""What a list entry's ``surface`` may name: one of the five surfaces or a whole axis."""


def _field_name(key: str) -> str:
    """The SurfaceFailure field of a failure key."""
    return f"failure_{key}" if key in FAILURE_PREFIXED else key


def named_value(value: Any, table: dict[str, int], where: str, what: str) -> int:
    """A value given by name (a key of ``table``: a failure mode, a surface, ...) or by its
    integer; one-line errors name ``where`` and list the names."""
    if isinstance(value, str):
        if value not in table:
            raise FtfcError(f"{where} = {value!r}: unknown {what} ({', '.join(table)})")
        return table[value]
    if isinstance(value, bool) or not isinstance(value, int):
        raise FtfcError(f"{where} = {value!r}: expected a {what} name or integer")
    return value


def failure_value(key: str, value: Any, where: str, number) -> Any:
    """One value of a failure (a ``[failure]`` table's or a list entry's) checked: a mode by
    name or integer, a trigger, a number (``number(value, where)`` checks it is finite) or a
    boolean; ``where`` names the failure in the one-line error."""
    if key == "mode":
        return named_value(value, FAILURE_MODE_NAMES, f"{where}.mode", "mode")
    if key == "trigger":
        if value not in TRIGGERS:
            raise FtfcError(f"{where}.trigger = {value!r}: must be one of {', '.join(TRIGGERS)}")
        return value
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        return number(value, f"{where}.{key}")
    raise FtfcError(f"{where}.{key} = {value!r}: expected a number or boolean")


def _surface_entry(entry: dict[str, Any], where: str, number) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in entry.items():
        if key == "surface":
            if value not in SURFACE_CHOICES:
                raise FtfcError(f"{where}.surface = {value!r}: no such surface ({', '.join(SURFACE_CHOICES)})")
            out[key] = value
        else:
            out[key] = failure_value(key, value, where, number)
    if "surface" not in out:
        raise FtfcError(f"{where}: missing key 'surface' (or 'damage' for a structural damage)")
    if "mode" not in out:
        raise FtfcError(f"{where}: missing key 'mode' ({', '.join(FAILURE_MODE_NAMES)})")
    if "time" not in out and out.get("trigger") != "switch":
        raise FtfcError(f"{where}: missing key 'time' (or trigger = \"switch\")")
    if out.get("time", 0.0) < 0.0:
        raise FtfcError(f"{where}.time = {out['time']!r}: must be >= 0 s")
    try:
        _surface_failures(out, switch_armed=False)    # the actuators' own checks of the values
    except ValueError as exc:
        raise FtfcError(f"{where}: {exc}") from None
    return out


def _damage_entry(entry: dict[str, Any], where: str, number) -> dict[str, Any]:
    # late: the damage schedule brings the airframe's model and damage modules, which every
    # run's start-up paid (about 25 ms) for scenarios without a damage entry
    from ftfc_fmus.airframe.damage_schedule import PARTS

    part = entry["damage"]
    if part not in PARTS:
        raise FtfcError(f"{where}.damage = {part!r}: no such part ({', '.join(PARTS)})")
    if "time" not in entry:
        raise FtfcError(f"{where}: missing key 'time' (when the {part} is lost)")
    out = {"damage": part, "fraction": number(entry.get("fraction", 1.0), f"{where}.fraction"),
           "time": number(entry["time"], f"{where}.time")}
    if not 0.0 < out["fraction"] <= 1.0:
        raise FtfcError(f"{where}.fraction = {entry['fraction']!r}: must be in (0, 1]")
    if out["time"] < 0.0:
        raise FtfcError(f"{where}.time = {entry['time']!r}: must be >= 0 s")
    return out


def parse_failures(spec: list[Any], source: str, number) -> list[dict[str, Any]]:
    """The checked entries of a ``[[failure]]`` list (module docstring); ``number(value,
    where)`` checks a finite number. Raises FtfcError naming ``source`` and the entry."""
    entries: list[dict[str, Any]] = []
    owner: dict[str, int] = {}
    for i, entry in enumerate(spec, 1):
        where = f"{source}: failure[{i}]"
        if not isinstance(entry, dict):
            raise FtfcError(f"{where}: expected a table (a [[failure]] entry)")
        is_damage = "damage" in entry
        allowed = DAMAGE_KEYS if is_damage else SURFACE_KEYS
        extra = sorted(set(entry) - allowed)
        if extra:
            raise FtfcError(f"{where}: unknown key {extra[0]!r} (allowed: {', '.join(sorted(allowed))})")
        out = _damage_entry(entry, where, number) if is_damage else _surface_entry(entry, where, number)
        for target in _targets(out):
            if target in owner:
                j = owner[target]
                raise FtfcError(f"{source}: failure[{j}] and failure[{i}] both fail {target}: one failure per "
                                "surface or part")
            owner[target] = i
        entries.append(out)
    return entries


def _targets(entry: dict[str, Any]) -> tuple[str, ...]:
    """The surfaces (or the part) an entry fails."""
    if "damage" in entry:
        return (entry["damage"],)
    s = entry["surface"]
    return SURFACES_OF[SURFACES[SURFACE_NAMES[s]]] if s in SURFACE_NAMES else (s,)


def _surface_failures(entry: dict[str, Any], switch_armed: bool) -> dict[str, SurfaceFailure]:
    """The per-surface failures of one surface entry (an axis split onto its surfaces)."""
    values = {_field_name(k): v for k, v in entry.items() if k not in ("surface", "trigger")}
    if (switch_armed and entry.get("trigger") != "time") or entry.get("trigger") == "switch":
        values["failure_time"] = -1.0
    s = entry["surface"]
    if s in SURFACE_NAMES:
        return split_failure(FailureConfig(**values, failure_surface=SURFACE_NAMES[s]))
    return {s: SurfaceFailure(**values, prefix=f"{s}_")}


def list_parameters(entries: list[dict[str, Any]], switch_armed: bool = False) -> dict[str, Any]:
    """The entries as parameter values (``instance.variable``): the actuators' per-surface
    failure parameters and the airframe's damage parameters. ``switch_armed``: the surface
    failures without ``trigger = "time"`` fire on the pilot's switch only (their time -1), as
    ``ftfc fly`` does; a damage always strikes at its time."""
    params: dict[str, Any] = {}
    for entry in entries:
        if "damage" in entry:
            params[f"airframe.damage_{entry['damage']}"] = entry["fraction"]
            params[f"airframe.damage_{entry['damage']}_time"] = entry["time"]
            continue
        for s, failure in _surface_failures(entry, switch_armed).items():
            params.update({f"actuators.{s}_{n}": getattr(failure, n) for n in SURFACE_FAILURE_FIELDS})
    return params


def first_time(entries: list[dict[str, Any]]) -> float | None:
    """The earliest time of the entries (None: none has one)."""
    times = [e["time"] for e in entries if "time" in e and e.get("trigger") != "switch"]
    return min(times) if times else None
