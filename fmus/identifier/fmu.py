"""pythonfmu adapter of the identifier: Identifier.fmu (no identification code here).

Inputs ``contract.IDENTIFIER_INPUTS``, outputs ``contract.IDENTIFIER_OUTPUTS`` plus
``updates``; parameters ``settings.PARAMETERS`` and ``compiled`` (the compiled kernel,
``compiled.identifier_model``). One RLS update per communication step on the inputs present at
the start of the step; outputs change only in do_step.
"""

from __future__ import annotations

import sys
from operator import itemgetter

from ..common.contract import CHANNELS, IDENTIFIER_INPUTS, IDENTIFIER_OUTPUTS
from ..common.fmi import ComponentSlave, ParameterError
from ..common.kernels import PARAMETER, PARAMETER_TEXT
from .compiled import identifier_model
from .model import REAL_OUTPUTS, IdentifierModel
from .settings import PARAMETERS, SettingsError

_RESETS = tuple(f"resets_{c}" for c in CHANNELS)
_PUBLISHED_REALS = tuple(map(sys.intern, REAL_OUTPUTS))
"""``REAL_OUTPUTS`` as the interned strings that key the instance ``__dict__`` (setattr interns
attribute names), so that publishing finds each key by identity."""


class Identifier(ComponentSlave):
    """Six-channel RLS identification of the Citation's aerodynamic derivatives with
    innovation monitors and covariance resets."""

    description = ("Citation 500 aerodynamic model identification: coefficient reconstruction, "
                   "six RLS channels, innovation monitors, covariance resets")
    author = "ftfc"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare_parameters(PARAMETERS)
        self.boolean(PARAMETER, True, "parameter", PARAMETER_TEXT)
        for name in IDENTIFIER_INPUTS:
            self.signal(name, "input")
        for name in IDENTIFIER_OUTPUTS:
            self.signal(name, "output")
        self.integer("updates", 0, "output", "number of RLS updates made (skipped samples not counted)")
        self._inputs = itemgetter(*IDENTIFIER_INPUTS)   # read from __dict__ (faster than getattr)
        self._model = None
        self._published_resets = -1

    def initialize(self) -> None:
        try:
            model = IdentifierModel(**{name: getattr(self, name) for name in PARAMETERS})
        except SettingsError as exc:
            raise ParameterError(str(exc)) from None
        self._model = identifier_model(model, self.compiled, self._log_kernel)
        self._published_resets = -1
        self._publish()

    def _log_kernel(self, message: str) -> None:
        self.log(f"{self.instance_name}: {message}")

    def _publish(self) -> None:
        m = self._model
        d = self.__dict__
        d.update(zip(_PUBLISHED_REALS, m.real_output_list()))
        d["updates"] = m.updates
        if m.reset_count != self._published_resets:     # resets change rarely
            d.update(zip(_RESETS, m.resets.tolist()))
            self._published_resets = m.reset_count
        d["fault_detected"] = m.fault_detected

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._model.step_signals(current_time, *self._inputs(self.__dict__)):
            self._publish()
        return True
