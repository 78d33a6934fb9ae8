"""The validation scenarios and the closed-loop pilot's acceptance check (180 deg turn)."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest
from fmu_helpers import ftfc_cli
from ftfc.pilot.segments import GAINS
from ftfc.run import run_scenario
from ftfc.scenario import load_scenario

DEG = math.pi / 180.0


def test_turn180_with_pi_holds_heading_and_altitude(root, fmu_dir):
    """180 deg right turn at 30 deg bank, PI, no failure: heading within 5 deg of the
    target, altitude within 30 m of 2000 m all the way."""
    run = run_scenario(root / "scenarios" / "turn180.toml", controller="PI", out=None, fmu_dir=fmu_dir,
                       plots=False, build=False)
    r = run.results
    psi, h, phi, t = r["airframe.psi"], r["airframe.h"], r["airframe.phi"], r.time
    heading_error = abs(math.remainder(psi[-1] - math.pi, 2 * math.pi))
    assert heading_error < 5.0 * DEG, f"heading error {heading_error / DEG:.2f} deg"
    assert np.max(np.abs(h - 2000.0)) < 30.0, f"altitude deviation {np.max(np.abs(h - 2000.0)):.1f} m"
    # it was a right turn flown at the commanded bank, and the wings are level at the end
    assert np.all(np.diff(psi[t > 6.0]) > -1e-4)
    hold = (t > 20.0) & (t < 45.0)
    assert np.all(np.abs(phi[hold] - 30.0 * DEG) < 1.0 * DEG)
    assert abs(phi[-1]) < 1.0 * DEG
    # the pilot's commands respect its rate limits (human-like stick)
    dt = np.diff(t)
    assert np.max(np.abs(np.diff(r["pilot.p_ref"])) / dt) <= GAINS.p_accel * (1 + 1e-9)
    assert np.max(np.abs(np.diff(r["pilot.q_ref"])) / dt) <= GAINS.q_accel * (1 + 1e-9)


def test_validation_files_differ_only_in_the_failure(root):
    with open(root / "scenarios" / "validation.toml", "rb") as f:
        a = tomllib.load(f)
    with open(root / "scenarios" / "validation-nofailure.toml", "rb") as f:
        b = tomllib.load(f)
    for key in ("name", "description", "failure"):
        a.pop(key)
        b.pop(key)
    assert a == b
    sa = load_scenario(root / "scenarios" / "validation.toml")
    sb = load_scenario(root / "scenarios" / "validation-nofailure.toml")
    assert sa.failure["mode"] == 1 and sa.failure["surface"] == 1 and sa.failure["offset"] == 0.28
    assert sb.failure["mode"] == 0 and sb.failure_time == sa.failure_time == 70.0
    assert 280.0 <= sa.stop_time <= 320.0 and sa.parameters["airframe.h0"] == 2000.0
    assert sa.parameters["airframe.V0"] == 90.0 and sa.controller == "PI"


def test_validation_timeline(root):
    """Excitation on p, q and beta before and after the failure; the failure after the first
    (right) turn; a left and a right turn after it; a hands-off cruise at the end."""
    sc = load_scenario(root / "scenarios" / "validation.toml")
    segs = sc.pilot["p_ref"].source.segments
    kinds = [(s.kind, s.start) for s in segs]
    turns = [s for s in segs if s.kind == "turn"]
    tf = sc.failure_time
    assert turns[0].start < tf and turns[0].heading == pytest.approx(90 * DEG) and turns[0].direction == "right"
    after = [s for s in turns if s.start > tf]
    assert [s.direction for s in after] == ["left", "right"]
    excite = [s for s in segs if s.kind == "3211"]
    assert {s.axis for s in excite if s.start < turns[0].start} == {0, 1, 2}
    assert {s.axis for s in excite if tf < s.start < after[0].start} == {0, 1, 2}
    assert kinds[-1][0] == "hands_off" and sc.stop_time - kinds[-1][1] >= 60.0


def test_validation_run_failure_starts_at_the_stated_time(root, fmu_dir, tmp_path):
    """`ftfc run` of the validation scenario (cut at 75 s) writes results, summary and plots;
    the hardover acts from the failure time on (the step that starts at 70 s)."""
    out = tmp_path / "val"
    res = ftfc_cli("run", str(root / "scenarios" / "validation.toml"), "--out", str(out), "--stop-time", "75",
                   "--fmu-dir", str(fmu_dir))
    assert res.returncode == 0, res.stderr
    for name in ("results.csv", "summary.json", "rates.png", "surfaces.png", "trajectory.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    from ftfc.results import read_csv

    r = read_csv(out / "results.csv")
    t, failed = r.time, r["actuators.failed"]
    assert np.all(failed[t <= 70.0 + 1e-9] == 0) and np.all(failed[t >= 70.01 - 1e-9] == 1)
    k = int(np.searchsorted(t, 70.01 - 1e-9))
    assert r["actuators.da"][k] - 0.5 * r["actuators.da_m"][k] == pytest.approx(0.28, abs=1e-12)
    assert r["actuators.da"][k - 1] == r["actuators.da_m"][k - 1]
    # the first right turn is done by the failure: heading 90 deg, wings level
    i60 = int(np.searchsorted(t, 60.0))
    assert abs(r["airframe.psi"][i60] - 90 * DEG) < 2 * DEG and abs(r["airframe.phi"][i60]) < 2 * DEG
    summary = json.loads((out / "summary.json").read_text())
    assert summary["metrics"]["failure_time"] == 70.0
    assert summary["metrics"]["detection_delay"]["L"] is not None
