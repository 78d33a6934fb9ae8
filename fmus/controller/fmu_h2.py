"""pythonfmu adapter of the reliable H2 landing law: ControllerH2.fmu (no law here).

Commands the five surfaces (``<surface>_cmd``: the actuators' ``surface_commands``) and the
thrust (``thrust_cmd``, which then drives airframe.thrust instead of the pilot); reads the
states (alpha for the go-around's check), the body velocities, the heading, the applied
thrust, the measured surfaces and the landing issue's runway signals. Gains: the bundled ``data/h2_gains.toml``.
"""

from __future__ import annotations

import math

from ..common.contract import H2_AIRFRAME_INPUTS, H2_RUNWAY_INPUTS, SURFACE_COMMANDS, SURFACE_MEASURED, THRUST_COMMAND
from ..common.fmi import ComponentSlave, ParameterError
from ..common.kernels import PARAMETER, PARAMETER_TEXT
from ..common.parameters import config_from, parameters_of
from ..common.surfaces import SPLIT_SURFACES, SURFACE_WORDS
from .compiled import compiled_law
from .h2 import MODES, H2Config, H2Law

INPUTS = (("p", "q", "r", "V", "alpha", "beta", "phi", "theta") + H2_AIRFRAME_INPUTS + SURFACE_MEASURED
          + H2_RUNWAY_INPUTS)
"""The contract inputs the law reads."""


class ControllerH2(ComponentSlave):
    """Reliable H2 landing law ([Liao2005]): u = K x_a on the five surfaces, eq. 49's thrust."""

    author = "ftfc"
    description = ("Reliable H2 automatic landing law ([Liao2005], Theorem 4.1): one fixed state feedback on the "
                   "five surfaces, designed by LMIs against stuck ailerons and elevator halves; eq. 49's airspeed "
                   "hold on the thrust; level, glide path and flare from the runway signals")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare_parameters(parameters_of(H2Config))
        self.boolean(PARAMETER, True, "parameter", PARAMETER_TEXT)
        self._law = H2Law()
        g = self._law.gains
        start = {"u": g.state[0], "v": g.state[1], "w": g.state[2], "theta": g.state[7], "V": g.airspeed,
                 "alpha": math.atan2(g.state[2], g.state[0]),
                 "thrust_applied": g.thrust, "thrust_trim": g.thrust,
                 **{f"{n}_m": v for n, v in zip(SPLIT_SURFACES, g.surfaces)}}
        for name in INPUTS:      # starts: the design's trim
            self.signal(name, "input", float(start.get(name, 0.0)))
        for name, value in zip(SPLIT_SURFACES, g.surfaces):
            self.real(f"{name}_cmd", float(value), "output", "rad", f"commanded {SURFACE_WORDS[name]}")
        self.signal(THRUST_COMMAND, "output", g.thrust)
        self.integer("mode", 0, "output", "landing mode: " + ", ".join(f"{i} {m}" for i, m in enumerate(MODES)))

    def initialize(self) -> None:
        try:
            self._law = H2Law(config_from(H2Config, self.__dict__))
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self._law = compiled_law(self._law, self.compiled)

    def _hold_trim(self) -> None:
        """Until the first step: the surfaces where they are, the airframe's trim thrust (an
        importer that sets the inputs in initialization mode reads a trimmed start)."""
        for name in SPLIT_SURFACES:
            setattr(self, f"{name}_cmd", getattr(self, f"{name}_m"))
        self.thrust_cmd = self.thrust_trim

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        super().set_real(vrs, values)
        if not self._law.started:
            self._hold_trim()

    def do_step(self, current_time: float, step_size: float) -> bool:
        surfaces, thrust = self._law.step(self, current_time, step_size)
        for name, value in zip(SURFACE_COMMANDS, surfaces):
            setattr(self, name, float(value))      # SURFACE_COMMANDS: SPLIT_SURFACES' order
        self.thrust_cmd = thrust
        self.mode = self._law.mode
        return True

