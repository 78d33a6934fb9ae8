"""Result formats: a run written as CSV, .mat and Parquet holds the same signals (read by
scipy.io.loadmat, pandas and pyarrow without project code, units present), the one reader
reads every format and run folders, a long run streams to disk block by block with the same
file as a run held in memory, ``ftfc export`` converts a stored run, bad input is one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from ftfc import recorder
from ftfc.errors import FtfcError
from ftfc.result_formats import FORMATS, mat_names
from ftfc.results import export_results, find_results, read_results, write_results
from ftfc.run import run_scenario
from ftfc.scenario import scenario_from_dict
from ftfc.study.metrics import metric_columns

pd = pytest.importorskip("pandas", reason="pandas is not installed (pip install -e '.[test]')")
pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed (pip install -e '.[parquet]')")

DATA = Path(__file__).resolve().parent / "data"
STOP = 25.0      # past the failure at 20 s, so the failed flag and the resets move


@pytest.fixture(scope="module")
def runs(fmu_dir, tmp_path_factory):
    """The short failure flight written in each format: {format: Run}."""
    base = tmp_path_factory.mktemp("formats")
    return {fmt: run_scenario(DATA / "short_failure.toml", out=base / fmt, fmu_dir=fmu_dir, build=False,
                              plots=False, stop_time=STOP, format=fmt) for fmt in FORMATS}


def test_every_signal_is_equal_in_the_three_formats_read_without_project_code(runs):
    folder = {fmt: run.out for fmt, run in runs.items()}
    text = pd.read_csv(folder["csv"] / "results.csv")
    mat = scipy.io.loadmat(folder["mat"] / "results.mat")
    table = pd.read_parquet(folder["parquet"] / "results.parquet")
    columns = [str(c[0]) for c in mat["columns"].ravel()]
    variables = [str(v[0]) for v in mat["variables"].ravel()]
    assert columns == list(text.columns) == list(table.columns) == ["time", *runs["csv"].results.names]
    assert len(columns) > 100 and len(text) == int(STOP / 0.01) + 1
    for name, var in zip(columns, variables):
        printed = text[name].to_numpy()
        assert np.allclose(mat[var].ravel(), printed, rtol=1e-15, atol=0.0), name
        assert np.allclose(table[name].to_numpy(), printed, rtol=1e-15, atol=0.0), name
    assert np.array_equal(runs["mat"].results.data, runs["parquet"].results.data)   # the same flight
    assert text["actuators.failed"].iloc[-1] == 1.0 and text["actuators.failed"].iloc[0] == 0.0


def test_units_and_descriptions_are_in_the_mat_and_parquet_files_and_summary(runs):
    mat = scipy.io.loadmat(runs["mat"].out / "results.mat")
    units = dict(zip((str(c[0]) for c in mat["columns"].ravel()), (str(u[0]) if u.size else "" for u in
                                                                   mat["units"].ravel())))
    schema = pq.read_schema(runs["parquet"].out / "results.parquet")
    assert units["time"] == "s" and units["airframe.V"] == "m/s" and units["airframe.p"] == "rad/s"
    assert units["pilot.p_ref"] == "rad/s" and units["airframe.thrust_applied"] == "N"
    for name in ("time", "airframe.V", "pilot.p_ref", "actuators.da"):
        assert schema.field(name).metadata[b"unit"].decode() == units[name], name
    assert schema.field("airframe.V").metadata[b"description"]
    assert any("airspeed" in str(d[0]) for d in mat["descriptions"].ravel() if d.size)
    for fmt, run in runs.items():
        entry = json.loads((run.out / "summary.json").read_text())["files"][f"results{FORMATS[fmt]}"]
        assert entry["format"] == fmt and entry["rows"] == len(run.results.time)
        assert entry["units"] == units and entry["columns"] == list(units)


def test_the_one_reader_reads_every_format_bit_for_bit(runs):
    ref = runs["csv"].results
    for fmt, run in runs.items():
        back = read_results(run.out)                          # a run folder
        assert back.names == ref.names and np.array_equal(back.time, ref.time), fmt
        assert np.array_equal(back.data, run.results.data), fmt
        assert back.units["airframe.V"] == "m/s", fmt
        some = read_results(run.out / f"results{FORMATS[fmt]}", ["airframe.h", "nowhere.x", "airframe.p"])
        assert some.names == ["airframe.h", "airframe.p"], fmt
        assert np.array_equal(some["airframe.p"], ref["airframe.p"]), fmt


def test_a_long_run_streams_block_by_block_to_the_same_file(runs, fmu_dir, tmp_path, monkeypatch):
    monkeypatch.setattr(recorder, "STREAM_BYTES", 64 * 1024)      # this short run counts as long
    monkeypatch.setattr(recorder, "BLOCK_BYTES", 128 * 1024)      # blocks of ~110 rows
    for fmt, held in runs.items():
        run = run_scenario(DATA / "short_failure.toml", out=tmp_path / fmt, fmu_dir=fmu_dir, build=False,
                           plots=False, stop_time=STOP, format=fmt)
        assert run.results.stored == tmp_path / fmt / f"results{FORMATS[fmt]}", fmt
        assert set(run.results.names) == set(metric_columns()) & set(held.results.names), fmt
        assert run.summary["metrics"] == held.summary["metrics"], fmt
        again = read_results(tmp_path / fmt)
        assert again.names == held.results.names and np.array_equal(again.data, held.results.data), fmt
        assert not list((tmp_path / fmt).glob("*.part")), fmt
    assert (tmp_path / "csv" / "results.csv").read_bytes() == (runs["csv"].out / "results.csv").read_bytes()


def test_the_recorder_holds_one_block_when_streaming(monkeypatch):
    monkeypatch.setattr(recorder, "STREAM_BYTES", 0)
    monkeypatch.setattr(recorder, "BLOCK_BYTES", 8 * 3 * 10)       # 10 rows of time + 2 signals

    class Store:
        values, ivalues = np.zeros(2), np.zeros(0, dtype=np.int32)
        index, iindex = {"a.x": 0, "a.y": 1}, {}

    blocks = []

    class Sink:
        def open(self, names, units, descriptions, rows):
            blocks.append(names)

        def append(self, time, block):
            blocks.append((time.copy(), block.copy()))

        def finish(self, info):
            return info

    rec = recorder.Recorder(Store(), ["a.x", "a.y"], 1_000_000, stream=Sink())
    write = rec.row_writer()
    for k in range(35):
        Store.values[:] = (k, -k)
        write(float(k))
    assert rec.data.shape == (10, 2) and rec.count == 35
    assert rec.results({"end": 1}) == {"end": 1}
    assert blocks[0] == ["a.x", "a.y"] and [len(t) for t, _ in blocks[1:]] == [10, 10, 10, 5]
    assert np.array_equal(np.concatenate([b for _, b in blocks[1:]])[:, 1], -np.arange(35.0))


def test_the_recorder_copies_a_contiguous_run_and_scattered_columns_alike():
    """Every Real and every discrete signal in store order (copied from a view of the store)
    and a subset out of order (taken) give the store's current values in every row."""
    class Store:
        values, ivalues = np.zeros(3), np.zeros(2, dtype=np.int32)
        index, iindex = {"a.x": 0, "a.y": 1, "a.z": 2}, {"a.n": 0, "a.b": 1}

    everything = recorder.Recorder(Store(), ["a.x", "a.y", "a.z", "a.n", "a.b"], 4)
    scattered = recorder.Recorder(Store(), ["a.z", "a.x", "a.b"], 4)
    writers = [everything.row_writer(), scattered.row_writer()]
    for k in range(4):
        Store.values[:] = (k, 10 * k, 100 * k)
        Store.ivalues[:] = (-k, k % 2)
        for write in writers:
            write(float(k))
    k = np.arange(4.0)
    assert np.array_equal(everything.data, np.column_stack([k, 10 * k, 100 * k, -k, k % 2]))
    assert np.array_equal(scattered.data, np.column_stack([100 * k, k, k % 2]))
    assert recorder.contiguous_run(Store.values, np.array([1, 2])) is not None
    assert recorder.contiguous_run(Store.values, np.array([2, 0])) is None


