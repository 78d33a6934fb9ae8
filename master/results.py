"""Writing and reading run results: results.csv, summary.json and the PNG plots."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .recorder import Results

RAD2DEG = 180.0 / math.pi


def write_csv(results: Results, path: Path) -> Path:
    """results.csv: header ``time`` then ``instance.variable``; 17 significant digits, so
    the values read back are bit-identical (readable by fmpy.util.read_csv)."""
    table = np.column_stack([results.time, results.data])
    header = ",".join(["time", *results.names])
    np.savetxt(path, table, delimiter=",", fmt="%.17g", header=header, comments="")
    return path


def read_csv(path: Path, columns: list[str] | None = None) -> Results:
    """Read a results.csv written by ``write_csv`` (or any CSV with a ``time`` column first);
    ``columns``: only those (the ones present). Parsed by the one results reader,
    ``ftfc_fmus.identifier.offline.read_results``."""
    from ftfc_fmus.identifier.offline import read_results

    table = read_results(path, columns)
    names = list(table.dtype.names[1:])
    data = np.empty((len(table), len(names)))
    for i, n in enumerate(names):
        data[:, i] = table[n]
    return Results(names, table["time"].copy(), data)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(data: Any, path: Path, indent: int = 2) -> Path:
    """A JSON file of run data (numpy values converted, non-finite numbers become null)."""
    path.write_text(json.dumps(_jsonable(data), indent=indent) + "\n")
    return path


def write_summary(summary: dict, path: Path) -> Path:
    """summary.json."""
    return write_json(summary, path)


def _col(results: Results, name: str):
    return results[name] if name in results else None


def write_plots(results: Results, out: Path, title: str = "") -> list[Path]:
    """PNG plots of the key signals (degrees at this edge, labelled)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = results.time
    paths = []
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    for ax, (sig, ref, label) in zip(axes[:3], [("p", "p_ref", "roll rate p"), ("q", "q_ref", "pitch rate q"),
                                                 ("beta", "beta_ref", "sideslip beta")]):
        y = _col(results, f"airframe.{sig}")
        if y is not None:
            ax.plot(t, y * RAD2DEG, label=sig)
        r = _col(results, f"pilot.{ref}")
        if r is not None:
            ax.plot(t, r * RAD2DEG, "--", label=ref)
        ax.set_ylabel(f"{label} [deg{'/s' if sig != 'beta' else ''}]")
        ax.legend(loc="upper right")
        ax.grid(True)
    for sig in ("phi", "theta"):
        y = _col(results, f"airframe.{sig}")
        if y is not None:
            axes[3].plot(t, y * RAD2DEG, label=sig)
    axes[3].set_ylabel("attitude [deg]")
    axes[3].set_xlabel("time [s]")
    axes[3].legend(loc="upper right")
    axes[3].grid(True)
    fig.suptitle(f"{title} rates and attitude")
    fig.tight_layout()
    paths.append(out / "rates.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for ax, s in zip(axes, ("de", "da", "dr")):
        for name, style, label in ((f"actuators.{s}", "-", f"{s} applied"), (f"actuators.{s}_m", ":", f"{s} measured"),
                                   (f"controller.{s}_cmd", "--", f"{s} commanded")):
            y = _col(results, name)
            if y is not None:
                ax.plot(t, y * RAD2DEG, style, label=label)
        ax.set_ylabel(f"{s} [deg]")
        ax.legend(loc="upper right")
        ax.grid(True)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title} control surfaces")
    fig.tight_layout()
    paths.append(out / "surfaces.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)

    xn, ye, h = (_col(results, f"airframe.{s}") for s in ("x_n", "y_e", "h"))
    if xn is not None and ye is not None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 5))
        axes[0].plot(ye / 1000.0, xn / 1000.0)
        axes[0].set_xlabel("east [km]")
        axes[0].set_ylabel("north [km]")
        axes[0].set_aspect("equal", adjustable="datalim")
        axes[0].grid(True)
        axes[0].set_title("ground track")
        if h is not None:
            axes[1].plot(t, h)
            axes[1].set_xlabel("time [s]")
            axes[1].set_ylabel("altitude [m]")
            axes[1].grid(True)
            axes[1].set_title("altitude")
        fig.suptitle(title)
        fig.tight_layout()
        paths.append(out / "trajectory.png")
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    return paths
