"""The airframe's compiled path: ``airframe_kernel.c`` (the RK4 step and the outputs) behind
the interface of ``model.AirframeModel``.

``airframe_model(model, enabled)`` gives the model the FMU steps: a ``CompiledAirframeModel``
when the compiled kernel is available and implements ``model`` (``unsupported_reason``),
otherwise ``model`` itself (the pure-Python reference, ``common.kernels``). The compiled model
runs ``step`` and ``output_values`` (the FMU's whole per-step cost) in C with the same
operation order, bit-identical to the Python model; everything else (trim, forces_moments,
with_wind, ...) is the Python model's.

The kernel implements exactly today's ``model.py``: the configuration it knows (the model's
attributes, the switches, the aerodynamic coefficients, the split-surface effects) is listed
here, and the Python source it restates is fingerprinted (``VERIFIED_SOURCE``). A model with
anything else (a new switch, a new coefficient, changed equations) runs in Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

from ..common import atmosphere
from ..common.kernels import (
    implementing_kernel,
    import_kernel,
    isa_parameters,
    pack_parameters,
    shape_reason,
    source_fingerprint,
)
from . import ground_effect
from . import model as model_module
from .model import CROSS_EFFECTS, STILL_AIR, SYMMETRIC, AirframeModel, Switches

_AXES = ("0", "b", "p", "r", "da", "dr")
AERO_NAMES = (("CL_0", "CL_a", "CL_q", "CL_de", "CD_0", "CD_k", "Cm_0", "Cm_a", "Cm_q", "Cm_de")
              + tuple(f"{c}_{k}" for c in ("CY", "Cl", "Cn") for k in _AXES) + ("Cl_a", "Cl_q"))
"""The aerodynamic coefficients the kernel implements, in the order of its parameter block."""
_OPTIONAL_AERO = ("Cl_a", "Cl_q")
"""Coefficients that may be missing (0.0): only an asymmetric (damaged) tail has them."""
_MODEL_ATTRIBUTES = frozenset({"aircraft", "_mass", "switches", "cross", "ground", "_inertia", "_forces",
                               "_angular_acceleration", "_attitude", "_state_derivative", "_outputs"})
_SWITCHES = ("aero", "thrust", "gravity")
KERNEL = import_kernel(__package__, "airframe_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "d1d0c3c9659c82dabed285808e4feb988f6c85234cf7747dab9b604df42f593f"
"""sha256 of the Python source files airframe_kernel.c restates (model.py,
ground_effect.py and common/atmosphere.py, ``python_source_fingerprint``); the compiled path runs only while they
match (tests/test_compiled_kernels.py checks it)."""


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(model_module, atmosphere, ground_effect)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def unsupported_reason(model: AirframeModel) -> str | None:
    """Why the kernel cannot fly ``model`` (None: it can)."""
    reason = shape_reason(model, AirframeModel, _MODEL_ATTRIBUTES)
    if reason is not None:
        return reason
    if tuple(f.name for f in fields(Switches)) != _SWITCHES:
        return f"switches {', '.join(f.name for f in fields(Switches))}"
    unknown = (set(model.aircraft.aero) - set(AERO_NAMES)) | (set(model.cross) - set(CROSS_EFFECTS))
    if unknown:
        return f"coefficients {', '.join(sorted(unknown))}"
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "model.py, ground_effect.py or atmosphere.py changed since airframe_kernel.c was verified against them"
    return None


def kernel_parameters(model: AirframeModel) -> bytes:
    """The kernel's parameter block of ``model``: every constant ``build_kernels`` binds, in
    the order of airframe_kernel.c's enum, computed by the same expressions."""
    ac, a = model.aircraft, model.aircraft.aero
    aero = [a.get(k, 0.0) if k in _OPTIONAL_AERO else a[k] for k in AERO_NAMES]
    cross = [model.cross.get(k, 0.0) for k in CROSS_EFFECTS]
    Ixx, Iyy, Izz, Ixz = ac.Ixx, ac.Iyy, ac.Izz, ac.Ixz
    gamma = Ixx * Izz - Ixz * Ixz
    inertia = [Ixx, Iyy, Izz, Ixz, -Ixz, Izz / gamma, Ixz / gamma, 1.0 / Iyy, Ixx / gamma]
    sw, m = model.switches, model.mass
    switches = [1.0 if sw.aero else 0.0, 1.0 if sw.thrust else 0.0, atmosphere.G0 if sw.gravity else 0.0]
    air = isa_parameters()
    ground = model.ground
    ge = [0.0 if ground is None else 1.0, 0.0 if ground is None else ground.elevation,
          *ground_effect.wing_constants(ac.S, ac.b), ground_effect.MIN_HEIGHT]
    return pack_parameters([ac.S, ac.b, ac.c, *aero, *cross, *inertia, *switches, m, m * atmosphere.G0, *air, *ge])


class CompiledAirframeModel:
    """``AirframeModel`` with ``step`` and ``output_values`` in C; every other attribute is
    the Python model's (``python``)."""

    def __init__(self, python: AirframeModel, step, output_values) -> None:
        self.python = python
        self._params = kernel_parameters(python)
        self._step, self._output_values = step, output_values
        self.applied_thrust = python.applied_thrust     # called every step: bound once, no __getattr__

    def __reduce__(self):
        """Pickle and copy by the Python model and the kernel's functions."""
        return type(self), (self.python, self._step, self._output_values)

    def __deepcopy__(self, memo: dict) -> CompiledAirframeModel:
        """A copy with a deep copy of the Python model (the kernel functions are shared)."""
        from copy import deepcopy
        return type(self)(deepcopy(self.python, memo), self._step, self._output_values)

    def __getattr__(self, name: str):
        if name == "python":
            raise AttributeError(name)
        return getattr(self.python, name)

    def step(self, x: Sequence[float], de: float, da: float, dr: float, thrust: float, h: float,
             substeps: int = 1, wind: Sequence[float] = STILL_AIR,
             asym: Sequence[float] = SYMMETRIC) -> list[float]:
        """``AirframeModel.step`` in C."""
        return self._step(self._params, x, de, da, dr, thrust, h, substeps, wind, asym)

    def output_values(self, x: Sequence[float], de: float, da: float, dr: float, thrust: float,
                      wind: Sequence[float] = STILL_AIR, asym: Sequence[float] = SYMMETRIC) -> tuple[float, ...]:
        """``AirframeModel.output_values`` in C."""
        return self._output_values(self._params, x, de, da, dr, thrust, wind, asym)


def airframe_model(model: AirframeModel, enabled: bool = True) -> AirframeModel | CompiledAirframeModel:
    """The model to fly: ``model`` on the compiled kernel when it is enabled, available and
    implements ``model``, else ``model`` itself (``common.kernels``)."""
    kernel = implementing_kernel(model, KERNEL, enabled, unsupported_reason, "airframe")
    return model if kernel is None else CompiledAirframeModel(model, kernel.step, kernel.output_values)
