"""Tests of ascent_opt.atmosphere against the published US Standard Atmosphere 1976.

Source of the published rows: *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 /
NASA-TM-X-74335, Table I (geometric altitude, SI units), values as printed (5 significant
figures). The exact layered standard is re-implemented below as an independent REFERENCE
(from the standard's defining constants and its Table 4 layer-base pressures) so that the
smooth fit can be compared on a dense grid; the reference is itself pinned to the table.
"""

import math

import casadi as ca
import numpy as np
import pytest

from ascent_opt.atmosphere import (
    Atmosphere,
    exponential_density,
    exponential_pressure,
    us76_density,
    us76_pressure,
    us76_speed_of_sound,
    us76_temperature,
)

# Published US76 Table I rows: geometric altitude [km], T [K], p [Pa], rho [kg/m^3], a [m/s].
# T is the kinetic temperature; it equals T_M below 80 km (186.87 K vs T_M = 186.946 K at 86).
PUBLISHED_US76 = [
    (0.0, 288.150, 1.01325e5, 1.2250e0, 340.29),
    (1.0, 281.651, 8.9876e4, 1.1117e0, 336.43),
    (2.0, 275.154, 7.9501e4, 1.0066e0, 332.53),
    (5.0, 255.676, 5.4048e4, 7.3643e-1, 320.55),
    (10.0, 223.252, 2.6500e4, 4.1351e-1, 299.53),
    (11.0, 216.774, 2.2700e4, 3.6480e-1, 295.15),
    (15.0, 216.650, 1.2112e4, 1.9476e-1, 295.07),
    (20.0, 216.650, 5.5293e3, 8.8910e-2, 295.07),
    (25.0, 221.552, 2.5492e3, 4.0084e-2, 298.39),
    (32.0, 228.490, 8.8906e2, 1.3555e-2, 303.02),
    (40.0, 250.350, 2.8714e2, 3.9957e-3, 317.19),
    (50.0, 270.650, 7.9779e1, 1.0269e-3, 329.80),
    (60.0, 247.021, 2.1958e1, 3.0968e-4, 315.07),
    (70.0, 219.585, 5.2209e0, 8.2829e-5, 297.06),
    (80.0, 198.639, 1.0525e0, 1.8458e-5, 282.54),
    (86.0, 186.870, 3.7338e-1, 6.9580e-6, 274.10),
]
QUANTITIES = ("temperature", "pressure", "density", "speed_of_sound")
US76_MODEL = {
    "temperature": us76_temperature,
    "pressure": us76_pressure,
    "density": us76_density,
    "speed_of_sound": us76_speed_of_sound,
}
ALL_MODELS = [*US76_MODEL.values(), exponential_density, exponential_pressure]

# --- REFERENCE: exact layered US76 below 86 km (not the code under test) ---------------------
_R0 = 6356766.0  # effective Earth radius for geopotential altitude [m]
_G0 = 9.80665  # [m/s^2]
_R_STAR = 8314.32  # universal gas constant [J/(kmol K)]
_M0 = 28.9644  # sea-level molecular weight [kg/kmol]
_HB = np.array([0.0, 11.0, 20.0, 32.0, 47.0, 51.0, 71.0]) * 1e3  # layer bases, geopotential [m]
_LB = np.array([-6.5, 0.0, 1.0, 2.8, 0.0, -2.8, -2.0]) * 1e-3  # gradients dT_M/dH [K/m]
_TB = np.array([288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65])  # base T_M [K]
_PB = np.array([101325.0, 22632.06, 5474.889, 868.0187, 110.9063, 66.93887, 3.956420])  # [Pa]


def reference_us76(z):
    """REFERENCE: exact layered US76 (T_M [K], p [Pa], rho [kg/m^3], a [m/s]) at geometric z [m].

    Branchy by design (it is the piecewise standard, valid 0..86 km), vectorized with numpy.
    """
    z = np.asarray(z, dtype=float)
    geo = _R0 * z / (_R0 + z)
    i = np.clip(np.searchsorted(_HB, geo, side="right") - 1, 0, len(_HB) - 1)
    t_base, p_base, lapse, dh = _TB[i], _PB[i], _LB[i], geo - _HB[i]
    t_m = t_base + lapse * dh
    gmr = _G0 * _M0 / _R_STAR
    safe_lapse = np.where(lapse == 0.0, 1.0, lapse)
    p = np.where(
        lapse == 0.0,
        p_base * np.exp(-gmr * dh / t_base),
        p_base * (t_base / t_m) ** (gmr / safe_lapse),
    )
    rho = p * _M0 / (_R_STAR * t_m)
    a = np.sqrt(1.4 * _R_STAR / _M0 * t_m)
    return {"temperature": t_m, "pressure": p, "density": rho, "speed_of_sound": a}


