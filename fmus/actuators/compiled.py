"""The actuators' compiled path: ``actuators_kernel.c`` (the step of the five servos, the
mixer, the active failure blocks and the axis deflections) behind the interface of
``model.ActuatorModel``.

``actuator_model(model, enabled)`` gives the model the FMU steps: a ``CompiledActuatorModel``
when the compiled kernel is available and implements ``model`` (``unsupported_reason``),
otherwise ``model`` itself (the pure-Python reference, ``common.kernels``). The compiled
model runs ``ActuatorModel.step`` in one C call per step with the same operation order,
bit-identical to the Python model; the activation of due failures (a rare event) and
everything else is the Python model's, on the Python model's own state (``measured``,
``applied``, ``surface_failed``, the active failures), except the floating surfaces'
positions, which live in the failure records here.

The kernel implements exactly today's ``model.py`` and ``failures.py``: a model with anything
else (a new attribute, a new failure mode, changed equations: ``VERIFIED_SOURCE``) runs in
Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from copy import deepcopy

from ..common.kernels import (
    implementing_kernel,
    import_kernel,
    pack_parameters,
    shape_reason,
    source_fingerprint,
)
from . import failures as failures_module
from . import model as model_module
from .failures import FailureMode
from .model import ActiveFailure, ActuatorModel

KERNEL = import_kernel(__package__, "actuators_kernel")
"""The compiled module, or why it is missing (``common.kernels.import_kernel``)."""
VERIFIED_SOURCE = "6dcaaaed1fae2cee6af57686593261d050da39273e36d90d8d18ea28c9ebe82b"
"""sha256 of the Python source files actuators_kernel.c restates (model.py and failures.py,
``python_source_fingerprint``); the compiled path runs only while they match
(tests/test_compiled_actuators.py checks it)."""
SERVO_FIELDS = ("bandwidth", "lower", "upper", "rate_limit")
"""The ``ServoConfig`` fields of each surface in the parameter block, in the kernel's order."""
FAILURE_FIELDS = ("failure_share", "failure_offset", "lock_at_angle", "lock_angle", "failure_factor",
                  "float_gain", "float_share", "runaway_rate")
"""The ``SurfaceFailure`` fields of a failure record (after the surface index and the mode,
before held, activation_time and float_position), in the kernel's order."""
MODES = frozenset({FailureMode.HARDOVER, FailureMode.LOCK, FailureMode.LOSS, FailureMode.FLOATING,
                   FailureMode.RUNAWAY})
"""The failure modes the kernel implements."""
_MODEL_ATTRIBUTES = frozenset({"servos", "failures", "initial", "axis_failure", "surface_commands", "measured",
                               "applied", "surface_failed", "_servos", "_pending", "_active", "_next_time"})


def python_source_fingerprint() -> str | None:
    """The fingerprint of the Python code the kernel restates (None: source unreadable)."""
    return source_fingerprint(model_module, failures_module)


_FINGERPRINT = python_source_fingerprint()
"""Taken at import: the FMU's extraction folder (the source files) may be gone later."""


def unsupported_reason(model: ActuatorModel) -> str | None:
    """Why the kernel cannot step ``model`` (None: it can)."""
    reason = shape_reason(model, ActuatorModel, _MODEL_ATTRIBUTES)
    if reason is not None:
        return reason
    modes = {f.failure_mode for _, f in model._pending} | {a.mode for _, a in model._active}
    if not modes <= MODES:
        return f"failure modes {', '.join(str(int(m)) for m in sorted(modes - MODES))}"
    if _FINGERPRINT != VERIFIED_SOURCE:
        return "model.py or failures.py changed since actuators_kernel.c was verified against them"
    return None


def kernel_parameters(model: ActuatorModel) -> bytes:
    """The kernel's parameter block of ``model``: the servos' fields (``SERVO_FIELDS``, each
    surface in turn) and the mixer switch, in the order of actuators_kernel.c's enum."""
    values = [float(getattr(cfg, name)) for cfg in model.servos for name in SERVO_FIELDS]
    values.append(1.0 if model.surface_commands else 0.0)
    return pack_parameters(values)


def failure_record(index: int, failure: ActiveFailure) -> list[float]:
    """The kernel's record of the active ``failure`` of surface ``index`` (the kernel's F_ enum)."""
    f = failure.config
    return [float(index), float(int(failure.mode)), *(float(getattr(f, name)) for name in FAILURE_FIELDS),
            failure.held, failure.activation_time, failure.float_position]


class CompiledActuatorModel:
    """``ActuatorModel`` with ``step`` in C; every other attribute is the Python model's
    (``python``)."""

    def __init__(self, python: ActuatorModel, step, records: list[float] | None = None) -> None:
        self.python = python
        self._params = kernel_parameters(python)
        self._step = step
        self._records = records if records is not None else self._records_of(python._active)
        self._axes = (*python.axis_applied(), *python.axis_measured())
        self.measured, self.applied, self.surface_failed = python.measured, python.applied, python.surface_failed

    @staticmethod
    def _records_of(active: Sequence[tuple[int, ActiveFailure]]) -> list[float]:
        return [value for i, failure in active for value in failure_record(i, failure)]

    def __reduce__(self):
        """Pickle and copy by the Python model, the kernel's function and the failure records."""
        return type(self), (self.python, self._step, self._records)

    def __deepcopy__(self, memo: dict) -> CompiledActuatorModel:
        """A copy with deep copies of the Python model and the records (the kernel is shared)."""
        new = type(self)(deepcopy(self.python, memo), self._step, list(self._records))
        new._axes = self._axes
        return new

    def __getattr__(self, name: str):
        if name == "python":
            raise AttributeError(name)
        return getattr(self.python, name)

    @property
    def failed(self) -> bool:
        """True once any surface's failure is active."""
        return bool(self.python._active)

    def step(self, commands: Sequence[float], alpha: float, t: float, h: float, fail: bool = False) -> None:
        """``ActuatorModel.step`` in C (the activation of due failures in Python)."""
        m = self.python
        if m._pending and (fail or m._next_time <= t + 1e-9 * h):
            known = {i for i, _ in m._active}
            m._activate(t, h, fail)
            for i, failure in m._active:
                if i not in known:
                    self._records += failure_record(i, failure)
        self._axes = self._step(self._params, m.measured, m.applied, commands, alpha, t, h, self._records)

    def axis_applied(self) -> tuple[float, float, float]:
        """The applied (de, da, dr) [rad] the five surfaces make (of the last step)."""
        return self._axes[:3]

    def axis_measured(self) -> tuple[float, float, float]:
        """The measured (de_m, da_m, dr_m) [rad]: the healthy servos' axis deflections."""
        return self._axes[3:]


def actuator_model(model: ActuatorModel, enabled: bool = True) -> ActuatorModel | CompiledActuatorModel:
    """The model to step: ``model`` on the compiled kernel when it is enabled, available and
    implements ``model``, else ``model`` itself (``common.kernels``)."""
    kernel = implementing_kernel(model, KERNEL, enabled, unsupported_reason, "actuators")
    return model if kernel is None else CompiledActuatorModel(model, kernel.step)
