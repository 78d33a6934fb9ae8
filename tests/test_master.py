"""Master algorithm on tiny FMUs and the airframe: coupling, multirate, NaN stop, refusals."""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from ftfc.cosim import CoSimulation, SimulationError, build_plans, finite_check, unnamed_plans
from ftfc.errors import FtfcError
from ftfc.fmu_unit import InPort
from ftfc.pilot import Constant, Pilot, Table
from ftfc.ssp import Component, System
from tiny.build import BROKEN_CTOR, NAN, PASS, RAISES, WARN_FAIL, build, build_c_pass


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("tiny")
    return {
        "PassA": build(PASS, "PassA", "tiny_pass_a", out, expr=""),
        "PassB": build(PASS, "PassB", "tiny_pass_b", out, expr=""),
        "ClashOne": build(PASS, "ClashOne", "clash", out / "one", expr="+ 1.0"),
        "ClashTwo": build(PASS, "ClashTwo", "clash", out / "two", expr="+ 2.0"),
        "Nan": build(NAN, "Nan", "tiny_nan", out, ),
        "Broken": build(BROKEN_CTOR, "Broken", "tiny_broken", out),
        "WarnFail": build(WARN_FAIL, "WarnFail", "tiny_warn_fail", out),
        "Raises": build(RAISES, "Raises", "tiny_raises", out),
    }


def _step_pilot():
    programs = {"p_ref": Table([0.0, 0.1, 0.1, 1.0], [0.0, 0.0, 1.0, 1.0]), "q_ref": Constant(0.0),
                "beta_ref": Constant(0.0), "thrust": Constant(0.0)}
    return Pilot(programs)


def _chain(tiny, **kw):
    system = System("chain", {"a": Component("a", tiny["PassA"]), "b": Component("b", tiny["PassB"])},
                    [("a", "y", "b", "x")])
    return CoSimulation(system, step_size=0.01, pilot=_step_pilot(), pilot_targets={"p_ref": ("a", "x")}, **kw)


def _first_one(res, name):
    return round(float(res.time[np.argmax(res[name] > 0.5)]), 6)


def test_jacobi_delays_every_hop_gauss_seidel_only_feedback(tiny):
    with _chain(tiny) as sim:
        jac = sim.run(0.5)
    with _chain(tiny, coupling="gauss-seidel", order=["a", "b"]) as sim:
        gs = sim.run(0.5)
    # the pilot steps to 1 at t = 0.1; a passes its input on at the end of the step
    assert _first_one(jac, "pilot.p_ref") == 0.1
    assert _first_one(jac, "a.y") == 0.11
    assert _first_one(jac, "b.y") == 0.12      # one more communication step per hop
    assert _first_one(gs, "a.y") == 0.11
    assert _first_one(gs, "b.y") == 0.11       # b reads a's fresh output


@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="no C compiler")
def test_runs_a_compiled_c_fmu_beside_a_python_one(tiny, tmp_path):
    """A non-Python FMU (called with the GIL released, as fmpy does) in a chain with a
    pythonfmu one gives the same timing as two pythonfmu FMUs, in both couplings."""
    system = System("mixed", {"a": Component("a", build_c_pass("CPass", tmp_path)),
                              "b": Component("b", tiny["PassB"])}, [("a", "y", "b", "x")])
    for coupling, b_first in (("jacobi", 0.12), ("gauss-seidel", 0.11)):
        kw = {"order": ["a", "b"]} if coupling == "gauss-seidel" else {}
        with CoSimulation(system, step_size=0.01, pilot=_step_pilot(), pilot_targets={"p_ref": ("a", "x")},
                          coupling=coupling, **kw) as sim:
            res = sim.run(0.5)
        assert _first_one(res, "a.y") == 0.11
        assert _first_one(res, "b.y") == b_first
        assert res["b.y"][-1] == 1.0


def test_multirate_steps_slow_instance_every_n(tiny):
    with _chain(tiny, multirate={"b": 3}) as sim:
        res = sim.run(0.3)
    b = res["b.y"]
    changes = np.flatnonzero(np.diff(b) != 0)
    assert len(changes) == 1 and (changes[0] + 1) % 3 == 0


