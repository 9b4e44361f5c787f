"""Launch vehicles: stages (masses, engines, aerodynamics) and payload. SI units."""

from dataclasses import dataclass

import numpy as np

from .validation import ProblemError, in_range, non_negative, positive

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

    def __post_init__(self):
        p = f"stage '{self.name}'"
        non_negative(f"{p}.dry_mass", self.dry_mass, "kg")
        positive(f"{p}.propellant_mass", self.propellant_mass, "kg")
        positive(f"{p}.thrust_vac", self.thrust_vac, "N")
        positive(f"{p}.isp_vac", self.isp_vac, "s")
        if self.thrust_sl is not None:
            t_sl = positive(f"{p}.thrust_sl", self.thrust_sl, "N")
            if t_sl > self.thrust_vac:
                raise ProblemError(
                    f"{p}.thrust_sl = {t_sl:g} N exceeds thrust_vac = {self.thrust_vac:g} N: "
                    "sea-level thrust cannot exceed vacuum thrust"
                )
        non_negative(f"{p}.reference_area", self.reference_area, "m^2")
        _check_drag_coefficient(f"{p}.drag_coefficient", self.drag_coefficient)
        if not np.isscalar(self.drag_coefficient):  # hashable, so models can be cached
            rows = tuple(tuple(float(v) for v in row) for row in self.drag_coefficient)
            object.__setattr__(self, "drag_coefficient", rows)
        non_negative(f"{p}.lift_curve_slope", self.lift_curve_slope, "1/rad")
        in_range(f"{p}.min_throttle", self.min_throttle, 0.0, 1.0)
        non_negative(f"{p}.coast_after", self.coast_after, "s")

    @classmethod
    def from_wet_mass(cls, wet_mass, dry_mass, **kwargs):
        """Build a stage from its loaded (wet) and empty (dry) masses (kg)."""
        name = kwargs.get("name", "stage")
        wet = positive(f"stage '{name}'.wet_mass", wet_mass, "kg")
        dry = non_negative(f"stage '{name}'.dry_mass", dry_mass, "kg")
        if dry >= wet:
            raise ProblemError(
                f"stage '{name}'.dry_mass = {dry:g} kg >= wet_mass = {wet:g} kg: "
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


def _check_drag_coefficient(name, cd):
    if np.isscalar(cd):
        non_negative(name, cd)
        return
    table = np.asarray(cd, dtype=float) if _is_table(cd) else None
    if table is None or table.ndim != 2 or table.shape[1] != 2 or table.shape[0] < 2:
        raise ProblemError(
            f"{name} = {cd!r}: must be a number or a table of at least 2 [mach, C_D] rows"
        )
    if not np.all(np.isfinite(table)) or np.any(table < 0):
        raise ProblemError(f"{name}: table entries must be finite and non-negative")
    if np.any(np.diff(table[:, 0]) <= 0):
        raise ProblemError(f"{name}: Mach numbers {table[:, 0].tolist()} must increase strictly")


def _is_table(cd):
    try:
        np.asarray(cd, dtype=float)
        return True
    except (TypeError, ValueError):
        return False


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
        if not self.stages:
            raise ProblemError("vehicle.stages is empty: give at least one stage")
        object.__setattr__(self, "stages", tuple(self.stages))
        for s in self.stages:
            if not isinstance(s, Stage):
                raise ProblemError(f"vehicle.stages holds {s!r}: each entry must be a Stage")
        non_negative("vehicle.payload_mass", self.payload_mass, "kg")
        non_negative("vehicle.fairing_mass", self.fairing_mass, "kg")
        k = self.fairing_stage
        if self.fairing_mass > 0 and (not isinstance(k, int) or not 0 <= k < len(self.stages) - 1):
            raise ProblemError(
                f"vehicle.fairing_stage = {k!r}: the fairing is dropped at the burn-out of a "
                f"stage 0..{len(self.stages) - 2} (not the last stage)")

    @property
    def liftoff_mass(self):
        """Total mass at ignition of the first stage (kg)."""
        return self.mass_at_ignition(0)

    def mass_at_ignition(self, k):
        """Mass when stage k ignites (kg)."""
        fairing = self.fairing_mass if k <= self.fairing_stage else 0.0
        return sum(s.wet_mass for s in self.stages[k:]) + self.payload_mass + fairing

    def dropped_after(self, k):
        """Mass dropped at the burn-out of stage k (kg): its dry mass, and the fairing."""
        if k == len(self.stages) - 1:
            return 0.0
        return self.stages[k].dry_mass + (self.fairing_mass if k == self.fairing_stage else 0.0)

    def thrust_to_weight(self, g0):
        """Lift-off thrust-to-weight ratio at sea level."""
        s = self.stages[0]
        t_sl = s.thrust_vac if s.thrust_sl is None else s.thrust_sl
        return t_sl / (self.liftoff_mass * g0)