def sx_function(model):
    """Scalar CasADi SX Function ``h -> model(h)``."""
    h = ca.SX.sym("h")
    return ca.Function("f", [h], [model(h)])


def evaluate_on_grid(model, z):
    """Evaluate ``model`` through its SX Function on a 1-D grid, as a numpy array."""
    return np.array(sx_function(model)(np.asarray(z, dtype=float)[None, :])).ravel()


# --- published values -------------------------------------------------------------------------
@pytest.mark.parametrize("row", PUBLISHED_US76, ids=lambda row: f"{row[0]:g}km")
def test_reference_matches_published_table(row):
    """The in-test reference reproduces Table I to 0.1 % (kinetic vs T_M at 86 km: 0.04 %)."""
    reference = reference_us76(row[0] * 1e3)
    for name, published in zip(QUANTITIES, row[1:], strict=True):
        assert float(reference[name]) == pytest.approx(published, rel=1e-3), name


@pytest.mark.parametrize("row", PUBLISHED_US76, ids=lambda row: f"{row[0]:g}km")
def test_us76_fit_matches_published_table(row):
    """Smooth fit within 0.5 % of Table I (the requirement), evaluated with a float."""
    for name, published in zip(QUANTITIES, row[1:], strict=True):
        assert US76_MODEL[name](row[0] * 1e3) == pytest.approx(published, rel=5e-3), name


@pytest.mark.parametrize("spacing", [500.0, 10.0])
@pytest.mark.parametrize("name", QUANTITIES)
def test_us76_fit_matches_exact_standard_on_grid(name, spacing):
    """Within 0.5 % of the exact standard from 0 to 86 km, every 0.5 km and every 10 m."""
    z = np.arange(0.0, 86e3 + 1.0, spacing)
    fit = evaluate_on_grid(US76_MODEL[name], z)
    np.testing.assert_allclose(fit, reference_us76(z)[name], rtol=5e-3)


def test_us76_continues_plausibly_above_86_km():
    """Isothermal continuation stays within 5 % of Table I at 90 and 100 km (3.416e-6, 5.604e-7)."""
    assert us76_density(90e3) == pytest.approx(3.4160e-6, rel=0.05)
    assert us76_density(100e3) == pytest.approx(5.6040e-7, rel=0.05)
    assert us76_temperature(200e3) == pytest.approx(186.946, rel=1e-9)


# --- exponential model ------------------------------------------------------------------------
def test_exponential_density_lecture_values():
    """Stengel: rho = 1.225 exp(-h / 9042 m) kg/m^3."""
    assert exponential_density(0.0) == 1.225
    assert exponential_density(9042.0) == pytest.approx(1.225 / math.e, rel=1e-15)
    assert exponential_density(7200.0, scale_height=7200.0) == pytest.approx(1.225 / math.e)
    assert exponential_pressure(9042.0) == pytest.approx(101325.0 / math.e, rel=1e-15)


@pytest.mark.parametrize("h", [-90420.0, -9042.0, -1.0, 0.5, 1e4, 8.6e4, 3e5])
def test_exponential_density_exact_above_minus_ten_scale_heights(h):
    """The smooth exponent cap leaves exp() untouched to machine precision for h > -10 H."""
    assert exponential_density(h) == pytest.approx(1.225 * math.exp(-h / 9042.0), rel=3e-16)


def test_exponential_exponent_capped_below_ground():
    """Far below ground the exponent saturates at 60 instead of overflowing."""
    assert exponential_density(-1e9) == pytest.approx(1.225 * math.exp(60.0), rel=1e-12)


# --- types: float, SX, MX, numpy --------------------------------------------------------------
@pytest.mark.parametrize("model", ALL_MODELS, ids=lambda model: model.__name__)
def test_float_and_casadi_agree(model):
    """Same value from a float, a CasADi SX Function, an MX Function and a numpy array."""
    altitudes = np.array([-5e3, 0.0, 11019.0, 47e3, 86e3, 2e5])
    raw = [model(float(h)) for h in altitudes]
    assert all(isinstance(value, float) for value in raw)
    floats = np.array(raw)
    np.testing.assert_allclose(evaluate_on_grid(model, altitudes), floats, rtol=1e-14)
    h_mx = ca.MX.sym("h")
    mx_function = ca.Function("f", [h_mx], [model(h_mx)])
    np.testing.assert_allclose([float(mx_function(h)) for h in altitudes], floats, rtol=1e-14)
    grid = altitudes.reshape(2, 3)
    array_values = model(grid)
    assert isinstance(array_values, np.ndarray)
    assert array_values.shape == (2, 3)
    np.testing.assert_allclose(array_values, floats.reshape(2, 3), rtol=1e-14)


