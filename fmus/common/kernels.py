"""The compiled-kernel switch: which FMUs run a compiled kernel, and the fallback to Python.

A model that has a compiled kernel keeps its pure-Python code as the reference and the
fallback. ``ftfc build`` compiles each kernel's C source (``<name>.c`` beside the model, a
CPython extension module) and bundles the module in the FMU; an FMU runs it when

* the environment variable ``FTFC_KERNELS`` is not ``python`` (``auto``, the default, or
  ``compiled``: then a missing kernel is an error instead of the quiet fallback),
* the FMU's parameter ``compiled`` is true (the default),
* the module imports (it is missing when the FMU was built without a compiler or is run by
  another Python version than the one that built it), and
* the model implements only what the kernel implements (each model's own check).

Otherwise the pure-Python model runs: the reference flights, bit for bit.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import os
import struct
import sys
import sysconfig
import tempfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import fields
from pathlib import Path
from types import ModuleType

ENVIRONMENT_VARIABLE = "FTFC_KERNELS"
"""python: the pure-Python models everywhere; auto (default): compiled where available;
compiled: compiled where the model has a kernel, an error when it is unavailable."""
MODES = ("auto", "python", "compiled")
KERNEL_FLAGS = ("-O2", "-fPIC", "-shared", "-fno-fast-math", "-ffp-contract=off", "-fno-strict-aliasing")
"""Compiler flags of the kernels: optimized, but no fast-math and no FMA contraction (so the
C doubles are CPython's float results bit for bit); no -march=native (the FMU moves)."""
CACHED_KERNELS = ("identifier/identifier_kernel.c",)
"""The model kernels the master process runs itself (offline re-identification, under
``ftfc_fmus``), compiled by the build check into the user's cache (``cached_module_path``)."""
PARAMETER = "compiled"
"""The FMU parameter (Boolean, default true) that selects the compiled kernel of one instance."""
PARAMETER_TEXT = (f"run the compiled kernel bundled in the FMU where it implements the configuration "
                  f"(false: the pure-Python model; env {ENVIRONMENT_VARIABLE}=python: false everywhere)")


class KernelUnavailable(RuntimeError):
    """A compiled kernel was required (``FTFC_KERNELS=compiled``) but cannot run."""


def mode() -> str:
    """The kernel mode of this process, from ``FTFC_KERNELS`` (default auto)."""
    value = os.environ.get(ENVIRONMENT_VARIABLE, "auto").strip().lower() or "auto"
    if value not in MODES:
        raise ValueError(f"{ENVIRONMENT_VARIABLE}={value}: must be one of {', '.join(MODES)}")
    return value


def import_kernel(package: str, name: str) -> ModuleType | str:
    """The compiled module ``package.name``, or why it does not import. Called when the
    model's module is imported (not per instance): an FMU's package is imported from the
    folder its first instance was extracted to, which the importer may delete later. Where
    the package has no built module (the installed ``ftfc_fmus`` of the master process),
    the one the build check compiled into the cache is loaded (``cached_module_path``)."""
    try:
        return importlib.import_module(f".{name}", package)
    except ImportError as exc:
        missing = f"{package}.{name}: compiled kernel not available ({exc})"
    if package.partition(".")[0] != "ftfc_fmus":      # an FMU's bundle: only what it was built with
        return missing
    source = Path(importlib.import_module(package).__file__).parent / f"{name}.c"
    path = cached_module_path(source) if source.is_file() else None
    if path is None or not path.is_file():
        return missing
    return load_module(f"{package}.{name}", path)


def cache_root() -> Path:
    """The user's cache of compiled modules: ``$XDG_CACHE_HOME/ftfc/kernels`` (default
    ``~/.cache``)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ftfc" / "kernels"


def cached_module_path(source: Path, glue: Path | None = None) -> Path:
    """Where the build check keeps the module compiled from C ``source`` (with kernel_glue.h
    and ``KERNEL_FLAGS``; a folder per version of the three, and this Python's suffix)."""
    glue = glue or Path(__file__).with_name("kernel_glue.h")
    digest = hashlib.sha256(source.read_bytes() + glue.read_bytes() + " ".join(KERNEL_FLAGS).encode())
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    return cache_root() / f"{source.stem}-{digest.hexdigest()[:16]}" / f"{source.stem}{suffix}"


def master_cached_paths() -> dict[str, Path]:
    """Where this installation's cache holds each module of :data:`CACHED_KERNELS`: by the
    path relative to :func:`cache_root` (the folder names carry the sources' hash)."""
    root = Path(__file__).resolve().parents[1]
    paths = (cached_module_path(root / k) for k in CACHED_KERNELS)
    return {p.relative_to(cache_root()).as_posix(): p for p in paths}


def cached_master_modules() -> dict[str, bytes]:
    """The bytes of each module of :data:`CACHED_KERNELS` this process finds in its cache, by
    relative path (none with ``FTFC_KERNELS=python``): what a Dask client sends its workers,
    so that their offline re-identification runs the client's compiled code
    (:func:`install_cached_modules`)."""
    if mode() == "python":
        return {}
    return {name: path.read_bytes() for name, path in master_cached_paths().items() if path.is_file()}


def install_cached_modules(modules: Mapping[str, bytes]) -> list[str]:
    """Put each of ``modules`` (:func:`cached_master_modules` of another process) into this
    process's cache where this installation would look for it and it is missing (a module
    of other sources has another name and is left out); the names written. Each is written
    beside its place and moved into it, so processes racing for one place cannot see half a
    module."""
    written = []
    for name, path in master_cached_paths().items():
        if name not in modules or path.is_file():
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, delete=False) as tmp:
            tmp.write(modules[name])
        os.replace(tmp.name, path)
        written.append(name)
    return written


def load_module(name: str, path: Path) -> ModuleType | str:
    """The extension module at ``path`` imported as ``name``, or why it does not load."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except ImportError as exc:
        return f"{path}: does not load ({exc})"
    return module


def select_kernel(kernel: ModuleType | str, enabled: bool = True) -> ModuleType | None:
    """``kernel`` (an ``import_kernel`` result) if this instance runs it, else None:
    disabled (``enabled`` false or ``FTFC_KERNELS=python``) or unavailable (then an error
    in mode compiled)."""
    selected = mode()
    if selected == "python" or not enabled:
        return None
    if isinstance(kernel, str):
        if selected == "compiled":
            raise KernelUnavailable(kernel)
        return None
    return kernel


def bind_step(law, kernel: ModuleType | str, enabled: bool, reason: Callable[[object], str | None],
              parameters: Callable[[object], bytes], what: str):
    """``law`` with its ``step`` bound to ``kernel.step(parameters(law), law, ...)`` when the
    kernel is selected (``select_kernel``) and implements it (``reason(law)`` None), else
    unchanged; in mode compiled a law the kernel does not implement is an error (``what``
    names it). The laws' kernels share this (``controller.compiled``, ``h2_compiled``,
    ``rfcs_compiled``)."""
    selected = implementing_kernel(law, kernel, enabled, reason, what)
    if selected is not None:
        law.step = functools.partial(selected.step, parameters(law), law)
    return law


def implementing_kernel(obj, kernel: ModuleType | str, enabled: bool, reason: Callable[[object], str | None],
                        what: str) -> ModuleType | None:
    """``kernel`` if it is selected (``select_kernel``) and implements ``obj`` (``reason(obj)``
    None), else None; in mode compiled an ``obj`` the kernel does not implement is an error
    (``what`` names it). The models' wrappers and :func:`bind_step` share this."""
    selected = select_kernel(kernel, enabled)
    if selected is None:
        return None
    why = reason(obj)
    unsupported(why, what)
    return selected if why is None else None


