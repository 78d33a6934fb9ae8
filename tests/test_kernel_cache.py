"""The master's compiled modules in the user's cache, and how a Dask client hands them to a
worker without one (``kernels.cached_master_modules`` / ``install_cached_modules``)."""

import json
import os
import pickle
import subprocess
import sys
import textwrap

import pytest
from ftfc_fmus.common import kernels

WORKER = textwrap.dedent("""
    import json, pickle, sys
    from ftfc_fmus.common import kernels
    from ftfc_fmus.identifier import compiled
    from ftfc_fmus.identifier.model import IdentifierModel
    before = isinstance(compiled.KERNEL, str)
    written = kernels.install_cached_modules(pickle.load(open(sys.argv[1], "rb")))
    model = compiled.identifier_model(IdentifierModel())
    again = kernels.install_cached_modules(pickle.load(open(sys.argv[1], "rb")))
    print(json.dumps([before, sorted(written), compiled.runs_compiled(model), again]))
""")


@pytest.fixture
def client_modules():
    modules = kernels.cached_master_modules()
    if not modules:
        pytest.skip("this process has no compiled master modules (no compiler, or FTFC_KERNELS=python)")
    return modules


def test_a_worker_with_an_empty_cache_installs_the_clients_module_and_then_runs_it(client_modules, tmp_path):
    (tmp_path / "modules.pickle").write_bytes(pickle.dumps(client_modules))
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", WORKER, str(tmp_path / "modules.pickle")], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    # missing at import, installed, then run compiled; a second install writes nothing
    assert json.loads(done.stdout) == [True, sorted(client_modules), True, []], done.stdout
    for name, data in client_modules.items():
        assert (tmp_path / "cache" / "ftfc" / "kernels" / name).read_bytes() == data


def test_modules_of_other_sources_are_not_installed_and_none_is_overwritten(client_modules, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    foreign = {"identifier_kernel-0000000000000000/identifier_kernel.so": b"not ours"}
    assert kernels.install_cached_modules(foreign) == []
    assert not (tmp_path / "ftfc").exists()
    assert kernels.install_cached_modules(client_modules) == sorted(client_modules)
    changed = {name: b"other bytes" for name in client_modules}
    assert kernels.install_cached_modules(changed) == []
    assert kernels.cached_master_modules() == client_modules


def test_a_python_only_process_sends_nothing(client_modules, monkeypatch):
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "python")
    assert kernels.cached_master_modules() == {}
