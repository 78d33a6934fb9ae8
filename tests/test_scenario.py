"""Scenario files: every bad input is one line naming the file and key; plain pilot forms."""

from __future__ import annotations

import math
import re

import numpy as np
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
    ("stop_time = 10\nweather = 3\n", "unknown key 'weather'"),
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




def test_wind_table_gives_the_wind_fmus_parameters(tmp_path):
    sc = load_scenario(_write(tmp_path, '[wind]\nturbulence = "moderate"\nwind_speed = 5.0\nwind_from_deg = 90\n'
                                        'gust_axis = "lateral"\nseed = 7\nmicroburst = false\n'))
    assert sc.wind_parameters() == {"wind.turbulence": 2, "wind.wind_speed": 5.0,
                                    "wind.wind_from": pytest.approx(math.pi / 2, rel=1e-15),
                                    "wind.gust_axis": 2, "wind.seed": 7, "wind.microburst": False}
    assert load_scenario(_write(tmp_path, "stop_time = 1\n")).wind is None       # no table: still air


@pytest.mark.parametrize("text, message", [
    ("[wind]\nturbulence = \"stormy\"\n", "wind.turbulence = 'stormy': unknown turbulence"),
    ("[wind]\nturbulance = 1\n", "wind: unknown key 'turbulance'"),
    ("[wind]\nseed = 1.5\n", "wind.seed = 1.5: expected an integer"),
    ("[wind]\nmicroburst = 1\n", "wind.microburst = 1: expected true or false"),
    ("[wind]\nwind_from = 0.1\nwind_from_deg = 5\n", "give only one of wind_from, wind_from_deg"),
    ("wind = 3\n", "wind: expected a table"),
])
def test_bad_wind_tables_are_one_line_errors(tmp_path, text, message):
    with pytest.raises(FtfcError, match=re.escape(message)):
        load_scenario(_write(tmp_path, text))


def test_extends_takes_the_base_file_and_overrides_it_table_by_table(tmp_path):
    base = _write(tmp_path, 'name = "base"\nstop_time = 50\n[parameters]\n"airframe.h0" = 1500.0\n'
                            '"airframe.V0" = 80.0\n[failure]\nmode = "hardover"\nsurface = "aileron"\ntime = 20.0\n',
                  "base.toml")
    child = _write(tmp_path, f'extends = "{base.name}"\nname = "child"\n[parameters]\n"airframe.V0" = 95.0\n'
                             '[wind]\nturbulence = "light"\n', "child.toml")
    sc = load_scenario(child)
    assert sc.name == "child" and sc.stop_time == 50.0 and sc.failure_time == 20.0
    assert sc.parameters == {"airframe.h0": 1500.0, "airframe.V0": 95.0} and sc.wind == {"turbulence": 1}
    loop = _write(tmp_path, 'extends = "loop.toml"\n', "loop.toml")
    with pytest.raises(FtfcError, match="extend each other in a circle"):
        load_scenario(loop)
    with pytest.raises(FtfcError, match="no such scenario file"):
        load_scenario(_write(tmp_path, 'extends = "nowhere.toml"\n', "orphan.toml"))


def test_a_scenario_with_wind_flies_with_the_wind_instance(root, fmu_dir):
    """The wind instance joins the system only with a [wind] table; the same seed flies the
    same turbulence, another seed other turbulence."""
    from ftfc.run import run_scenario

    path = root / "scenarios" / "validation-light-turbulence.toml"
    runs = [run_scenario(path, stop_time=3.0, fmu_dir=fmu_dir, build=False, plots=False,
                         parameters={"wind.seed": seed}) for seed in (1, 1, 2)]
    w = [r.results["wind.wind_d"] for r in runs]
    assert "wind" in runs[0].summary["fmus"] and np.std(w[0]) > 0.01
    assert np.array_equal(w[0], w[1]) and not np.array_equal(w[0], w[2])
    assert np.array_equal(runs[0].results["airframe.phi"], runs[1].results["airframe.phi"])
    still = run_scenario(root / "scenarios" / "validation.toml", stop_time=3.0, fmu_dir=fmu_dir, build=False,
                         plots=False)
    assert "wind" not in still.summary["fmus"] and "wind.wind_d" not in still.results


def test_failure_trigger_arms_the_failure_for_the_switch_or_the_time(tmp_path):
    base = '[failure]\nmode = "hardover"\nsurface = "aileron"\ntime = 20.0\n'
    plain = load_scenario(_write(tmp_path, base))
    assert plain.failure_trigger is None and plain.actuator_parameters()["actuators.failure_time"] == 20.0
    switch = load_scenario(_write(tmp_path, base + 'trigger = "switch"\n'))
    assert switch.actuator_parameters()["actuators.failure_time"] == -1.0 and switch.failure_time == 20.0
    assert "trigger" not in switch.failure
    assert load_scenario(_write(tmp_path, base + 'trigger = "time"\n')).failure_trigger == "time"
    with pytest.raises(FtfcError, match="failure.trigger = 'button': must be one of time, switch"):
        load_scenario(_write(tmp_path, base + 'trigger = "button"\n'))
