"""Rocket propulsion models; SI units (thrust N, Isp s, mass flow kg/s)."""

import math


def mass_flow(throttle, thrust_vac, isp_vac, g0):
    """Propellant mass flow ``eta T_vac / (Isp_vac g0)`` (kg/s)."""
    return throttle * thrust_vac / (isp_vac * g0)


def thrust(throttle, thrust_vac, exit_area, ambient_pressure):
    """Delivered thrust ``eta (T_vac - A_e p_a)`` (N).

    ``exit_area`` A_e (m^2) is derived from the sea-level and vacuum thrusts,
    ``A_e = (T_vac - T_sl) / p_sl``; throttling scales the thrust available at
    the current ambient pressure ``p_a`` (Pa).
    """
    return throttle * (thrust_vac - exit_area * ambient_pressure)


def exhaust_velocity(isp, g0):
    """Effective exhaust velocity ``c = Isp g0`` (m/s)."""
    return isp * g0


def rocket_equation_delta_v(isp, g0, initial_mass, final_mass):
    """Ideal velocity change ``Isp g0 ln(m0 / mf)`` (m/s), Tsiolkovsky."""
    return isp * g0 * math.log(initial_mass / final_mass)
