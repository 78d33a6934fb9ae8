"""pythonfmu adapter of the restructurable law ([OchiKanai1991]): ControllerRFCS.fmu (no law here).

Commands the five surfaces directly (outputs ``<surface>_cmd``: the master then sets the
actuators' ``surface_commands``); the axis outputs de_cmd, da_cmd give the same commands as
axis deflections for recording. Reads the pilot commands, the states, the five measured
surfaces (eq. 23) and their failure flags (J, the allocator, the covariance reset); no identifier estimates, no
reset. Records the references, the tracking errors y and identification errors epsilon
(eq. 18) per output, M_r (eq. 25), J (eq. 39) and the generic inputs.
"""

from __future__ import annotations

from ..common.contract import AXIS_COMMANDS, CONTROLLER_ACCELERATIONS, SURFACE_COMMANDS
from ..common.parameters import Param, config_from, parameters_of
from ..common.surfaces import axis_deflections
from .common import CommonConfig
from .fmu_base import ControllerSlave
from .rfcs import FAILED, MEASURED, RFCSConfig, RFCSGains, RFCSLaw
from .rfcs_model import GENERIC, OUTPUTS

TRACKED = ("alpha", "theta", "v", "phi")
"""The controlled outputs whose tracking error y is recorded."""
UNITS = {"alpha": "rad", "theta": "rad", "v": "m/s", "phi": "rad", "q": "rad/s", "r": "rad/s", "p": "rad/s"}
"""Units of the outputs by name."""


class ControllerRFCS(ControllerSlave):
    """Restructurable flight control ([OchiKanai1991]): feedback linearization with actuator
    dynamics, control distributor, on-line RLS on state-variable-filtered signals."""

    description = ("Restructurable flight control ([OchiKanai1991]): alpha, theta, v, phi by feedback "
                   "linearization with actuator dynamics, a control distributor onto the five surfaces, "
                   "M_r input modification, parameters identified on line (state-variable filter, RLS)")
    LAW = RFCSLaw
    INPUTS = ("alpha", "h") + CONTROLLER_ACCELERATIONS + MEASURED + FAILED

    def law_parameters(self) -> dict[str, Param]:
        return {**parameters_of(RFCSGains), **parameters_of(RFCSConfig)}

    def declare_outputs(self) -> None:
        for name in SURFACE_COMMANDS:
            if name not in AXIS_COMMANDS:
                self.signal(name, "output", self.de_cmd if name.startswith("de_") else 0.0)
        for name in TRACKED:
            self.real(f"ref_{name}", 0.0, "output", UNITS[name], f"reference {name}* of the law")
            self.real(f"y_{name}", 0.0, "output", UNITS[name], f"tracking error {name} - {name}*")
        for name in OUTPUTS:
            self.real(f"eps_{name}", 0.0, "output", UNITS[name],
                      f"identification error epsilon (eq. 18) of the {name} channel")
        for name in GENERIC:
            self.real(f"u_g_{name}", 0.0, "output", "1", f"generic input {name} (imaginary actuator)")
        self.real("M_r", 1.0, "output", "1", "generic-input modification M_r (eq. 25; > 1 while a surface saturates)")
        self.real("J", 0.0, "output", "1", "sum of |surface| / travel over the healthy surfaces (eq. 39)")
        self.real("eta_change", 0.0, "output", "1",
                  "largest relative change of an identified parameter from its initial value")

    def make_law(self, config: CommonConfig) -> RFCSLaw:
        return RFCSLaw(config_from(RFCSGains, self.__dict__), config_from(RFCSConfig, self.__dict__), config)

    def _hold_trim(self) -> None:
        super()._hold_trim()
        for name in SURFACE_COMMANDS:
            setattr(self, name, self.de_trim if name.startswith("de_") else 0.0)

    def do_step(self, current_time: float, step_size: float) -> bool:
        law = self._law
        commands = law.step(self, current_time, step_size)
        for name, value in zip(SURFACE_COMMANDS, commands):
            setattr(self, name, float(value))
        self.de_cmd, self.da_cmd, _ = axis_deflections(*(float(c) for c in commands))
        self.p_c, self.q_c, self.beta_c, self.r_c = law.p_c, law.q_c, law.beta_c, 0.0
        self.publish(law)
        return True

    def publish(self, law: RFCSLaw) -> None:
        errors = law.tracking
        refs = law.refs
        self.ref_alpha, self.ref_v = float(refs.y[0]), refs.v_ref
        self.ref_theta, self.ref_phi = refs.theta_ref, refs.phi_ref
        for name in TRACKED:
            setattr(self, f"y_{name}", errors[name])
        for name, value in zip(OUTPUTS, law.epsilon):
            setattr(self, f"eps_{name}", float(value))
        for name, value in zip(GENERIC, law.u_g):
            setattr(self, f"u_g_{name}", float(value))
        self.M_r, self.J = law.m_r, law.J
        self.eta_change = law.parameter_change()

