"""The result file formats: one writer and one reader per format (``ftfc.results`` chooses).

- **csv**: ``results.csv``, header ``time`` then ``instance.variable``, 17 significant digits
  (the values read back are bit-identical); no units in the file (summary.json lists them).
- **mat**: ``results.mat``, MATLAB 5 (zlib-compressed), readable by MATLAB and
  ``scipy.io.loadmat``: ``time`` and one column vector per signal, named ``instance_variable``
  (a MATLAB name has no dot), plus the cell arrays ``columns`` (the column names
  ``instance.variable``), ``variables`` (the MAT name of each), ``units`` and ``descriptions``.
- **parquet**: ``results.parquet`` (zstd, byte-stream-split floats; ``pip install -e
  ".[parquet]"`` for pyarrow), columns named as in the CSV; each field's metadata holds
  ``unit`` and ``description``. pandas, polars and DuckDB read it.

Every writer takes rows in blocks (``append(time, block)``, then ``close()``), so a long run
streams to disk; it copies what it keeps, so the caller may reuse its block. Every value is
stored as float64 (Integer and Boolean signals as 0.0, 1.0, ...), as the recorder holds them.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Protocol

import numpy as np

from .csv_kernel import csv_rows
from .errors import FtfcError

FORMATS = {"csv": ".csv", "mat": ".mat", "parquet": ".parquet"}
"""The result formats and their file suffixes."""
MAT_NAME_MAX = 63
"""The longest variable name MATLAB takes (namelengthmax)."""
MAT_TABLES = ("columns", "variables", "units", "descriptions")
"""The cell arrays a results.mat holds beside the signals."""
MAT_READ_BYTES = 64 * 2**20
"""The most signal data one ``loadmat`` call of the reader brings in."""


class ColumnWriter(Protocol):
    """What every format's writer does: take blocks of rows, then finish the file."""

    def append(self, time: np.ndarray, block: np.ndarray) -> None: ...

    def close(self) -> Path: ...


def format_of(path: Path) -> str:
    """The format of a results file, from its suffix (one-line error naming the file)."""
    for fmt, suffix in FORMATS.items():
        if path.suffix.lower() == suffix:
            return fmt
    raise FtfcError(f"{path}: not a results file (suffix {', '.join(FORMATS.values())})")


def check_format(fmt: str, where: str = "format") -> str:
    """``fmt`` if it is a result format, else a one-line error naming ``where``."""
    if fmt not in FORMATS:
        raise FtfcError(f"{where}: unknown result format {fmt!r} ({', '.join(FORMATS)})")
    if fmt == "parquet":
        _pyarrow()
    return fmt


def _pyarrow():
    """pyarrow and pyarrow.parquet, or a one-line error saying how to install them."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise FtfcError('the parquet format needs pyarrow: pip install -e ".[parquet]"') from None
    return pyarrow, pyarrow.parquet


# ---------------------------------------------------------------------- csv
class CsvWriter:
    """results.csv: the header, then each block as text (``%.17g``; ``ftfc.csv_kernel``)."""

    def __init__(self, path: Path, names: list[str], units: dict[str, str], descriptions: dict[str, str]) -> None:
        self.path = path
        self._file = open(path, "wb")
        self._file.write((",".join(["time", *names]) + "\n").encode())

    def append(self, time: np.ndarray, block: np.ndarray) -> None:
        self._file.write(csv_rows(time, block))

    def close(self) -> Path:
        self._file.close()
        return self.path


CSV_CHUNK_ROWS = 50_000
"""Rows parsed at a time when reading a results CSV."""


def _count_rows(path: Path) -> int:
    """Data rows of a CSV file (its lines after the header)."""
    lines, last = 0, b""
    with open(path, "rb") as raw:
        while chunk := raw.read(1 << 24):
            lines += chunk.count(b"\n")
            last = chunk[-1:]
    return lines - 1 + (1 if last not in (b"", b"\n") else 0)


def read_csv_file(path: Path, columns: list[str] | None) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(names, time, data) of a results CSV: the project's, or one in ``fmpy.util.write_csv``
    style (quoted header, ``True``/``False`` booleans); ``columns``: only those present. The
    project's files are parsed straight from disk in chunks into the final table (a long
    run's file is never held as text, nor its table twice)."""
    with open(path) as f:
        names = [n.strip().strip('"') for n in f.readline().strip().split(",")]
        if not names or names[0] != "time":
            raise FtfcError(f"{path}: first column must be 'time'")
        wanted = names[1:] if columns is None else [c for c in columns if c in names and c != "time"]
        use = [0] + [names.index(c) for c in wanted]
        start = f.tell()
        first = f.readline()
        f.seek(start)
        if "True" in first or "False" in first:     # fmpy's booleans: small files, read as text
            text = io.StringIO(f.read().replace("True", "1").replace("False", "0"))
            table = _loadtxt(path, text, use, None, len(names))
            return wanted, table[:, 0].copy(), np.asfortranarray(table[:, 1:])
        rows = _count_rows(path)
        time, data = np.empty(rows), np.empty((rows, len(wanted)), order="F")
        done = 0
        while done < rows:
            block = _loadtxt(path, f, use, min(CSV_CHUNK_ROWS, rows - done), len(names))
            if not len(block):
                break
            time[done:done + len(block)] = block[:, 0]
            data[done:done + len(block)] = block[:, 1:]
            done += len(block)
    return wanted, time[:done], data[:done]


