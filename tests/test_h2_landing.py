"""ControllerH2 through the master: the short final (scenarios/landing/short-final.toml) flown by
the reliable H2 law in still air and with an aileron stuck at its travel, and the standard H2
law on the same fault ([Liao2005]'s checks, docs/controllers.md "H2 landings through the
master")."""

from __future__ import annotations

import pytest
from ftfc.scenario import load_scenario
from ftfc_fmus.common.units import DEG
from ftfc_fmus.runway.model import GlidePath, RunwaySettings

RECORD = ["runway.x_runway", "runway.h_runway", "runway.d_lon", "runway.d_lat"]
BOX = (200.0 * 0.3048, 2700.0 * 0.3048, 70.0 * 0.3048)
"""AC 120-28D's touchdown box as the landing study adopts it: earliest and latest distance past
the threshold, largest distance of the outer main gear from the centreline [m]."""


def _fly(fmu_dir, root, tmp_path, law: int, failure: str = ""):
    from ftfc.run import run_scenario

    case = tmp_path / "case.toml"
    case.write_text(f'extends = "{root / "scenarios" / "landing" / "short-final.toml"}"\nname = "h2-case"\n'
                    + failure)
    sc = load_scenario(case)
    run = run_scenario(sc, controller="H2", fmu_dir=fmu_dir, build=False, plots=False,
                       record=RECORD, parameters={"controller.law": law})
    glide = (run.results["runway.x_runway"] < GlidePath.of(RunwaySettings(**sc.runway)).x_flare) & (
        run.results.time > 0.0)
    return sc, run, glide


def _in_box(td) -> bool:
    return (td is not None and td["contact"] == "main_gear" and BOX[0] <= td["x_runway"] <= BOX[1]
            and td["gear_lat"] <= BOX[2])


STUCK_DA_LEFT_DOWN = ('[[failure]]\nsurface = "da_left"\nmode = "lock"\nlock_at_angle = true\n'
                      'lock_angle = -0.325\ntime = 2.0\n')
"""The left aileron stuck trailing edge down at its travel (a [Liao2005] vertex fault) from 2 s."""


def test_reliable_h2_lands_the_short_final_on_the_glide_path_and_in_the_box(fmu_dir, root, tmp_path):
    """Still air: |d_lat| <= 0.1 m and |d_lon| <= 0.5 m (eq. 50 below 150 m) on the glide path,
    touchdown on the main gear inside the box at the flare's sink (0.4 m/s, within 0.15),
    wings level, the thrust commanded by the law (the pilot does not feed it)."""
    sc, run, glide = _fly(fmu_dir, root, tmp_path, 0)
    td = run.summary["touchdown"]
    assert _in_box(td), td
    assert abs(td["sink_rate"] - sc.runway["flare_sink"]) < 0.15 and abs(td["phi"]) < 1.0 * DEG
    assert abs(run.results["runway.d_lat"][glide]).max() <= 0.1
    assert abs(run.results["runway.d_lon"][glide]).max() <= 0.5


def test_reliable_h2_lands_with_an_aileron_stuck_where_the_standard_law_departs(fmu_dir, root, tmp_path):
    """The left aileron stuck at -0.325 rad from 2 s, at 60 m: the reliable law keeps |d_lat|
    <= 10 m ([Liao2005]'s bound for a stuck fault) and lands in the box; the fault's transient
    reaches |d_lon| 0.71 m 0.9 s after it (measured; below 1 m asserted), eq. 50's 0.5 m holds
    from 8 s after it. The standard H2 law (designed for the normal aircraft, unstable at this
    vertex in Table 1) rolls over before the threshold."""
    _, run, glide = _fly(fmu_dir, root, tmp_path, 0, STUCK_DA_LEFT_DOWN)
    assert _in_box(run.summary["touchdown"]), run.summary["touchdown"]
    d_lon = abs(run.results["runway.d_lon"])
    assert abs(run.results["runway.d_lat"][glide]).max() <= 10.0
    assert d_lon[glide].max() <= 1.0 and d_lon[glide & (run.results.time > 10.0)].max() <= 0.5
    _, standard, _ = _fly(fmu_dir, root, tmp_path, 1, STUCK_DA_LEFT_DOWN)
    td = standard.summary["touchdown"]
    assert td is not None and td["contact"] != "main_gear" and td["x_runway"] < 0.0