def test_a_stored_subset_and_a_scenario_format(fmu_dir, tmp_path):
    raw = {"name": "parq", "stop_time": 1.0, "record": {"format": "parquet"}}
    run = run_scenario(scenario_from_dict(raw, source="inline"), out=tmp_path, fmu_dir=fmu_dir, build=False,
                       plots=False, store=["airframe.h", "airframe.V"])
    assert find_results(tmp_path) == tmp_path / "results.parquet"
    assert read_results(tmp_path).names == ["airframe.V", "airframe.h"]
    assert len(run.results.names) > 100              # in memory: everything recorded


def test_export_converts_a_stored_run_and_records_it(runs, tmp_path):
    source = runs["mat"].out
    path = export_results(source, "parquet", tmp_path / "new")
    assert path == tmp_path / "new" / "results.parquet"
    back = read_results(path)
    assert np.array_equal(back.data, runs["mat"].results.data) and back.units["airframe.V"] == "m/s"
    cli = subprocess.run([sys.executable, "-m", "ftfc.cli", "export", str(source), "--format", "csv"],
                         capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    assert (source / "results.csv").read_bytes() == (runs["csv"].out / "results.csv").read_bytes()
    files = json.loads((source / "summary.json").read_text())["files"]
    assert list(files) == ["results.mat", "results.csv"] and files["results.csv"]["format"] == "csv"
    same = subprocess.run([sys.executable, "-m", "ftfc.cli", "export", str(source), "--format", "mat"],
                          capture_output=True, text=True)
    assert same.returncode == 2 and "is the source itself" in same.stderr and same.stderr.count("\n") == 1
    none = subprocess.run([sys.executable, "-m", "ftfc.cli", "export", str(tmp_path / "nothing"), "--format",
                           "mat"], capture_output=True, text=True)
    assert none.returncode == 2 and "no such results file" in none.stderr


def test_bad_formats_and_names_are_one_line_errors(tmp_path, monkeypatch):
    with pytest.raises(FtfcError, match=r"inline: record.format: unknown result format 'xlsx'"):
        scenario_from_dict({"name": "x", "record": {"format": "xlsx"}}, source="inline")
    (tmp_path / "results.txt").write_text("time\n0\n")
    with pytest.raises(FtfcError, match=r"results.txt: not a results file \(suffix .csv, .mat, .parquet\)"):
        read_results(tmp_path / "results.txt")
    with pytest.raises(FtfcError, match=r"signal '1a.x': no MATLAB variable name"):
        mat_names(["1a.x"])
    with pytest.raises(FtfcError, match="signal 'a_b.c': no MATLAB variable name"):
        mat_names(["a.b_c", "a_b.c"])
    res = recorder.Results(["a.x"], np.arange(3.0), np.ones((3, 1)))
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(FtfcError, match=r"the parquet format needs pyarrow: pip install"):
        write_results(res, tmp_path / "r.parquet")
