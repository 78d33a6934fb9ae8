"""Scenario files: every bad input is one line naming the file and key; plain pilot forms."""

from __future__ import annotations

import math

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


