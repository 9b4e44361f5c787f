"""Smooth atmosphere models: exponential (Stengel), a C-infinity fit of the US Standard 1976
from 0 to 1000 km, and vacuum.

Every model function is a pure expression of the geometric altitude ``h`` [m]: it accepts a
Python float, a numpy array or a CasADi SX/MX/DM symbol, never branches on the value, is
C-infinity, and returns finite values with finite first and second derivatives for any real
``h`` (checked from -1e9 m to +1e9 m), so the same expression serves the simulator and the NLP.
The US76 fit is within 0.13 % (T, rho), 0.003 % (p) and 0.07 % (a) of the exact layered
standard from 0 to 86 km. Above 86 km, where the standard's density and pressure follow from
the species number densities and have no closed form, ln p and ln(rho T) are interpolating
splines through Table I (`US76_TABLE_ABOVE_86_KM`: within 0.003 % at its 27 rows from 86 to
1000 km, 0.1 % at the Table I rows between them) and T is the standard's kinetic temperature
(within 0.01 K), joined onto the lower fit by a smooth blend at 86-90 km; above 1000 km
ln rho and ln p continue linearly. ``us76_density`` of an SX symbol costs 690 SX instructions
(227 for the 0-86 km fit alone). ``Atmosphere(model="none")`` is vacuum: no density, no
pressure, placeholder temperature and speed of sound. ``Atmosphere(model="mars")`` is an
isothermal exponential CO2 atmosphere of Mars [3]_ [4]_: pressure, density, temperature and
speed of sound from one state, ``p = rho R T``.

References
----------
.. [1] R. F. Stengel, Aircraft Flight Dynamics (MAE 331) lecture notes, Princeton University:
   exponential atmosphere ``rho = rho_SL exp(-h / H)``, rho_SL = 1.225 kg/m^3, H = 9042 m.
.. [2] *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 / NASA-TM-X-74335, U.S. Government
   Printing Office, Washington, D.C., 1976 (defining layers below 86 km, Table 4; kinetic
   temperature above 86 km, Part 1; Table I, geometric altitude, SI units).
.. [3] D. R. Williams, "Mars Fact Sheet", NASA Space Science Data Coordinated Archive
   (nssdc.gsfc.nasa.gov/planetary/factsheet/marsfact.html): surface pressure 6.36 mb,
   average temperature ~210 K, scale height 11.1 km, mean molecular weight 43.34 g/mol
   (surface density "~0.020 kg/m^3", a rounder figure than p / (R T) = 0.0158 of its own
   pressure and temperature).
.. [4] NASA Glenn Research Center, "Mars Atmosphere Model - Metric Units"
   (www.grc.nasa.gov/www/k-12/airplane/atmosmrm.html): ``p = 0.699 exp(-0.00009 h)`` kPa
   (scale height 11.1 km), ``rho = p / (0.1921 T)`` (R = 192.1 J/(kg K)).
"""

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..validation import (
    ProblemError,
    finite,
    in_range,
    non_negative,
    plain_numbers,
    positive,
    show,
    table_rows,
)
from .smooth import hinge, rounded_table, smooth_clip, smooth_max, smooth_min

__all__ = [
    "Atmosphere",
    "exponential_density",
    "exponential_pressure",
    "us76_density",
    "us76_pressure",
    "us76_speed_of_sound",
    "us76_temperature",
]

# --- US76 defining constants [2] ------------------------------------------------------------
G0 = 9.80665  # standard gravity [m/s^2]
R_AIR = 287.053  # specific gas constant of air R*/M0 [J/(kg K)]
GAMMA_AIR = 1.4  # ratio of specific heats [-]
EARTH_RADIUS_US76 = 6356766.0  # r0 for geopotential altitude [m]
SEA_LEVEL_TEMPERATURE = 288.15  # [K]
SEA_LEVEL_PRESSURE = 101325.0  # [Pa]

# Layer bases in geopotential altitude [m] and molecular-scale temperature gradients [K/m].
# The last layer (84.852 km geopotential = 86 km geometric) is the isothermal continuation.
_BASE_ALTITUDE = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0)
_LAPSE_RATE = (-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3, 0.0)

