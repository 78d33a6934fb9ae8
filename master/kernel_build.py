"""Compiling a C kernel into a CPython extension module (the FMUs' kernels, ``ftfc.build``,
and the master's CSV rows, ``ftfc.csv_kernel``): the machine's C compiler (``CC``, default
cc) with the flags that keep the floating point CPython's."""

from __future__ import annotations

import os
import shlex
import subprocess
import sysconfig
from pathlib import Path

import ftfc_fmus

FMUS_COMMON = Path(ftfc_fmus.__file__).resolve().parent / "common"
"""The folder of ``kernel_glue.h``, the kernels' shared C helpers."""


KERNEL_FLAGS = ("-O2", "-fPIC", "-shared", "-fno-fast-math", "-ffp-contract=off", "-fno-strict-aliasing")
"""Compiler flags of the kernels: optimized, but no fast-math and no FMA contraction (so the
C doubles are CPython's float results bit for bit); no -march=native (the FMU moves)."""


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