def test_the_pilot_does_not_feed_the_thrust_of_a_law_that_commands_it(fmu_dir):
    """ControllerH2's thrust_cmd drives airframe.thrust; the pilot's thrust target is dropped."""
    from ftfc.system import add_runway, default_system, pilot_targets, prune_connections
    from ftfc_fmus.common.contract import PILOT_TARGETS

    system = default_system(fmu_dir, "H2")
    add_runway(system, fmu_dir)
    prune_connections(system)
    assert ("controller", "thrust_cmd", "airframe", "thrust") in system.connections
    assert "thrust" not in pilot_targets(system, PILOT_TARGETS)
    fed = {(c[2], c[3]) for c in system.connections if c[0] == "runway"}
    assert {("controller", n) for n in ("x_runway", "d_lat", "h_runway", "h_ref", "hdot_ref")} <= fed


def test_on_a_runway_heading_east_it_lands_as_on_one_heading_north(fmu_dir, root, tmp_path):
    """The law takes psi relative to the runway's heading from the runway's own signal
    (heading_runway at engagement), so the short final turned to a runway heading 090 lands
    where the northbound one does (it had a runway_heading parameter, 0 unless set)."""
    from ftfc.run import run_scenario

    case = tmp_path / "east.toml"
    case.write_text(f'extends = "{root / "scenarios" / "landing" / "short-final.toml"}"\nname = "h2-east"\n'
                    '[parameters]\n"airframe.psi0" = 1.5707963267948966\n'
                    '[runway]\nthreshold_n = 0.0\nthreshold_e = 1359.0\nheading_deg = 90.0\n')
    east = run_scenario(load_scenario(case), controller="H2", fmu_dir=fmu_dir, build=False, plots=False,
                        record=RECORD).summary["touchdown"]
    _, north, _ = _fly(fmu_dir, root, tmp_path, 0)
    north = north.summary["touchdown"]
    assert _in_box(east) and abs(east["d_lat"]) < 0.1
    assert east["x_runway"] == pytest.approx(north["x_runway"], abs=1.0)


def test_crab_heading_points_the_ground_track_along_the_track():
    """trim.crab_heading: air velocity at the heading plus the wind is along the track, for a
    wind from either side and a track not north; no crab in still air (the same float)."""
    import math

    from ftfc_fmus.airframe.trim import TrimError, crab_heading

    for track, wind_n, wind_e in ((0.0, 0.0, 4.4), (0.0, 1.0, -3.0), (1.2, -2.0, 5.0)):
        psi = crab_heading(track, 65.0, wind_n, wind_e)
        north, east = 65.0 * math.cos(psi) + wind_n, 65.0 * math.sin(psi) + wind_e
        assert math.atan2(east, north) == pytest.approx(track, abs=1e-12)
    assert crab_heading(0.3, 65.0, 0.0, 0.0) == 0.3
    with pytest.raises(TrimError, match="cross wind"):
        crab_heading(0.0, 65.0, 0.0, 70.0)


