"""Launch vehicles: stages (masses, engines, aerodynamics) and payload. SI units."""

import numbers
from dataclasses import dataclass

from .airframe import Airframe, mach_table
from .airframe import check as check_airframe
from .validation import (
    ProblemError,
    in_range,
    non_negative,
    plain_numbers,
    positive,
    show,
    text,
)

SEA_LEVEL_PRESSURE = 101325.0  # Pa, US76


@dataclass(frozen=True)
class Stage:
    """One stage (or a group of motors burning together).

    Parameters
    ----------
    dry_mass : float
        Mass left when the propellant is gone, dropped at staging (kg).
    propellant_mass : float
        Usable propellant (kg).
    thrust_vac : float
        Full-throttle vacuum thrust (N).
    isp_vac : float
        Vacuum specific impulse (s).
    thrust_sl : float or None
        Full-throttle sea-level thrust (N); ``None`` means no back-pressure loss.
    reference_area : float
        Aerodynamic reference area S (m^2).
    drag_coefficient : float or tuple of (mach, C_D)
        Constant C_D, or a table of at least 2 rows interpolated smoothly in Mach.
    lift_curve_slope : float
        Normal-force slope C_N_alpha (1/rad).
    min_throttle : float
        Lowest throttle setting the optimizer may use (1 = not throttleable).
    coast_after : float
        Coast between this stage's burn-out and the next ignition (s).
    airframe : Airframe or None
        Rigid-body moment data (stations, centre of pressure, inertia, gimbal) of the stack
        that flies while this stage burns, for the loads analysis; None (default): none.
        A ``[vehicle.stages.airframe]`` table in a problem file.
    """

    dry_mass: float
    propellant_mass: float
    thrust_vac: float
    isp_vac: float
    thrust_sl: float | None = None
    reference_area: float = 0.0
    drag_coefficient: float | tuple = 0.0
    lift_curve_slope: float = 0.0
    min_throttle: float = 1.0
    coast_after: float = 0.0
    name: str = "stage"
    airframe: Airframe | None = None

    def __post_init__(self):
        text("stage.name", self.name)
        p = f"stage {show(self.name)}"
        non_negative(f"{p}.dry_mass", self.dry_mass, "kg")
        positive(f"{p}.propellant_mass", self.propellant_mass, "kg")
        t_vac = positive(f"{p}.thrust_vac", self.thrust_vac, "N")
        positive(f"{p}.isp_vac", self.isp_vac, "s")
        if self.thrust_sl is not None:
            t_sl = positive(f"{p}.thrust_sl", self.thrust_sl, "N")
            if t_sl > t_vac:
                raise ProblemError(
                    f"{p}.thrust_sl = {t_sl:g} N exceeds thrust_vac = {t_vac:g} N: "
                    "sea-level thrust cannot exceed vacuum thrust"
                )
        non_negative(f"{p}.reference_area", self.reference_area, "m^2")
        # a float or a tuple of float rows: hashable, so models can be cached
        object.__setattr__(self, "drag_coefficient",
                           mach_table(f"{p}.drag_coefficient", self.drag_coefficient, "C_D"))
        non_negative(f"{p}.lift_curve_slope", self.lift_curve_slope, "1/rad")
        in_range(f"{p}.min_throttle", self.min_throttle, 0.0, 1.0)
        non_negative(f"{p}.coast_after", self.coast_after, "s")
        check_airframe(f"{p}.airframe", self.airframe)
        if (self.airframe is not None and self.airframe.normal_force_slope is None
                and self.lift_curve_slope == 0):
            raise ProblemError(
                f"{p}: airframe data with lift_curve_slope = 0 and no "
                "airframe.normal_force_slope: the moments about the cg need a normal-force "
                "slope; give one of them")
        plain_numbers(self, ("dry_mass", "propellant_mass", "thrust_vac", "isp_vac", "thrust_sl",
                             "reference_area", "lift_curve_slope", "min_throttle", "coast_after"))

    @classmethod
    def from_wet_mass(cls, wet_mass, dry_mass, **kwargs):
        """Build a stage from its loaded (wet) and empty (dry) masses (kg)."""
        name = show(kwargs.get("name", "stage"))
        wet = positive(f"stage {name}.wet_mass", wet_mass, "kg")
        dry = non_negative(f"stage {name}.dry_mass", dry_mass, "kg")
        if dry >= wet:
            raise ProblemError(
                f"stage {name}.dry_mass = {dry:g} kg >= wet_mass = {wet:g} kg: "
                "the dry mass must be smaller than the loaded mass"
            )
        return cls(dry_mass=dry, propellant_mass=wet - dry, **kwargs)

    @property
    def wet_mass(self):
        """Loaded mass (kg)."""
        return self.dry_mass + self.propellant_mass

    @property
    def exit_area(self):
        """Nozzle exit area ``(T_vac - T_sl) / p_sl`` (m^2) for the back-pressure correction."""
        t_sl = self.thrust_vac if self.thrust_sl is None else self.thrust_sl
        return (self.thrust_vac - t_sl) / SEA_LEVEL_PRESSURE

    def mass_flow_at(self, g0):
        """Full-throttle mass flow (kg/s) for standard gravity g0 (m/s^2)."""
        return self.thrust_vac / (self.isp_vac * g0)

    def burn_time(self, g0):
        """Full-throttle burn time (s)."""
        return self.propellant_mass / self.mass_flow_at(g0)


