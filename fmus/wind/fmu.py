"""pythonfmu adapter of the wind: Wind.fmu (no physics here).

Parameters: ``model.WindSettings`` (declared once there) and ``compiled`` (the compiled
kernel, compiled.py; ``common.kernels``). Inputs ``contract.WIND_INPUTS``
(h, V, psi from the airframe), outputs ``contract.WIND_OUTPUTS``. An input set in
initialization mode restarts the model, so the initial outputs belong to the initial inputs.
"""

from __future__ import annotations

from operator import itemgetter

from ..common.aircraft import citation
from ..common.contract import WIND_INPUTS, WIND_OUTPUTS
from ..common.fmi import ComponentSlave, ParameterError
from ..common.kernels import PARAMETER, PARAMETER_TEXT
from ..common.parameters import config_from, parameters_of
from .compiled import CompiledWindModel, wind_model
from .model import WindModel, WindSettings

_inputs_of = itemgetter(*WIND_INPUTS)


class Wind(ComponentSlave):
    """Mean wind, MIL-F-8785C Dryden turbulence, 1 - cos gust, [Liao2005] gust and microburst."""

    description = ("Wind: mean wind and profile, Dryden turbulence (MIL-F-8785C) with rotational gusts, "
                   "1 - cos discrete gust, [Liao2005] longitudinal gust and microburst shear")
    author = "ftfc"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare_parameters(parameters_of(WindSettings))
        self.boolean(PARAMETER, True, "parameter", PARAMETER_TEXT)
        ac = citation()
        starts = {"h": ac.trim_altitude, "V": ac.trim_airspeed, "psi": ac.trim_heading}
        for name in WIND_INPUTS:
            self.signal(name, "input", starts[name])
        for name in WIND_OUTPUTS:
            self.signal(name, "output")
        self._model: WindModel | CompiledWindModel | None = None
        self._initial_inputs = None

    def initialize(self) -> None:
        try:
            settings = config_from(WindSettings, self.__dict__)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self._model = wind_model(WindModel(settings), self.compiled)
        self._initial_inputs = _inputs_of(self.__dict__)
        self.__dict__.update(zip(WIND_OUTPUTS, self._model.start(0.0, *self._initial_inputs)))

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        super().set_real(vrs, values)
        if self._in_init and self._initialized and _inputs_of(self.__dict__) != self._initial_inputs:
            self._dirty = True      # restart at the inputs now held

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.__dict__.update(zip(WIND_OUTPUTS, self._model.step(current_time, step_size, self.h, self.V, self.psi)))
        return True