_CORNER_WIDTH = 300.0  # tanh blend width at each layer base (geopotential) [m]
_FLOOR_ALTITUDE = -30000.0  # geometric altitude below which h is smoothly clamped [m]
_FLOOR_WIDTH = 1.0  # width of that clamp (algebraic tail: 1e-5 m shift at h = 0) [m]
_LOG_GUARD_TEMPERATURE = 100.0  # layer temperatures are floored here before log() [K]
_LOG_GUARD_WIDTH = 1e-3  # only ever active where the layer weight is exactly 0 [K]
_PRESSURE_FLOOR = 1e-300  # added to p so ln(p) stays finite at any altitude [Pa]
_DENSITY_FLOOR = 1e-300  # added to rho so ln(rho) stays finite at any altitude [kg/m^3]

_EXPONENT_CAP = 60.0  # cap on -h/H of the exponential model (h < -60 H) [-]
_EXPONENT_CAP_WIDTH = 1e-7  # small enough that exp() is bit-exact for h > -10 H [-]


def _layer_bases():
    """Base temperatures [K] and pressures [Pa] of the US76 layers, from the exact formulas."""
    temperatures = [SEA_LEVEL_TEMPERATURE]
    pressures = [SEA_LEVEL_PRESSURE]
    for i, lapse in enumerate(_LAPSE_RATE[:-1]):
        dh = _BASE_ALTITUDE[i + 1] - _BASE_ALTITUDE[i]
        t_base, p_base = temperatures[-1], pressures[-1]
        t_top = t_base + lapse * dh
        if lapse == 0.0:  # build-time constant, not a model branch
            p_top = p_base * math.exp(-G0 * dh / (R_AIR * t_base))
        else:
            p_top = p_base * (t_top / t_base) ** (-G0 / (R_AIR * lapse))
        temperatures.append(t_top)
        pressures.append(p_top)
    return tuple(temperatures), tuple(pressures)


_BASE_TEMPERATURE, _BASE_PRESSURE = _layer_bases()


def _array_in_array_out(model):
    """Let a model take a numpy array: evaluate on a DM column, return an array of h's shape."""

    @functools.wraps(model)
    def wrapper(h, *args, **kwargs):
        if isinstance(h, np.ndarray):  # dispatch on the type, never on the value
            out = model(ca.DM(np.asarray(h, dtype=float).reshape(-1, 1)), *args, **kwargs)
            return np.asarray(out, dtype=float).reshape(h.shape)
        return model(h, *args, **kwargs)

    return wrapper


def _capped_exp(x):
    """``exp(min(x, 60))`` smoothly; bit-identical to ``exp(x)`` for x < 10."""
    # x - smooth_max(x - cap, 0) is smooth_min(x, cap) written so the correction is exactly 0.0
    # (not a rounding residue) far below the cap.
    return ca.exp(x - smooth_max(x - _EXPONENT_CAP, 0.0, _EXPONENT_CAP_WIDTH))


@_array_in_array_out
def exponential_density(h, sea_level_density=1.225, scale_height=9042.0):
    """Exponential atmosphere density ``rho = rho0 exp(-h / H)`` [kg/m^3].

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].
    sea_level_density : float
        ``rho0`` [kg/m^3]; 1.225 in Stengel's lecture model [1]_.
    scale_height : float
        ``H`` [m]; 9042 m in [1]_.

    Notes
    -----
    The exponent ``-h/H`` is capped smoothly at 60 (``h < -60 H``) so nothing overflows below
    ground; for ``h > -10 H`` the result equals ``rho0 * exp(-h / H)`` to the last bit.
    """
    return sea_level_density * _capped_exp(-h / scale_height)


@_array_in_array_out
def exponential_pressure(h, sea_level_pressure=101325.0, scale_height=9042.0):
    """Exponential atmosphere pressure ``p = p0 exp(-h / H)`` [Pa].

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].
    sea_level_pressure : float
        ``p0`` [Pa]; US76 sea-level value by default.
    scale_height : float
        ``H`` [m]; 9042 m as in Stengel's density model [1]_.

    Notes
    -----
    Same smooth exponent cap as `exponential_density`.
    """
    return sea_level_pressure * _capped_exp(-h / scale_height)


def _geopotential_altitude(h):
    """Geopotential altitude ``H = r0 z / (r0 + z)`` [m] of the smoothly floored geometric h."""
    # z = max(h, -30 km) smoothly: keeps r0 + z > 0 and the troposphere temperature positive.
    z = h + smooth_max(_FLOOR_ALTITUDE - h, 0.0, _FLOOR_WIDTH)
    return EARTH_RADIUS_US76 * z / (EARTH_RADIUS_US76 + z)


