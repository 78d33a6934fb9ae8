"""docs/piloted-cockpit.png: the cockpit window of a scripted flight with SDL's virtual
joystick (needs a display: run under ``xvfb-run`` or with DISPLAY set).

    xvfb-run -s "-screen 0 1024x768x24" .venv/bin/python docs/make_cockpit_screenshot.py

A right roll at 5 s, then hands off; the failure switch at 62 s (after the identifier's
calibration window), the last frame at 64.5 s; flown at 5x.
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import sdl2
    from ftfc.piloted.flight import FlightOptions, fly

    sdl2.SDL_InitSubSystem(sdl2.SDL_INIT_JOYSTICK)
    index = sdl2.SDL_JoystickAttachVirtual(sdl2.SDL_JOYSTICK_TYPE_GAMECONTROLLER, 4, 4, 0)
    stick = sdl2.SDL_JoystickOpen(index)

    def drive(k: int, t: float) -> None:
        sdl2.SDL_JoystickSetVirtualAxis(stick, 0, 16000 if 5.0 <= t < 8.0 else 0)
        sdl2.SDL_JoystickSetVirtualButton(stick, 0, int(62.0 <= t < 62.1))

    out = Path(tempfile.mkdtemp(prefix="cockpit_"))
    flight = fly(ROOT / "scenarios" / "fly.toml",
                 FlightOptions(joystick=index, speed=5.0, stop_time=64.5, out=str(out), plots=False,
                               on_step=drive, screenshot=str(ROOT / "docs" / "piloted-cockpit.png"),
                               fmu_dir=str(ROOT / "build" / "fmus")))
    print(flight.summary["piloted"]["display"], flight.summary["pacing"]["missed_deadlines"])


if __name__ == "__main__":
    main()
