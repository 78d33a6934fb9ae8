"""ControllerH2's law ([Liao2005]) on the nonlinear airframe (tests/h2_harness.py), its FMU and
its wiring (five surface commands, thrust_cmd driving airframe.thrust instead of the pilot)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmu_helpers import Slave
from ftfc.design.h2_plant import design_model
from ftfc_fmus.common.aircraft import citation
from ftfc_fmus.common.surfaces import SPLIT_SURFACES
from ftfc_fmus.controller.h2 import MODES, H2Config, H2Law
from h2_harness import Inputs, fly_approach

GAMMA = math.radians(3.0)


def _approach(law: H2Law, duration: float, level_time: float = 20.0, stuck=None, stuck_time: float = 10.0):
    g = law.gains
    threshold = -g.state[11] / math.tan(GAMMA) + g.airspeed * level_time
    return fly_approach(law, design_model(citation()), g.state, g.surfaces, g.thrust, duration, threshold, GAMMA,
                        stuck=stuck, stuck_time=stuck_time)


def test_engaged_in_trimmed_level_flight_it_holds_the_trim_without_a_transient():
    law = H2Law()
    rows = _approach(law, 10.0, level_time=60.0)
    surfaces = rows[:, 14:]
    assert np.max(np.abs(surfaces - np.array(law.gains.surfaces))) < 1e-6
    assert np.max(np.abs(rows[:, 13])) < 1e-6          # d_lon
    assert abs(law.thrust - law.gains.thrust) < 1e-3


def test_engagement_matches_the_measured_surfaces():
    law = H2Law()
    g = law.gains
    s = Inputs(u=g.state[0], v=0.0, w=g.state[2], theta=g.state[7], V=g.airspeed, thrust_applied=g.thrust + 100.0,
               h_runway=600.0, h_ref=601.0)
    measured = np.array(g.surfaces) + np.array([0.01, -0.02, 0.03, 0.01, -0.01])
    for name, value in zip(SPLIT_SURFACES, measured):
        setattr(s, f"{name}_m", float(value))
    surfaces, thrust = law.step(s, 0.0, 0.01)
    assert np.allclose(surfaces, measured, atol=1e-12)
    assert thrust == pytest.approx(g.thrust + 100.0, abs=1e-6)


def test_it_captures_and_tracks_the_glide_path_with_eq_50_accuracy():
    law = H2Law()
    rows = _approach(law, 80.0)
    t, d_lon, d_lat = rows[:, 0], rows[:, 13], rows[:, 11]
    assert np.max(np.abs(d_lon[t > 40.0])) < 5.0      # eq. 50: 5 m between 150 m and 500 m
    assert np.max(np.abs(d_lat)) < 0.1
    assert law.mode == MODES.index("glide")


def test_with_an_elevator_half_stuck_at_zero_it_stays_on_the_glide_path():
    law = H2Law()
    rows = _approach(law, 80.0, stuck=("de_right", 0.0), stuck_time=10.0)
    t, d_lon, d_lat = rows[:, 0], rows[:, 13], rows[:, 11]
    assert np.all(rows[t > 10.005, 14 + SPLIT_SURFACES.index("de_right")] == 0.0)
    assert np.max(np.abs(d_lon[t > 40.0])) < 5.0      # eq. 50
    assert np.max(np.abs(d_lat)) < 10.0               # [Liao2005]'s bound for a stuck fault


def test_bad_parameter_is_one_line_naming_it():
    with pytest.raises(ValueError, match="law = 3"):
        H2Law(H2Config(law=3))


def test_fmu_starts_at_the_trim_and_commands_thrust(fmu_dir):
    law = H2Law()
    g = law.gains
    fmu = Slave(fmu_dir / "ControllerH2.fmu")
    try:
        start = {"u": g.state[0], "w": g.state[2], "theta": g.state[7], "V": g.airspeed,
                 "thrust_applied": g.thrust, "h_runway": 600.0, "h_ref": 600.0}
        start.update({f"{n}_m": v for n, v in zip(SPLIT_SURFACES, g.surfaces)})
        fmu.set({"thrust_trim": g.thrust + 50.0})
        assert fmu.get("thrust_cmd") == pytest.approx(g.thrust + 50.0)     # held until the first step
        fmu.set(start)
        fmu.step(0.01)
        for name, value in zip(SPLIT_SURFACES, g.surfaces):
            assert fmu.get(f"{name}_cmd") == pytest.approx(value, abs=1e-9)
        assert fmu.get("thrust_cmd") == pytest.approx(g.thrust, abs=1e-6)
        assert fmu.get("mode") == MODES.index("level")
    finally:
        fmu.close()


def test_thrust_cmd_drives_the_airframe_instead_of_the_pilot(fmu_dir):
    from ftfc.system import default_system, pilot_targets, prune_connections
    from ftfc_fmus.common.contract import PILOT_TARGETS

    h2 = default_system(fmu_dir, "H2")
    prune_connections(h2)
    assert ("controller", "thrust_cmd", "airframe", "thrust") in h2.connections
    assert h2.components["actuators"].parameters["surface_commands"] is True
    assert "thrust" not in pilot_targets(h2, PILOT_TARGETS)
    pi = default_system(fmu_dir, "PI")
    prune_connections(pi)
    assert not any(c[1] == "thrust_cmd" for c in pi.connections)
    assert pilot_targets(pi, PILOT_TARGETS) == PILOT_TARGETS


def _on_the_glide_path(law: H2Law, gamma: float) -> Inputs:
    """The design's trim airspeed and alpha on a steady path of angle ``gamma`` (pitch lower by
    it), on the reference, the surfaces measured at their trim."""
    g = law.gains
    s = Inputs(u=g.state[0], w=g.state[2], theta=g.state[7] + gamma, V=g.airspeed, h_runway=300.0,
               h_ref=300.0, hdot_ref=g.airspeed * math.sin(gamma))
    for name, value in zip(SPLIT_SURFACES, g.surfaces):
        setattr(s, f"{name}_m", float(value))
    return s


def test_on_a_steady_glide_path_it_commands_the_trim_surfaces_and_the_paths_thrust():
    """The pitch reference is the trim pitch plus the path angle and the thrust has the weight's
    component along the path: on the path at the trim alpha and airspeed nothing is a
    deviation (before, K saw the path angle as a pitch error and held the ailerons at their
    travel as spoilers)."""
    from ftfc_fmus.common.atmosphere import G0

    law = H2Law()
    s = _on_the_glide_path(law, -GAMMA)
    s.thrust_applied = law.gains.thrust - law.aircraft.mass * G0 * math.sin(GAMMA)
    for k in range(300):
        surfaces, thrust = law.step(s, 0.01 * k, 0.01)
    assert np.max(np.abs(surfaces - np.array(law.gains.surfaces))) < 1e-9
    assert thrust == pytest.approx(s.thrust_applied, abs=1e-6)


def test_thrust_stops_at_the_speed_brakes_and_its_integral_does_not_wind_up():
    """10 m/s too fast on the 6 deg path for 10 s: the command stays at -speed_brake_drag (the
    data file's [approach]) and the airspeed integral is held there, so 1 m/s too slow the
    thrust leaves the floor within 2 s (an integral wound up over the 10 s would hold it there
    for about 90 s). The paper's law (go_around off, the default): with it on, this overspeed at
    the floor starts a go-around (below)."""
    law = H2Law()
    s = _on_the_glide_path(law, -math.radians(6.0))
    s.thrust_applied = law.gains.thrust
    gamma = -math.radians(6.0)
    s.V = law.gains.airspeed + 10.0
    s.hdot_ref = s.V * math.sin(gamma)          # the same path, flown faster
    floor = -law.aircraft.approach["speed_brake_drag"]
    thrusts = [law.step(s, 0.01 * k, 0.01)[1] for k in range(1000)]
    assert min(thrusts) == floor and thrusts[-1] == floor
    held = law.i_V
    law.step(s, 10.0, 0.01)
    assert law.i_V == held
    s.V = law.gains.airspeed - 1.0
    s.hdot_ref = s.V * math.sin(gamma)
    assert max(law.step(s, 10.0 + 0.01 * k, 0.01)[1] for k in range(200)) > floor


def _overspeed_on_the_glide_path(law: H2Law, excess: float) -> Inputs:
    """``excess`` [m/s] too fast on the 6 deg path at 200 m: eq. 49 goes to its floor."""
    s = _on_the_glide_path(law, -math.radians(6.0))
    s.thrust_applied = law.gains.thrust
    s.h_runway = s.h_ref = 200.0
    s.V = law.gains.airspeed + excess
    s.hdot_ref = s.V * math.sin(-math.radians(6.0))
    return s


def test_the_go_around_is_off_by_default_and_overspeed_at_the_thrust_floor_stays_on_the_path():
    law = H2Law()
    assert not law.config.go_around          # the paper's law
    s = _overspeed_on_the_glide_path(law, 10.0)
    for k in range(1000):
        law.step(s, 0.01 * k, 0.01)
    assert law.go_around_start is None and law.mode == MODES.index("glide")


def test_overspeed_at_the_thrust_floor_starts_the_go_around_and_its_climb():
    """10 m/s too fast with the thrust at its floor: the go-around starts at the step after the
    floor is reached and holds (mode 3); its reference climbs from the height it began at, at
    go_around_climb, and levels at go_around_height. 4 m/s too fast (below go_around_dV) it
    stays on the path; alpha at alpha_max starts it at once."""
    cfg = H2Config(go_around=True)
    law = H2Law(cfg)
    s = _overspeed_on_the_glide_path(law, 10.0)
    floor = -law.aircraft.approach["speed_brake_drag"]
    modes, thrusts = [], []
    for k in range(1000):
        thrusts.append(law.step(s, 0.01 * k, 0.01)[1])
        modes.append(law.mode)
    first = modes.index(MODES.index("go_around"))
    assert all(m == MODES.index("go_around") for m in modes[first:])
    assert thrusts[first - 1] == floor and thrusts[first - 2] > floor
    t0, h0 = law.go_around_start
    assert h0 == 200.0 and t0 == pytest.approx(0.01 * first)
    assert law.references(s, t0 + 10.0) == pytest.approx((200.0 + 10.0 * cfg.go_around_climb, cfg.go_around_climb))
    assert law.references(s, t0 + 60.0) == (cfg.go_around_height, 0.0)
    slower = H2Law(cfg)
    s = _overspeed_on_the_glide_path(slower, cfg.go_around_dV - 1.0)
    for k in range(1000):
        slower.step(s, 0.01 * k, 0.01)
    assert slower.go_around_start is None and slower.mode == MODES.index("glide")
    s.alpha = slower.aircraft.alpha_max
    slower.step(s, 10.0, 0.01)
    assert slower.mode == MODES.index("go_around")


def test_scaled_side_velocity_feeds_back_v_times_the_design_airspeed_over_the_airspeed():
    """``scaled_side_velocity`` (ours, on by default): x_p's v is (v - v_trim) V_design / V, so
    the v equation's kinematic term -u r keeps its design coefficient at any airspeed
    (docs/controllers.md, "The microburst"); off, v is the ground-relative body velocity as
    designed."""
    g = H2Law().gains
    s = Inputs(u=80.0, v=2.0, w=g.state[2], theta=g.state[7], V=80.0, h_runway=600.0, h_ref=600.0)
    iv = 4
    plain = H2Law(H2Config(scaled_side_velocity=False)).plant_deviation(s)[iv]
    scaled = H2Law().plant_deviation(s)[iv]
    assert plain == 2.0 - g.state[1]
    assert scaled == pytest.approx((2.0 - g.state[1]) * g.airspeed / 80.0, rel=1e-12)
