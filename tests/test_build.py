"""Build pipeline: incremental builds, unique module names, bundled data, CLI verdicts."""

import subprocess
import sys
import zipfile

from ftfc.build import FMUS, build_all, source_hash, stored_hash


def test_incremental_build_skips_unchanged(tmp_path):
    first, second = [], []
    build_all(tmp_path, log=first.append)
    build_all(tmp_path, log=second.append)
    built = [m for m in first if m.endswith(": built")]
    assert built and all(m.endswith(": up to date") or "skipped" in m for m in second)
    spec = FMUS[0]
    assert stored_hash(tmp_path / f"{spec.identifier}.fmu") == source_hash(spec)


def test_every_fmu_bundles_unique_module_names_and_the_data_file(fmu_dir):
    seen = {}
    for spec in FMUS:
        path = fmu_dir / f"{spec.identifier}.fmu"
        if not path.exists():
            continue
        with zipfile.ZipFile(path) as zf:
            names = zf.namelist()
        tops = {n.split("/")[1].removesuffix(".py") for n in names
                if n.startswith("resources/") and (n.endswith(".py") or n.count("/") > 1)}
        ours = tops - {"pythonfmu", "ftfc_build.json", "slavemodule.txt"}
        assert ours == {spec.package, spec.script_module}, ours
        assert f"resources/{spec.package}/data/citation500.toml" in names
        for top in ours:
            assert top not in seen, f"{top} in {seen.get(top)} and {spec.identifier}"
            seen[top] = spec.identifier


def _ftfc(*args):
    return subprocess.run([sys.executable, "-m", "ftfc.cli", *args], capture_output=True, text=True)


def test_cli_trim_prints_trim_and_fails_cleanly():
    ok = _ftfc("trim", "--altitude", "2000", "--airspeed", "90")
    assert ok.returncode == 0 and "alpha 0.0551 rad" in ok.stdout
    bad = _ftfc("trim", "--airspeed", "30")
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "below stall" in bad.stderr and "Traceback" not in bad.stderr
    for args, message in ((("--mass", "0"), "mass = 0.0 kg: must be positive"),
                          (("--mass", "-3"), "mass = -3.0 kg: must be positive"),
                          (("--airspeed", "inf"), "must be positive and finite")):
        bad = _ftfc("trim", *args)
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and message in bad.stderr, bad.stderr


def test_cli_validate_verdict_per_fmu(fmu_dir, tmp_path):
    junk = tmp_path / "junk.fmu"
    junk.write_text("not a zip")
    res = _ftfc("validate", str(fmu_dir / "Airframe.fmu"), str(junk))
    lines = res.stdout.strip().splitlines()
    assert res.returncode == 1 and len(lines) == 2
    assert lines[0].endswith(": OK") and "FAIL" in lines[1]


def test_cli_validate_an_ssp_checks_its_fmus_and_the_system(fmu_dir, tmp_path):
    import re

    ssp = fmu_dir.parent / "citation.ssp"
    _ftfc("build", "--out", str(fmu_dir), "--quiet")          # (re)writes build/citation.ssp
    res = _ftfc("validate", str(ssp))
    lines = res.stdout.strip().splitlines()
    assert res.returncode == 0 and len(lines) == 5 and all(line.endswith(": OK") for line in lines), res.stdout
    assert lines[-1] == f"{ssp}: system: OK"
    # the same archive with the initial airspeed below stall: the FMUs are fine, the system is not
    bad = tmp_path / "slow.ssp"
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(bad, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "SystemStructure.ssd":
                data, n = re.subn(rb'(<ssv:Parameter name="V0">\s*<ssv:Real value=")[^"]*', rb"\g<1>5.0", data)
                assert n == 1
            dst.writestr(name, data)
    res = _ftfc("validate", str(bad))
    lines = res.stdout.strip().splitlines()
    assert res.returncode == 1 and all(line.endswith(": OK") for line in lines[:-1])
    assert lines[-1].startswith(f"{bad}: system: FAIL: 1 problem(s): instance airframe: initialization failed")
    assert "below stall" in lines[-1]


def test_every_variable_of_every_fmu_has_a_description_and_every_real_a_unit(fmu_dir):
    from fmpy import read_model_description

    for spec in FMUS:
        md = read_model_description(str(fmu_dir / f"{spec.identifier}.fmu"))
        units = {u.name for u in md.unitDefinitions}
        for v in md.modelVariables:
            assert v.description, f"{spec.identifier}.{v.name}: no description"
            if v.type == "Real":
                assert v.unit in units, f"{spec.identifier}.{v.name}: unit {v.unit!r} not defined"
