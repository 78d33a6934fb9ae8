"""Piloted flight in real time (``ftfc fly``, ``ftfc calibrate``).

The master paced to the wall clock, a live pilot reading a joystick or the keyboard through
SDL (PySDL2), a cockpit display in its own process, the failure switch, and a replay
scenario that ``ftfc run`` reproduces bit for bit. docs/piloted.md is the user's guide.

    from ftfc.piloted.flight import FlightOptions, fly
    flight = fly("scenarios/fly.toml", FlightOptions(input="joystick", headless=True))
"""
