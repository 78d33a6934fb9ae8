"""Offline (re-)identification on recorded data, e.g. for the monitor comparison study.

The identifier model runs sample by sample over a recorded flight exactly as the FMU does
(same reconstruction function, same RLS, same monitors), with any settings:

    >>> out = reidentify("results.csv", monitor=1, k_gap=10)      # doctest: +SKIP
    >>> out["Cl_da"][-1], out["resets_L"][-1]                       # doctest: +SKIP

A results file has a ``time`` column and one column per ``instance.variable``; the identifier
inputs are taken from the columns of the instances that feed them in the system
(``contract.CONNECTIONS``: ``airframe.V`` ... ``airframe.h``, ``airframe.thrust_applied``,
``actuators.de_m`` ...), or, when a source column is missing, from a recorded
``identifier.<input>`` column (for the thrust: also ``airframe.thrust`` or ``pilot.thrust``).

Time convention (the FMU's): the value at ``time[k]`` is what the identifier publishes at
that communication point, i.e. after the updates with the samples at ``time[0..k-1]``;
index 0 holds the initial outputs (the priors).
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..common.contract import CHANNELS, CONNECTIONS, IDENTIFIER_INPUTS
from .model import REAL_OUTPUTS, IdentifierModel
from .reconstruction import air_density, measurements


def read_results(path: str | Path, columns: list[str] | None = None) -> np.ndarray:
    """Read a results CSV into a NumPy structured array of float columns: the project's
    results.csv (``ftfc.results.write_csv``) or one in ``fmpy.util.write_csv`` style (quoted
    header, ``True``/``False`` booleans). ``columns``: only these (and ``time``), those
    present. The project's one results reader (``ftfc.results.read_csv`` wraps it)."""
    path = Path(path)
    with open(path) as f:
        header = f.readline()
        body = f.read()
    names = [n.strip().strip('"') for n in header.strip().split(",")]
    if not names or names[0] != "time":
        raise ValueError(f"{path}: first column must be 'time'")
    if columns is not None:
        wanted = ["time"] + [c for c in columns if c in names and c != "time"]
        use = [names.index(c) for c in wanted]
    else:
        wanted, use = names, None
    if "True" in body or "False" in body:
        body = body.replace("True", "1").replace("False", "0")
    data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, usecols=use)
    if use is None and data.size and data.shape[1] != len(names):
        raise ValueError(f"{path}: {len(names)} header columns but {data.shape[1]} data columns")
    out = np.empty(len(data), dtype=[(n, float) for n in wanted])
    for i, n in enumerate(wanted):
        out[n] = data[:, i]
    return out


FALLBACK_COLUMNS: dict[str, tuple[str, ...]] = {"thrust": ("airframe.thrust", "pilot.thrust")}
"""Columns tried for an identifier input after its source and ``identifier.<input>``: a
recording without ``airframe.thrust_applied`` (older runs, or only the inputs recorded)
gives the thrust the airframe was commanded, the same value in the project's systems."""


def input_columns(names: tuple[str, ...] | list[str]) -> dict[str, str]:
    """Results column of each identifier input, from the system's connections (then
    ``identifier.<input>``, then :data:`FALLBACK_COLUMNS`)."""
    sources = {dst_var: f"{src}.{src_var}" for src, src_var, dst, dst_var in CONNECTIONS
               if dst == "identifier"}
    cols = {}
    for name in IDENTIFIER_INPUTS:
        tried = (sources.get(name, f"identifier.{name}"), f"identifier.{name}") + FALLBACK_COLUMNS.get(name, ())
        col = next((c for c in tried if c in names), None)
        if col is None:
            raise KeyError(f"results have no column {tried[0]!r} (nor {', '.join(tried[1:])}) "
                           f"for identifier input {name!r}")
        cols[name] = col
    return cols


def identify(time: np.ndarray, inputs: Mapping[str, np.ndarray], **settings: Any) -> dict[str, np.ndarray]:
    """Run the identifier over sampled inputs (names of ``contract.IDENTIFIER_INPUTS``).

    Returns a dict of arrays of the length of ``time``: ``time``, every Real output of the
    FMU (31 estimates, innov/metric/threshold/acorr/mavg/var per channel), ``resets_<C>``
    (int), ``fault_detected`` (bool) and ``updates`` (int), in the FMU's time convention
    (module docstring). ``settings`` are the FMU parameters by name.
    """
    t = np.asarray(time, dtype=float)
    n = len(t)
    model = IdentifierModel(**settings)
    cols = [np.asarray(inputs[name], dtype=float) for name in IDENTIFIER_INPUTS]
    d = model.deflection_delay
    if d:   # as the FMU: the deflections of d steps earlier (the first sample's at the start)
        cols[-3:] = [np.concatenate((np.full(min(d, n), c[0]), c[:max(n - d, 0)])) if n else c
                     for c in cols[-3:]]
    V = cols[0]
    valid = (V >= model.settings["V_min"]) & (V > 0.0) & np.all(np.isfinite(np.array(cols)), axis=0)
    safe = [np.where(valid, c, 1.0) for c in cols]
    M = measurements(*safe, model.constants)
    qbar = (0.5 * air_density(safe[12]) * safe[0] * safe[0]).tolist()      # as step_signals
    reals = np.empty((n, len(REAL_OUTPUTS)))
    resets = np.empty((n, len(CHANNELS)), dtype=int)
    fault = np.empty(n, dtype=bool)
    updates = np.empty(n, dtype=int)
    for k in range(n):
        reals[k] = model._out
        resets[k] = model.resets
        fault[k] = model.fault_detected
        updates[k] = model.updates
        if valid[k]:
            model.step(float(t[k]), M[k], qbar[k])
    out: dict[str, np.ndarray] = {"time": t}
    out.update({name: reals[:, i] for i, name in enumerate(REAL_OUTPUTS)})
    out.update({f"resets_{c}": resets[:, i] for i, c in enumerate(CHANNELS)})
    out["fault_detected"] = fault
    out["updates"] = updates
    return out


def reidentify(results: np.ndarray | str | Path, **settings: Any) -> dict[str, np.ndarray]:
    """Re-identify a recorded run (structured array or results CSV path) with ``settings``.

    See :func:`identify` for the result; the inputs come from the columns named by
    :func:`input_columns`.
    """
    if not isinstance(results, np.ndarray):
        results = read_results(results)
    cols = input_columns(results.dtype.names)
    return identify(results["time"], {name: results[col] for name, col in cols.items()}, **settings)