@pytest.mark.parametrize("h", [-1e9, -1e6, -1e4, 0.0, 1e5, 1e6, 1e9])
@pytest.mark.parametrize("model", ALL_MODELS, ids=lambda model: model.__name__)
def test_finite_value_gradient_hessian(model, h):
    """Finite value, first and second derivative anywhere from -1e9 m to +1e9 m."""
    h_sx = ca.SX.sym("h")
    expr = model(h_sx)
    hessian, gradient = ca.hessian(expr, h_sx)
    derivatives = ca.Function("d", [h_sx], [expr, gradient, hessian])
    values = [float(value) for value in derivatives(h)]
    assert np.all(np.isfinite(values)), values


def test_log_density_second_derivative_is_continuous():
    """d2 ln(rho)/dh2 has no jumps on 0..100 km: halving the step halves the largest jump.

    A C1-only model (e.g. the layered standard, whose ln(rho) has kinks) would show jumps
    that do not shrink with the step; the smooth fit's jumps are O(step).
    """
    h = ca.SX.sym("h")
    second = ca.Function("d2", [h], [ca.hessian(ca.log(us76_density(h)), h)[0]])
    largest_jump = {}
    for step in (10.0, 5.0):
        z = np.arange(0.0, 100e3 + step / 2, step)
        d2 = np.array(second(z[None, :])).ravel()
        assert np.all(np.isfinite(d2))
        largest_jump[step] = np.max(np.abs(np.diff(d2)))
        scale = np.max(np.abs(d2))
    assert largest_jump[5.0] < 0.05 * scale
    assert largest_jump[5.0] < 0.6 * largest_jump[10.0]


@pytest.mark.parametrize(
    "model",
    [us76_density, us76_pressure, exponential_density, exponential_pressure],
    ids=lambda model: model.__name__,
)
def test_density_and_pressure_decrease_monotonically(model):
    """Strictly decreasing from -5 km to 1000 km (every 50 m), and still positive at 1000 km."""
    values = evaluate_on_grid(model, np.arange(-5e3, 1e6 + 1.0, 50.0))
    assert np.all(np.diff(values) < 0.0)
    assert values[-1] > 0.0


# --- Atmosphere --------------------------------------------------------------------------------
def test_atmosphere_exponential_model():
    """Exponential density/pressure with one scale height; temperature from the US76 fit."""
    atmosphere = Atmosphere(scale_height=7200.0, sea_level_density=1.2)
    assert atmosphere.density(7200.0) == pytest.approx(1.2 / math.e)
    assert atmosphere.pressure(7200.0) == pytest.approx(101325.0 / math.e)
    assert atmosphere.temperature(5e3) == us76_temperature(5e3)
    assert atmosphere.speed_of_sound(5e3) == us76_speed_of_sound(5e3)
    assert Atmosphere().density(9042.0) == pytest.approx(1.225 / math.e)


def test_atmosphere_us76_model():
    """model="us76" dispatches all four quantities to the smooth US76 fit, also for SX."""
    atmosphere = Atmosphere(model="us76")
    for name, model in US76_MODEL.items():
        assert getattr(atmosphere, name)(25e3) == model(25e3)
    h = ca.SX.sym("h")
    density = ca.Function("rho", [h], [atmosphere.density(h)])
    assert float(density(25e3)) == pytest.approx(4.0084e-2, rel=5e-3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"model": "us62"}, "atmosphere.model = 'us62': must be one of 'exponential', 'us76'"),
        ({"scale_height": -5.0}, "atmosphere.scale_height = -5 m: must be positive"),
        ({"scale_height": 0.0}, "atmosphere.scale_height = 0 m: must be positive"),
        ({"scale_height": math.inf}, "atmosphere.scale_height = inf: must be a finite number in m"),
        ({"scale_height": "9042"}, "atmosphere.scale_height = '9042': must be a number in m"),
        (
            {"sea_level_density": math.nan},
            "atmosphere.sea_level_density = nan: must be a finite number in kg/m\\^3",
        ),
        (
            {"sea_level_density": -1.225},
            "atmosphere.sea_level_density = -1.225 kg/m\\^3: must be positive",
        ),
    ],
)
def test_atmosphere_validation_names_field_and_value(kwargs, message):
    """Bad settings raise ValueError naming the field, the value and what is allowed."""
    with pytest.raises(ValueError, match=message):
        Atmosphere(**kwargs)


def test_atmosphere_is_frozen():
    """Atmosphere is immutable."""
    with pytest.raises(AttributeError):
        Atmosphere().model = "us76"
