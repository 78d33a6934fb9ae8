"""results.csv's row text in C (``csv_text.c``), compiled once per machine into the user's
cache folder, with ``numpy.savetxt`` (the same bytes) as the fallback.

Formatting the validation flight's 30001 rows of 153 values with numpy.savetxt's ``%.17g`` took
1.7 s of its 5.9 s. The C module writes the same bytes (``tests/test_csv_kernel.py``): the
digits of most values from exact integer arithmetic (about 35 ns a value), the rest by the C
library's printf (270 ns), without Python objects or the GIL, the rows split over the process's
cores (:func:`formatting_threads`): 0.29 s for that block on one core, 0.19 s on two (loaded
machine). The module is not part of an FMU: the master compiles it with the kernels' compiler
and flags when the build check runs (``kernel_build.ensure_master_kernels``, once per source
version and Python), into the user's cache (``$XDG_CACHE_HOME/ftfc/kernels/``, default
``~/.cache``; ``kernels.cached_module_path``). Without a compiler, or with
``FTFC_KERNELS=python``, results.csv is written by numpy.savetxt; ``FTFC_KERNELS=compiled``
makes a missing module an error.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from types import ModuleType

import numpy as np
from ftfc_fmus.common import kernels

SOURCE = Path(__file__).with_name("csv_text.c")
"""The C source of the ``csv_text`` extension module."""
_state: dict[str, ModuleType | str] = {}
"""The loaded module (key "module"), or why it is not available (a string), once per process."""


def _load() -> ModuleType | str:
    """The compiled module from the cache, or why it is not there."""
    path = kernels.cached_module_path(SOURCE)
    if not path.is_file():
        return f"{path}: not compiled (ftfc build compiles it)"
    return kernels.load_module("csv_text", path)


def row_formatter() -> ModuleType | None:
    """The compiled module if this process uses it (``FTFC_KERNELS``), else None."""
    if kernels.mode() == "python":
        return None
    if "module" not in _state:
        _state["module"] = _load()
    found = _state["module"]
    if isinstance(found, str):
        if kernels.mode() == "compiled":
            raise kernels.KernelUnavailable(found)
        return None
    return found


def formatting_threads() -> int:
    """Threads asked of the C formatting: the cores this process may run on (``csv_text.c``
    caps them at its ``MAX_THREADS``). The file is written when the flight has ended, so the
    other cores are idle unless other processes use them."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def csv_rows(time: np.ndarray, block: np.ndarray) -> bytes:
    """The text of results.csv's rows ``time[i], block[i, :]`` (``%.17g``, comma-separated)."""
    time = np.ascontiguousarray(time, dtype=np.float64)
    block = np.ascontiguousarray(block, dtype=np.float64).reshape(len(time), -1)
    module = row_formatter()
    if module is not None:
        return module.format_rows(time, block, formatting_threads())
    return _savetxt_rows(time, block)


def _savetxt_rows(time: np.ndarray, block: np.ndarray) -> bytes:
    """The same text by numpy.savetxt (the reference and the fallback)."""
    buffer = io.BytesIO()
    np.savetxt(buffer, np.column_stack([time, block]), delimiter=",", fmt="%.17g")
    return buffer.getvalue()
