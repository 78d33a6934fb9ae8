"""``ftfc calibrate``: a joystick's raw axes shown live, and a calibration profile written.

Phases (each ``seconds`` long, the raw axes printed on one live line):

1. hands off: the stick's rest position gives each axis's bias and dead zone (twice the
   largest wander at rest, at least MIN_DEAD_ZONE);
2. roll, 3. pitch, 4. yaw (twist), 5. throttle: move only that control to both stops; the
   axis that moves most (and was not taken yet) is that command's axis, its stops give the
   scale (full deflection at the nearer stop). A throttle phase where no axis moves by
   more than MIN_TRAVEL means there is no throttle;
6. failure switch: press the button that shall fire the failure (none pressed: button 0).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import FtfcError
from .devices import NO_DEVICE, open_sdl_joysticks
from .profile import RAW_FULL_SCALE, AxisMap, Profile, profile_toml
from .sdl import sdl2_module

PHASES = ("centre", "roll", "pitch", "yaw", "throttle", "failure")
PROMPTS = {"centre": "hands off the stick", "roll": "move the stick fully left and right",
           "pitch": "move the stick fully forward and back", "yaw": "twist the stick (or the pedals) both ways",
           "throttle": "move the throttle over its range (leave it if there is none)",
           "failure": "press the button for the failure switch"}
SAMPLE_PERIOD = 0.01
MIN_DEAD_ZONE = 0.02
MIN_TRAVEL = 0.3
"""[1] smallest range (as a fraction of full scale) that counts as a moved axis."""


def axis_map(centre: np.ndarray, sweep: np.ndarray, invert: bool = False) -> AxisMap:
    """Bias, scale and dead zone of one axis from its samples at rest and over its range
    (values normalized to [-1, 1])."""
    bias = float(np.mean(centre))
    reach = min(float(np.max(sweep)) - bias, bias - float(np.min(sweep)))
    if reach <= 0.05:
        raise FtfcError(f"calibration: the axis reached only {reach:.3f} of full scale on one side of its centre")
    scale = 1.0 / reach
    wander = float(np.max(np.abs(centre - bias))) * scale
    return AxisMap(axis=0, bias=bias, scale=scale, dead_zone=min(max(2.0 * wander, MIN_DEAD_ZONE), 0.3),
                   invert=invert)


def profile_from_samples(samples: dict[str, np.ndarray], buttons_pressed: list[int], name: str = "") -> Profile:
    """A profile from each phase's raw samples (shape (n, n_axes), SDL raw units)."""
    norm = {phase: np.asarray(s, dtype=float) / RAW_FULL_SCALE for phase, s in samples.items()}
    centre = norm["centre"]
    axes, taken = {}, set()
    for command in ("roll", "pitch", "yaw", "throttle"):
        sweep = norm[command]
        travel = np.ptp(sweep, axis=0)
        travel[list(taken)] = -1.0
        axis = int(np.argmax(travel))
        if travel[axis] < MIN_TRAVEL:
            if command == "throttle":
                continue
            raise FtfcError(f"calibration: no axis moved in the {command} phase (largest travel "
                            f"{max(travel[axis], 0.0):.2f} of full scale, needs {MIN_TRAVEL})")
        taken.add(axis)
        m = axis_map(centre[:, axis], sweep[:, axis], invert=(command == "yaw"))
        if command == "throttle":
            m = AxisMap(axis, bias=0.0, scale=1.0, dead_zone=0.0)   # a throttle has no centre
        m.axis = axis
        axes[command] = m
    failure = buttons_pressed[0] if buttons_pressed else 0
    others = [b for b in range(8) if b != failure][:3]
    return Profile(axes=axes, buttons={"failure": failure, "pause": others[0], "restart": others[1],
                                       "quit": others[2]}, name=name)


def record_phases(index: int, seconds: float, drive: Callable[[str, float], None] | None = None,
                  show: Callable[[str], None] | None = None) -> tuple[dict[str, np.ndarray], list[int], str]:
    """Sample joystick ``index`` through every phase; ``drive(phase, fraction)`` is called
    before each sample (a script moving a virtual stick), ``show`` gets the live line."""
    sdl2 = sdl2_module()
    n = open_sdl_joysticks(sdl2)
    if n == 0:
        raise FtfcError(NO_DEVICE.format(detail=""))
    if not 0 <= index < n:
        raise FtfcError(f"--joystick {index}: SDL sees {n} joystick(s), indices 0..{n - 1}")
    j = sdl2.SDL_JoystickOpen(index)
    name = (sdl2.SDL_JoystickName(j) or b"").decode(errors="replace")
    n_axes, n_buttons = sdl2.SDL_JoystickNumAxes(j), sdl2.SDL_JoystickNumButtons(j)
    samples, pressed = {}, []
    try:
        for phase in PHASES:
            if show:
                show(f"\n{name}: {PROMPTS[phase]} ({seconds:g} s)\n")
            rows, n_samples = [], max(1, int(seconds / SAMPLE_PERIOD))
            for i in range(n_samples):
                if drive:
                    drive(phase, i / max(n_samples - 1, 1))
                sdl2.SDL_JoystickUpdate()
                rows.append([sdl2.SDL_JoystickGetAxis(j, a) for a in range(n_axes)])
                pressed += [b for b in range(n_buttons) if phase == "failure" and sdl2.SDL_JoystickGetButton(j, b)
                            and b not in pressed]
                if show and i % 10 == 0:
                    show("\r" + " ".join(f"a{a}:{v:+6d}" for a, v in enumerate(rows[-1])))
                if not drive:
                    time.sleep(SAMPLE_PERIOD)
            samples[phase] = np.array(rows, dtype=float).reshape(len(rows), n_axes)
    finally:
        sdl2.SDL_JoystickClose(j)
    return samples, pressed, name


def calibrate_interactive(out: Path, joystick: int = 0, seconds: float = 5.0,
                          drive: Callable[[str, float], None] | None = None) -> Profile:
    """Run the phases, write the profile to ``out``; the profile."""
    if not seconds > 0:
        raise FtfcError(f"--seconds {seconds!r}: must be positive")
    show = None if drive else (lambda s: (sys.stdout.write(s), sys.stdout.flush()))
    samples, pressed, name = record_phases(joystick, seconds, drive, show)
    profile = profile_from_samples(samples, pressed, name)
    try:
        Path(out).write_text(profile_toml(profile))
    except OSError as exc:
        raise FtfcError(f"{out}: cannot be written ({exc.strerror})") from None
    if show:
        print(f"\n{out}: written ({', '.join(f'{c} axis {m.axis}' for c, m in profile.axes.items())}, "
              f"failure button {profile.buttons['failure']})")
    return profile
