"""Pilot input devices: any joystick or gamepad SDL sees, and the keyboard.

Each source has ``poll() -> (Deflections, events)``, called once per communication step
by the live pilot; ``events`` is a set of the control events in EVENTS that happened since
the last poll (a button or key press, edge-triggered).

- :class:`JoystickSource` reads SDL's joystick API in the simulation process (SDL's
  joystick subsystem needs no window) through a calibration profile.
- :class:`KeyboardSource` reads key states that the cockpit window's process writes into
  shared memory (a keyboard reaches a program only through a focused window), with
  rate-like auto-centring: a held key moves its deflection toward the stop at KEY_RATE, a
  released one returns to centre at CENTRE_RATE; the throttle keys move the thrust at the
  scripted pilot's thrust rate and it stays where it is left.
"""

from __future__ import annotations

from ..errors import FtfcError
from .commands import Deflections
from .profile import Profile
from .sdl import sdl2_module, sdl_error

EVENTS = ("failure", "pause", "restart", "quit")
HELD_KEYS = ("roll_left", "roll_right", "pitch_down", "pitch_up", "yaw_left", "yaw_right",
             "thrust_up", "thrust_down")
"""Keys whose state (held or not) the keyboard mapping reads, in the shared array's order;
the event counters of EVENTS follow them."""
KEY_RATE = 2.0
"""[1/s] deflection rate of a held key (full deflection in 0.5 s)."""
CENTRE_RATE = 4.0
"""[1/s] return-to-centre rate of a released key (from the stop in 0.25 s)."""
NO_DEVICE = ("no joystick or gamepad found by SDL{detail}: plug one in, or fly with the keyboard "
             "(ftfc fly --input keyboard, needs the cockpit window)")


def open_sdl_joysticks(sdl2) -> int:
    """Initialize SDL's joystick subsystem; the number of joysticks it sees."""
    sdl2.SDL_SetHint(sdl2.SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, b"1")
    if sdl2.SDL_InitSubSystem(sdl2.SDL_INIT_JOYSTICK) != 0:
        raise FtfcError(NO_DEVICE.format(detail=f" (SDL joystick subsystem: {sdl_error(sdl2)})"))
    sdl2.SDL_JoystickEventState(sdl2.SDL_IGNORE)   # read by polling: nothing piles up in the event queue
    return sdl2.SDL_NumJoysticks()


class JoystickSource:
    """An SDL joystick through a calibration profile."""

    def __init__(self, profile: Profile, index: int = 0) -> None:
        sdl2 = self.sdl2 = sdl2_module()
        n = open_sdl_joysticks(sdl2)
        if n == 0:
            raise FtfcError(NO_DEVICE.format(detail=""))
        if not 0 <= index < n:
            raise FtfcError(f"--joystick {index}: SDL sees {n} joystick(s), indices 0..{n - 1}")
        self.handle = sdl2.SDL_JoystickOpen(index)
        if not self.handle:
            raise FtfcError(f"joystick {index}: SDL cannot open it ({sdl_error(sdl2)})")
        self.name = (sdl2.SDL_JoystickName(self.handle) or b"").decode(errors="replace")
        n_axes, n_buttons = sdl2.SDL_JoystickNumAxes(self.handle), sdl2.SDL_JoystickNumButtons(self.handle)
        for command, a in profile.axes.items():
            if a.axis >= n_axes:
                raise FtfcError(f"profile axes.{command}.axis = {a.axis}: joystick {self.name!r} has {n_axes} axes")
        self.buttons = {e: b for e, b in profile.buttons.items() if b < n_buttons}
        self.profile = profile
        self._pressed = {e: False for e in self.buttons}

    def poll(self) -> tuple[Deflections, set[str]]:
        """Read the joystick now."""
        sdl2, j = self.sdl2, self.handle
        sdl2.SDL_JoystickUpdate()
        axes = self.profile.axes
        d = Deflections(*(axes[c].deflection(sdl2.SDL_JoystickGetAxis(j, axes[c].axis))
                          for c in ("roll", "pitch", "yaw")))
        if "throttle" in axes:
            d.throttle = 0.5 * (1.0 + axes["throttle"].deflection(sdl2.SDL_JoystickGetAxis(j, axes["throttle"].axis)))
        events = set()
        for event, button in self.buttons.items():
            down = bool(sdl2.SDL_JoystickGetButton(j, button))
            if down and not self._pressed[event]:
                events.add(event)
            self._pressed[event] = down
        return d, events

    def close(self) -> None:
        """Close the joystick (SDL stays initialized for others in this process)."""
        if self.handle:
            self.sdl2.SDL_JoystickClose(self.handle)
            self.handle = None


class KeyboardSource:
    """Key states from the cockpit window (a shared integer array: HELD_KEYS then EVENTS
    counters), with rate-like auto-centring."""

    def __init__(self, keys, h: float) -> None:
        self.keys = keys
        self.h = float(h)
        self.stick = [0.0, 0.0, 0.0]
        self._seen = [0] * len(EVENTS)

    def _held(self, name: str) -> bool:
        return bool(self.keys[HELD_KEYS.index(name)])

    def poll(self) -> tuple[Deflections, set[str]]:
        """Advance the auto-centring deflections by one step from the keys held now."""
        pairs = (("roll_left", "roll_right"), ("pitch_down", "pitch_up"), ("yaw_right", "yaw_left"))
        for i, (neg, pos) in enumerate(pairs):
            direction = self._held(pos) - self._held(neg)
            s = self.stick[i]
            if direction:
                s = min(max(s + direction * KEY_RATE * self.h, -1.0), 1.0)
            elif s > 0.0:
                s = max(s - CENTRE_RATE * self.h, 0.0)
            else:
                s = min(s + CENTRE_RATE * self.h, 0.0)
            self.stick[i] = s
        trim = float(self._held("thrust_up") - self._held("thrust_down"))
        events = set()
        for i, event in enumerate(EVENTS):
            count = self.keys[len(HELD_KEYS) + i]
            if count != self._seen[i]:
                events.add(event)
                self._seen[i] = count
        return Deflections(*self.stick, throttle=None, thrust_trim_rate=trim), events

    def close(self) -> None:
        """Nothing to release (the window process owns the keyboard)."""
