"""What runs in a worker: one job executed and its result made (:func:`execute_job`, local
processes and Dask alike), and on a Dask worker first the job's transferred files unpacked
and the worker's ftfc checked against the client's (:func:`execute_remote`).

A result is a dict with ``name``, ``ok``, ``wall_time`` and either the job's output or
``error`` (a one-line message), and ``worker`` (where it ran, taken off by the executor).
"""

from __future__ import annotations

import functools
import hashlib
import os
import time
import traceback
from importlib import metadata
from pathlib import Path
from typing import Any

import ftfc_fmus
from ftfc_fmus.common.kernels import cache_root, install_cached_modules

from ..errors import FtfcError
from .transfer import Payload, is_token, unpack

SOURCE_SUFFIXES = (".py", ".toml", ".c", ".h")
"""The files of ftfc and ftfc_fmus that :func:`code_version` hashes: the code, its data and
the compiled kernels' sources."""
JOB_STARTED = "ftfc-job-started"
"""The Dask event topic a worker logs when it starts a job (the client counts restarts)."""


def failed_result(name: str, error: str, wall_time: float = 0.0) -> dict[str, Any]:
    """The result of a job that did not finish: its one-line error."""
    return {"name": name, "ok": False, "error": error, "wall_time": wall_time}


def execute_job(job) -> dict[str, Any]:
    """Run one job (in a worker process); never raises."""
    t0 = time.perf_counter()
    try:
        out = job.execute()
        return {"name": job.name, "ok": True, "wall_time": time.perf_counter() - t0, **out}
    except FtfcError as exc:
        return failed_result(job.name, str(exc), time.perf_counter() - t0)
    except Exception as exc:  # a bug in a job must not kill the campaign: report it
        last = traceback.extract_tb(exc.__traceback__)[-1]
        return failed_result(job.name, f"{type(exc).__name__}: {exc} ({os.path.basename(last.filename)}:{last.lineno})",
                             time.perf_counter() - t0)


def execute_local(job) -> dict[str, Any]:
    """A job in a local worker process: :func:`execute_job`, and the process that ran it."""
    return {**execute_job(job), "worker": f"local process {os.getpid()}"}


@functools.cache
def code_version() -> str:
    """This installation's ftfc: the package version and a hash of the ftfc and ftfc_fmus
    sources (Python files and data), so two checkouts of one version with other code differ."""
    h = hashlib.sha256()
    roots = {"ftfc": Path(__file__).resolve().parents[1], "ftfc_fmus": Path(ftfc_fmus.__file__).resolve().parent}
    for label, root in roots.items():
        for path in sorted(p for p in root.rglob("*") if p.suffix in SOURCE_SUFFIXES and p.is_file()):
            h.update(f"{label}/{path.relative_to(root).as_posix()}\0".encode() + path.read_bytes())
    try:
        version = metadata.version("ftfc")
    except metadata.PackageNotFoundError:
        version = "unknown"
    return f"{version}+{h.hexdigest()[:12]}"


def version_mismatch(worker: str, found: object, expected: str) -> str | None:
    """The one-line complaint about a worker whose ftfc (``found``: its :func:`code_version`,
    or the exception raised asking for it) is not the client's ``expected``; None if it is."""
    if found == expected:
        return None
    if isinstance(found, BaseException):
        return (f"worker {worker} has no usable ftfc ({type(found).__name__}: {found}); install this ftfc "
                f"({expected}) in every worker's environment")
    return f"worker {worker} has ftfc {found}, this client {expected}: install the same ftfc on every worker"


def _dask_worker():
    """The Dask worker running this task (None outside one)."""
    try:
        from distributed import get_worker  # optional dependency: only on a cluster
        return get_worker()
    except (ImportError, ValueError):
        return None


def execute_remote(key: str, job, payloads: dict[str, Payload], expected: str,
                   modules: dict[str, bytes] | None = None) -> dict[str, Any]:
    """A job on a Dask worker: log its start (``JOB_STARTED``, the task ``key``), check the
    worker's ftfc against the client's ``expected``, put the client's compiled master modules
    (``modules``: ``kernels.cached_master_modules``) into the worker's cache where they are
    missing, so that both run the same code, unpack the transferred files (tokens to local
    paths, :func:`ftfc.study.transfer.unpack`), run it; in the result every local path of a
    transferred file reads as its token again (the client maps tokens to its paths)."""
    worker = _dask_worker()
    address = worker.address if worker is not None else f"process {os.getpid()}"
    if worker is not None:
        worker.log_event(JOB_STARTED, {"key": key, "name": job.name, "worker": address})
    problem = version_mismatch(address, code_version(), expected)
    if problem:
        return {**failed_result(job.name, problem), "worker": address}
    try:
        install_cached_modules(modules or {})
    except OSError as exc:
        return {**failed_result(job.name, f"{address}: cannot store the compiled modules in {cache_root()} "
                                          f"({exc})"), "worker": address}
    landed: dict[str, str] = {}
    try:
        local = job.moved(lambda path: landed.setdefault(path, unpack(path, payloads[path])) if is_token(path)
                          else path)
    except (FtfcError, OSError) as exc:
        return {**failed_result(job.name, f"{address}: cannot unpack the job's files ({exc})"), "worker": address}
    result = execute_job(local)
    return {**replace_paths(result, {path: token for token, path in landed.items()}), "worker": address}


def replace_paths(value: Any, mapping: dict[str, str]) -> Any:
    """``value`` with every string that starts with a key of ``mapping`` starting with its
    value instead (dicts and lists walked; other values, arrays too, kept as they are)."""
    if not mapping:
        return value
    if isinstance(value, str):
        for old, new in mapping.items():
            if value.startswith(old):
                return new + value[len(old):]
        return value
    if isinstance(value, dict):
        return {k: replace_paths(v, mapping) for k, v in value.items()}
    if isinstance(value, list):
        return [replace_paths(v, mapping) for v in value]
    return value
