"""Swapping controllers through `ftfc run --controller PATH` (issue 5): the example user
controller flies; an FMU without da_cmd is refused with one line naming it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from fmu_helpers import ftfc_cli

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "custom_controller"


@pytest.fixture(scope="module")
def user_fmus(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("user_fmus")
    built = {}
    for script in ("my_ftfc_controller", "broken_controller"):
        res = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(EXAMPLE / f"{script}.py"),
                              "-d", str(out)], capture_output=True, text=True, cwd=EXAMPLE)
        assert res.returncode == 0, res.stderr
    for fmu in out.glob("*.fmu"):
        built[fmu.stem] = fmu
    return built


def _run(*args, cwd):
    return ftfc_cli("run", *args, cwd=cwd)


def test_user_controller_flies_the_smoke_scenario(user_fmus, fmu_dir, tmp_path):
    out = tmp_path / "user"
    res = _run(str(ROOT / "scenarios" / "smoke.toml"), "--controller", str(user_fmus["MyController"]),
               "--out", str(out), "--fmu-dir", str(fmu_dir), "--quiet", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"].endswith("MyController.fmu")
    assert summary["metrics"]["rms_p_error_all"] < 0.05          # it tracks the stick inputs [rad/s]
    assert (out / "results.csv").stat().st_size > 0


def test_controller_without_da_cmd_is_refused(user_fmus, fmu_dir, tmp_path):
    res = _run(str(ROOT / "scenarios" / "smoke.toml"), "--controller", str(user_fmus["BrokenController"]),
               "--out", str(tmp_path / "broken"), "--fmu-dir", str(fmu_dir), "--quiet", cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "missing required output da_cmd" in lines[0], res.stderr


def test_controller_file_that_is_not_an_fmu_is_refused(fmu_dir, tmp_path):
    fake = tmp_path / "Mine.fmu"
    fake.write_text("not a zip archive")
    res = _run(str(ROOT / "scenarios" / "smoke.toml"), "--controller", str(fake),
               "--out", str(tmp_path / "fake"), "--fmu-dir", str(fmu_dir), "--quiet", cwd=tmp_path)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert f"controller FMU {fake}: not a readable FMU" in lines[0]
