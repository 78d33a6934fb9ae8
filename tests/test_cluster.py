"""Studies on a real Dask cluster whose workers share no folder with the campaign.

A scheduler and two workers are started as separate processes (``python -m dask scheduler``,
``python -m dask worker``) in a private mount namespace (``unshare --mount``) where the
campaign's folders (pytest's temporary folder: FMUs, scenarios, outputs) and the project's
build folder are empty tmpfs mounts, with their own working and temporary folder. A shortened
campaign (with the turbulence stage, a Monte Carlo run and the detection study) run there
gives the same tables and byte-identical results files as on local processes; a worker
killed in the middle of a campaign costs only its jobs, retried on the other worker. Needs
root and a permitted ``unshare --mount`` (plain Debian CI as root); skipped with the reason
elsewhere. The transfer and the version check are also tested without a cluster.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from ftfc.errors import FtfcError
from ftfc.results import find_results, read_results
from ftfc.study.campaign import (
    CampaignSettings,
    DetectionSettings,
    TurbulenceSettings,
    run_campaign,
)
from ftfc.study.executor import VERSION_EXPRESSION, check_workers
from ftfc.study.transfer import pack, unpack
from ftfc.study.worker import JOB_STARTED, code_version
from ftfc_fmus.common import kernels

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
WORKERS = 2
MAIN_RUNS = ("PI-nominal", "PI-failure", "ANDI-nominal", "ANDI-failure")
"""The runs of stage 3 of the short campaign: the first to finish starts the kill."""


# ---------------------------------------------------------------- without a cluster
def test_a_packed_folder_unpacks_once_into_the_cache_and_its_hash_follows_its_contents(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path / "worker-tmp"))
    (tmp_path / "worker-tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", None)       # gettempdir() reads TMPDIR again
    src = tmp_path / "fmus"
    src.mkdir()
    (src / "A.fmu").write_bytes(b"one")
    (src / "B.fmu").write_bytes(b"two")
    packed = pack(src)
    local = Path(unpack(packed.token, packed.payload))
    assert local.is_relative_to(tmp_path / "worker-tmp") and local.name == "fmus"
    assert {p.name: p.read_bytes() for p in local.iterdir()} == {"A.fmu": b"one", "B.fmu": b"two"}
    assert unpack(packed.token, {"A.fmu": b"not read again"}) == str(local)   # cached by hash
    (src / "B.fmu").write_bytes(b"three")
    assert pack(src).digest != packed.digest
    with pytest.raises(FtfcError, match="do not match their hash"):
        unpack(pack(src).token, {"A.fmu": b"tampered"})


def test_a_worker_without_ftfc_or_with_another_is_named_in_one_line():
    class Client:       # what distributed.Client.run(..., on_error="return") gives
        def __init__(self, found):
            self.found = found

        def run(self, function, expression, on_error):
            assert function is eval and on_error == "return"
            return self.found

    ok = code_version()
    assert eval(VERSION_EXPRESSION) == ok
    check_workers(Client({"tcp://10.0.0.1:1": ok}), ok)
    with pytest.raises(FtfcError, match=r"^worker tcp://b:2 has no usable ftfc \(ModuleNotFoundError: No module "):
        check_workers(Client({"tcp://a:1": ok, "tcp://b:2": ModuleNotFoundError("No module named 'ftfc'")}), ok)
    with pytest.raises(FtfcError, match=r"^worker tcp://a:1 has ftfc 0\.0\.9\+abc, this client .* \(and 1 more"):
        check_workers(Client({"tcp://a:1": "0.0.9+abc", "tcp://b:2": "0.1.0+def"}), ok)


# ---------------------------------------------------------------- the cluster
def _namespace_problem() -> str | None:
    """Why workers cannot be started in a private mount namespace here (None: they can)."""
    if os.geteuid() != 0:
        return "needs root: the workers run in a private mount namespace (unshare --mount)"
    if shutil.which("unshare") is None or shutil.which("mount") is None:
        return "needs unshare and mount (util-linux)"
    probe = subprocess.run(["unshare", "--mount", "--propagation", "private", "true"], capture_output=True, text=True)
    if probe.returncode:
        return f"unshare --mount is not permitted here: {probe.stderr.strip()}"
    return None


def _cluster_script(hidden: list[Path], workdir: Path) -> str:
    """The shell script run in the namespace: hide ``hidden``, start the scheduler and workers."""
    q = shlex.quote
    dask = f"{q(sys.executable)} -m dask"
    file = q(str(workdir / "scheduler.json"))
    lines = [f"mount -t tmpfs -o size=1m ftfc-hidden {q(str(p))}" for p in hidden]
    lines += [f"cd {q(str(workdir))}",
              f"{dask} scheduler --host 127.0.0.1 --port 0 --no-dashboard --scheduler-file {file} &"]
    lines += [f"{dask} worker --scheduler-file {file} --name w{i} --nthreads 1 --no-nanny --no-dashboard "
              f"--memory-limit 0 --local-directory {q(str(workdir / f'w{i}'))} &" for i in range(WORKERS)]
    return "set -e\n" + "\n".join(lines) + "\nwait\n"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A client of a scheduler and ``WORKERS`` workers that cannot see pytest's temporary
    folder or the project's build folder, with their own working and temporary folders."""
    problem = _namespace_problem()
    if problem:
        pytest.skip(problem)
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed (pip install dask)")
    workdir = Path(tempfile.mkdtemp(prefix="ftfc-cluster-"))
    (workdir / "tmp").mkdir()
    hidden = [tmp_path_factory.getbasetemp()] + [p for p in (ROOT / "build",) if p.is_dir()]
    env = {**os.environ, "TMPDIR": str(workdir / "tmp"), "HOME": str(workdir), "XDG_CACHE_HOME": str(workdir / "cache"),
           "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
    with open(workdir / "cluster.log", "w") as log:
        proc = subprocess.Popen(["unshare", "--mount", "--propagation", "private", "bash", "-c",
                                 _cluster_script(hidden, workdir)], env=env, cwd=workdir, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
    client = None
    try:
        deadline = time.monotonic() + 60
        while not (workdir / "scheduler.json").exists():
            assert proc.poll() is None and time.monotonic() < deadline, (workdir / "cluster.log").read_text()
            time.sleep(0.1)
        client = distributed.Client(scheduler_file=str(workdir / "scheduler.json"), timeout=30)
        client.wait_for_workers(WORKERS, timeout=60)
        yield client, workdir
    finally:
        if client is not None:
            client.close()
        _end_group(proc)
        shutil.rmtree(workdir, ignore_errors=True)


def _end_group(proc: subprocess.Popen) -> None:
    """End the process group ``proc`` leads (the namespace's shell, scheduler and workers):
    SIGTERM, then SIGKILL for any member still there after 10 s (a worker whose scheduler
    went first may hang trying to reach it)."""
    os.killpg(proc.pid, signal.SIGTERM)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        proc.poll()
        time.sleep(0.1)
    else:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.fixture(scope="module")
def inputs(fmu_dir, tmp_path_factory) -> Path:
    """The campaign's FMUs and scenarios, copied into a folder only the client can see."""
    folder = tmp_path_factory.mktemp("inputs")
    shutil.copytree(fmu_dir, folder / "fmus")
    for name in ("short_failure.toml", "short_nominal.toml"):
        shutil.copy(DATA / name, folder / name)
    return folder


def _settings(inputs: Path, **kw) -> CampaignSettings:
    """A short campaign (PI and ANDI, 25 s flights, two monitor settings, no split-surface
    stage) from ``inputs``."""
    return CampaignSettings(failure_scenario=inputs / "short_failure.toml",
                            nominal_scenario=inputs / "short_nominal.toml", controllers=("PI", "ANDI"),
                            lambdas=(1.0,), monitors=(2, 3), coupling_study=False, stop_time=25.0,
                            fmu_dir=inputs / "fmus", surface_failures=None, **kw)


def _full(inputs: Path) -> CampaignSettings:
    """The short campaign with the turbulence stage and a detection study of one flight."""
    return _settings(inputs, turbulence=TurbulenceSettings(intensities=("light",), seeds=(1,)),
                     detection=DetectionSettings(flights=1, per_case=0, duration=30.0))


@pytest.fixture(scope="module")
def local(inputs, tmp_path_factory):
    """The shortened campaign on two local processes: its folder and state."""
    out = tmp_path_factory.mktemp("local")
    return out, run_campaign(out, workers=2, settings=_full(inputs), log=lambda m: None, report=False)


def _tables(state) -> dict:
    """What the report's tables are made of, without wall times."""
    def timeless(rows):
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]
    return {"selected": state.selected, "monitor": timeless(state.monitor_study),
            "runs": {n: (r.summary["metrics"], r.final_estimates) for n, r in state.runs.items()},
            "turbulence": state.turbulence}


CACHED_MODULES_EXPRESSION = ("tuple(sorted(__import__('ftfc_fmus.common.kernels', fromlist=['kernels'])"
                             ".cached_master_modules()))")
"""Evaluated on a worker: the compiled master modules its own cache holds."""


def _detection(folder: Path) -> dict:
    summary = json.loads((folder / "summary.json").read_text())
    flights = {p.name: dict(np.load(p)) for p in sorted((folder / "flights").iterdir())}
    return {"records": json.loads((folder / "records.json").read_text()),
            "tables": (summary["false_alarms"], summary["detection"]),
            "tradeoff": json.loads((folder / "tradeoff.json").read_text()),
            "flights": {n: {k: v.tolist() for k, v in arrays.items()} for n, arrays in flights.items()}}


def test_a_campaign_on_workers_that_share_no_folder_gives_the_local_tables(cluster, inputs, local, tmp_path):
    from ftfc.study.executor import DaskExecutor

    client, workdir = cluster
    assert set(client.run(os.path.exists, str(inputs)).values()) == {False}   # the campaign's folders are hidden
    assert set(client.run(os.path.exists, str(ROOT / "build" / "fmus" / "Airframe.fmu")).values()) == {False}
    assert all(Path(d).is_relative_to(workdir) for d in client.run(tempfile.gettempdir).values())
    assert all(Path(d).is_relative_to(workdir) for d in client.run(os.getcwd).values())
    local_out, local_state = local
    lines: list[str] = []
    with DaskExecutor(client=client) as ex:
        state = run_campaign(tmp_path, settings=_full(inputs), executor=ex, log=lines.append)
    assert not state.failed, state.failed
    assert _tables(state) == _tables(local_state)
    if kernels.cached_master_modules():       # the client's compiled modules went with the jobs
        cached = client.run(eval, CACHED_MODULES_EXPRESSION)
        assert set(cached.values()) == {tuple(sorted(kernels.cached_master_modules()))}, cached
    assert _detection(tmp_path / "detection") == _detection(local_out / "detection")
    for name, run in local_state.runs.items():
        assert state.runs[name].summary["controller"] == run.summary["controller"]    # the client's path
        theirs, ours = read_results(tmp_path / "runs" / name), read_results(local_out / "runs" / name)
        assert find_results(tmp_path / "runs" / name).name == find_results(local_out / "runs" / name).name, name
        assert theirs.names == ours.names and np.array_equal(theirs.data, ours.data), name   # a .mat has a date
    assert (tmp_path / "index.html").is_file()
    assert sorted(state.ran_on) == sorted(client.scheduler_info()["workers"])   # both ran jobs
    assert sum(state.ran_on.values()) == sum(sorted(local_state.ran_on.values()))
    assert any(line.startswith("jobs by worker: tcp://127.0.0.1:") for line in lines), lines


def test_a_worker_killed_mid_campaign_costs_only_its_jobs_retried_elsewhere(cluster, inputs, local, tmp_path):
    """Last in this file: it leaves the cluster one worker short."""
    from ftfc.study.executor import DaskExecutor

    client, _ = cluster
    pids = client.run(os.getpid)
    killed: dict = {}
    lines: list[str] = []

    def worker_jobs(worker: str) -> set[str]:
        """The keys a worker runs or holds the result of: the jobs its loss can cost."""
        processing = client.processing(workers=[worker]).get(worker, ())
        in_memory = client.has_what(workers=[worker]).get(worker, ())
        return {str(k) for k in (*processing, *in_memory)}

    def kill_a_busy_worker() -> None:
        """SIGKILL a worker that has started a job it has not finished."""
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not killed:
            started = {m["key"] for _, m in client.get_events(JOB_STARTED)}
            for worker, keys in client.processing().items():
                running = {str(k) for k in keys} & started
                if running:
                    held = worker_jobs(worker)
                    os.kill(pids[worker], signal.SIGKILL)
                    killed.update(worker=worker, keys=running, assigned=held | worker_jobs(worker))
                    return
            time.sleep(0.05)

    def log(line: str) -> None:
        lines.append(line)
        if not killed and any(f"] {name}: ok" in line for name in MAIN_RUNS):
            kill_a_busy_worker()

    with DaskExecutor(client=client) as ex:
        state = run_campaign(tmp_path, settings=_settings(inputs), executor=ex, log=log, report=False)
    assert killed, "no worker was busy to kill"
    assert not state.failed, state.failed
    assert {n: r.summary["metrics"] for n, r in state.runs.items()} == {
        n: r.summary["metrics"] for n, r in local[1].runs.items()}
    def job(key: str) -> str:
        return key.removeprefix("ftfc-").rsplit("-", 1)[0]

    # the jobs it had started are retried, and nothing but the jobs it had been given or held
    # the result of: a job assigned to it whose start had not yet been reported, and a job it had
    # finished whose result the client had not yet gathered (lost with the worker), are rerun
    started, assigned = {job(k) for k in killed["keys"]}, {job(k) for k in killed["assigned"]}
    assert state.retried and started <= set(state.retried) <= assigned, (state.retried, started, assigned)
    for workers in state.retried.values():
        assert workers[0] == killed["worker"] and workers[1] != killed["worker"]
    assert killed["worker"] not in state.ran_on or all(
        name not in state.retried for name, w in ex.ran_on.items() if w == killed["worker"])
    retried_line = next(line for line in lines if line.startswith("retried after a lost worker: "))
    assert all(name in retried_line for name in state.retried)