def _us76_state(h):
    """Smooth molecular-scale temperature T [K] and ln(p / 1 Pa) at geometric altitude h [m].

    T is the US76 piecewise-linear profile in geopotential altitude with each corner rounded
    by a tanh blend of width 300 m; ln p blends the exact per-layer hydrostatic solutions
    (which meet with equal value and slope at each base) with the same tanh weights. Above
    84.852 km geopotential (86 km geometric) the top layer continues isothermally at
    186.946 K; below -30 km geometric h is smoothly clamped.
    """
    geo = _geopotential_altitude(h)
    # step[i] ~ 1 above base i, ~ 0 below; tanh saturates to exactly +-1 (no overflow).
    step = [1.0] + [
        0.5 * (1.0 + ca.tanh((geo - base) / _CORNER_WIDTH)) for base in _BASE_ALTITUDE[1:]
    ]
    temperature = _BASE_TEMPERATURE[0] + _LAPSE_RATE[0] * geo
    log_pressure = 0.0
    for i, (base, lapse) in enumerate(zip(_BASE_ALTITUDE, _LAPSE_RATE, strict=True)):
        if i > 0:  # loop over constant layers: T_0 + sum_i step_i * dL_i * (H - H_i)
            temperature = temperature + step[i] * ((lapse - _LAPSE_RATE[i - 1]) * (geo - base))
        t_base, p_base = _BASE_TEMPERATURE[i], _BASE_PRESSURE[i]
        if lapse == 0.0:  # isothermal layer: ln p linear in H
            layer_log_p = math.log(p_base) - G0 / (R_AIR * t_base) * (geo - base)
        else:  # gradient layer: p = p_b (T / T_b)^(-g0 / (R L)), T floored so log() is finite
            layer_t = smooth_max(
                t_base + lapse * (geo - base), _LOG_GUARD_TEMPERATURE, _LOG_GUARD_WIDTH
            )
            layer_log_p = math.log(p_base) - G0 / (R_AIR * lapse) * ca.log(layer_t / t_base)
        window = step[i] - step[i + 1] if i + 1 < len(step) else step[i]
        log_pressure = log_pressure + window * layer_log_p
    return temperature, log_pressure


# --- US76 above 86 km [2] -------------------------------------------------------------------
#: Table I of [2] above 86 km (every row from 86 to 1000 km), as printed: geometric altitude
#: [km], kinetic temperature [K], pressure [Pa], density [kg/m^3]. The upper fit passes
#: through ln p and ln(rho T) of every row.
US76_TABLE_ABOVE_86_KM = (
    (86.0, 186.87, 3.7338e-1, 6.958e-6),
    (90.0, 186.87, 1.8359e-1, 3.416e-6),
    (95.0, 188.42, 7.5966e-2, 1.393e-6),
    (100.0, 195.08, 3.2011e-2, 5.604e-7),
    (105.0, 208.84, 1.4477e-2, 2.325e-7),
    (110.0, 240.00, 7.1042e-3, 9.708e-8),
    (115.0, 300.00, 4.0096e-3, 4.289e-8),
    (120.0, 360.00, 2.5382e-3, 2.222e-8),
    (130.0, 469.27, 1.2505e-3, 8.152e-9),
    (140.0, 559.63, 7.2028e-4, 3.831e-9),
    (150.0, 634.39, 4.5422e-4, 2.076e-9),
    (160.0, 696.29, 3.0395e-4, 1.233e-9),
    (170.0, 747.57, 2.1210e-4, 7.815e-10),
    (180.0, 790.07, 1.5271e-4, 5.194e-10),
    (190.0, 825.31, 1.1266e-4, 3.581e-10),
    (200.0, 854.56, 8.4736e-5, 2.541e-10),
    (250.0, 941.33, 2.4767e-5, 6.073e-11),
    (300.0, 976.01, 8.7704e-6, 1.916e-11),
    (350.0, 990.06, 3.4498e-6, 7.014e-12),
    (400.0, 995.83, 1.4518e-6, 2.803e-12),
    (450.0, 998.22, 6.4468e-7, 1.184e-12),
    (500.0, 999.24, 3.0236e-7, 5.215e-13),
    (600.0, 999.85, 8.2130e-8, 1.137e-13),
    (700.0, 999.97, 3.1908e-8, 3.070e-14),
    (800.0, 999.99, 1.7036e-8, 1.136e-14),
    (900.0, 1000.00, 1.0873e-8, 5.759e-15),
    (1000.0, 1000.00, 7.5138e-9, 3.561e-15),
)

