"""Work-around for pythonfmu 0.7's double release at process exit, for any Python host.

pythonfmu 0.7 keeps its interpreter state in a function-static shared_ptr; at process exit
the C++ exit handlers destroy it and then the library's destructor (its
``finalizePythonInterpreter``) resets it again: valgrind reports an invalid read there, and
now and then the process aborts after its last line ("corrupted double-linked list").
Calling the library's exported ``finalizePythonInterpreter`` once after every instance made
from it is freed empties that state early, so the exit has nothing left to release twice
(ftfc's master does this itself; see docs/architecture.md).

A host that loads the FMU libraries itself (ecos, libcosim) does not hand them out, so this
finds them among the libraries the process has mapped (Linux: /proc/self/maps) and calls
the function in each one that has it. Call it after the simulation is freed.
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path

MAPS = Path("/proc/self/maps")
DELETED = " (deleted)"      # a mapped file removed since (ecos deletes its FMU folders)


def _mapped_libraries() -> set[str]:
    """Paths of the shared libraries this process has mapped (empty where /proc is absent)."""
    if not MAPS.is_file():
        return set()
    paths = set()
    for line in MAPS.read_text().splitlines():
        fields = line.split(None, 5)
        if len(fields) == 6 and ".so" in fields[5]:
            path = fields[5].strip()
            paths.add(path[: -len(DELETED)] if path.endswith(DELETED) else path)
    return paths


def release_pythonfmu_state() -> int:
    """Call ``finalizePythonInterpreter`` of every pythonfmu library already loaded in this
    process (only after all their instances are freed); returns how many were released."""
    released = 0
    for path in sorted(_mapped_libraries()):
        try:     # RTLD_NOLOAD: a handle to the loaded copy only, never a fresh load
            lib = ctypes.CDLL(path, mode=os.RTLD_NOLOAD)
        except OSError:
            continue
        finalize = getattr(lib, "finalizePythonInterpreter", None)
        if finalize is not None:
            finalize.restype = None
            finalize()
            released += 1
    return released
