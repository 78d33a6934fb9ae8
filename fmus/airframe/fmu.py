"""pythonfmu adapter of the airframe: Airframe.fmu (no physics here)."""

from __future__ import annotations

import math
from operator import itemgetter

from ..common.aircraft import citation
from ..common.contract import AIRFRAME_INPUTS, AIRFRAME_OUTPUTS, SIGNALS, WIND_OUTPUTS
from ..common.fmi import ComponentSlave, ParameterError
from ..common.kernels import PARAMETER, PARAMETER_TEXT
from ..common.surfaces import SPLIT_SURFACES, SURFACES_OF, asymmetry, axis_deflections
from .compiled import airframe_model
from .damage_schedule import DAMAGE_PARAMETERS, DamageSchedule
from .ground_effect import GroundEffect
from .model import CROSS_EFFECTS, OUTPUT_NAMES, STATE_NAMES, AirframeModel
from .sensors import MEASURED, NOISY_SIGNALS, SensorNoise
from .trim import TrimError, crab_heading, default_trim, trim

_STATES = STATE_NAMES[:-1]
"""The states published as outputs: all but z_d, which is published as h."""
_TRUTH_NAMES = OUTPUT_NAMES + _STATES + ("h",)
_measured_of = itemgetter(*(_TRUTH_NAMES.index(n) for n in MEASURED))
"""The measured signals (noise-free) out of the truth values, in the order of MEASURED."""
_TRUE_NAMES = tuple(f"{n}_true" for n in MEASURED)
_wind_of = itemgetter(*WIND_OUTPUTS)
"""The six wind inputs (wind_n, wind_e, wind_d, p_g, q_g, r_g) out of the instance dict."""
_surfaces_of = itemgetter(*SPLIT_SURFACES)
"""The five surface inputs (de_left, de_right, da_left, da_right, dr) out of the instance dict."""


