"""Parallel execution of the study's jobs: local processes (default) or a Dask cluster, chosen
in one place (:func:`make_executor`; :func:`executor_for` for "the caller's, else a new one")
for the campaign and the detection study alike.

A job is one of the dataclasses of ``ftfc.study.jobs`` (or the detection study's), executed
in a worker by ``ftfc.study.worker``; the result is a dict with ``name``, ``ok``,
``wall_time`` and either the job's output or ``error`` (a one-line message). A failed job
never stops the others. Each executor keeps where every job ran (:meth:`Executor.where_lines`).

Local processes share the client's folders: a job reads its files and writes its output
folder itself, as a single process would. A Dask cluster may not (workers on other machines):
there a job carries what it reads by content (``ftfc.study.transfer``: the FMU folder, result
files, an SSP; each sent once per executor, cached on each worker in its temporary folder),
its scenario by value, and returns its output, which the client alone writes (the job's
``write_returned``). Every worker's ftfc is checked against the client's.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ftfc_fmus.common.kernels import cached_master_modules

from ..errors import FtfcError
from .jobs import Job
from .transfer import pack, stat_signature
from .worker import (
    JOB_STARTED,
    code_version,
    execute_job,
    execute_local,
    execute_remote,
    failed_result,
    replace_paths,
    version_mismatch,
)

__all__ = ["DaskExecutor", "Executor", "LocalExecutor", "execute_job", "executor_for", "make_executor", "run_jobs"]


class Executor:
    """Submit jobs, get their results as they finish; remembers where each ran."""

    workers: int = 1

    def __init__(self) -> None:
        self.ran_on: dict[str, str] = {}
        """Job name: the worker that returned its result."""

    def submit(self, job: Job) -> Future:  # pragma: no cover - interface
        raise NotImplementedError

    def wait_any(self, futures: list) -> tuple[list, list]:  # pragma: no cover - interface
        raise NotImplementedError

    def result(self, future) -> dict[str, Any]:
        """The finished job's result (where it ran taken off and remembered)."""
        return self._record(future.result())

    def retried(self) -> dict[str, list[str]]:
        """Jobs started again after their worker was lost: name, the workers in start order."""
        return {}

    def where_lines(self) -> list[str]:
        """How many jobs ran where, and which were retried after a lost worker (one line each)."""
        counts = Counter(self.ran_on.values())
        lines = [f"jobs by worker: {', '.join(f'{w} {n}' for w, n in sorted(counts.items())) or 'none'}"]
        retried = self.retried()
        if retried:
            lines.append("retried after a lost worker: " + ", ".join(
                f"{name} (started on {', '.join(ws)}; done on {self.ran_on.get(name, 'none')})"
                for name, ws in sorted(retried.items())))
        return lines

    def _record(self, res: dict[str, Any]) -> dict[str, Any]:
        self.ran_on[res["name"]] = res.pop("worker", "unknown")
        return res

    def close(self) -> None:
        pass

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LocalExecutor(Executor):
    """A pool of ``workers`` local processes (fork on Linux: no re-import per job)."""

    def __init__(self, workers: int | None = None) -> None:
        super().__init__()
        self.workers = workers or os.cpu_count() or 1
        if self.workers < 1:
            raise FtfcError(f"--workers {workers}: must be at least 1")
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self.pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context(method))

    def submit(self, job: Job) -> Future:
        return self.pool.submit(execute_local, job)

    def wait_any(self, futures):
        done, pending = wait(futures, return_when=FIRST_COMPLETED)
        return list(done), list(pending)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


VERSION_EXPRESSION = "__import__('ftfc.study.worker', fromlist=['code_version']).code_version()"
"""Evaluated on each worker (by the builtin eval, so a worker without ftfc can still answer)."""


