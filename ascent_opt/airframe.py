"""Rigid-body moment data of a stage's flying stack, for the loads analysis (winds, static
stability, thrust-vector trim). SI units, angles in deg; validated on construction.

Stations are measured forward from the base of the stack (the nozzle exit plane), so a
centre of pressure ahead of the centre of gravity (``x_cp > x_cg``) is statically unstable.
The centre of gravity and the pitch inertia move linearly with the propellant burned.
"""

import math
from dataclasses import InitVar, dataclass

from .models.aero import mach_function
from .validation import (
    ProblemError,
    angle_or_inf,
    finite,
    in_range,
    non_negative,
    plain_numbers,
    positive,
    show,
)


def mach_table(name, value, column, positive_values=False, unit=""):
    """A number, or a table of at least 2 ``[mach, column]`` rows with Mach strictly
    increasing, as a float or a tuple of float rows (hashable, so models can be cached).

    Mach numbers must be >= 0; the values >= 0, or > 0 with ``positive_values``. ``column``
    names the second column in messages (``"C_D"``, ``"x_cp m"``); ``unit`` is the unit of a
    single number."""
    check = positive if positive_values else non_negative
    if not isinstance(value, (list, tuple)) and getattr(value, "ndim", 0) == 0:
        return float(check(name, value, unit))  # a number (np.isscalar holds for the models)
    rows = tuple(value.tolist() if hasattr(value, "tolist") else value)
    if len(rows) < 2 or any(not isinstance(r, (list, tuple)) or len(r) != 2 for r in rows):
        raise ProblemError(
            f"{name} = {show(value)}: must be a number or a table of at least 2 "
            f"[mach, {column}] rows")
    table = tuple(tuple(finite(name, v) for v in r) for r in rows)
    if positive_values:
        if any(m < 0 or v <= 0 for m, v in table):
            raise ProblemError(f"{name} = {show(value)}: table entries must be finite, the "
                               f"Mach numbers zero or positive and each {column} positive")
    elif any(v < 0 for r in table for v in r):
        raise ProblemError(f"{name} = {show(value)}: table entries must be finite and non-negative")
    machs = [r[0] for r in table]
    if any(b <= a for a, b in zip(machs, machs[1:], strict=False)):
        raise ProblemError(f"{name}: Mach numbers {machs} must increase strictly")
    return table


def _station(name, value):
    """A station (m) of the vehicle: finite and > 0, forward of the nozzle exit plane."""
    x = finite(name, value, "m")
    if x <= 0:
        raise ProblemError(
            f"{name} = {x:g} m: must be positive; stations are measured forward from the base "
            "of the stack (the nozzle exit plane), so a point of the vehicle lies at x > 0")
    return x