def test_reliable_h2_holds_the_centreline_in_the_lateral_turbulence(fmu_dir, root):
    """scenarios/landing/lateral-turbulence.toml (light lateral Dryden, seed 1), the whole
    approach: [Liao2005]'s |d_lat| <= 5 m on the glide path (measured 0.42 m), touchdown in the
    box. The flight starts crabbed into the turbulence's initial gust (airframe.crab0 of the
    landing scenarios): ground track along the runway at t = 0, the heading turned by
    -asin(wind_e / V0). Started un-crabbed it drifted across the centreline at the gust's
    4.4 m/s and |d_lat| peaked at 6.9 m at 2.4 s (0.35 m after 20 s)."""
    import math

    from ftfc.run import run_scenario

    sc = load_scenario(root / "scenarios" / "landing" / "lateral-turbulence.toml")
    run = run_scenario(sc, controller="H2", fmu_dir=fmu_dir, build=False, plots=False,
                       record=RECORD + ["airframe.psi", "airframe.chi", "wind.wind_e"])
    r = run.results
    assert abs(r["wind.wind_e"][0]) > 2.0       # a gust at the start: the case the crab is for
    assert r["airframe.chi"][0] == pytest.approx(0.0, abs=1e-12)
    assert r["airframe.psi"][0] == pytest.approx(-math.asin(r["wind.wind_e"][0] / 65.0), abs=1e-12)
    glide = (r["runway.x_runway"] < GlidePath.of(RunwaySettings(**sc.runway)).x_flare) & (r.time > 0.0)
    assert abs(r["runway.d_lat"][glide]).max() <= 5.0
    assert _in_box(run.summary["touchdown"]), run.summary["touchdown"]


def test_reliable_h2_lands_through_the_microburst_and_goes_around_when_asked(fmu_dir, root):
    """scenarios/landing/microburst.toml ([Liao2005] eq. 16). The paper's law (the default, no
    go-around) holds the path through the updraft at the thrust floor, the airspeed rising to
    81 m/s, and through the reversal at 300 ft: |d_lon| at most 10 m on the glide path (the
    issue's wind-shear check; measured 3.5 m), touchdown in the box. With the side velocity as
    designed (not scaled by the airspeed) the lateral loop is unstable there and it rolls over:
    first contact a wingtip before the threshold. With the go-around (ours, `go_around=true`:
    the updraft's sudden alpha reaches alpha_max at 510 ft) it climbs away wings level to
    go_around_height and flies level at V_glide: no touchdown by the end of the flight (200 s),
    alpha back near trim."""
    from ftfc.run import run_scenario
    from ftfc_fmus.common.aircraft import citation
    from ftfc_fmus.controller.h2 import GO_AROUND, H2Config

    sc = load_scenario(root / "scenarios" / "landing" / "microburst.toml")
    signals = RECORD + ["airframe.phi", "airframe.alpha", "airframe.V", "controller.mode"]
    glide_of = GlidePath.of(RunwaySettings(**sc.runway)).x_flare
    paper = run_scenario(sc, controller="H2", fmu_dir=fmu_dir, build=False, plots=False, record=signals)
    r = paper.results
    glide = (r["runway.x_runway"] < glide_of) & (r.time > 0.0)
    assert _in_box(paper.summary["touchdown"])
    assert abs(r["runway.d_lon"][glide]).max() <= 10.0
    assert r["airframe.V"].max() > 78.0
    unscaled = run_scenario(sc, controller="H2", fmu_dir=fmu_dir, build=False, plots=False, record=signals,
                            parameters={"controller.scaled_side_velocity": False})
    td = unscaled.summary["touchdown"]
    assert td is not None and td["contact"] != "main_gear" and td["x_runway"] < 0.0
    run = run_scenario(sc, controller="H2", fmu_dir=fmu_dir, build=False, plots=False, record=signals,
                       parameters={"controller.go_around": True})
    r = run.results
    assert run.summary["touchdown"] is None
    around = r["controller.mode"] == GO_AROUND
    assert around.any() and around[around.argmax():].all()      # once on, held
    assert r["runway.h_runway"][-1] == pytest.approx(H2Config().go_around_height, abs=1.0)
    assert abs(r["airframe.phi"]).max() < 1.0 * DEG
    assert r["airframe.alpha"][-1] < citation().alpha_max - 0.1
    assert abs(r["airframe.V"][-1] - 65.0) < 1.0
