"""Scenario files: every bad input is one line naming the file and key; plain pilot forms."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from ftfc.errors import FtfcError
from ftfc.pilot import Pilot
from ftfc.scenario import load_scenario


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_smoke_scenario_parses(root):
    sc = load_scenario(root / "scenarios" / "smoke.toml")
    assert sc.stop_time == 20.0 and sc.controller == "PI" and sc.coupling == "jacobi"
    pilot = Pilot(sc.pilot)
    pilot.bind(lambda name: 0)
    p, q, beta, thrust = pilot(300, 3.0, [3147.0])
    assert p == pytest.approx(5 * math.pi / 180) and q == 0.0 and thrust == 3147.0


@pytest.mark.parametrize("text, message", [
    ("stop_time = 10\nwind = 3\n", "unknown key 'wind'"),
    ("name = \"x\"\nstop_time = = 1\n", "TOML syntax error: .*line 2"),
    ("stop_time = 'long'\n", r"stop_time = 'long': expected a finite number"),
    ("stop_time = -5\n", "stop_time = -5: must be positive"),
    ("stop_time = 0\n", "stop_time = 0: must be positive"),
    ("step_size = 0.0\n", "step_size = 0.0: must be positive"),
    ("step_size = nan\n", "step_size = nan: expected a finite number"),
    ("coupling = 'magic'\n", "coupling = 'magic': must be one of jacobi, gauss-seidel"),
    ("[parameters]\nh0 = 3\n", r"parameters.h0: expected \"instance.variable\""),
    ("[failure]\nmode = 'explode'\n", "failure.mode = 'explode': unknown mode"),
    ("[failure]\nsurface = 'flap'\n", "failure.surface = 'flap': unknown surface"),
    ("[failure]\nmagnitude = 0.3\n", "failure: unknown key 'magnitude'"),
    ("[failure]\nmode = 'hardover'\ntime = 1.0\n", "failure: missing key 'surface' \\(a hardover failure"),
    ("[failure]\nmode = 2\nsurface = 'aileron'\n", "failure: missing key 'time' \\(a lock failure"),
    ("[failure]\nmode = 'lock'\nsurface = 'aileron'\ntime = -1.0\n", "failure.time = -1.0: must be >= 0 s"),
    ("[pilot]\nyaw = 1\n", "pilot: unknown key 'yaw'"),
    ("[pilot]\np_ref = 'fast'\n", "pilot.p_ref: expected a number"),
    ("[pilot]\np_ref = { table = [[0, 1], [2]] }\n", r"pilot.p_ref.table: expected a list of \[time, value\] pairs"),
    ("[pilot]\np_ref = { table = [[2, 1], [1, 0]] }\n", "times must be finite and non-decreasing"),
    ("[pilot]\nthrust = { table_deg = [[0, 1]] }\n", "degrees are only for"),
    ("[record]\nrate = 3\n", "record: unknown key 'rate'"),
    ("[record]\nsignals = []\n", "record.signals: expected a non-empty list"),
    ("multirate = { identifier = 0 }\n", "multirate.identifier = 0: expected a positive integer"),
])
def test_bad_scenarios_name_file_and_key(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(FtfcError, match=message) as info:
        load_scenario(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(FtfcError, match="no such scenario file"):
        load_scenario(tmp_path / "none.toml")
    with pytest.raises(FtfcError, match="is a directory"):
        load_scenario(tmp_path)
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(FtfcError, match="not a text|TOML syntax error"):
        load_scenario(binary)


def _ftfc(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ftfc.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_run_bad_input_is_one_line_and_exit_2(tmp_path):
    res = _ftfc("run", str(tmp_path / "missing.toml"))
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and "no such scenario file" in res.stderr
    bad = _write(tmp_path, "stop_time = 5\n[parameters]\n\"wing.span\" = 3.0\n")
    res = _ftfc("run", str(bad), "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "unknown instance 'wing'" in res.stderr and res.stderr.strip().count("\n") == 0


def test_cli_run_set_overrides_a_parameter(tmp_path, root, fmu_dir):
    import json

    out = tmp_path / "o"
    res = _ftfc("run", str(root / "scenarios" / "smoke.toml"), "--stop-time", "1", "--quiet", "--out", str(out),
                "--fmu-dir", str(fmu_dir), "--set", "controller.tau_cmd=0.25", "--set", "airframe.substeps=2")
    assert res.returncode == 0, res.stderr
    params = json.loads((out / "summary.json").read_text())["parameters"]
    assert params["controller.tau_cmd"] == 0.25 and params["airframe.substeps"] == 2


@pytest.mark.parametrize("item, message", [
    ("tau_cmd=0.2", "expected instance.variable=value"),
    ("controller.tau_cmd", "expected instance.variable=value"),
    ("controller.tau_cmd=fast", "value 'fast' is not a number or true/false"),
    ("controller.no_such=1.0", "no variable 'no_such'"),
    ("airframe.trim=0.5", "expected true or false"),
])
def test_cli_run_bad_set_is_one_line_and_exit_2(tmp_path, root, fmu_dir, item, message):
    res = _ftfc("run", str(root / "scenarios" / "smoke.toml"), "--stop-time", "1", "--quiet",
                "--out", str(tmp_path / "o"), "--fmu-dir", str(fmu_dir), "--set", item)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert message in res.stderr and res.stderr.strip().count("\n") == 0, res.stderr


def test_cli_run_that_fails_after_loading_exits_cleanly(tmp_path, root, fmu_dir):
    """A bad parameter is found after the FMUs are instantiated; the master frees them. Left
    unfreed to the interpreter's exit, the pythonfmu instances corrupted the heap and the
    process aborted (exit -6, 'corrupted double-linked list') in about half the runs."""
    for i in range(4):
        res = _ftfc("run", str(root / "scenarios" / "smoke.toml"), "--stop-time", "1", "--quiet",
                    "--out", str(tmp_path / f"o{i}"), "--fmu-dir", str(fmu_dir), "--set", "controller.no_such=1.0")
        assert res.returncode == 2, (res.returncode, res.stderr[-300:])


@pytest.mark.parametrize("command", ["run", "campaign"])
def test_cli_output_folder_that_cannot_be_made_is_one_line_and_exit_2(tmp_path, root, fmu_dir, command):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    args = [str(root / "scenarios" / "smoke.toml")] if command == "run" else []
    res = _ftfc(command, *args, "--out", str(blocker / "out"), "--fmu-dir", str(fmu_dir), "--quiet")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert str(blocker) in res.stderr and "Not a directory" in res.stderr
    assert res.stderr.strip().count("\n") == 0, res.stderr
