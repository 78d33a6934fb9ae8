"""The cockpit window: its own process, drawing the shared snapshot at up to FPS frames a
second and writing the keyboard back; the simulation never waits for it.

``start_window`` spawns the process and waits for its first word: "ready" or the reason it
has no window (no display), which becomes a one-line FtfcError. ``render_png`` draws one
frame of a given state into a PNG (tests, docs).
"""

from __future__ import annotations

import ctypes
import math
import multiprocessing as mp
import time
from pathlib import Path

from ..errors import FtfcError
from .cockpit import HEIGHT, WIDTH, Painter, draw_frame
from .devices import EVENTS, HELD_KEYS
from .sdl import sdl2_module, sdl_error
from .snapshot import STATS, Snapshot

FPS = 60.0
NO_DISPLAY = ("no display for the cockpit window ({reason}): run under a desktop or `xvfb-run`, "
              "or fly without a window: ftfc fly --headless (joystick input)")
KEYS = {"roll_left": "LEFT", "roll_right": "RIGHT", "pitch_down": "UP", "pitch_up": "DOWN",
        "yaw_left": "A", "yaw_right": "D", "thrust_up": "W", "thrust_down": "S"}
EVENT_KEYS = {"F": "failure", "SPACE": "pause", "P": "pause", "R": "restart", "Q": "quit", "ESCAPE": "quit"}


def _open(sdl2, title: str, hidden: bool = False):
    """SDL video, a window and a renderer, or an error text."""
    if sdl2.SDL_InitSubSystem(sdl2.SDL_INIT_VIDEO) != 0:
        return None, None, sdl_error(sdl2)
    flags = sdl2.SDL_WINDOW_HIDDEN if hidden else sdl2.SDL_WINDOW_SHOWN
    window = sdl2.SDL_CreateWindow(title.encode(), sdl2.SDL_WINDOWPOS_CENTERED, sdl2.SDL_WINDOWPOS_CENTERED,
                                   WIDTH, HEIGHT, flags)
    if not window:
        return None, None, sdl_error(sdl2)
    renderer = sdl2.SDL_CreateRenderer(window, -1, sdl2.SDL_RENDERER_SOFTWARE)
    if not renderer:
        return None, None, sdl_error(sdl2)
    return window, renderer, ""


def _save_png(sdl2, renderer, path: str) -> None:
    import numpy as np
    from matplotlib.image import imsave

    buf = (ctypes.c_uint8 * (WIDTH * HEIGHT * 4))()
    sdl2.SDL_RenderReadPixels(renderer, None, sdl2.SDL_PIXELFORMAT_ABGR8888, buf, WIDTH * 4)
    rgba = np.frombuffer(buf, dtype=np.uint8).reshape(HEIGHT, WIDTH, 4).copy()
    rgba[..., 3] = 255
    imsave(path, rgba)


def _keyboard(sdl2, keys, quit_index: int) -> None:
    """Events into the event counters, held keys into their flags."""
    event = sdl2.SDL_Event()
    while sdl2.SDL_PollEvent(ctypes.byref(event)):
        if event.type == sdl2.SDL_QUIT:
            keys[quit_index] += 1
        elif event.type == sdl2.SDL_KEYDOWN and not event.key.repeat:
            name = EVENT_KEYS.get(sdl2.SDL_GetScancodeName(event.key.keysym.scancode).decode().upper())
            if name is not None:
                keys[len(HELD_KEYS) + EVENTS.index(name)] += 1
    state = sdl2.SDL_GetKeyboardState(None)
    for i, name in enumerate(HELD_KEYS):
        keys[i] = int(state[sdl2.SDL_GetScancodeFromName(KEYS[name].encode())])