def _loadtxt(path: Path, source, use: list[int], rows: int | None, width: int) -> np.ndarray:
    """``rows`` rows (None: all) of the columns ``use`` from ``source``, as a 2-D table."""
    try:
        table = np.loadtxt(source, delimiter=",", ndmin=2, usecols=use, max_rows=rows)
    except ValueError as exc:
        raise FtfcError(f"{path}: not a results table of {width} columns ({exc})") from None
    return table.reshape(-1, len(use))


# ---------------------------------------------------------------------- mat
def mat_names(names: list[str]) -> list[str]:
    """The MAT variable name of each column (``airframe.V`` -> ``airframe_V``); a name MATLAB
    cannot take, or two columns with one name, is a one-line error naming the column."""
    out, seen = [], {"time", *MAT_TABLES}
    for name in names:
        var = name.replace(".", "_")
        if not var.isidentifier() or not var[0].isalpha() or len(var) > MAT_NAME_MAX or var in seen:
            raise FtfcError(f"signal {name!r}: no MATLAB variable name for it ({var!r} is not a valid "
                            f"or unique name of at most {MAT_NAME_MAX} characters)")
        seen.add(var)
        out.append(var)
    return out


def _cell(values: list[str]) -> np.ndarray:
    """A list of strings as a MATLAB cell array (1 x n)."""
    cell = np.empty((1, len(values)), dtype=object)
    cell[0, :] = values
    return cell


class MatWriter:
    """results.mat: blocks are spilled column by column to ``<file>.part``; ``close`` writes
    each signal as one compressed variable (one signal in memory at a time)."""

    def __init__(self, path: Path, names: list[str], units: dict[str, str], descriptions: dict[str, str]) -> None:
        self.path = path
        self.names = list(names)
        self.variables = mat_names(self.names)
        self.units = [units.get(n, "") for n in ["time", *self.names]]
        self.descriptions = [descriptions.get(n, "") for n in ["time", *self.names]]
        self._part_path = path.with_name(path.name + ".part")
        self._part = open(self._part_path, "wb+")
        self._blocks: list[int] = []     # rows per spilled block

    def append(self, time: np.ndarray, block: np.ndarray) -> None:
        self._part.write(np.ascontiguousarray(time, dtype=float).tobytes())
        self._part.write(np.ascontiguousarray(np.asarray(block, dtype=float).T).tobytes())
        self._blocks.append(len(time))

    def _column(self, j: int) -> np.ndarray:
        """Column ``j`` of the spilled rows (0: time), read back block by block."""
        width = len(self.names) + 1
        out = np.empty(sum(self._blocks))
        offset, row = 0, 0
        for n in self._blocks:
            self._part.seek(offset + j * n * 8)
            out[row:row + n] = np.frombuffer(self._part.read(n * 8), dtype=float)
            offset += width * n * 8
            row += n
        return out.reshape(-1, 1)

    def close(self) -> Path:
        from scipy.io import savemat  # late: scipy.io takes a while to import

        try:
            with open(self.path, "wb") as f:
                tables = {"columns": ["time", *self.names], "variables": ["time", *self.variables],
                          "units": self.units, "descriptions": self.descriptions}
                savemat(f, {k: _cell(v) for k, v in tables.items()}, do_compression=True)
                for j, var in enumerate(["time", *self.variables]):   # the file is open: no second header
                    savemat(f, {var: self._column(j)}, do_compression=True)
        finally:
            self._part.close()
            os.unlink(self._part_path)
        return self.path