@dataclass(frozen=True)
class Vehicle:
    """A stack of stages fired in order, carrying a payload.

    ``stages[0]`` lifts off; at each burn-out its dry mass is dropped. A payload
    fairing of ``fairing_mass`` (kg) is jettisoned at the burn-out of stage
    ``fairing_stage`` (0-based; it must not be the last stage).
    """

    stages: tuple[Stage, ...]
    payload_mass: float = 0.0
    name: str = "vehicle"
    fairing_mass: float = 0.0
    fairing_stage: int = 0

    def __post_init__(self):
        text("vehicle.name", self.name)
        if not isinstance(self.stages, (list, tuple)):
            raise ProblemError(f"vehicle.stages = {show(self.stages)}: must be a list or tuple "
                               "of Stage")
        if not self.stages:
            raise ProblemError("vehicle.stages is empty: give at least one stage")
        object.__setattr__(self, "stages", tuple(self.stages))
        for s in self.stages:
            if not isinstance(s, Stage):
                raise ProblemError(f"vehicle.stages holds {show(s)}: each entry must be a Stage")
        non_negative("vehicle.payload_mass", self.payload_mass, "kg")
        non_negative("vehicle.fairing_mass", self.fairing_mass, "kg")
        plain_numbers(self, ("payload_mass", "fairing_mass"))
        k = self.fairing_stage
        if isinstance(k, bool) or not isinstance(k, numbers.Integral):
            raise ProblemError(f"vehicle.fairing_stage = {show(k)}: must be a whole number, the "
                               "0-based index of the stage whose burn-out drops the fairing")
        if self.fairing_mass > 0 and not 0 <= k < len(self.stages) - 1:
            raise ProblemError(
                f"vehicle.fairing_stage = {k}: the fairing is dropped at the burn-out of a "
                f"stage 0..{len(self.stages) - 2} (not the last stage)")
        object.__setattr__(self, "fairing_stage", int(k))

    @property
    def liftoff_mass(self):
        """Total mass at ignition of the first stage (kg)."""
        return self.mass_at_ignition(0)

    def mass_at_ignition(self, k):
        """Mass when stage k ignites (kg)."""
        fairing = self.fairing_mass if k <= self.fairing_stage else 0.0
        return sum(s.wet_mass for s in self.stages[k:]) + self.payload_mass + fairing

    def burnout_mass(self, k):
        """Mass when stage k has burnt all its propellant (kg): its ignition mass less the
        propellant."""
        return self.mass_at_ignition(k) - self.stages[k].propellant_mass

    def dropped_after(self, k):
        """Mass dropped at the burn-out of stage k (kg): its dry mass, and the fairing."""
        if k == len(self.stages) - 1:
            return 0.0
        return self.stages[k].dry_mass + (self.fairing_mass if k == self.fairing_stage else 0.0)

    def thrust_to_weight(self, gravity, ambient_pressure=SEA_LEVEL_PRESSURE):
        """Lift-off thrust-to-weight ratio under ``gravity`` (m/s^2, the body's surface
        gravity) at ``ambient_pressure`` (Pa; the Earth's sea level by default):
        ``(T_vac - A_e p) / (m0 g)``, ``T_sl / (m0 g)`` at sea level."""
        s = self.stages[0]
        if ambient_pressure == SEA_LEVEL_PRESSURE:  # the given sea-level thrust, as written
            thrust = s.thrust_vac if s.thrust_sl is None else s.thrust_sl
        else:
            thrust = s.thrust_vac - s.exit_area * ambient_pressure
        return thrust / (self.liftoff_mass * gravity)

