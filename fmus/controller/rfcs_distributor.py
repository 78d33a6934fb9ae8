"""The control distributor of the restructurable law ([OchiKanai1991] eq. 4-5, 23-25, 39)
for the Citation's five surfaces (pure model code, numpy; no FMI).

U = P U_G maps the four generic inputs U_G = [e, s, a, r] onto the five surfaces
U = [de_left, de_right, da_left, da_right, dr] (``surfaces.SPLIT_SURFACES``):

    de_left  = p_e e + p_ed a          de_right = p_e e - p_ed a
    da_left  = -p_s s + p_a a          da_right = p_s s + p_a a          dr = p_r r

so e is the symmetric elevator (de = p_e e), s the symmetric aileron (direct lift:
d_as = p_s s, the role of the paper's canard), a the roll input (da = 2 p_a a with the
differential elevator d_ed = p_ed a, as the paper's tails share its roll input) and r the
rudder. With the entries at the surface travels (as the paper's), one unit of a generic
input is about a full deflection.

M_r (eq. 25) scales the generic inputs that share surfaces so that no surface command
leaves its travel; a generic input that drives its surface alone (the rudder) is clipped on
its own, as the paper leaves its rudder out of the modification. J (eq. 39) is the sum of
|surface| / travel over the surfaces that have not failed. Eq. 23 compensates servos
whose time constants differ from the imaginary actuator's T.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..common.surfaces import SPLIT_SURFACES


@dataclass(frozen=True)
class Distributor:
    """P [5 x 4] with the surfaces' position limits [rad] (``surfaces.surface_limits``).
    ``P``, ``lower`` and ``upper`` are arrays (the allocator, the tests); the per-step
    methods work on plain floats with the structure of P worked out once (``__post_init__``)."""

    P: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        used = self.P != 0.0
        shared = tuple(bool(np.any(used[:, j] & np.any(np.delete(used, j, axis=1), axis=1)))
                       for j in range(self.P.shape[1]))
        rows = tuple(int(i) for i in np.flatnonzero(np.any(used[:, list(shared)], axis=1)))
        clips = {}
        for j in (j for j, sh in enumerate(shared) if not sh):
            k = int(np.flatnonzero(used[:, j])[0])
            clips[j] = tuple(sorted((float(self.lower[k] / self.P[k, j]), float(self.upper[k] / self.P[k, j]))))
        nonzero = tuple(tuple((j, float(x)) for j, x in enumerate(row) if x != 0.0) for row in self.P)
        for name, value in (("_nonzero", nonzero),
                            ("_lower", tuple(float(x) for x in self.lower)),
                            ("_upper", tuple(float(x) for x in self.upper)),
                            ("_shared", shared), ("_shared_rows", rows), ("_clips", clips)):
            object.__setattr__(self, name, value)

    @classmethod
    def of(cls, p_e: float, p_ed: float, p_s: float, p_a: float, p_r: float,
           limits: dict[str, tuple[float, float]]) -> Distributor:
        """The Citation's P (module text) from its entries and the surface limits."""
        P = np.array([[p_e, 0.0, p_ed, 0.0], [p_e, 0.0, -p_ed, 0.0], [0.0, -p_s, p_a, 0.0],
                      [0.0, p_s, p_a, 0.0], [0.0, 0.0, 0.0, p_r]])
        lower = np.array([limits[s][0] for s in SPLIT_SURFACES])
        upper = np.array([limits[s][1] for s in SPLIT_SURFACES])
        return cls(P, lower, upper)

    @property
    def axis_of_generic(self) -> np.ndarray:
        """[5 x 4]: the axis deflections (de, da, dr, d_ed, d_as) of one unit of each
        generic input (``surfaces.axis_deflections`` and ``asymmetry`` applied to P)."""
        P = self.P
        return np.array([0.5 * (P[0] + P[1]), P[2] + P[3], P[4], 0.5 * (P[0] - P[1]), 0.5 * (P[3] - P[2])])

    @property
    def shared(self) -> np.ndarray:
        """Boolean [4]: the generic inputs that share a surface with another (scaled by M_r)."""
        return np.array(self._shared)

    def surfaces(self, u_g: Sequence[float]) -> list[float]:
        """U = P U_G [5] (eq. 4)."""
        out = []
        for row in self._nonzero:
            x = 0.0
            for j, p in row:
                x += p * u_g[j]
            out.append(x)
        return out

    def ratio(self, u: Sequence[float]) -> list[float]:
        """M_ri = |U_CDi / U_i,max| [5], against the limit on the side of the command."""
        return [x / hi if x >= 0.0 else x / lo for x, lo, hi in zip(u, self._lower, self._upper)]

    def modify(self, u_cg: Sequence[float]) -> tuple[list[float], float]:
        """(U'_CG, M_r): the generic commands scaled by M_r (eq. 25) over the surfaces of the
        shared generic inputs, the others clipped at their own surface's travel."""
        shared = self._shared
        m_r = 1.0
        if self._shared_rows:
            u_shared = self.surfaces([u if sh else 0.0 for u, sh in zip(u_cg, shared)])
            ratio = self.ratio(u_shared)
            m_r = max(1.0, max(ratio[i] for i in self._shared_rows))
        out = [u / m_r if sh else u for u, sh in zip(u_cg, shared)]
        for j, (lo, hi) in self._clips.items():
            out[j] = min(max(out[j], lo), hi)
        return out, m_r

    def usage(self, u: Sequence[float], failed: Sequence[bool]) -> float:
        """J (eq. 39): sum of |U_i| / U_i,max over the surfaces that have not failed."""
        return sum(r for r, f in zip(self.ratio(u), failed) if not f)


def compensated_commands(u_cd: Sequence[float], u_measured: Sequence[float], time_constants: Sequence[float],
                         T: float) -> list[float]:
    """Eq. 23: U_C = (I - Lambda^-1/T) U + (Lambda^-1/T) U_CD, so that every servo with its
    own time constant T_i <= T behaves like the imaginary actuator of time constant T (equal
    time constants give U_C = U_CD exactly)."""
    out = []
    for c, u, tau in zip(u_cd, u_measured, time_constants):
        ratio = tau / T
        out.append((1.0 - ratio) * u + ratio * c)
    return out
