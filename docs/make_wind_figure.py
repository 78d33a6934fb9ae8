"""Make the figure of docs/wind.md: a Dryden turbulence sample and its spectra.

    python docs/make_wind_figure.py [--out docs]

Writes docs/wind-turbulence.png: 60 s of u_g, v_g, w_g (moderate turbulence, 91 m above
ground, 80 m/s, communication step 0.01 s; left) and the Welch power spectral densities of
one hour of each (right, measured) over the MIL-F-8785C Dryden forms (theory). The sample
comes from ftfc_fmus.wind.sampling, the vectorised form of the step Wind.fmu runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
H, V, DT = 91.0, 80.0, 0.01


def turbulence_figure(out: Path) -> Path:
    """Write the turbulence figure into ``out``; return its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ftfc_fmus.common.aircraft import citation
    from ftfc_fmus.wind.model import WindSettings
    from ftfc_fmus.wind.sampling import turbulence_sample
    from ftfc_fmus.wind.turbulence import spectrum
    from scipy.signal import welch

    sample = turbulence_sample(WindSettings(turbulence=2, seed=1), citation().b, DT, int(3600 / DT), H, V)
    sc = sample["scales"]
    t = DT * np.arange(len(sample["u"]))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [1.2, 1]})
    shown = t <= 60.0
    for c, colour in zip("uvw", ("C0", "C1", "C2")):
        ax.plot(t[shown], sample[c][shown], color=colour, lw=0.8, label=f"{c}_g")
        f, pxx = welch(sample[c], fs=1.0 / DT, nperseg=int(163.84 / DT))
        sigma, L = {"u": (sc.sigma_u, sc.L_u), "v": (sc.sigma_v, sc.L_v), "w": (sc.sigma_w, sc.L_w)}[c]
        keep = f > 0
        bx.loglog(f[keep], pxx[keep], color=colour, lw=0.7, alpha=0.8, label=f"{c}_g measured (Welch, 1 h)")
        bx.loglog(f[keep], spectrum(f[keep], sigma, L, V, c), color="k" if c == "u" else colour, lw=1.4,
                  ls="--", label=f"{c}_g Dryden (MIL-F-8785C)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("turbulence velocity [m/s]")
    ax.set_title(f"moderate turbulence, {H:g} m AGL, {V:g} m/s: sigma_u {sc.sigma_u:.2f}, "
                 f"sigma_w {sc.sigma_w:.2f} m/s", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    bx.set_xlim(0.01, 1.0 / (2 * DT))
    bx.set_xlabel("frequency [Hz]")
    bx.set_ylabel("PSD [(m/s)^2/Hz]")
    bx.set_title("one-sided power spectral density", fontsize=10)
    bx.legend(fontsize=7, loc="lower left")
    bx.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path = out / "wind-turbulence.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    print(f"wrote {turbulence_figure(ap.parse_args().out)}")


if __name__ == "__main__":
    main()