# Kinetic temperature above 86 km, defined in [2] by four segments of geometric altitude z [km]:
# isothermal to 91 km, an ellipse to 110 km, linear to 120 km, then the Bates exponential.
_T7 = 186.8673  # isothermal segment 86-91 km [K]
_Z8, _TC, _A8, _A8_AXIS = 91.0, 263.1905, -76.3232, -19.9429  # ellipse: km, K, K, km
_Z9, _T9, _LK9 = 110.0, 240.0, 12.0  # linear segment: base km, K, gradient K/km
_Z10, _T10, _T_INF = 120.0, 360.0, 1000.0  # exponential segment: base km, K, exospheric K
_LAMBDA = _LK9 / (_T_INF - _T10)  # 0.01875 /km: slope continuous at 120 km
_R0_KM = EARTH_RADIUS_US76 / 1000.0
_SEGMENT_WIDTH = (0.3, 0.1, 0.3)  # tanh blend widths at 91, 110, 120 km [km]
_CLAMP_WIDTH = 0.01  # smooth clamps of each segment's argument [km]

# Join onto the 0-86 km fit: tanh weight centred at 88 km, exactly 0 below 80.4 km, 4.5e-5
# at 86 km, exactly 1 above 95.4 km.
_JOIN_ALTITUDE = 88000.0  # [m]
_JOIN_WIDTH = 400.0  # [m]

# Interpolating spline of ln p and ln(rho T) in u = (z - 86 km) / 100 km.
_SPLINE_UNIT = 100.0  # [km]
_SPLINE_ROUNDING = 0.005  # hinge width of the spline's cubic pieces (0.5 km) [-]
_SPLINE_RANGE = (-0.36, 10.14)  # argument clamped smoothly to 50 .. 1100 km [-]
_SPLINE_CLAMP_WIDTH = 1e-4  # 10 m: shifts u by < 1e-8 inside the table [-]


def _spline_basis(u, knots):
    """``[1, u, hinge(u - u_k)^3 for each knot]``: the C-infinity truncated-power basis."""
    return [1.0, u] + [hinge(u - knot, _SPLINE_ROUNDING) ** 3 for knot in knots]


def _natural_spline(knots, values):
    """Coefficients of the interpolating spline ``s(u) = a + b u + sum_k e_k hinge(u - u_k)^3``.

    With ``sum e_k = sum e_k u_k = 0`` (natural end conditions) the cubic and quadratic
    terms cancel outside the knots, so s continues linearly there; the rounded hinges make
    it C-infinity (a natural cubic spline as the rounding goes to 0). Built once at import.
    """
    n = len(knots)
    matrix = np.zeros((n + 2, n + 2))
    matrix[:n] = np.column_stack(
        [np.broadcast_to(term, (n,)) for term in _spline_basis(knots, knots)]
    )
    matrix[n, 2:] = 1.0
    matrix[n + 1, 2:] = knots
    coefficients = np.linalg.solve(matrix, np.concatenate([values, [0.0, 0.0]]))
    slope_above = coefficients[1] + 3.0 * float(np.sum(coefficients[2:] * knots**2))
    return tuple(float(c) for c in coefficients), slope_above


def _upper_splines():
    table = np.array(US76_TABLE_ABOVE_86_KM)
    knots = (table[:, 0] - table[0, 0]) / _SPLINE_UNIT
    log_p = _natural_spline(knots, np.log(table[:, 2]))
    log_rho_t = _natural_spline(knots, np.log(table[:, 3] * table[:, 1]))
    return tuple(float(k) for k in knots), log_p, log_rho_t


_SPLINE_KNOTS, _LOG_P_SPLINE, _LOG_RHO_T_SPLINE = _upper_splines()


def _step(x, centre, width):
    """Smooth step ``(1 + tanh((x - centre) / width)) / 2``: exactly 0 or 1 far from centre."""
    return 0.5 * (1.0 + ca.tanh((x - centre) / width))