@dataclass(frozen=True)
class Airframe:
    """Rigid-body moment data of the stack that flies while one stage burns.

    Stations (m) are measured FORWARD from the base of that stack (the nozzle exit plane),
    so a centre of pressure ahead of the centre of gravity (``x_cp > x_cg``) is statically
    unstable: ``M_alpha = C_N_alpha q S (x_cp - x_cg) > 0``. The centre of gravity and the
    inertia move linearly with the propellant burned, from ``*_full`` at this stage's
    ignition to ``*_empty`` at its burn-out.

    Parameters
    ----------
    reference_length : float
        The body diameter (m): one caliber of static margin (> 0).
    center_of_pressure : float or tuple of (mach, x_cp)
        Centre-of-pressure station x_cp (m, > 0): a number, or a table of at least 2
        ``[mach, x_cp]`` rows with Mach strictly increasing.
    cg_full, cg_empty : float
        Centre-of-gravity station (m, > 0) at this stage's ignition and at its burn-out.
    inertia_full, inertia_empty : float
        Pitch moment of inertia I_yy about the centre of gravity (kg m^2, > 0) at
        ignition and at burn-out.
    gimbal_station : float
        Engine gimbal pivot station (m, >= 0), below both cg stations: an engine pivoting
        ahead of the centre of gravity cannot trim.
    normal_force_slope : float, tuple of (mach, C_N_alpha) or None
        Normal-force slope (1/rad, > 0, on the stage's reference area): a number or a
        Mach table; None (default): the stage's ``lift_curve_slope``.
    thrust_misalignment : float
        3-sigma thrust misalignment (deg, in [0, 90]); 0.25 as in the lecture's table
        (Stengel, MAE 342, from NASA TN D-4662).
    thrust_dispersion : float
        3-sigma relative thrust shortfall (fraction in [0, 1)).
    cg_offset : float
        3-sigma lateral offset of the centre of gravity from the thrust line (m, >= 0).
    gimbal_range : float
        The engine's gimbal range (deg, in (0, 90] or inf: not given): what the loads
        analysis checks the thrust-vector budget against (:mod:`ascent_opt.loads`).
    where : str, init only
        Field path that messages start with (default ``"airframe"``); the problem loader
        passes ``"stage 'first'.airframe"``. Not a field: not compared, hashed or saved.
    """

    reference_length: float
    center_of_pressure: float | tuple
    cg_full: float
    cg_empty: float
    inertia_full: float
    inertia_empty: float
    gimbal_station: float = 0.0
    normal_force_slope: float | tuple | None = None
    thrust_misalignment: float = 0.25
    thrust_dispersion: float = 0.03
    cg_offset: float = 0.0
    gimbal_range: float = math.inf
    where: InitVar[str] = "airframe"

    def __post_init__(self, where):
        p = where if isinstance(where, str) else "airframe"
        positive(f"{p}.reference_length", self.reference_length, "m")
        object.__setattr__(self, "center_of_pressure", mach_table(
            f"{p}.center_of_pressure", self.center_of_pressure, "x_cp m", True, "m"))
        for name in ("cg_full", "cg_empty"):
            _station(f"{p}.{name}", getattr(self, name))
        for name in ("inertia_full", "inertia_empty"):
            positive(f"{p}.{name}", getattr(self, name), "kg m^2")
        gimbal = non_negative(f"{p}.gimbal_station", self.gimbal_station, "m")
        cg = min(float(self.cg_full), float(self.cg_empty))
        if gimbal >= cg:
            raise ProblemError(
                f"{p}.gimbal_station = {gimbal:g} m is not below the centre of gravity "
                f"(cg_full = {float(self.cg_full):g} m, cg_empty = {float(self.cg_empty):g} m): "
                "the gimbal must be aft of the cg, else the engine cannot trim; stations are "
                f"measured forward from the nozzle exit plane, so give a gimbal_station below "
                f"{cg:g} m")
        if self.normal_force_slope is not None:
            object.__setattr__(self, "normal_force_slope", mach_table(
                f"{p}.normal_force_slope", self.normal_force_slope, "C_N_alpha 1/rad", True,
                "1/rad"))
        in_range(f"{p}.thrust_misalignment", self.thrust_misalignment, 0.0, 90.0, "deg")
        dispersion = finite(f"{p}.thrust_dispersion", self.thrust_dispersion)
        if not 0.0 <= dispersion < 1.0:
            raise ProblemError(
                f"{p}.thrust_dispersion = {dispersion:g}: must lie in [0, 1), the 3-sigma "
                "thrust shortfall as a fraction of the thrust (0.03 for 3 %)")
        offset = non_negative(f"{p}.cg_offset", self.cg_offset, "m")
        if offset >= cg - gimbal:
            raise ProblemError(
                f"{p}.cg_offset = {offset:g} m: must be less than the shortest gimbal arm, "
                f"{cg - gimbal:g} m (from gimbal_station to the nearest cg), or no gimbal "
                "angle trims it")
        object.__setattr__(self, "gimbal_range", angle_or_inf(f"{p}.gimbal_range",
                                                                self.gimbal_range))
        plain_numbers(self, ("reference_length", "cg_full", "cg_empty", "inertia_full",
                             "inertia_empty", "gimbal_station", "thrust_misalignment",
                             "thrust_dispersion", "cg_offset"))

    def cg(self, burned):
        """Centre-of-gravity station (m) after a fraction ``burned`` (0 at ignition, 1 at
        burn-out) of the stage's propellant; floats, numpy or CasADi."""
        return self.cg_full + (self.cg_empty - self.cg_full) * burned

    def inertia(self, burned):
        """Pitch moment of inertia I_yy (kg m^2) after a fraction ``burned`` of the propellant."""
        return self.inertia_full + (self.inertia_empty - self.inertia_full) * burned

    def cp(self, mach):
        """Centre-of-pressure station x_cp (m) at a Mach number (smooth in Mach)."""
        return mach_function(self.center_of_pressure)(mach)

    def cn_alpha(self, mach, lift_curve_slope=0.0):
        """Normal-force slope (1/rad) at a Mach number; ``lift_curve_slope`` (the stage's)
        where ``normal_force_slope`` is None."""
        if self.normal_force_slope is None:
            return mach_function(lift_curve_slope)(mach)
        return mach_function(self.normal_force_slope)(mach)

    def static_margin(self, mach, burned):
        """``(x_cg - x_cp) / reference_length`` (calibers): positive is statically stable,
        negative unstable (the centre of pressure ahead of the centre of gravity)."""
        return (self.cg(burned) - self.cp(mach)) / self.reference_length

    def gimbal_arm(self, burned):
        """Lever arm (m) of the engine's side force about the centre of gravity, > 0."""
        return self.cg(burned) - self.gimbal_station


def check(where, value):
    """``value`` if it is an Airframe or None; else a ProblemError naming ``where``."""
    if value is None or isinstance(value, Airframe):
        return value
    raise ProblemError(
        f"{where} = {show(value)}: must be an Airframe (a [vehicle.stages.airframe] table "
        "in a problem file) or None (no moment data)")

