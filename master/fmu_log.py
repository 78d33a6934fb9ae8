"""The log messages of one FMU instance, collected instead of printed.

fmpy's default callbacks print an FMU's messages to stdout, and an FMU instantiated with
logging off (fmpy's default) sends none: pythonfmu then drops the message that names the
bad parameter of a failed initialization. The master instantiates every FMU with logging on
and one :class:`FmuLog` as its callbacks, so that a failed call is reported with the FMU's
own words (``last_problem``) and every message ends up in the run's summary (``messages``).

fmpy formats the variadic FMI message in a native proxy that forwards to ONE Python logger
per process (the one registered last). So there is one logger, :func:`_dispatch`, and each
instance's callbacks carry their own ``componentEnvironment`` (which the FMU passes back as
the logger's first argument) to find their :class:`FmuLog`. Messages of FMUs instantiated
with fmpy's default callbacks (no environment) are printed as fmpy prints them.
"""

from __future__ import annotations

import itertools
from ctypes import byref, c_void_p

from fmpy import calloc, free
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
KEEP = 50
"""Messages kept per instance (the oldest go first; ``dropped`` counts them)."""

_PYTHONFMU_WRAPPER = "Fatal py exception encountered"
"""pythonfmu's own follow-up message after a Python exception (names the call, not the cause)."""


class FmuLog:
    """FMI callbacks whose logger keeps the messages (status, text) of one instance; call
    :meth:`close` once the instance is freed."""

    def __init__(self, instance: str) -> None:
        self.instance = instance
        self.messages: list[tuple[int, str]] = []
        self.dropped = 0
        self._key = next(_KEYS)
        _LOGS[self._key] = self
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _LOGGER
        self.callbacks.allocateMemory = _ALLOCATE
        self.callbacks.freeMemory = _FREE
        self.callbacks.componentEnvironment = c_void_p(self._key)
        addLoggerProxy(byref(self.callbacks))                  # formats the variadic message

    def add(self, status: int, message: bytes) -> None:
        """Keep one message (the logger's work)."""
        self.messages.append((int(status), " ".join(message.decode("utf-8", "replace").split())))
        if len(self.messages) > KEEP:
            del self.messages[0]
            self.dropped += 1

    def close(self) -> None:
        """Stop routing messages here (the instance is freed)."""
        _LOGS.pop(self._key, None)

    def last_problem(self) -> str | None:
        """The newest Discard/Error/Fatal message, preferring the FMU's own over pythonfmu's
        wrapper message; None if there is none."""
        problems = [text for status, text in self.messages if status >= 2]
        own = [text for text in problems if not text.startswith(_PYTHONFMU_WRAPPER)]
        return (own or problems or [None])[-1]

    def lines(self) -> list[str]:
        """Every kept message as ``instance [Status] text`` (for the run summary)."""
        out = [f"{self.instance} [{_label(s)}] {text}" for s, text in self.messages]
        if self.dropped:
            out.insert(0, f"{self.instance}: {self.dropped} older message(s) not kept")
        return out


def _label(status: int) -> str:
    """The name of an FMI status (the number itself if it is not one)."""
    return STATUS[status] if 0 <= status < len(STATUS) else str(status)


_KEYS = itertools.count(1)
_LOGS: dict[int, FmuLog] = {}


def _dispatch(environment, instance_name: bytes, status: int, category: bytes, message: bytes) -> None:
    log = _LOGS.get(environment or 0)
    if log is not None:
        log.add(status, message)
    else:   # an FMU with fmpy's default callbacks
        print(f"[{_label(status).upper()}] {message.decode('utf-8', 'replace')}")


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)