def _kinetic_temperature(z):
    """US76 kinetic temperature [K] above 86 km at geometric altitude z [km], smooth fit.

    The four segments of [2] meet with equal value and slope at 91, 110 and 120 km (their
    curvature jumps); each is evaluated at a smoothly clamped argument where it is defined
    and the segments are blended with tanh weights 0.3, 0.1 and 0.3 km wide (error < 0.01 K).
    """
    z_ellipse = smooth_clip(z, 80.0, 110.5, _CLAMP_WIDTH)  # |z - 91| < 19.94 km
    s = (z_ellipse - _Z8) / _A8_AXIS
    ellipse = _TC + _A8 * ca.sqrt(1.0 - s * s)
    linear = _T9 + _LK9 * (smooth_clip(z, 100.0, 130.0, _CLAMP_WIDTH) - _Z9)
    z_exp = smooth_max(z, 110.0, _CLAMP_WIDTH)
    xi = (z_exp - _Z10) * (_R0_KM + _Z10) / (_R0_KM + z_exp)  # geopotential distance [km]
    exponential = _T_INF - (_T_INF - _T10) * ca.exp(-_LAMBDA * xi)
    s91, s110, s120 = (
        _step(z, centre, width)
        for centre, width in zip((_Z8, _Z9, _Z10), _SEGMENT_WIDTH, strict=True)
    )
    return (_T7 * (1.0 - s91) + ellipse * (s91 - s110) + linear * (s110 - s120)
            + exponential * s120)


def _upper_state(h):
    """Kinetic T [K], ln(p / 1 Pa) and ln(rho / 1 kg m^-3) above 86 km at geometric h [m].

    ln p and ln(rho T) are interpolating splines through `US76_TABLE_ABOVE_86_KM` (ln(rho T)
    rather than ln rho: its slope, like that of ln p, depends on T and not on dT/dz, so it
    is smooth where T bends at 110-120 km); T is `_kinetic_temperature`. Beyond the last row
    the splines continue linearly (density scale height about 225 km above 1000 km); below
    50 km they are held (they only enter through the join weight, exactly 0 there).
    """
    z = h / 1000.0
    temperature = _kinetic_temperature(z)
    u_raw = (z - US76_TABLE_ABOVE_86_KM[0][0]) / _SPLINE_UNIT
    u_top = smooth_min(u_raw, _SPLINE_RANGE[1], _SPLINE_CLAMP_WIDTH)
    u = smooth_max(u_top, _SPLINE_RANGE[0], _SPLINE_CLAMP_WIDTH)
    basis = _spline_basis(u, _SPLINE_KNOTS)

    def spline(fit):
        coefficients, slope_above = fit
        value = sum(c * b for c, b in zip(coefficients, basis, strict=True))
        return value + slope_above * (u_raw - u_top)

    log_pressure = spline(_LOG_P_SPLINE)
    log_density = spline(_LOG_RHO_T_SPLINE) - ca.log(temperature)
    return temperature, log_pressure, log_density


def _us76(h):
    """Smooth US76 temperature [K], ln p and ln rho at geometric altitude h [m], 0-1000 km.

    The 0-86 km fit (`_us76_state`, its temperature T_M, density p / (R T_M)) and the upper
    fit (`_upper_state`, kinetic temperature) blended with a tanh weight centred at 88 km,
    400 m wide, on T, ln p and ln rho: exactly the lower fit below 80.4 km, exactly the upper
    one above 95.4 km, C-infinity throughout.
    """
    lower_t, lower_log_p = _us76_state(h)
    lower_log_rho = lower_log_p - ca.log(R_AIR * lower_t)
    upper_t, upper_log_p, upper_log_rho = _upper_state(h)
    w = _step(h, _JOIN_ALTITUDE, _JOIN_WIDTH)
    return (
        (1.0 - w) * lower_t + w * upper_t,
        (1.0 - w) * lower_log_p + w * upper_log_p,
        (1.0 - w) * lower_log_rho + w * upper_log_rho,
    )


@_array_in_array_out
def us76_temperature(h):
    """US Standard Atmosphere 1976 temperature [K], smooth fit, -30 km to beyond 1000 km.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Temperature [K]. Below 86 km the molecular-scale temperature ``T_M`` of [2]_, corners
    of the layer profile rounded over about 300 m; ``T_M`` equals the kinetic temperature
    below 80 km and exceeds it by at most 0.04 % at 86 km (186.946 K vs the table's
    186.87 K). Above 86 km the kinetic temperature of [2]_ (isothermal to 91 km, elliptical
    to 110 km, linear to 120 km, then ``T_inf - (T_inf - T_120) exp(-lambda xi)`` rising to
    1000 K), within 0.01 K of its defining formulas; the two are joined by a tanh blend
    centred at 88 km. Clamped below -30 km; 1000 K above 1000 km.
    """
    return _us76(h)[0]