class Airframe(ComponentSlave):
    """Citation 500 nonlinear 6-DOF with ISA atmosphere, trimmed at initialization.

    Five surface inputs (``surfaces.SPLIT_SURFACES``), the estimated effects of split
    surfaces (each switched by an ``estimate_<name>`` parameter) and structural damage at a
    time (``damage_*`` parameters). The six wind inputs (default 0: still air) are held over
    each step. The trim is relative
    to the air: the initial inertial velocity includes the wind the inputs hold when the
    instance initializes (a wind input set in initialization mode re-initializes it); with
    ``crab0`` the heading is turned into that wind so that the ground track is psi0.
    """

    description = "Cessna Citation 500 nonlinear 6-DOF airframe, ISA atmosphere, RK4"
    author = "ftfc"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        ac = citation()
        default = default_trim()
        self.real("h0", ac.trim_altitude, "parameter", "m", "initial altitude")
        self.real("V0", ac.trim_airspeed, "parameter", "m/s", "initial true airspeed")
        self.real("psi0", ac.trim_heading, "parameter", "rad", "initial heading")
        self.boolean("crab0", False, "parameter",
                     "psi0 is the initial ground track: the heading is turned into the wind the inputs hold "
                     "at initialization so that the aircraft starts drifting neither way (false: heading psi0)")
        self.real("mass", ac.mass, "parameter", "kg", "aircraft mass")
        self.integer("substeps", 1, "parameter", "RK4 substeps per communication step")
        self.boolean("trim", True, "parameter",
                     "trim level wings-level flight at initialization (false: start at alpha0, no trim)")
        self.real("alpha0", 0.0, "parameter", "rad", "initial angle of attack when trim is false")
        for group, names in NOISY_SIGNALS.items():
            unit = SIGNALS[names[0]][0]
            self.real(f"noise_{group}", 0.0, "parameter", unit,
                      f"sensor noise standard deviation on {', '.join(names)} (0: none)")
        self.integer("noise_seed", 1, "parameter", "seed of the sensor noise generator")
        for name in CROSS_EFFECTS:
            est = ac.estimates[name]
            self.boolean(f"estimate_{name}", est.enabled, "parameter",
                         f"apply the estimated split-surface derivative {name} = {est.value:g} "
                         f"(+-{est.uncertainty:.0%}; false: 0)")
        self.declare_parameters(DAMAGE_PARAMETERS)
        self.boolean("ground_effect", False, "parameter",
                     "correct lift and induced drag for the height over the span above ground_elevation "
                     "(a scenario with a [runway] sets it)")
        self.real("ground_elevation", 0.0, "parameter", "m", "elevation of the ground for the ground effect")
        self.boolean(PARAMETER, True, "parameter", PARAMETER_TEXT)
        self.boolean("damaged", False, "output", "a structural damage is in effect")
        starts = {**{s: default.de for s in SURFACES_OF["de"]}, "thrust": default.thrust, "de_trim": default.de,
                  "thrust_trim": default.thrust, "thrust_applied": default.thrust}
        for name in AIRFRAME_INPUTS:
            self.signal(name, "input", starts.get(name, 0.0))
        for name in AIRFRAME_OUTPUTS:
            self.signal(name, "output", starts.get(name, 0.0))
        for name in MEASURED:
            unit, text = SIGNALS[name]
            self.real(f"{name}_true", 0.0, "output", unit, f"{text}, noise-free")
        self._model = None
        self._x = None
        self._noise = None
        self._initial_wind = None

    def initialize(self) -> None:
        if self.substeps < 1:
            raise ParameterError(f"substeps = {self.substeps}: must be >= 1")
        for name in ("h0", "V0", "psi0", "mass", "alpha0"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(f"{name} = {getattr(self, name)}: must be finite")
        if not self.mass > 0.0:
            raise ParameterError(f"mass = {self.mass} kg: must be positive")
        cross = {name: citation().estimates[name].value for name in CROSS_EFFECTS
                 if getattr(self, f"estimate_{name}")}
        try:
            self._damage = DamageSchedule.from_values(self.__dict__)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        try:
            ground = GroundEffect(self.ground_elevation) if self.ground_effect else None
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self._model = airframe_model(AirframeModel(citation(), mass=self.mass, cross=cross, ground=ground),
                                     self.compiled)
        self._elevator = (1.0, 1.0)     # effectiveness of the elevator halves (damage)
        try:
            self._noise = SensorNoise({g: getattr(self, f"noise_{g}") for g in NOISY_SIGNALS},
                                      self.noise_seed)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        if self.trim:
            try:
                t = trim(self._model, self.h0, self.V0)
            except TrimError as exc:
                raise ParameterError(f"trim failed (h0 = {self.h0:g} m, V0 = {self.V0:g} m/s): {exc}") from None
            self.de_trim, self.thrust_trim = t.de, t.thrust
            alpha = t.alpha
        else:
            self.de_trim = self.thrust_trim = 0.0
            alpha = self.alpha0
        self._initial_wind = wind = _wind_of(self.__dict__)
        try:
            psi = crab_heading(self.psi0, self.V0, wind[0], wind[1]) if self.crab0 else self.psi0
        except TrimError as exc:
            raise ParameterError(f"crab0: {exc}") from None
        x_air = [self.V0 * math.cos(alpha), 0.0, self.V0 * math.sin(alpha), 0.0, 0.0, 0.0,
                 0.0, alpha, psi, 0.0, 0.0, -self.h0]
        self._x = self._model.with_wind(x_air, self._initial_wind)
        # Inputs nothing has set hold the trim: other tools get trimmed, hands-off flight.
        for s in SURFACES_OF["de"]:
            if not self.was_set(s):
                setattr(self, s, self.de_trim)
        if not self.was_set("thrust"):
            self.thrust = self.thrust_trim
        self._publish()

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        super().set_real(vrs, values)
        if self._in_init and self._initialized and _wind_of(self.__dict__) != self._initial_wind:
            self._dirty = True      # start trimmed relative to the wind now held

    def _deflections(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The axis deflections (de, da, dr) and the asymmetry (d_ed, d_as, d_a2) the five
        surface inputs make, the elevator halves weighted by their effectiveness."""
        de_left, de_right, da_left, da_right, dr = _surfaces_of(self.__dict__)
        k_left, k_right = self._elevator
        if k_left != 1.0 or k_right != 1.0:
            de_left, de_right = k_left * de_left, k_right * de_right
        return (axis_deflections(de_left, de_right, da_left, da_right, dr),
                asymmetry(de_left, de_right, da_left, da_right))

    def _publish(self, held: tuple | None = None) -> None:
        """The outputs at the current state; ``held``: the step's ((de, da, dr), asymmetry,
        wind), the inputs held over it (None: formed from the inputs now)."""
        x = self._x
        (de, da, dr), asym, wind = held or (*self._deflections(), _wind_of(self.__dict__))
        values = (self._model.output_values(x, de, da, dr, self.thrust, wind, asym)
                  + tuple(x[:11]) + (-x[11],))
        d = self.__dict__
        d.update(zip(_TRUTH_NAMES, values))
        d["thrust_applied"] = self._model.applied_thrust(self.thrust)
        truth = _measured_of(values)
        d.update(zip(_TRUE_NAMES, truth))
        if self._noise.enabled:
            d.update(zip(MEASURED, self._noise.apply_values(truth)))

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._damage.due(current_time, step_size):
            model, self._elevator = self._damage.apply(self._model, current_time, step_size)
            self._model = airframe_model(model, self.compiled)
            self.damaged = True
        (de, da, dr), asym = axes_asym = self._deflections()
        wind = _wind_of(self.__dict__)
        self._x = self._model.step(self._x, de, da, dr, self.thrust, step_size, self.substeps, wind, asym)
        self._publish((*axes_asym, wind))      # inputs held over the step: formed once
        return True
