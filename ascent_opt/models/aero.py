"""Aerodynamic models (Stengel, MAE 342, "Aerodynamic forces").

Pure functions of floats or CasADi symbols, SI units. Drag acts opposite the
air-relative velocity; lift (normal force) is perpendicular to it.
"""

import casadi as ca
import numpy as np

from .smooth import rounded_table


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


def drag_coefficient_model(drag_coefficient):
    """Return ``cd(mach)``, a smooth function of floats or CasADi symbols.

    ``drag_coefficient`` is a constant or a table ``((mach, cd), ...)`` with at
    least 2 strictly increasing Mach numbers, interpolated by
    :func:`~ascent_opt.models.smooth.rounded_table` (corners at most Mach 0.05 wide): smooth,
    and never outside the table's values (a cubic spline through a sharp transonic
    peak overshoots, even below zero).
    """
    return mach_function(drag_coefficient)


def mach_function(value):
    """``f(mach)`` of a number or a ``((mach, value), ...)`` table: smooth (corners rounded
    at most Mach 0.05 wide), held at the end values, for floats, numpy or CasADi symbols
    (the drag coefficient, an airframe's centre of pressure and normal-force slope)."""
    if np.isscalar(value):
        x = float(value)
        return lambda mach: x + 0 * mach
    table = np.asarray(value, dtype=float)
    return rounded_table(table[:, 0], table[:, 1], 0.05)


def with_cross_wind(alpha, air_speed, cross_wind):
    """Total angle of attack (rad) and air speed (m/s) of a vertical-plane flight in a wind
    blowing across the plane: the in-plane air velocity of speed ``air_speed`` meets the
    thrust axis at ``alpha``; ``cross_wind`` (m/s) adds the sideslip
    beta = atan2(w, V), and ``cos(alpha_total) = cos(alpha) cos(beta)``."""
    speed = ca.sqrt(air_speed * air_speed + cross_wind * cross_wind)
    cos_total = ca.cos(alpha) * air_speed / speed
    sin_total = ca.sqrt(ca.sin(alpha) ** 2 + (ca.cos(alpha) * cross_wind / speed) ** 2)
    return ca.atan2(sin_total, cos_total), speed


def drag_ratio(cd, ref):
    """cd / ref when the drag coefficient ``cd`` (a number or a (Mach, C_D) table) is a
    positive multiple of ``ref`` (tables: on the same Mach column), else None."""
    if cd == ref:
        return 1.0
    a = np.atleast_2d(np.asarray(cd, dtype=float))
    b = np.atleast_2d(np.asarray(ref, dtype=float))
    if a.shape != b.shape:
        return None
    if a.shape[1] == 2 and a.shape[0] > 1:  # a table: (mach, C_D) rows
        if not np.array_equal(a[:, 0], b[:, 0]):
            return None
        a, b = a[:, 1], b[:, 1]
    a, b = a.ravel(), b.ravel()
    if np.any(a <= 0) or np.any(b <= 0):
        return None
    k = a / b
    if not np.allclose(k, k[0], rtol=1e-14, atol=0.0):
        return None
    return float(k[0])