@_array_in_array_out
def us76_pressure(h):
    """US Standard Atmosphere 1976 pressure [Pa], smooth fit, -30 km to beyond 1000 km.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Pressure [Pa]: within 0.01 % of [2]_ from 0 to 86 km; above 86 km an interpolating
    spline of ln p through Table I of [2]_ (`US76_TABLE_ABOVE_86_KM`: 0.001 % at its rows,
    the join at 86-90 km included), continued linearly in ln p above 1000 km. A floor of
    1e-300 Pa keeps ``log(p)`` finite as h -> infinity.
    """
    return ca.exp(_us76(h)[1]) + _PRESSURE_FLOOR


@_array_in_array_out
def us76_density(h):
    """US Standard Atmosphere 1976 density [kg/m^3], smooth fit, -30 km to beyond 1000 km.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Density [kg/m^3]. From 0 to 86 km ``p / (R T_M)`` with R = 287.053 J/(kg K): within
    0.2 % of [2]_ (largest next to the 11 km corner). Above 86 km, where the air is no
    longer mixed and rho follows from the species number densities, ``exp(s(z)) / T`` with
    s an interpolating spline of ln(rho T) through Table I of [2]_
    (`US76_TABLE_ABOVE_86_KM`, every row from 86 to 1000 km) and T the kinetic temperature:
    within 0.003 % at the rows (the 86-90 km join included), 0.1 % at the Table I rows
    between them (87, 125 to 175 km). (Fitted through every other row only, it stays within
    1.4 % of the rows left out: between the rows the full fit is far closer.) Above 1000 km
    ln rho continues linearly (scale height about 225 km). A floor of
    1e-300 kg/m^3 keeps ``log(rho)`` finite as h -> infinity.
    """
    return ca.exp(_us76(h)[2]) + _DENSITY_FLOOR


@_array_in_array_out
def us76_speed_of_sound(h):
    """US Standard Atmosphere 1976 speed of sound ``a = sqrt(gamma R T)`` [m/s], smooth fit.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Speed of sound [m/s] with gamma = 1.4, R = 287.053 J/(kg K) [2]_ and T from
    `us76_temperature`. Above 86 km, where the table gives none (the air there is no
    continuum), this is a placeholder from the kinetic temperature (up to 634 m/s at
    1000 K): finite and positive so the Mach number stays defined.
    """
    return ca.sqrt(GAMMA_AIR * R_AIR * _us76(h)[0])


# --- Mars [3] [4] -----------------------------------------------------------------------
MARS_SURFACE_PRESSURE = 636.0  # mean surface pressure, 6.36 mb [3] [Pa]
MARS_TEMPERATURE = 210.0  # average temperature, isothermal model [3] [K]
MARS_SCALE_HEIGHT = 11100.0  # [3]; 1 / 0.00009 m = 11111 m in [4] [m]
MARS_GAS_CONSTANT = 8.314462618 / 0.04334  # R* / M, M = 43.34 g/mol [3]: 191.84 J/(kg K)
#: Ratio of specific heats of the CO2 atmosphere near 210 K [-] (CO2 1.29-1.33 from 300 K to
#: 200 K; 1.29 the value Mars entry analyses usually take).
MARS_GAMMA = 1.29
#: Surface density p / (R T) [kg/m^3], 0.01579: consistent with the pressure and temperature.
MARS_SURFACE_DENSITY = MARS_SURFACE_PRESSURE / (MARS_GAS_CONSTANT * MARS_TEMPERATURE)
#: Speed of sound sqrt(gamma R T) [m/s], 227.97 at every altitude (isothermal).
MARS_SPEED_OF_SOUND = math.sqrt(MARS_GAMMA * MARS_GAS_CONSTANT * MARS_TEMPERATURE)


_MODELS = ("exponential", "us76", "none", "mars", "isothermal")
_ISOTHERMAL = ("mars", "isothermal")  # exponential air at one temperature

#: Placeholder temperature [K] and speed of sound [m/s] of the vacuum model ``"none"``: the
#: US76 sea-level values, so that a Mach number V / a stays finite where there is no air.
VACUUM_TEMPERATURE = SEA_LEVEL_TEMPERATURE
VACUUM_SPEED_OF_SOUND = math.sqrt(GAMMA_AIR * R_AIR * SEA_LEVEL_TEMPERATURE)  # 340.29 m/s


