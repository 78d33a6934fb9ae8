"""results.csv's row text in C (``csv_text.c``), compiled once per machine into the user's
cache folder, with ``numpy.savetxt`` (the same bytes) as the fallback.

Formatting the validation flight's 30001 rows of 153 values with numpy.savetxt's ``%.17g``
took 1.7 s of its 5.9 s; the C loop calls the function Python's ``%`` calls for each value
(``PyOS_double_to_string``) without the Python objects, the same bytes
(``tests/test_csv_kernel.py``) in 1.3 s. The module is not part of an FMU: the master compiles it with the
kernels' compiler and flags (``ftfc.kernel_build.compile_kernel``) when the build check runs
(``ensure_built``, once per source version and Python), into
``$XDG_CACHE_HOME/ftfc/kernels/<source hash>/`` (default ``~/.cache``). Without a compiler,
or with ``FTFC_KERNELS=python``, results.csv is written by numpy.savetxt;
``FTFC_KERNELS=compiled`` makes a missing module an error.
"""

from __future__ import annotations

import hashlib
import importlib.util
import io
import os
import sysconfig
import tempfile
from pathlib import Path
from types import ModuleType

import numpy as np
from ftfc_fmus.common import kernels

from .kernel_build import KERNEL_FLAGS, KernelBuildError, compile_kernel

SOURCE = Path(__file__).with_name("csv_text.c")
"""The C source of the ``csv_text`` extension module."""
_state: dict[str, ModuleType | str] = {}
"""The loaded module (key "module"), or why it is not available (a string), once per process."""


def cache_folder() -> Path:
    """The folder of this source version's compiled module (module text)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    tag = hashlib.sha256(SOURCE.read_bytes() + " ".join(KERNEL_FLAGS).encode()).hexdigest()[:16]
    return base / "ftfc" / "kernels" / f"csv_text-{tag}"


def module_path() -> Path:
    """The compiled module's path for this source and this Python."""
    return cache_folder() / f"csv_text{sysconfig.get_config_var('EXT_SUFFIX') or '.so'}"


def ensure_built(log=print) -> Path | None:
    """Compile the module into the cache unless it is there; its path, or None (with one log
    line) when it cannot be compiled. Two processes may race: each compiles into a folder
    of its own and moves the module into place."""
    target = module_path()
    if target.is_file() or kernels.mode() == "python":
        return target if target.is_file() else None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            os.replace(compile_kernel(SOURCE, Path(tmp)), target)
    except (KernelBuildError, OSError) as exc:
        log(f"{SOURCE.name}: {exc}: results.csv is written by numpy.savetxt")
        return None
    return target


def _load() -> ModuleType | str:
    """The compiled module from the cache, or why it is not there."""
    path = module_path()
    if not path.is_file():
        return f"{path}: not compiled (ftfc build compiles it)"
    spec = importlib.util.spec_from_file_location("csv_text", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except ImportError as exc:
        return f"{path}: does not load ({exc})"
    return module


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


def csv_rows(time: np.ndarray, block: np.ndarray) -> bytes:
    """The text of results.csv's rows ``time[i], block[i, :]`` (``%.17g``, comma-separated)."""
    time = np.ascontiguousarray(time, dtype=np.float64)
    block = np.ascontiguousarray(block, dtype=np.float64).reshape(len(time), -1)
    module = row_formatter()
    if module is not None:
        return module.format_rows(time, block)
    return _savetxt_rows(time, block)


def _savetxt_rows(time: np.ndarray, block: np.ndarray) -> bytes:
    """The same text by numpy.savetxt (the reference and the fallback)."""
    buffer = io.BytesIO()
    np.savetxt(buffer, np.column_stack([time, block]), delimiter=",", fmt="%.17g")
    return buffer.getvalue()