def _cell_strings(value: np.ndarray) -> list[str]:
    """A cell array of strings as loadmat gives it, as a list."""
    return [str(np.asarray(v).reshape(-1)[0]) if np.asarray(v).size else "" for v in value.reshape(-1)]


def read_mat_file(path: Path, columns: list[str] | None) -> tuple[list[str], np.ndarray, np.ndarray, dict, dict]:
    """(names, time, data, units, descriptions) of a results.mat (``columns``: only those)."""
    from scipy.io import loadmat

    try:
        tables = loadmat(path, variable_names=list(MAT_TABLES))
    except (ValueError, OSError) as exc:
        raise FtfcError(f"{path}: not a readable MAT file ({exc})") from None
    if "columns" not in tables or "variables" not in tables:
        raise FtfcError(f"{path}: no 'columns' and 'variables' (not a results.mat written by ftfc)")
    names, variables = _cell_strings(tables["columns"]), _cell_strings(tables["variables"])
    units = dict(zip(names, _cell_strings(tables["units"]))) if "units" in tables else {}
    texts = dict(zip(names, _cell_strings(tables["descriptions"]))) if "descriptions" in tables else {}
    by_name = dict(zip(names, variables))
    wanted = names[1:] if columns is None else [c for c in columns if c in by_name and c != "time"]
    time = loadmat(path, variable_names=["time"])["time"].reshape(-1).astype(float)
    data = np.empty((len(time), len(wanted)), order="F")
    # loadmat decompresses every variable it passes: a few calls, each for a group of signals
    # of at most MAT_READ_BYTES, so the table is never held twice and the file not read often
    group = max(1, MAT_READ_BYTES // max(1, 8 * len(time)))
    for start in range(0, len(wanted), group):
        part = wanted[start:start + group]
        arrays = loadmat(path, variable_names=[by_name[c] for c in part])
        for i, c in enumerate(part, start):
            data[:, i] = arrays.pop(by_name[c]).reshape(-1)
    return wanted, time, data, units, texts


# ---------------------------------------------------------------------- parquet
class ParquetWriter:
    """results.parquet: one row group per block; units and descriptions in the fields'
    metadata."""

    def __init__(self, path: Path, names: list[str], units: dict[str, str], descriptions: dict[str, str]) -> None:
        pa, pq = _pyarrow()
        self.path = path
        self._pa = pa
        self.names = ["time", *names]
        fields = [pa.field(n, pa.float64(), metadata={"unit": units.get(n, ""),
                                                       "description": descriptions.get(n, "")})
                  for n in self.names]
        self.schema = pa.schema(fields)
        self._writer = pq.ParquetWriter(path, self.schema, compression="zstd", use_dictionary=False,
                                        use_byte_stream_split=True)

    def append(self, time: np.ndarray, block: np.ndarray) -> None:
        columns = np.ascontiguousarray(np.column_stack([time, block]).T)
        table = self._pa.Table.from_arrays([self._pa.array(c) for c in columns], schema=self.schema)
        self._writer.write_table(table)

    def close(self) -> Path:
        self._writer.close()
        return self.path


def read_parquet_file(path: Path, columns: list[str] | None) -> tuple[list[str], np.ndarray, np.ndarray, dict, dict]:
    """(names, time, data, units, descriptions) of a results.parquet (``columns``: only those)."""
    _, pq = _pyarrow()
    try:
        schema = pq.read_schema(path)
    except (OSError, ValueError) as exc:
        raise FtfcError(f"{path}: not a readable Parquet file ({exc})") from None
    names = list(schema.names)
    if not names or names[0] != "time":
        raise FtfcError(f"{path}: first column must be 'time'")
    wanted = names[1:] if columns is None else [c for c in columns if c in names and c != "time"]
    meta = {f.name: {k.decode(): v.decode() for k, v in (f.metadata or {}).items()} for f in schema}
    file = pq.ParquetFile(path)
    rows = file.metadata.num_rows
    time, data = np.empty(rows), np.empty((rows, len(wanted)), order="F")
    done = 0
    for batch in file.iter_batches(columns=["time", *wanted]):     # a batch at a time, into the table
        n = batch.num_rows
        time[done:done + n] = batch.column(0).to_numpy()
        for i in range(len(wanted)):
            data[done:done + n, i] = batch.column(i + 1).to_numpy()
        done += n
    units = {n: m.get("unit", "") for n, m in meta.items()}
    texts = {n: m.get("description", "") for n, m in meta.items()}
    return wanted, time, data, units, texts


WRITERS = {"csv": CsvWriter, "mat": MatWriter, "parquet": ParquetWriter}
"""The writer of each format."""
