"""Shared fixtures: the FMUs are built once per session into build/fmus (incremental)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def pytest_configure(config) -> None:
    """The master's own compiled modules (the CSV rows, the identifier's kernel for offline
    re-identification) compiled into the user's cache before any test imports the models, as
    the build check of `ftfc run` does (none with FTFC_KERNELS=python or without a compiler)."""
    from ftfc.kernel_build import ensure_master_kernels

    ensure_master_kernels(log=lambda m: None)


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    """Folder with every built FMU (built if missing or out of date)."""
    from ftfc.build import build_all

    out = ROOT / "build" / "fmus"
    build_all(out, log=lambda m: None)
    return out


@pytest.fixture(scope="session")
def root() -> Path:
    """The repository root."""
    return ROOT


@pytest.fixture(scope="session")
def compiled_kernel(tmp_path_factory):
    """``load(source)``: the kernel module compiled from ``source`` (a ``*_kernel.c`` path)
    into a temporary folder by ``ftfc.build.compile_kernel`` and imported; the test skips
    where there is no compiler."""
    from ftfc.build import KernelBuildError, compile_kernel
    from ftfc_fmus.common.kernels import load_module

    def load(source: Path):
        try:
            path = compile_kernel(source, tmp_path_factory.mktemp("kernels"))
        except KernelBuildError as exc:
            pytest.skip(f"no compiled kernel on this machine: {exc}")
        module = load_module(source.stem, path)
        if isinstance(module, str):          # compiled but does not load: an error, not a skip
            raise ImportError(module)
        return module
    return load


HEADLINE_AFTER_END = 130.0
"""[s] stop time that covers the validation flight's after-failure window (failure at 70 s,
window 60 s): the after-failure metrics of a flight cut there equal the full flight's."""


@pytest.fixture(scope="session")
def validation_flight(fmu_dir):
    """``fly(controller, stop_time=None, **parameters)``: scenarios/validation.toml through
    ``ftfc.run.run_scenario`` (real identifier, every signal recorded), each distinct flight
    flown once per session and shared by every test module that asks for it."""
    from ftfc.run import run_scenario

    flown: dict = {}

    def fly(controller: str, stop_time: float | None = None, **parameters: float):
        key = (controller, stop_time, tuple(sorted(parameters.items())))
        if key not in flown:
            flown[key] = run_scenario(ROOT / "scenarios" / "validation.toml", controller=controller, out=None,
                                      fmu_dir=fmu_dir, build=False, plots=False, stop_time=stop_time,
                                      parameters={f"controller.{k}": v for k, v in parameters.items()} or None)
        return flown[key]

    return fly