def test_nan_stops_run_naming_instance_variable_time_and_keeps_results(tiny):
    system = System("nan", {"bad": Component("bad", tiny["Nan"])}, [])
    with CoSimulation(system, step_size=0.01) as sim:
        with pytest.raises(SimulationError, match=r"instance bad, variable y at t = 0\.5 s") as info:
            sim.run(1.0)
    res = info.value.results
    assert res is not None and res.time[-1] == pytest.approx(0.49)
    assert np.isfinite(res["bad.y"]).all()


def test_refuses_same_module_name_with_different_content(tiny):
    system = System("clash", {"one": Component("one", tiny["ClashOne"]), "two": Component("two", tiny["ClashTwo"])},
                    [])
    with pytest.raises(FtfcError, match=r"ClashOne.fmu \(one\) and ClashTwo.fmu \(two\).*'clash'"):
        CoSimulation(system)


def test_two_instances_of_one_fmu_are_fine(tiny):
    system = System("twins", {"a": Component("a", tiny["PassA"]), "b": Component("b", tiny["PassA"])},
                    [("a", "y", "b", "x")])
    with CoSimulation(system) as sim:
        res = sim.run(0.05)
    assert len(res.time) == 6


def test_unit_mismatch_is_refused_and_missing_unit_accepted(tiny, fmu_dir):
    af = Component("airframe", fmu_dir / "Airframe.fmu")
    act = Component("actuators", fmu_dir / "Actuators.fmu")
    system = System("units", {"airframe": af, "actuators": act}, [("airframe", "V", "actuators", "alpha")])
    with pytest.raises(FtfcError, match=r"airframe.V -> actuators.alpha: units differ \(m/s -> rad\)"):
        CoSimulation(system)
    # a tiny pythonfmu FMU declares no unit: connecting it is allowed
    system = System("units", {"airframe": af, "a": Component("a", tiny["PassA"])}, [("airframe", "alpha", "a", "x")])
    with CoSimulation(system) as sim:
        res = sim.run(0.02)
    assert res["a.y"][-1] == pytest.approx(res["airframe.alpha"][0])


def test_unknown_variable_in_connection_is_refused(tiny):
    system = System("bad", {"a": Component("a", tiny["PassA"]), "b": Component("b", tiny["PassB"])},
                    [("a", "nope", "b", "x")])
    with pytest.raises(FtfcError, match="a has no output 'nope'"):
        CoSimulation(system)


def test_fmu_that_fails_to_instantiate(tiny):
    system = System("broken", {"x": Component("x", tiny["Broken"])}, [])
    with pytest.raises(FtfcError, match="instance x: .*Broken.fmu failed to instantiate"):
        CoSimulation(system)


def test_fmu_that_is_not_cosimulation(tmp_path):
    fake = tmp_path / "ME.fmu"
    with zipfile.ZipFile(fake, "w") as zf:
        zf.writestr("modelDescription.xml", '<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" '
                    'modelName="me" guid="{x}"><ModelExchange modelIdentifier="me"/><ModelVariables>'
                    '</ModelVariables><ModelStructure/></fmiModelDescription>')
    with pytest.raises(FtfcError, match="instance m: .*ME.fmu is not a co-simulation FMU"):
        CoSimulation(System("me", {"m": Component("m", fake)}, []))


def test_missing_fmu_file(tmp_path):
    with pytest.raises(FtfcError, match="instance m: FMU file .*nope.fmu not found"):
        CoSimulation(System("x", {"m": Component("m", tmp_path / "nope.fmu")}, []))


