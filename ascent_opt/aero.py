"""Aerodynamic models (Stengel, MAE 342, "Aerodynamic forces").

Pure functions of floats or CasADi symbols, SI units. Drag acts opposite the
air-relative velocity; lift (normal force) is perpendicular to it.
"""

from functools import lru_cache

import casadi as ca
import numpy as np

from .smooth import smooth_clip


def dynamic_pressure(density, speed):
    """Dynamic pressure ``q = rho V^2 / 2`` (Pa) from density (kg/m^3) and air speed (m/s)."""
    return 0.5 * density * speed * speed


def mach_number(speed, speed_of_sound):
    """Mach number ``M = V / a`` (air speed and speed of sound in m/s; a > 0)."""
    return speed / speed_of_sound


def drag_force(q, drag_coefficient, reference_area):
    """Drag ``D = C_D q S`` (N)."""
    return drag_coefficient * q * reference_area


def normal_force(q, lift_curve_slope, reference_area, sin_alpha):
    """Normal (lift) force ``C_N_alpha sin(alpha) q S`` (N); ~ C_L_alpha alpha q S, small alpha."""
    return lift_curve_slope * sin_alpha * q * reference_area


def relative_velocity(r_vec, v_vec, omega, wind=None):
    """Air-relative velocity ``v - Omega x r - w`` (m/s), inertial frame, spin about z.

    The lower atmosphere rotates with the Earth (lecture); ``wind`` (m/s, inertial
    components) is measured with respect to the rotating surface.
    """
    v_atm = ca.vertcat(-omega * r_vec[1], omega * r_vec[0], 0)
    vr = v_vec - v_atm
    return vr if wind is None else vr - wind


@lru_cache(maxsize=64)
def _cd_table(machs, values):
    return ca.interpolant("cd_of_mach", "bspline", [list(machs)], list(values))


def drag_coefficient_model(drag_coefficient):
    """Return ``cd(mach)``, a smooth function of floats or CasADi symbols.

    ``drag_coefficient`` is a constant or a table ``((mach, cd), ...)`` with at
    least 4 strictly increasing Mach numbers. Tables are interpolated by a cubic
    B-spline (C2) and held constant outside their range by a smooth clamp.
    """
    if np.isscalar(drag_coefficient):
        cd = float(drag_coefficient)
        return lambda mach: cd + 0 * mach
    table = np.asarray(drag_coefficient, dtype=float)
    machs, values = tuple(table[:, 0]), tuple(table[:, 1])
    spline = _cd_table(machs, values)
    lo, hi = machs[0], machs[-1]
    width = 0.01 * (hi - lo)

    def cd(mach):
        return spline(smooth_clip(mach, lo + 2 * width, hi - 2 * width, width))

    return cd