def shape_reason(obj: object, kind: type, attributes: frozenset[str], what: str = "model") -> str | None:
    """Why ``obj`` is not the object a kernel restates (None: it is): another type than
    ``kind``, or instance attributes beyond ``attributes`` (something the kernel would not see)."""
    if type(obj) is not kind:
        return f"{what} type {type(obj).__name__}"
    extra = set(vars(obj)) - attributes
    if extra:
        return f"{what} attributes {', '.join(sorted(extra))}"
    return None


def configuration_reason(configs: Iterable[object], expected: Mapping[type, Iterable[str]]) -> str | None:
    """Why one of the dataclass instances ``configs`` is not a configuration a kernel restates
    (None: each is): a type ``expected`` does not list (type: its field names, in any order),
    or fields other than those listed (a new option the kernel would not see)."""
    for config in configs:
        names = expected.get(type(config))
        if names is None or {f.name for f in fields(config)} != set(names):
            return f"configuration {type(config).__name__}"
    return None


def float_sum_reason() -> str | None:
    """Why a kernel that restates the builtin ``sum`` of floats cannot run here (None: it can):
    from CPython 3.12 ``sum()`` of floats is compensated, and the kernels restate 3.11's plain
    left-to-right sum."""
    if sys.version_info >= (3, 12):
        return "Python 3.12 or later (sum() of floats is compensated; the kernel restates 3.11's sum)"
    return None


def unsupported(reason: str | None, what: str) -> None:
    """In mode compiled, a model the kernel does not implement is an error (``reason``)."""
    if reason is not None and mode() == "compiled":
        raise KernelUnavailable(f"{what}: the compiled kernel does not implement this model ({reason})")


def source_fingerprint(*modules: ModuleType) -> str | None:
    """sha256 of the source files of ``modules`` (the Python code a kernel restates), or None
    when one cannot be read. Whole files, read once: ``inspect.getsource`` of the functions
    alone took 21 ms, a cost every process that loads the FMU would pay."""
    h = hashlib.sha256()
    try:
        for module in modules:
            h.update(Path(module.__file__).read_bytes())
    except (OSError, TypeError):
        return None
    return h.hexdigest()


def pack_parameters(values: Iterable[float]) -> bytes:
    """A kernel's parameter block: ``values`` as doubles (bools and ints as their floats), the
    bytes kernel_glue.h's ``parameter_block`` reads."""
    block = [float(v) for v in values]
    return struct.pack(f"{len(block)}d", *block)


def isa_parameters() -> list[float]:
    """The seven ISA constants of ``common.atmosphere`` in the order of kernel_glue.h's
    ``isa_density`` (which every kernel that needs the air density calls on its block)."""
    from . import atmosphere

    a = atmosphere
    return [a.RHO0, a.LAPSE_TROPOSPHERE, a.T0, a._EXPONENT, a.H_TROPOPAUSE, a.RHO_TROPOPAUSE,
            -a.G0 / (a.R * a.T_TROPOPAUSE)]