def test_parameter_errors_name_instance_and_variable(fmu_dir):
    system = System("af", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu")}, [])
    with pytest.raises(FtfcError, match="unknown instance 'wing'"):
        CoSimulation(system, parameters={"wing.span": 3.0})
    with pytest.raises(FtfcError, match="parameter 'airframe': expected \"instance.variable\""):
        CoSimulation(system, parameters={"airframe": 3.0})
    with pytest.raises(FtfcError, match="record: an empty list of signals"):
        CoSimulation(system, record=[])
    with CoSimulation(system) as sim, pytest.raises(FtfcError, match="record: an empty list of signals"):
        sim.run(0.1, record=[])
    with pytest.raises(FtfcError, match="instance airframe has no variable 'h00'"):
        CoSimulation(system, parameters={"airframe.h00": 3.0})
    with pytest.raises(FtfcError, match=r"airframe.substeps = 1.5: expected an integer"):
        CoSimulation(system, parameters={"airframe.substeps": 1.5})
    with pytest.raises(FtfcError, match=r"airframe.h0 = 'high': expected a finite number"):
        CoSimulation(system, parameters={"airframe.h0": "high"})


def test_bad_step_and_stop_time(fmu_dir):
    system = System("af", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu")}, [])
    for h in (0.0, -0.01, float("nan"), float("inf")):
        with pytest.raises(FtfcError, match="step size"):
            CoSimulation(system, step_size=h)
    with CoSimulation(system) as sim:
        for t in (0.0, -1.0, float("nan")):
            with pytest.raises(FtfcError, match="stop time"):
                sim.run(t)
        for t in (0.004, 1.003):     # shorter than a step; not on a communication point
            with pytest.raises(FtfcError, match=f"stop time {t:g} s: not a whole number of 0.01 s steps"):
                sim.run(t)


def test_airframe_trimmed_start_has_no_transient(fmu_dir):
    system = System("af", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu")}, [])
    pilot = Pilot({"p_ref": Constant(0.0), "q_ref": Constant(0.0), "beta_ref": Constant(0.0),
                   "thrust": __import__("ftfc.pilot", fromlist=["HoldSignal"]).HoldSignal("airframe.thrust_trim")})
    with CoSimulation(system, pilot=pilot, pilot_targets={"thrust": ("airframe", "thrust")}) as sim:
        res = sim.run(10.0)
    assert np.max(np.abs(res["airframe.h"] - 2000.0)) < 0.05
    assert np.max(np.abs(res["airframe.q"])) < 1e-5


def test_recording_a_subset_gives_the_same_metrics(fmu_dir, root):
    from ftfc.run import run_scenario
    from ftfc.study.metrics import metric_columns

    scenario = root / "tests" / "data" / "short_failure.toml"
    full = run_scenario(scenario, controller="ANDI", fmu_dir=fmu_dir, build=False, plots=False)
    part = run_scenario(scenario, controller="ANDI", fmu_dir=fmu_dir, build=False, plots=False,
                        record=metric_columns())
    assert sorted(part.results.names) == sorted(metric_columns())
    assert part.summary["metrics"] == full.summary["metrics"]


def test_a_master_that_fails_to_set_up_frees_what_it_loaded(fmu_dir, tmp_path, monkeypatch):
    """An error after the FMUs are instantiated (here a bad parameter of the second instance)
    frees every instance (the process-level consequence is tested in
    test_scenario.py::test_cli_run_that_fails_after_loading_exits_cleanly; the extracted
    folders stay for the process's next flight: tests/test_fmu_folders.py)."""
    import ftfc.fmu_unit as fmu_unit

    freed = []
    real_free = fmu_unit.FmuUnit.free
    monkeypatch.setattr(fmu_unit.FmuUnit, "free", lambda unit, initialized: freed.append(unit.name)
                        or real_free(unit, initialized))
    system = System("two", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu"),
                            "actuators": Component("actuators", fmu_dir / "Actuators.fmu")}, [])
    with pytest.raises(FtfcError, match="instance actuators has no variable 'nope'"):
        CoSimulation(system, parameters={"actuators.nope": 1.0})
    assert sorted(freed) == ["actuators", "airframe"]


def test_a_failing_fmu_is_reported_in_its_own_words_and_its_messages_kept(tiny):
    system = System("w", {"w": Component("w", tiny["WarnFail"])}, [])
    with CoSimulation(system, step_size=0.1) as sim:
        with pytest.raises(SimulationError, match=r"instance w: fmi2DoStep\* failed at t = 0.4 s: rotor stalled$"):
            sim.run(1.0)
        assert sim.messages() == ["w [Warning] gusty start", "w [Error] rotor stalled"]


def test_a_bad_parameter_is_reported_with_the_fmus_reason(fmu_dir):
    system = System("af", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu")}, [])
    with CoSimulation(system, parameters={"airframe.substeps": 0}) as sim:
        with pytest.raises(FtfcError, match=r"^instance airframe: initialization failed: substeps = 0: must be >= 1$"):
            sim.initialize()


def test_an_exception_in_a_project_fmu_is_reported_with_type_and_place(tiny):
    """pythonfmu's own report of a Python exception gives its repr at most (never where it
    was raised); the adapter base logs type, message and place, and the master reports it."""
    system = System("r", {"r": Component("r", tiny["Raises"])}, [])
    with CoSimulation(system, step_size=0.05) as sim:
        with pytest.raises(SimulationError, match=r"instance r: fmi2DoStep\* failed at t = 0.15 s: "
                           r"ZeroDivisionError: float division by zero \(in tiny_raises.py:\d+, do_step\)$"):
            sim.run(1.0)


def test_close_releases_each_pythonfmu_librarys_state(fmu_dir, monkeypatch):
    """close() frees each instance, then calls its library's finalizePythonInterpreter (the
    workaround for pythonfmu 0.7's double release at process exit; the process-level check
    is tests/test_exit_cleanup.py, under valgrind)."""
    import ftfc.fmu_unit as fmu_unit

    released = []
    real = fmu_unit.release_pythonfmu_state
    monkeypatch.setattr(fmu_unit, "release_pythonfmu_state", lambda unit: released.append(unit.name) or real(unit))
    system = System("two", {"airframe": Component("airframe", fmu_dir / "Airframe.fmu"),
                            "actuators": Component("actuators", fmu_dir / "Actuators.fmu")}, [])
    with CoSimulation(system) as sim:
        sim.initialize()
        sim.run(0.05)
    assert released == ["airframe", "actuators"]


def _fake_unit(name: str, multiple: int, store: np.ndarray, index: int):
    """What ``build_plans`` reads of a unit: one Real input port (fed by ``store[index]``)
    and one Real output port with one connected and two recorded values."""
    port_in = InPort("Real", [7], store, [index])
    port_out = SimpleNamespace(kind="Real", vr="vr", n_connected=1, n_recorded=2, buf="obuf")
    return SimpleNamespace(name=name, multiple=multiple, inputs=[port_in], outputs=[port_out], c=f"c-{name}",
                           set={"Real": f"set-{name}"}, get={"Real": f"get-{name}"}, do_step=f"step-{name}")


def test_plans_name_their_fields_and_the_loop_gets_plain_tuples_of_the_same_calls():
    """Jacobi, a at every step and b every second: two phases; b pushes and steps in phase 0
    only and is pulled (all it records, being multirate) at the end of phase 1."""
    store = np.array([10.0, 20.0, 30.0])
    plans = build_plans([_fake_unit("a", 1, store, 2), _fake_unit("b", 2, store, 0)], "jacobi", 0.01)
    assert len(plans) == 2 and len(plans[0].plain) == 1          # one stage holds every unit
    phase0, phase1 = plans[0].plain[0], plans[1].plain[0]
    assert [s.unit.name for s in phase0.steps] == ["a", "b"] and [s.unit.name for s in phase1.steps] == ["a"]
    assert phase0.steps[1].ch.value == pytest.approx(0.02) and phase0.pushes[1].set_fn == "set-b"
    # one take gathers both units' inputs; each push sets its own window of that buffer
    (gather,) = phase0.gathers
    gather.take(gather.idx, out=gather.view)
    assert list(gather.view) == [30.0, 10.0] and [list(p.buf) for p in phase0.pushes] == [[30.0], [10.0]]
    assert len(phase1.gathers) == 1 and list(phase1.gathers[0].idx) == [2]   # b does not start in phase 1
    assert [p.unit.name for p in phase0.pulls] == ["a"] and [p.unit.name for p in phase1.pulls] == ["a", "b"]
    assert phase1.pulls[1].n.value == 2 and phase0.pulls[0].n.value == 1
    assert plans[0].recording[0].pulls[0].n.value == 2             # a recording step pulls the recorded too
    plain = unnamed_plans(plans)
    for named_plan, plain_plan in zip(plans, plain):
        for named_stages, plain_stages in zip(named_plan, plain_plan):
            for named, unnamed in zip(named_stages, plain_stages):
                for calls, plain_calls in zip(named, unnamed):
                    assert all(type(c) is tuple for c in plain_calls) and plain_calls == [tuple(c) for c in calls]


def test_the_finite_check_sees_nan_and_inf_but_not_large_finite_values():
    values = np.array([1e308, 1e308, -3.0])          # their sum overflows; every value is finite
    check = finite_check(values)
    assert check()
    for bad in (np.nan, np.inf, -np.inf):
        values[2] = bad
        assert not check()
    values[2] = 0.0
    assert check()
