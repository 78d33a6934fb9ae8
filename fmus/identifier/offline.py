"""Offline (re-)identification on recorded data, e.g. for the monitor comparison study.

The identifier model runs sample by sample over a recorded flight exactly as the FMU does
(same reconstruction function, same RLS, same monitors), with any settings:

    >>> from ftfc.results import read_results                       # doctest: +SKIP
    >>> out = reidentify(read_results("out/validation"), monitor=1, k_gap=10)   # doctest: +SKIP
    >>> out["Cl_da"][-1], out["resets_L"][-1]                       # doctest: +SKIP

Recorded results (read from any stored format by the project's one reader,
``ftfc.results.read_results``; this package does not read files) have a ``time`` column and
one column per ``instance.variable``; the identifier
inputs are taken from the columns of the instances that feed them in the system
(``contract.CONNECTIONS``: ``airframe.V`` ... ``airframe.h``, ``airframe.thrust_applied``,
``actuators.de_m`` ...), or, when a source column is missing, from a recorded
``identifier.<input>`` column (for the thrust: also ``airframe.thrust`` or ``pilot.thrust``).

Time convention (the FMU's): the value at ``time[k]`` is what the identifier publishes at
that communication point, i.e. after the updates with the samples at ``time[0..k-1]``;
index 0 holds the initial outputs (the priors).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..common.contract import CHANNELS, CONNECTIONS, IDENTIFIER_INPUTS
from ..common.kernels import PARAMETER
from .compiled import identifier_model, runs_compiled
from .model import REAL_OUTPUTS, IdentifierModel
from .reconstruction import air_density, measurements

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
    (module docstring). ``settings`` are the FMU parameters by name, and ``compiled`` (as the
    FMU's parameter, default true: the identifier's compiled kernel where the build check
    cached it, as the FMU steps it, about 15 times faster; the Python model where it is not
    cached, ``FTFC_KERNELS=python`` or ``compiled=False``, the results then differing by the
    kernel's stated bound, docs/architecture.md). A Dask client sends its cached module to
    its workers, so that a study gives the same numbers there as on the client.
    """
    t = np.asarray(time, dtype=float)
    n = len(t)
    compiled = bool(settings.pop(PARAMETER, True))
    model = identifier_model(IdentifierModel(**settings), compiled)
    cols = [np.asarray(inputs[name], dtype=float) for name in IDENTIFIER_INPUTS]
    if runs_compiled(model):
        return _identify_by_signals(t, cols, model)
    d = model.deflection_delay
    if d:   # as the FMU: the deflections of d steps earlier (the first sample's at the start)
        cols[-3:] = [np.concatenate((np.full(min(d, n), c[0]), c[:max(n - d, 0)])) if n else c
                     for c in cols[-3:]]
    V = cols[0]
    valid = (V >= model.settings["V_min"]) & (V > 0.0) & np.all(np.isfinite(np.array(cols)), axis=0)
    safe = [np.where(valid, c, 1.0) for c in cols]
    M = measurements(*safe, model.constants)
    qbar = (0.5 * air_density(safe[12]) * safe[0] * safe[0]).tolist()      # as step_signals

    def step(k: int) -> None:
        if valid[k]:
            model.step(float(t[k]), M[k], qbar[k])
    return _record_run(t, model, step)


def _identify_by_signals(t: np.ndarray, cols: list[np.ndarray], model: IdentifierModel) -> dict[str, np.ndarray]:
    """:func:`identify` through the model's ``step_signals`` sample by sample, as the FMU
    steps it: the path of the compiled kernel (``compiled.identifier_model``), which takes
    the raw signals (its results equal the Python model's to the kernel's stated bound,
    docs/architecture.md). ``step_signals`` applies the deflection delay and skips the
    samples :func:`identify` masks."""
    times = t.tolist()
    rows = np.column_stack(cols).tolist() if len(t) else []
    signals = model.step_signals

    def step(k: int) -> None:
        signals(times[k], *rows[k])
    return _record_run(t, model, step)


def _record_run(t: np.ndarray, model: IdentifierModel, step: Callable[[int], None]) -> dict[str, np.ndarray]:
    """The result dict of :func:`identify`: at each sample k the model's outputs, resets,
    fault flag and update count before its update (the FMU's time convention), then
    ``step(k)``."""
    n = len(t)
    reals = np.empty((n, len(REAL_OUTPUTS)))
    resets = np.empty((n, len(CHANNELS)), dtype=int)
    fault = np.empty(n, dtype=bool)
    updates = np.empty(n, dtype=int)
    for k in range(n):
        reals[k] = model._out
        resets[k] = model.resets
        fault[k] = model.fault_detected
        updates[k] = model.updates
        step(k)
    out: dict[str, np.ndarray] = {"time": t}
    out.update({name: reals[:, i] for i, name in enumerate(REAL_OUTPUTS)})
    out.update({f"resets_{c}": resets[:, i] for i, c in enumerate(CHANNELS)})
    out["fault_detected"] = fault
    out["updates"] = updates
    return out


def reidentify(results: Any, **settings: Any) -> dict[str, np.ndarray]:
    """Re-identify a recorded run with ``settings``: a NumPy structured array (fields ``time``
    and ``instance.variable``) or any object with ``names`` and ``results[name]`` (the
    ``Results`` of ``ftfc.results.read_results``).

    See :func:`identify` for the result; the inputs come from the columns named by
    :func:`input_columns`.
    """
    names = results.dtype.names if isinstance(results, np.ndarray) else list(results.names)
    cols = input_columns(names)
    return identify(results["time"], {name: results[col] for name, col in cols.items()}, **settings)
