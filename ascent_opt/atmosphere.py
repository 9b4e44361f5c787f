"""Smooth atmosphere models: exponential (Stengel) and a C-infinity fit of the US Standard 1976.

Every model function is a pure expression of the geometric altitude ``h`` [m]: it accepts a
Python float, a numpy array or a CasADi SX/MX/DM symbol, never branches on the value, is
C-infinity, and returns finite values with finite first and second derivatives for any real
``h`` (checked from -1e9 m to +1e9 m), so the same expression serves the simulator and the NLP.
The US76 fit is within 0.13 % (T, rho), 0.003 % (p) and 0.07 % (a) of the exact layered
standard from 0 to 86 km; ``us76_density`` of an SX symbol costs 227 SX instructions.

References
----------
.. [1] R. F. Stengel, Aircraft Flight Dynamics (MAE 331) lecture notes, Princeton University:
   exponential atmosphere ``rho = rho_SL exp(-h / H)``, rho_SL = 1.225 kg/m^3, H = 9042 m.
.. [2] *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 / NASA-TM-X-74335, U.S. Government
   Printing Office, Washington, D.C., 1976 (defining layers below 86 km, Table 4).
"""

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .smooth import rounded_table, smooth_max
from .validation import ProblemError, plain_numbers, positive, show, table_rows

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
_PRESSURE_FLOOR = 1e-300  # added to p so ln(p), ln(rho) stay finite at any altitude [Pa]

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


@_array_in_array_out
def us76_temperature(h):
    """US Standard Atmosphere 1976 temperature [K], smooth fit.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Molecular-scale temperature ``T_M`` [K] of [2]_, corners of the layer profile rounded over
    about 300 m. ``T_M`` equals the kinetic temperature below 80 km and exceeds it by at most
    0.04 % at 86 km (the table's 186.87 K is kinetic; ``T_M`` = 186.946 K). Isothermal above
    86 km; clamped below -30 km.
    """
    return _us76_state(h)[0]


@_array_in_array_out
def us76_pressure(h):
    """US Standard Atmosphere 1976 pressure [Pa], smooth fit.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Pressure [Pa], within 0.01 % of [2]_ from 0 to 86 km. Above 86 km it decays
    hydrostatically at the top-layer temperature 186.946 K (scale height about 5.5 km; this
    underestimates the real thermosphere above ~120 km, where drag no longer matters). A
    floor of 1e-300 Pa keeps ``log(p)`` finite as h -> infinity.
    """
    return ca.exp(_us76_state(h)[1]) + _PRESSURE_FLOOR


@_array_in_array_out
def us76_density(h):
    """US Standard Atmosphere 1976 density ``rho = p / (R T_M)`` [kg/m^3], smooth fit.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Density [kg/m^3], R = 287.053 J/(kg K), ``T_M`` from `us76_temperature`. Within 0.2 % of
    [2]_ from 0 to 86 km (largest next to the 11 km corner); above 86 km it decays
    monotonically like `us76_pressure` (within 5 % of [2]_ up to 110 km, far too low above
    ~150 km where the real thermosphere heats up).
    """
    temperature, log_pressure = _us76_state(h)
    return (ca.exp(log_pressure) + _PRESSURE_FLOOR) / (R_AIR * temperature)


@_array_in_array_out
def us76_speed_of_sound(h):
    """US Standard Atmosphere 1976 speed of sound ``a = sqrt(gamma R T_M)`` [m/s], smooth fit.

    Parameters
    ----------
    h : float, array or casadi SX/MX/DM
        Geometric altitude [m].

    Returns
    -------
    Speed of sound [m/s] with gamma = 1.4, R = 287.053 J/(kg K) [2]_.
    """
    return ca.sqrt(GAMMA_AIR * R_AIR * _us76_state(h)[0])


_MODELS = ("exponential", "us76")


@dataclass(frozen=True)
class Atmosphere:
    """Atmosphere model selected by name, with methods of geometric altitude h [m].

    Parameters
    ----------
    model : {"exponential", "us76"}
        ``"exponential"``: Stengel's ``rho = rho0 exp(-h / H)`` [1]_, pressure with the same
        scale height and sea-level pressure 101325 Pa. The lecture gives no temperature
        model, but Mach number needs one, so temperature and speed of sound come from the
        smooth US76 fit. ``"us76"``: the smooth US76 fit [2]_ for all four quantities.
    scale_height : float
        ``H`` [m] of the exponential model (unused by ``"us76"``).
    sea_level_density : float
        ``rho0`` [kg/m^3] of the exponential model (unused by ``"us76"``).
    wind : tuple of (altitude m, east m/s, north m/s)
        Wind relative to the rotating surface against altitude (the direction it blows
        toward), interpolated smoothly and held beyond the rows; empty for calm air.
    """

    model: str = "exponential"
    scale_height: float = 9042.0
    sea_level_density: float = 1.225
    wind: tuple = ()

    def __post_init__(self):
        if not isinstance(self.model, str) or self.model not in _MODELS:
            allowed = ", ".join(repr(name) for name in _MODELS)
            raise ProblemError(f"atmosphere.model = {show(self.model)}: must be one of {allowed}")
        positive("atmosphere.scale_height", self.scale_height, "m")
        positive("atmosphere.sea_level_density", self.sea_level_density, "kg/m^3")
        plain_numbers(self, ("scale_height", "sea_level_density"))
        rows = table_rows("atmosphere.wind", self.wind, 3, "[altitude m, east m/s, north m/s]")
        heights = [r[0] for r in rows]
        if any(b <= a for a, b in zip(heights, heights[1:], strict=False)):
            raise ProblemError(f"atmosphere.wind altitudes {heights} must increase strictly")
        object.__setattr__(self, "wind", rows)

    def wind_east_north(self, h):
        """Wind (east, north) [m/s] at geometric altitude h [m]; (0, 0) in calm air."""
        if not self.wind:
            return 0.0 * h, 0.0 * h
        alt, east, north = (np.array(c) for c in zip(*self.wind, strict=True))
        return (rounded_table(alt, east, 100.0)(h), rounded_table(alt, north, 100.0)(h))

    def density(self, h):
        """Density [kg/m^3] at geometric altitude h [m]."""
        if self.model == "us76":  # configuration, not the value of h
            return us76_density(h)
        return exponential_density(h, self.sea_level_density, self.scale_height)

    def pressure(self, h):
        """Pressure [Pa] at geometric altitude h [m]."""
        if self.model == "us76":
            return us76_pressure(h)
        return exponential_pressure(h, SEA_LEVEL_PRESSURE, self.scale_height)

    def temperature(self, h):
        """Temperature [K] at geometric altitude h [m] (US76 fit for both models)."""
        return us76_temperature(h)

    def speed_of_sound(self, h):
        """Speed of sound [m/s] at geometric altitude h [m] (US76 fit for both models)."""
        return us76_speed_of_sound(h)