def window_main(snapshot: Snapshot, conn, title: str, screenshot: str | None) -> None:
    """The window process: draw frames until the flight is done or the parent is gone."""
    sdl2 = sdl2_module()
    import sdl2.sdlgfx as gfx

    window, renderer, error = _open(sdl2, title)
    if window is None:
        conn.send(("error", error))
        return
    conn.send(("ready", sdl2.SDL_GetCurrentVideoDriver().decode()))
    painter = Painter(sdl2, gfx, renderer)
    frames, fps, t_fps, n_fps = 0, 0.0, time.perf_counter(), 0
    period = 1.0 / FPS
    next_frame = time.perf_counter()
    while True:
        _keyboard(sdl2, snapshot.keys, len(HELD_KEYS) + EVENTS.index("quit"))
        state = snapshot.read()
        t_draw = time.perf_counter()
        draw_frame(painter, state, fps)
        done = state.get("done") == 1.0
        if done and screenshot:
            _save_png(sdl2, renderer, screenshot)
        sdl2.SDL_RenderPresent(renderer)
        now = time.perf_counter()
        frames, n_fps = frames + 1, n_fps + 1
        if now - t_fps >= 1.0:
            fps, t_fps, n_fps = n_fps / (now - t_fps), now, 0
        snapshot.stats[STATS.index("frames")] = frames
        snapshot.stats[STATS.index("fps")] = fps
        snapshot.stats[STATS.index("draw_time")] = max(snapshot.stats[STATS.index("draw_time")], now - t_draw)
        if done:
            break
        next_frame += period
        time.sleep(max(0.0, next_frame - time.perf_counter()))
        if time.perf_counter() - next_frame > period:
            next_frame = time.perf_counter()
    sdl2.SDL_DestroyRenderer(renderer)
    sdl2.SDL_DestroyWindow(window)
    sdl2.SDL_Quit()


class Window:
    """The cockpit window's process (``start_window``)."""

    def __init__(self, process, snapshot: Snapshot, driver: str) -> None:
        self.process, self.snapshot, self.driver = process, snapshot, driver
        self.started = time.perf_counter()

    def close(self, timeout: float = 5.0) -> dict:
        """Tell the window the flight is done, wait for it; its frame statistics."""
        self.snapshot.write({"done": 1.0})
        self.process.join(timeout)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(1.0)
        wall = time.perf_counter() - self.started
        frames = self.snapshot.stats[STATS.index("frames")]
        return {"video_driver": self.driver, "frames": int(frames), "mean_fps": frames / wall if wall > 0 else math.nan,
                "worst_draw_time": self.snapshot.stats[STATS.index("draw_time")]}


def start_window(snapshot: Snapshot, title: str = "ftfc fly", screenshot: str | None = None,
                 timeout: float = 20.0) -> Window:
    """Spawn the cockpit window; FtfcError (one line) if it cannot open."""
    sdl2_module()                      # a missing PySDL2 is said here, not in the child
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    process = ctx.Process(target=window_main, args=(snapshot, child, title, screenshot), daemon=True)
    process.start()
    if not parent.poll(timeout):
        process.terminate()
        raise FtfcError(NO_DISPLAY.format(reason=f"the window process did not answer in {timeout:g} s"))
    word, detail = parent.recv()
    if word != "ready":
        process.join(2.0)
        raise FtfcError(NO_DISPLAY.format(reason=f"SDL: {detail}"))
    return Window(process, snapshot, detail)


def render_png(state: dict, path: str | Path, fps: float = 0.0) -> Path:
    """Draw one frame of ``state`` (snapshot fields) in a window and save it as a PNG."""
    sdl2 = sdl2_module()
    import sdl2.sdlgfx as gfx

    window, renderer, error = _open(sdl2, "ftfc cockpit")
    if window is None:
        raise FtfcError(NO_DISPLAY.format(reason=f"SDL: {error}"))
    try:
        draw_frame(Painter(sdl2, gfx, renderer), state, fps)
        _save_png(sdl2, renderer, str(path))
        sdl2.SDL_RenderPresent(renderer)
    finally:
        sdl2.SDL_DestroyRenderer(renderer)
        sdl2.SDL_DestroyWindow(window)
        sdl2.SDL_QuitSubSystem(sdl2.SDL_INIT_VIDEO)
    return Path(path)
