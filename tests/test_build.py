"""Build pipeline: incremental builds, unique module names, bundled data, CLI verdicts."""

import importlib.util
import stat
import zipfile
from concurrent.futures import ProcessPoolExecutor

import pytest
from ftfc.build import FMUS, build_all, source_hash, stored_hash
from ftfc.ssp import read_ssp
from ftfc.system import write_default_ssp


def test_incremental_build_skips_unchanged(tmp_path):
    first, second = [], []
    build_all(tmp_path, log=first.append)
    build_all(tmp_path, log=second.append)
    built = [m for m in first if m.endswith(": built")]
    assert built and all(m.endswith(": up to date") or "skipped" in m for m in second)
    spec = FMUS[0]
    assert stored_hash(tmp_path / f"{spec.identifier}.fmu") == source_hash(spec)


def test_processes_writing_the_same_ssp_at_once_leave_a_whole_archive(fmu_dir, tmp_path):
    """Two ``ftfc run`` after a source change both write build/citation.ssp; with one fixed
    temporary name the second failed ("build/citation.tmp: No such file or directory")."""
    path = tmp_path / "citation.ssp"
    with ProcessPoolExecutor(2) as pool:
        done = list(pool.map(write_default_ssp, [fmu_dir] * 8, [path] * 8))
    assert done == [path] * 8
    assert set(read_ssp(path, cache_dir=tmp_path / "cache").components) >= {"airframe", "identifier"}
    assert [p.name for p in tmp_path.iterdir() if p.suffix == ".tmp"] == []
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_every_fmu_bundles_unique_module_names_and_the_data_file(fmu_dir):
    seen = {}
    for spec in FMUS:
        path = fmu_dir / f"{spec.identifier}.fmu"
        assert path.is_file(), f"{path} was not built: nothing to check"
        with zipfile.ZipFile(path) as zf:
            names = zf.namelist()
        tops = {n.split("/")[1].removesuffix(".py") for n in names
                if n.startswith("resources/") and (n.endswith(".py") or n.count("/") > 1)}
        ours = tops - {"pythonfmu", "ftfc_build.json", "slavemodule.txt", "__pycache__"}
        assert ours == {spec.package, spec.script_module}, ours
        assert f"resources/{spec.package}/data/citation500.toml" in names
        for top in ours:
            assert top not in seen, f"{top} in {seen.get(top)} and {spec.identifier}"
            seen[top] = spec.identifier


def test_every_bundled_module_carries_its_hash_checked_bytecode(fmu_dir):
    """fmpy extracts an FMU into a new folder at every load: without the bytecode in the FMU
    every process compiled the bundled modules anew. The .pyc beside each source is checked
    against the source's hash (PEP 552), so an edited source is compiled, not the stale code."""
    for spec in FMUS:
        with zipfile.ZipFile(fmu_dir / f"{spec.identifier}.fmu") as zf:
            names = set(zf.namelist())
            sources = [n for n in names if n.startswith("resources/") and n.endswith(".py")]
            assert f"resources/{spec.package}/common/fmi.py" in sources
            for name in sources:
                pyc = importlib.util.cache_from_source(name, optimization="")
                assert pyc in names, f"{spec.identifier}: no bytecode for {name}"
                header = zf.read(pyc)[:16]
                assert header[:4] == importlib.util.MAGIC_NUMBER and int.from_bytes(header[4:8], "little") == 0b11
                assert header[8:] == importlib.util.source_hash(zf.read(name)), name


def test_every_variable_of_every_fmu_has_a_description_and_every_real_a_unit(fmu_dir):
    from fmpy import read_model_description

    for spec in FMUS:
        md = read_model_description(str(fmu_dir / f"{spec.identifier}.fmu"))
        units = {u.name for u in md.unitDefinitions}
        for v in md.modelVariables:
            assert v.description, f"{spec.identifier}.{v.name}: no description"
            if v.type == "Real":
                assert v.unit in units, f"{spec.identifier}.{v.name}: unit {v.unit!r} not defined"


def test_one_build_compiles_a_kernel_source_once_and_a_failing_one_once(tmp_path, monkeypatch):
    from ftfc import build
    from ftfc.kernel_build import FMUS_COMMON, KernelBuildError

    calls = []

    def fake_compile(source, dest_dir, glue=None):
        calls.append(source.read_bytes())
        if b"broken" in source.read_bytes():
            raise KernelBuildError(f"{source.name}: cc failed: broken")
        target = dest_dir / f"{source.stem}.so"
        target.write_bytes(b"module of " + source.read_bytes())
        return target

    monkeypatch.setattr(build, "compile_kernel", fake_compile)
    modules = build.KernelModules()
    stages = [tmp_path / f"fmu{i}" for i in range(3)]
    for stage, text in zip(stages, (b"int a;", b"int a;", b"int b;")):
        stage.mkdir()
        (stage / "k.c").write_bytes(text)
        modules.compile_into(stage / "k.c", FMUS_COMMON)
    assert calls == [b"int a;", b"int b;"]                     # the second FMU got a copy
    assert [(s / "k.so").read_bytes() for s in stages] == [b"module of int a;"] * 2 + [b"module of int b;"]
    for stage in stages[:2]:
        (stage / "k.c").write_bytes(b"broken")
        with pytest.raises(KernelBuildError, match="broken"):
            modules.compile_into(stage / "k.c", FMUS_COMMON)
    assert calls.count(b"broken") == 1
