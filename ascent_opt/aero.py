"""Aerodynamic models (Stengel, MAE 342, "Aerodynamic forces").

Pure functions of floats or CasADi symbols, SI units. Drag acts opposite the
air-relative velocity; lift (normal force) is perpendicular to it.
"""

import casadi as ca
import numpy as np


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
    least 2 strictly increasing Mach numbers. A table is interpolated linearly
    with every corner rounded (the hinge ``max(0, M - M_k)`` replaced by
    ``(x + sqrt(x^2 + w^2)) / 2``, w a tenth of the narrowest spacing, at most
    Mach 0.05) and held constant beyond its ends: C-infinity, finite for any
    Mach, and shape preserving: a rounded corner stays between its two lines, so
    the curve never leaves the range of the table (a cubic spline through a sharp
    transonic peak overshoots, even below zero).
    """
    if np.isscalar(drag_coefficient):
        cd = float(drag_coefficient)
        return lambda mach: cd + 0 * mach
    table = np.asarray(drag_coefficient, dtype=float)
    machs, values = table[:, 0], table[:, 1]
    slopes = np.concatenate([[0.0], np.diff(values) / np.diff(machs), [0.0]])
    kinks = np.diff(slopes)  # slope change at each table Mach number
    width = min(0.1 * float(np.min(np.diff(machs))), 0.05)

    def cd(mach):  # exact end values far out; a rounded corner stays on its own side
        return float(values[0]) + sum(float(k) * _hinge(mach - float(m), width)
                                      for k, m in zip(kinks, machs, strict=True))

    return cd


def _hinge(x, width):
    """Smooth ``max(0, x)``: ``(x + sqrt(x^2 + width^2)) / 2``."""
    root = ca.sqrt if isinstance(x, (ca.SX, ca.MX, ca.DM)) else np.sqrt
    return 0.5 * (x + root(x * x + width * width))