def check_workers(client, expected: str) -> None:
    """Every worker of ``client`` runs the client's ftfc (``expected``), else a one-line
    FtfcError naming the first worker that does not and the version it has."""
    found = client.run(eval, VERSION_EXPRESSION, on_error="return")
    problems = [p for w, v in sorted(found.items()) if (p := version_mismatch(w, v, expected))]
    if problems:
        more = f" (and {len(problems) - 1} more worker(s))" if len(problems) > 1 else ""
        raise FtfcError(problems[0] + more)


class DaskExecutor(Executor):
    """Jobs on a Dask distributed cluster (``--scheduler ADDRESS``, or a given
    ``distributed.Client``) whose workers need share no folder with the client: files go by
    content (each packed and scattered once, ``_ship``), output comes back to the client."""

    def __init__(self, address: str | None = None, client=None) -> None:
        super().__init__()
        try:    # dask is an optional dependency (ftfc[dask])
            from distributed import Client
        except ImportError:
            raise FtfcError("--scheduler needs dask: pip install 'ftfc[dask]'") from None
        self._own = client is None
        if client is None:
            try:
                client = Client(address, timeout=10)
            except OSError as exc:
                raise FtfcError(f"--scheduler {address}: cannot connect ({exc})") from None
        self.client = client
        self.version = code_version()
        try:
            check_workers(client, self.version)
        except FtfcError:
            self.close()
            raise
        self.workers = len(client.scheduler_info().get("workers", {})) or 1
        self._modules: tuple[Any] | None = None
        """(the future of this process's compiled master modules, or None: there are none), once
        scattered (``_modules_future``); None: to be scattered at the next submit."""
        self._packed: dict[str, tuple[tuple, str, Any]] = {}
        """Resolved path: (its stat signature, token, the scattered bytes' future)."""
        self._jobs: dict[str, tuple[Job, dict[str, str], bool]] = {}
        """Task key: (the job as given, token -> the client's path, whether it returns output)."""
        self._keys: set[str] = set()
        """Every task key this executor submitted (the cluster's events name others' too)."""
        self._resubmitted: dict[str, str] = {}
        """Task key of a job submitted again after the cluster cancelled it -> the job's name."""
        self._earlier: dict[str, str] = {}
        """Task key of a job submitted again -> the key of the cancelled first attempt."""

    def submit(self, job: Job):
        key = f"ftfc-{job.name}-{time.time_ns()}"
        self._keys.add(key)
        paths: dict[str, str] = {}
        payloads: dict[str, Any] = {}

        def ship(path: str) -> str:
            token, future = self._ship(path)
            paths[token], payloads[token] = str(Path(path)), future
            return token

        try:
            remote = job.moved(ship) if hasattr(job, "moved") else job
        except FtfcError as exc:
            return self.client.submit(failed_result, job.name, str(exc), key=key, pure=False)
        detached = remote.detached() if hasattr(remote, "detached") else None
        self._jobs[key] = (job, paths, detached is not None)
        return self.client.submit(execute_remote, key, detached or remote, payloads, self.version,
                                  self._modules_future(), key=key, pure=False)

    def _modules_future(self):
        """This process's compiled master modules (``kernels.cached_master_modules``) on every
        worker, as one future (None: there are none), scattered once and again after a lost
        worker (as the shipped files)."""
        if self._modules is None:
            modules, future = cached_master_modules(), None
            if modules:
                digest = hashlib.sha256(b"".join(n.encode() + data for n, data in sorted(modules.items())))
                name = f"ftfc-modules-{digest.hexdigest()[:16]}"
                future = self.client.scatter({name: modules}, hash=False, broadcast=True)[name]
            self._modules = (future,)
        return self._modules[0]

    def _ship(self, path: str) -> tuple[str, Any]:
        """The token of a file or folder and the future of its bytes on the cluster (packed and
        scattered again only when it changed)."""
        resolved = Path(path).resolve()
        try:
            signature = stat_signature(resolved)
        except OSError:
            raise FtfcError(f"{path}: no such file or folder to send to the workers") from None
        known = self._packed.get(str(resolved))
        if known is not None and known[0] == signature:
            return known[1], known[2]
        packed = pack(resolved)
        name = f"ftfc-file-{packed.digest}"
        # on every worker: a worker lost later must not take the only copy with it
        future = self.client.scatter({name: packed.payload}, hash=False, broadcast=True)[name]
        self._packed[str(resolved)] = (signature, packed.token, future)
        return packed.token, future

    def wait_any(self, futures):
        from distributed import wait as dwait  # optional dependency: only with a cluster
        from distributed.client import FuturesCancelledError

        while True:
            try:
                res = dwait(futures, return_when="FIRST_COMPLETED")
                return list(res.done), list(res.not_done)
            except FuturesCancelledError:
                futures = self._resubmit_cancelled(futures)
                stuck = [f for f in futures if f.cancelled()]      # cancelled again: failed results
                if stuck:
                    return stuck, [f for f in futures if not f.cancelled()]

    def _resubmit_cancelled(self, futures: list) -> list:
        """The futures with each one the cluster cancelled (its task forgotten when a worker
        was lost with data it needed) submitted again, once per job, with its files scattered
        afresh; a job cancelled a second time stays cancelled (its result is a failure)."""
        out = []
        for future in futures:
            entry = self._jobs.get(future.key)
            if not future.cancelled() or entry is None or entry[0].name in self._resubmitted.values():
                out.append(future)
                continue
            self._packed = {}          # a lost worker may have held the only copy: scatter again
            self._modules = None
            del self._jobs[future.key]
            new = self.submit(entry[0])
            self._resubmitted[new.key] = entry[0].name
            self._earlier[new.key] = future.key
            out.append(new)
        return out

    def result(self, future) -> dict[str, Any]:
        """The job's result with the client's paths in it; its returned output written by the
        client (``write_returned``); a lost job (its workers died) a failed result."""
        job, paths, returns = self._jobs.pop(future.key, (None, {}, False))
        name = job.name if job is not None else str(future.key)
        try:
            res = replace_paths(future.result(), paths)
        except Exception as exc:  # KilledWorker, a job that cannot be unpickled there, ...
            res = failed_result(name, f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
        if res["ok"] and returns:
            try:
                job.write_returned(res)
            except FtfcError as exc:
                res = {**failed_result(name, str(exc), res["wall_time"]), "worker": res.get("worker")}
        return self._record(res)

    def retried(self) -> dict[str, list[str]]:
        starts: dict[str, list[dict]] = defaultdict(list)
        for _, msg in self.client.get_events(JOB_STARTED):
            starts[msg["key"]].append(msg)
        for new, old in self._earlier.items():       # a job submitted again: one history
            starts[old] = starts.pop(old, []) + starts.pop(new, [])
        return {msgs[0]["name"]: [m["worker"] for m in msgs] for msgs in starts.values()
                if len(msgs) > 1 and msgs[0]["key"] in self._keys}

    def close(self) -> None:
        self._packed = {}
        if self._own:
            self.client.close()


def make_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor of a study: a Dask cluster at ``scheduler`` (``tcp://host:8786``), else
    ``workers`` local processes (None: one per core)."""
    return DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)


@contextmanager
def executor_for(executor: Executor | None, workers: int | None = None,
                 scheduler: str | None = None) -> Iterator[Executor]:
    """``executor`` when given (left open: its owner closes it), else a new one of
    :func:`make_executor`, closed on leaving the block."""
    if executor is not None:
        yield executor
        return
    with make_executor(workers, scheduler) as own:
        yield own


def run_jobs(executor: Executor, jobs: list[Job], on_result: Callable[[dict], list[Job] | None] | None = None,
             ) -> list[dict[str, Any]]:
    """Run ``jobs``; ``on_result(result)`` is called as each finishes and may return further
    jobs to submit (dependencies: e.g. INDI after the ANDI identification run)."""
    futures = [executor.submit(j) for j in jobs]
    results = []
    while futures:
        done, futures = executor.wait_any(futures)
        for f in done:
            res = executor.result(f)
            results.append(res)
            more = on_result(res) if on_result else None
            for job in more or []:
                futures.append(executor.submit(job))
    return results