def _constant_like(h, value):
    """``value`` shaped like h: a float, an array of h's shape, or a constant CasADi matrix
    of h's type and sparsity (no dependence on h, so a product with it simplifies away)."""
    if isinstance(h, np.ndarray):  # dispatch on the type, never on the value
        return np.full(h.shape, float(value))
    if isinstance(h, (ca.SX, ca.MX, ca.DM)):
        return type(h)(h.sparsity(), float(value))
    return float(value)


@dataclass(frozen=True)
class Atmosphere:
    """Atmosphere model selected by name, with methods of geometric altitude h [m].

    Parameters
    ----------
    model : {"exponential", "us76", "none", "mars", "isothermal"}
        ``"exponential"``: Stengel's ``rho = rho0 exp(-h / H)`` [1]_, pressure with the same
        scale height and sea-level pressure 101325 Pa. The lecture gives no temperature
        model, but Mach number needs one, so temperature and speed of sound come from the
        smooth US76 fit. ``"us76"``: the smooth US76 fit [2]_ for all four quantities, 0 to
        1000 km. ``"mars"``: Mars [3]_, isothermal at 210 K, pressure 636 Pa at the mean
        radius falling with a scale height of 11.1 km, density ``p / (R T)`` with R =
        191.84 J/(kg K), speed of sound 227.97 m/s (gamma = 1.29). ``"none"``: vacuum,
        density and pressure exactly 0 at every altitude (so dynamic pressure, drag, lift
        and the nozzle back-pressure loss vanish), temperature
        and speed of sound the placeholders `VACUUM_TEMPERATURE` (288.15 K) and
        `VACUUM_SPEED_OF_SOUND` (340.29 m/s) so that Mach numbers stay finite.
        ``"isothermal"``: a given body's air, ``rho = rho0 exp(-h / H)`` at the constant
        ``isothermal_temperature`` T, ``p = rho R T``, ``a = sqrt(gamma R T)``.
    scale_height : float
        ``H`` [m] of the exponential and isothermal models (unused by the others, "mars"
        included).
    sea_level_density : float
        ``rho0`` [kg/m^3] at h = 0 of the exponential and isothermal models (unused by the
        others), > 0; for no air
        use ``model = "none"`` (which accepts 0 here).
    isothermal_temperature : float
        T [K] of the isothermal model (unused by the others).
    gas_constant : float
        Specific gas constant R [J/(kg K)] of the isothermal model (unused by the others).
    gamma : float
        Ratio of specific heats [-] of the isothermal model, in [1, 2] (unused by the others).
    wind : tuple of (altitude m, east m/s, north m/s)
        Wind relative to the rotating surface against altitude (the direction it blows
        toward), interpolated smoothly and held beyond the rows; empty for calm air and
        always empty for ``"none"``.
    """

    model: str = "exponential"
    scale_height: float = 9042.0
    sea_level_density: float = 1.225
    wind: tuple = ()
    isothermal_temperature: float = SEA_LEVEL_TEMPERATURE  # K
    gas_constant: float = R_AIR  # J/(kg K)
    gamma: float = GAMMA_AIR

    def __post_init__(self):
        if not isinstance(self.model, str) or self.model not in _MODELS:
            allowed = ", ".join(repr(name) for name in _MODELS)
            raise ProblemError(f"atmosphere.model = {show(self.model)}: must be one of {allowed}")
        positive("atmosphere.scale_height", self.scale_height, "m")
        if self.model == "none":
            non_negative("atmosphere.sea_level_density", self.sea_level_density, "kg/m^3")
        else:
            density = finite("atmosphere.sea_level_density", self.sea_level_density, "kg/m^3")
            if density <= 0.0:
                raise ProblemError(
                    f"atmosphere.sea_level_density = {density:g} kg/m^3: must be positive "
                    "(use model = 'none' for vacuum)")
        positive("atmosphere.isothermal_temperature", self.isothermal_temperature, "K")
        positive("atmosphere.gas_constant", self.gas_constant, "J/(kg K)")
        in_range("atmosphere.gamma", self.gamma, 1.0, 2.0)
        plain_numbers(self, ("scale_height", "sea_level_density", "isothermal_temperature",
                             "gas_constant", "gamma"))
        rows = table_rows("atmosphere.wind", self.wind, 3, "[altitude m, east m/s, north m/s]")
        heights = [r[0] for r in rows]
        if any(b <= a for a, b in zip(heights, heights[1:], strict=False)):
            raise ProblemError(f"atmosphere.wind altitudes {heights} must increase strictly")
        if rows and self.model == "none":
            raise ProblemError(f"atmosphere.wind = {show(self.wind)}: model = 'none' is a "
                               "vacuum, which has no wind; remove the wind rows")
        object.__setattr__(self, "wind", rows)

    @property
    def has_air(self):
        """False for the vacuum model ``"none"``: no dynamic pressure, drag, lift or Mach
        number worth reporting; True otherwise."""
        return self.model != "none"

    def wind_east_north(self, h):
        """Wind (east, north) [m/s] at geometric altitude h [m]; (0, 0) in calm air."""
        if not self.wind:
            return 0.0 * h, 0.0 * h
        alt, east, north = (np.array(c) for c in zip(*self.wind, strict=True))
        return (rounded_table(alt, east, 100.0)(h), rounded_table(alt, north, 100.0)(h))

    def wind_along_across(self, h, azimuth):
        """Wind (along, across) [m/s] at altitude h [m] in the vertical plane of the
        ``azimuth`` (deg from North): along it (+: toward downrange) and across it (+: to
        its right, toward azimuth + 90 deg); (0, 0) in calm air."""
        east, north = self.wind_east_north(h)
        az = math.radians(azimuth)
        return (east * math.sin(az) + north * math.cos(az),
                east * math.cos(az) - north * math.sin(az))

    def density(self, h):
        """Density [kg/m^3] at geometric altitude h [m]; exactly 0 for ``"none"``."""
        if self.model == "us76":  # configuration, not the value of h
            return us76_density(h)
        if self.model == "none":
            return _constant_like(h, 0.0)
        if self.model in _ISOTHERMAL:
            rho0, scale, _, _, _ = self._isothermal
            return exponential_density(h, rho0, scale)
        return exponential_density(h, self.sea_level_density, self.scale_height)

    @property
    def _isothermal(self):
        """``(rho0 [kg/m^3], H [m], T [K], R [J/(kg K)], gamma)`` of an isothermal model:
        Mars's constants [3]_ for ``"mars"``, the fields for ``"isothermal"``."""
        if self.model == "mars":
            return (MARS_SURFACE_DENSITY, MARS_SCALE_HEIGHT, MARS_TEMPERATURE,
                    MARS_GAS_CONSTANT, MARS_GAMMA)
        return (self.sea_level_density, self.scale_height, self.isothermal_temperature,
                self.gas_constant, self.gamma)

    def pressure(self, h):
        """Pressure [Pa] at geometric altitude h [m]; exactly 0 for ``"none"``."""
        if self.model == "us76":
            return us76_pressure(h)
        if self.model == "none":
            return _constant_like(h, 0.0)
        if self.model in _ISOTHERMAL:  # p = rho R T
            rho0, scale, temperature, gas_constant, _ = self._isothermal
            return exponential_pressure(h, rho0 * gas_constant * temperature, scale)
        return exponential_pressure(h, SEA_LEVEL_PRESSURE, self.scale_height)

    def temperature(self, h):
        """Temperature [K] at geometric altitude h [m]: the US76 fit (exponential and US76
        models), `MARS_TEMPERATURE` (``"mars"``), ``isothermal_temperature``
        (``"isothermal"``) or the placeholder `VACUUM_TEMPERATURE` (``"none"``)."""
        if self.model == "none":
            return _constant_like(h, VACUUM_TEMPERATURE)
        if self.model in _ISOTHERMAL:
            return _constant_like(h, self._isothermal[2])
        return us76_temperature(h)

    def speed_of_sound(self, h):
        """Speed of sound [m/s] at geometric altitude h [m]: the US76 fit (exponential and
        US76 models), `MARS_SPEED_OF_SOUND` (``"mars"``), ``sqrt(gamma R T)``
        (``"isothermal"``) or the placeholder `VACUUM_SPEED_OF_SOUND` (``"none"``)."""
        if self.model == "none":
            return _constant_like(h, VACUUM_SPEED_OF_SOUND)
        if self.model in _ISOTHERMAL:  # a = sqrt(gamma R T)
            _, _, temperature, gas_constant, gamma = self._isothermal
            return _constant_like(h, math.sqrt(gamma * gas_constant * temperature))
        return us76_speed_of_sound(h)
