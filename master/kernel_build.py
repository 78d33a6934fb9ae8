"""Compiling a C kernel into a CPython extension module (the FMUs' kernels, ``ftfc.build``,
and the master's CSV rows, ``ftfc.csv_kernel``): the machine's C compiler (``CC``, default
cc) with the flags that keep the floating point CPython's."""

from __future__ import annotations

import os
import shlex
import subprocess
import sysconfig
import tempfile
from pathlib import Path

import ftfc_fmus
from ftfc_fmus.common.kernels import CACHED_KERNELS, KERNEL_FLAGS, cached_module_path, mode

FMUS_ROOT = Path(ftfc_fmus.__file__).resolve().parent
FMUS_COMMON = FMUS_ROOT / "common"
"""The folder of ``kernel_glue.h``, the kernels' shared C helpers."""


class KernelBuildError(RuntimeError):
    """A kernel's C source did not compile (no compiler, no Python headers, an error)."""


def compile_kernel(source: Path, dest_dir: Path, glue: Path | None = None) -> Path:
    """Compile the kernel ``source`` (``<name>.c``) into the extension module
    ``dest_dir/<name><EXT_SUFFIX>``; return its path (``KernelBuildError`` on failure).
    ``glue``: the folder of ``kernel_glue.h`` (default: ftfc_fmus/common)."""
    compiler = shlex.split(os.environ.get("CC") or "cc")
    target = Path(dest_dir) / f"{source.stem}{sysconfig.get_config_var('EXT_SUFFIX') or '.so'}"
    includes = [f"-I{sysconfig.get_paths()['include']}", f"-I{glue or FMUS_COMMON}"]
    command = [*compiler, *KERNEL_FLAGS, *includes, str(source), "-o", str(target), "-lm"]
    try:
        done = subprocess.run(command, capture_output=True, text=True)
    except OSError as exc:
        raise KernelBuildError(f"{source.name}: compiler {compiler[0]} not found ({exc})") from None
    if done.returncode != 0:
        first = (done.stderr.strip().splitlines() or ["no message"])[0]
        raise KernelBuildError(f"{source.name}: {compiler[0]} failed: {first}")
    return target


def ensure_cached(source: Path, log=print) -> Path | None:
    """Compile ``source`` into the user's cache (``kernels.cached_module_path``) unless it
    is there; the module's path, or None (with one log line) when it does not compile. Two
    processes may race: each compiles in a folder of its own and moves its module into place."""
    target = cached_module_path(source)
    if target.is_file():
        return target
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            os.replace(compile_kernel(source, Path(tmp)), target)
    except (KernelBuildError, OSError) as exc:
        log(f"{source.name}: {exc}: the master runs the Python code instead")
        return None
    return target


def ensure_master_kernels(log=print) -> None:
    """The modules the master process runs itself, compiled into the cache (the build check,
    unless ``FTFC_KERNELS=python``): the CSV rows and ``kernels.CACHED_KERNELS``."""
    if mode() == "python":
        return
    for source in (Path(__file__).with_name("csv_text.c"), *(FMUS_ROOT / k for k in CACHED_KERNELS)):
        ensure_cached(source, log)

