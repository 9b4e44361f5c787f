"""Gravity models (Stengel, MAE 342, "Force due to gravity").

Pure functions of floats or CasADi symbols; SI units.
"""

import casadi as ca

#: Earth's gravitational parameter used in the lecture, m^3/s^2.
MU_EARTH = 3.986e14
#: Earth's rotation rate used in the lecture, rad/s.
OMEGA_EARTH = 7.29e-5
#: Equatorial radius, m.
R_EARTH = 6378137.0
#: Standard gravity (m/s^2), by definition (3rd CGPM, 1901): the constant that converts a
#: specific impulse Isp (s) to an exhaust velocity ``c = Isp G0_STANDARD`` on any body; not
#: the gravity of the planet the vehicle flies from (the lecture rounds it to 9.807).
G0_STANDARD = 9.80665
#: Former name of `G0_STANDARD`.
G0 = G0_STANDARD


def inverse_square(r_vec, mu=MU_EARTH):
    """Inverse-square gravitational acceleration ``-mu r / |r|^3`` (m/s^2).

    ``r_vec`` is the 3-vector from the Earth's centre (m). The norm is floored
    smoothly at 1 m so the expression stays finite at the origin.
    """
    r = ca.sqrt(ca.sumsqr(r_vec) + 1.0)
    return -mu * r_vec / r**3


def inverse_square_magnitude(radius, mu=MU_EARTH):
    """Magnitude ``mu / r^2`` of inverse-square gravity at distance ``radius`` (m)."""
    return mu / (radius * radius + 1e-12 * mu)


def centrifugal(r_vec, omega=OMEGA_EARTH):
    """Centrifugal acceleration ``Omega^2 [x, y, 0]`` in an Earth-fixed rotating frame (m/s^2).

    The lecture writes the rotating-frame gravity as ``-mu r / r^3 - Omega^2 [x, y, 0]``
    with its own sign convention for the gravity vector; the physical apparent
    acceleration points away from the spin axis, which is what is returned here.
    """
    return omega**2 * ca.vertcat(r_vec[0], r_vec[1], 0)


def j2_acceleration(r_vec, mu=MU_EARTH, radius=R_EARTH, j2=1.08262668e-3):
    """Perturbing acceleration of the Earth's oblateness (J2), inertial frame, m/s^2.

    Vallado, *Fundamentals of Astrodynamics*, eq. 8-30; z is the spin axis.
    """
    x, y, z = r_vec[0], r_vec[1], r_vec[2]
    r2 = ca.sumsqr(r_vec) + 1.0
    r = ca.sqrt(r2)
    k = -1.5 * j2 * mu * radius**2 / r**5
    zr2 = 5.0 * z * z / r2
    return k * ca.vertcat(x * (1 - zr2), y * (1 - zr2), z * (3 - zr2))
