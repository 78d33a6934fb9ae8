"""Joystick calibration profiles (TOML) and the raw-axis to deflection mapping.

    [device]
    name = "Thrustmaster T.16000M"     # informative; the joystick is chosen by --joystick

    [axes.roll]                        # one table per command: roll, pitch, yaw, throttle
    axis = 0                           # SDL axis index
    bias = 0.0                         # raw centre, as a fraction of full scale [-1, 1]
    scale = 1.0                        # multiplies (raw - bias)
    dead_zone = 0.05                   # |deflection| below this is 0 (a stick that does not centre)
    invert = false

    [buttons]
    failure = 0                        # SDL button indices (optional each)
    pause = 1
    restart = 2
    quit = 3

A raw axis value r (SDL: -32768..32767) becomes x = r / 32767, then y = scale * (x - bias);
inside the dead zone y is 0, outside it is rescaled so the deflection still reaches 1 at the
stop: y' = sign(y) (|y| - dz) / (1 - dz); clipped to [-1, 1], negated if ``invert``. The
throttle (optional) is a fraction (1 + y') / 2 in [0, 1]. SDL's pitch axis is positive with
the stick pulled back, which is a nose-up (positive q_ref) command: not inverted by default.
A positive yaw deflection is a positive sideslip command (nose left of the airflow); SDL's
twist is positive to the right (nose right): the default profile inverts it.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import FtfcError

COMMAND_AXES = ("roll", "pitch", "yaw", "throttle")
BUTTONS = ("failure", "pause", "restart", "quit")
AXIS_KEYS = ("axis", "bias", "scale", "dead_zone", "invert")
RAW_FULL_SCALE = 32767.0


@dataclass
class AxisMap:
    """How one SDL axis becomes one command deflection."""

    axis: int
    bias: float = 0.0
    scale: float = 1.0
    dead_zone: float = 0.05
    invert: bool = False

    def deflection(self, raw: int) -> float:
        """The deflection in [-1, 1] for raw SDL axis value ``raw``."""
        y = self.scale * (raw / RAW_FULL_SCALE - self.bias)
        if abs(y) <= self.dead_zone:
            return 0.0
        y = math.copysign((abs(y) - self.dead_zone) / (1.0 - self.dead_zone), y)
        y = min(max(y, -1.0), 1.0)
        return -y if self.invert else y


@dataclass
class Profile:
    """A joystick calibration: an axis map per command, button indices, device name."""

    axes: dict[str, AxisMap] = field(default_factory=lambda: {
        "roll": AxisMap(0), "pitch": AxisMap(1), "yaw": AxisMap(2, invert=True)})
    buttons: dict[str, int] = field(default_factory=lambda: {"failure": 0, "pause": 1, "restart": 2, "quit": 3})
    name: str = ""


def _number(value, where: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise FtfcError(f"{where} = {value!r}: expected a number in [{low:g}, {high:g}]")
    return float(value)


def _index(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise FtfcError(f"{where} = {value!r}: expected a non-negative integer (an SDL index)")
    return value


def _axis_map(spec, where: str) -> AxisMap:
    if not isinstance(spec, dict):
        raise FtfcError(f"{where}: expected a table")
    extra = sorted(set(spec) - set(AXIS_KEYS))
    if extra:
        raise FtfcError(f"{where}: unknown key {extra[0]!r} (allowed: {', '.join(AXIS_KEYS)})")
    if "axis" not in spec:
        raise FtfcError(f"{where}: missing key 'axis'")
    invert = spec.get("invert", False)
    if not isinstance(invert, bool):
        raise FtfcError(f"{where}.invert = {invert!r}: expected true or false")
    return AxisMap(axis=_index(spec["axis"], f"{where}.axis"),
                   bias=_number(spec.get("bias", 0.0), f"{where}.bias", -1.0, 1.0),
                   scale=_number(spec.get("scale", 1.0), f"{where}.scale", 1e-3, 1e3),
                   dead_zone=_number(spec.get("dead_zone", 0.05), f"{where}.dead_zone", 0.0, 0.9),
                   invert=invert)


def load_profile(path: str | Path) -> Profile:
    """Read and check a calibration profile; every error names the file and the key."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise FtfcError(f"{path}: no such calibration profile (write one with `ftfc calibrate`)") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise FtfcError(f"{path}: not a TOML file ({exc})") from None
    extra = sorted(set(raw) - {"device", "axes", "buttons"})
    if extra:
        raise FtfcError(f"{path}: unknown key {extra[0]!r} (allowed: axes, buttons, device)")
    axes_spec = raw.get("axes", {})
    unknown = sorted(set(axes_spec) - set(COMMAND_AXES))
    if unknown:
        raise FtfcError(f"{path}: axes.{unknown[0]}: unknown command (allowed: {', '.join(COMMAND_AXES)})")
    missing = [a for a in COMMAND_AXES[:3] if a not in axes_spec]
    if missing:
        raise FtfcError(f"{path}: axes.{missing[0]}: missing (roll, pitch and yaw need an axis each)")
    axes = {name: _axis_map(spec, f"{path}: axes.{name}") for name, spec in axes_spec.items()}
    buttons_spec = raw.get("buttons", {})
    unknown = sorted(set(buttons_spec) - set(BUTTONS))
    if unknown:
        raise FtfcError(f"{path}: buttons.{unknown[0]}: unknown button (allowed: {', '.join(BUTTONS)})")
    buttons = {name: _index(v, f"{path}: buttons.{name}") for name, v in buttons_spec.items()}
    return Profile(axes=axes, buttons=buttons, name=str(raw.get("device", {}).get("name", "")))


def profile_toml(profile: Profile) -> str:
    """The profile as TOML text (floats written with repr: they read back exactly)."""
    lines = ["# ftfc joystick calibration profile (docs/piloted.md)", "[device]",
             f"name = {_quote(profile.name)}", ""]
    for name in COMMAND_AXES:
        a = profile.axes.get(name)
        if a is None:
            continue
        lines += [f"[axes.{name}]", f"axis = {a.axis}", f"bias = {a.bias!r}", f"scale = {a.scale!r}",
                  f"dead_zone = {a.dead_zone!r}", f"invert = {'true' if a.invert else 'false'}", ""]
    lines.append("[buttons]")
    lines += [f"{name} = {index}" for name, index in profile.buttons.items()]
    return "\n".join(lines) + "\n"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
