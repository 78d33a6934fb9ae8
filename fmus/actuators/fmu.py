"""pythonfmu adapter of the servo actuators: Actuators.fmu (no physics here; see model.py)."""

from __future__ import annotations

from ..airframe.trim import default_trim
from ..common.aircraft import citation
from ..common.contract import ACTUATOR_INPUTS, ACTUATOR_OUTPUTS, AXIS_COMMANDS, SURFACE_COMMANDS
from ..common.fmi import ComponentSlave, ParameterError
from ..common.kernels import PARAMETER, PARAMETER_TEXT
from ..common.parameters import config_from, parameters_of
from ..common.surfaces import AXIS_OF, SPLIT_SURFACES, surface_limits
from .compiled import CompiledActuatorModel, actuator_model
from .failures import FailureConfig, surface_failure_from, surface_failure_parameters
from .model import ActuatorModel, ServoConfig, servo_parameters, servos_from


class Actuators(ComponentSlave):
    """Five first-order servos (left and right elevator halves, left and right ailerons,
    rudder) with position and optional rate limits, a mixer from the three axis commands,
    and a failure library on every surface: hardover, lock-in-place, loss of effectiveness,
    floating, runaway, each surface with its own mode, time and parameters, and the
    one-surface model's failure of a whole axis ([AE4311] eq. 1.4).

    A failure activates at the communication point t_k where its ``failure_time >= 0`` and
    ``failure_time <= t_k + 1e-9 h``, or where ``fail`` is true when doStep(t_k) is called
    (latched); the step from t_k uses the failed law, so the outputs at t_k+1 onward are
    failed and every output up to t_k is the healthy servo's.
    """

    description = ("Citation 500 servo actuators (five surfaces: first-order lag, position/rate "
                   "limits) with a three-axis mixer and failure injection")
    author = "ftfc"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        ac = citation()
        # Start at the trim of the data file's default flight condition, so an importer that
        # sets nothing (e.g. fmpy.ssp) starts trimmed; the master sets de_left0 and de_right0
        # from the airframe.
        limits = surface_limits(ac.limits)
        servos = [ServoConfig(s, ac.bandwidth, *limits[s]) for s in SPLIT_SURFACES]
        de0 = default_trim().de
        self.declare_parameters(servo_parameters(servos, [de0 if AXIS_OF[s] == "de" else 0.0 for s in SPLIT_SURFACES]))
        self.declare_parameters(parameters_of(FailureConfig))
        self.declare_parameters(surface_failure_parameters())
        self.boolean("surface_commands", False, "parameter",
                     "the servos follow the five surface commands <surface>_cmd (false: the mixer of "
                     "de_cmd, da_cmd, dr_cmd)")
        self.boolean(PARAMETER, True, "parameter", PARAMETER_TEXT)
        for name in ACTUATOR_INPUTS:
            self.signal(name, "input")
        for name in ACTUATOR_OUTPUTS:
            self.signal(name, "output")
        self._model: ActuatorModel | CompiledActuatorModel | None = None
        self._commands: tuple[str, ...] = AXIS_COMMANDS

    def initialize(self) -> None:
        try:
            servos, initial = servos_from(self.__dict__)
            axis_failure = config_from(FailureConfig, self.__dict__)
            failures = {s: surface_failure_from(self.__dict__, s) for s in SPLIT_SURFACES}
            model = ActuatorModel(servos, failures, initial, axis_failure, bool(self.surface_commands))
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self._model = actuator_model(model, self.compiled)
        self._commands = SURFACE_COMMANDS if self.surface_commands else AXIS_COMMANDS
        # Commands nothing has set hold the initial positions (standalone use stays put).
        axes = self._model.axis_measured()
        starts = dict(zip(AXIS_COMMANDS, axes, strict=True))
        starts.update((f"{s}_cmd", x0) for s, x0 in zip(SPLIT_SURFACES, initial, strict=True)
                      if f"{s}_cmd" not in starts)
        for name, x0 in starts.items():
            if not self.was_set(name):
                setattr(self, name, x0)
        self._publish()

    def _publish(self) -> None:
        m = self._model
        d = self.__dict__
        d.update(zip(SPLIT_SURFACES, m.applied))
        d.update(zip(_MEASURED, m.measured))
        d.update(zip(_FAILED, m.surface_failed))
        self.de, self.da, self.dr = m.axis_applied()
        self.de_m, self.da_m, self.dr_m = m.axis_measured()
        self.failed = m.failed

    def do_step(self, current_time: float, step_size: float) -> bool:
        d = self.__dict__
        self._model.step([d[name] for name in self._commands], self.alpha, current_time, step_size, self.fail)
        self._publish()
        return True


_MEASURED = tuple(f"{s}_m" for s in SPLIT_SURFACES)
_FAILED = tuple(f"{s}_failed" for s in SPLIT_SURFACES)
