"""Tests of ascent_opt.models.atmosphere against the published US Standard Atmosphere 1976.

Source of the published rows: *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 /
NASA-TM-X-74335, Table I (geometric altitude, SI units), values as printed (5 significant
figures; 4 for density above 86 km). The exact layered standard is re-implemented below as
an independent REFERENCE (from the standard's defining constants and its Table 4 layer-base
pressures) so that the smooth fit can be compared on a dense grid, and so are the four
segments that define the kinetic temperature above 86 km; each reference is itself pinned to
the table. Above 86 km density and pressure follow from the species number densities (no
closed form), so there the fit is checked against the table's rows, including rows it does
not pass through.
"""

import math

import casadi as ca
import numpy as np
import pytest

from ascent_opt.models.atmosphere import (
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
# Published US76 Table I rows above 86 km: geometric altitude [km], kinetic T [K], p [Pa],
# rho [kg/m^3]. The fit passes through these (the module holds its own copy).
PUBLISHED_US76_UPPER = [
    (86.0, 186.87, 3.7338e-1, 6.958e-6), (90.0, 186.87, 1.8359e-1, 3.416e-6),
    (95.0, 188.42, 7.5966e-2, 1.393e-6), (100.0, 195.08, 3.2011e-2, 5.604e-7),
    (105.0, 208.84, 1.4477e-2, 2.325e-7), (110.0, 240.00, 7.1042e-3, 9.708e-8),
    (115.0, 300.00, 4.0096e-3, 4.289e-8), (120.0, 360.00, 2.5382e-3, 2.222e-8),
    (130.0, 469.27, 1.2505e-3, 8.152e-9), (140.0, 559.63, 7.2028e-4, 3.831e-9),
    (150.0, 634.39, 4.5422e-4, 2.076e-9), (160.0, 696.29, 3.0395e-4, 1.233e-9),
    (170.0, 747.57, 2.1210e-4, 7.815e-10), (180.0, 790.07, 1.5271e-4, 5.194e-10),
    (190.0, 825.31, 1.1266e-4, 3.581e-10), (200.0, 854.56, 8.4736e-5, 2.541e-10),
    (250.0, 941.33, 2.4767e-5, 6.073e-11), (300.0, 976.01, 8.7704e-6, 1.916e-11),
    (350.0, 990.06, 3.4498e-6, 7.014e-12), (400.0, 995.83, 1.4518e-6, 2.803e-12),
    (450.0, 998.22, 6.4468e-7, 1.184e-12), (500.0, 999.24, 3.0236e-7, 5.215e-13),
    (600.0, 999.85, 8.2130e-8, 1.137e-13), (700.0, 999.97, 3.1908e-8, 3.070e-14),
    (800.0, 999.99, 1.7036e-8, 1.136e-14), (900.0, 1000.00, 1.0873e-8, 5.759e-15),
    (1000.0, 1000.00, 7.5138e-9, 3.561e-15),
]
# Table I rows between those (not used by the fit): km, kinetic T [K], rho [kg/m^3].
PUBLISHED_US76_BETWEEN_ROWS = [
    (87.0, 186.87, 5.824e-6), (125.0, 417.23, 1.291e-8), (135.0, 516.59, 5.465e-9),
    (145.0, 598.78, 2.781e-9), (155.0, 666.80, 1.585e-9), (165.0, 723.13, 9.750e-10),
    (175.0, 769.81, 6.339e-10),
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


def reference_kinetic_temperature(z):
    """REFERENCE: the standard's kinetic temperature [K] above 86 km at geometric z [m].

    Its four segments, branchy by design: 186.8673 K to 91 km; the ellipse
    ``263.1905 - 76.3232 sqrt(1 - ((z - 91) / 19.9429)^2)`` to 110 km; ``240 + 12 (z - 110)``
    to 120 km; ``1000 - 640 exp(-0.01875 xi)``, ``xi = (z - 120)(r0 + 120) / (r0 + z)`` (km).
    """
    km = np.asarray(z, dtype=float) / 1e3
    r0 = _R0 / 1e3
    s = np.clip((km - 91.0) / 19.9429, -1.0, 1.0)
    xi = (km - 120.0) * (r0 + 120.0) / (r0 + np.maximum(km, 0.0))
    return np.select(
        [km < 91.0, km < 110.0, km < 120.0],
        [186.8673, 263.1905 - 76.3232 * np.sqrt(1.0 - s * s), 240.0 + 12.0 * (km - 110.0)],
        1000.0 - 640.0 * np.exp(-0.01875 * np.maximum(xi, 0.0)),
    )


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


# --- above 86 km -------------------------------------------------------------------------------
def test_upper_reference_matches_published_table():
    """The in-test kinetic-temperature reference reproduces Table I above 86 km to 0.01 K."""
    for row in PUBLISHED_US76_UPPER + PUBLISHED_US76_BETWEEN_ROWS:
        assert float(reference_kinetic_temperature(row[0] * 1e3)) == pytest.approx(
            row[1], abs=0.01), row[0]


@pytest.mark.parametrize("row", PUBLISHED_US76_UPPER, ids=lambda row: f"{row[0]:g}km")
def test_us76_fit_matches_published_table_above_86_km(row):
    """Density and pressure within 0.1 % (measured: 0.003 %), temperature within 0.1 K
    (0.08 K at 86 km, where T_M = 186.946 K joins the kinetic 186.87 K) of Table I."""
    z = row[0] * 1e3
    assert us76_temperature(z) == pytest.approx(row[1], abs=0.1)
    assert us76_pressure(z) == pytest.approx(row[2], rel=1e-3)
    assert us76_density(z) == pytest.approx(row[3], rel=1e-3)


@pytest.mark.parametrize("row", PUBLISHED_US76_BETWEEN_ROWS, ids=lambda row: f"{row[0]:g}km")
def test_us76_fit_between_the_rows_it_passes_through(row):
    """Table I rows the fit does not pass through: density within 0.5 % (measured 0.1 %)."""
    assert us76_density(row[0] * 1e3) == pytest.approx(row[2], rel=5e-3)


@pytest.mark.parametrize(
    ("km", "published"),
    [(100, 5.604e-7), (120, 2.222e-8), (150, 2.076e-9), (200, 2.541e-10), (300, 1.916e-11),
     (500, 5.215e-13), (1000, 3.561e-15)],
)
def test_us76_density_in_the_thermosphere(km, published):
    """Table I density within 0.1 %; at 120 km the isothermal continuation used before gave
    1.696e-8 kg/m^3, 24 % low, and at 500 km 6e-36 instead of 5.2e-13."""
    assert us76_density(km * 1e3) == pytest.approx(published, rel=1e-3)


def test_us76_temperature_follows_the_defining_formulas_above_90_km():
    """Within 0.01 K of the standard's four kinetic-temperature segments on 90..1000 km
    (every 100 m; the segment joins at 91, 110, 120 km are rounded), within 0.1 K above
    86 km; 1000 K, and a finite positive speed of sound, up to 2000 km."""
    z = np.arange(86e3, 2e6 + 1.0, 100.0)
    fit = evaluate_on_grid(us76_temperature, z)
    error = np.abs(fit - reference_kinetic_temperature(z))
    assert np.max(error[z >= 90e3]) < 0.01
    assert np.max(error) < 0.1
    sound = evaluate_on_grid(us76_speed_of_sound, z)
    assert np.all(np.isfinite(sound)) and np.all(sound > 270.0)
    assert sound[-1] == pytest.approx(math.sqrt(1.4 * 287.053 * 1000.0), rel=1e-9)


@pytest.mark.parametrize("z0", [86e3, 88e3, 91e3, 110e3, 120e3])
@pytest.mark.parametrize("name", QUANTITIES)
def test_us76_continuous_with_its_slope_across_the_joins(name, z0):
    """Value and first derivative agree to 1e-6 relative 0.01 mm either side of the 86 km
    layer top, the 88 km blend onto the upper fit and the 91/110/120 km temperature joins."""
    h = ca.SX.sym("h")
    expr = US76_MODEL[name](h)
    f = ca.Function("f", [h], [expr, ca.jacobian(expr, h)])
    (below, slope_below), (above, slope_above) = (
        [float(v) for v in f(z)] for z in (z0 - 1e-5, z0 + 1e-5))
    assert above == pytest.approx(below, rel=1e-6)
    assert slope_above == pytest.approx(slope_below, rel=1e-6, abs=1e-12 * abs(below))


@pytest.mark.parametrize("name", [*QUANTITIES, "log_density"])
def test_us76_first_and_second_derivatives_finite_from_minus_10_to_2000_km(name):
    """d/dh and d2/dh2 (CasADi SX) finite every 100 m from -10 km to 2000 km."""
    model = (lambda h: ca.log(us76_density(h))) if name == "log_density" else US76_MODEL[name]
    h = ca.SX.sym("h")
    expr = model(h)
    hessian, gradient = ca.hessian(expr, h)
    z = np.arange(-10e3, 2e6 + 1.0, 100.0)[None, :]
    values = ca.Function("d", [h], [expr, gradient, hessian])(z)
    for value in values:
        assert np.all(np.isfinite(np.array(value))), name


def test_us76_above_1000_km_continues_log_density_linearly():
    """Above the last row ln(rho) and ln(p) are straight lines (scale height about 225 km):
    equal slopes over 1200-1500 and 1500-1800 km to 1e-6."""
    slopes = [
        np.diff(np.log(evaluate_on_grid(model, [1.2e6, 1.5e6, 1.8e6]))) for model in
        (us76_density, us76_pressure)
    ]
    for slope in slopes:
        assert slope[0] == pytest.approx(slope[1], rel=1e-6)
    assert -3e5 / slopes[0][0] == pytest.approx(225e3, rel=0.01)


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
    """Same value from a float, a CasADi SX Function, an MX Function and a numpy array.

    To 1e-13: the upper-atmosphere fit chains several exp/log calls, and CasADi's and numpy's
    evaluations of them differ by a few ulp from one CPU and libm to another (1.4e-14 seen).
    """
    altitudes = np.array([-5e3, 0.0, 11019.0, 47e3, 86e3, 2e5])
    raw = [model(float(h)) for h in altitudes]
    assert all(isinstance(value, float) for value in raw)
    floats = np.array(raw)
    np.testing.assert_allclose(evaluate_on_grid(model, altitudes), floats, rtol=1e-13)
    h_mx = ca.MX.sym("h")
    mx_function = ca.Function("f", [h_mx], [model(h_mx)])
    np.testing.assert_allclose([float(mx_function(h)) for h in altitudes], floats, rtol=1e-13)
    grid = altitudes.reshape(2, 3)
    array_values = model(grid)
    assert isinstance(array_values, np.ndarray)
    assert array_values.shape == (2, 3)
    np.testing.assert_allclose(array_values, floats.reshape(2, 3), rtol=1e-13)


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
    """d2 ln(rho)/dh2 has no jumps on 0..300 km: halving the step halves the largest jump.

    A C1-only model (e.g. the layered standard, whose ln(rho) has kinks) would show jumps
    that do not shrink with the step; the smooth fit's jumps are O(step).
    """
    h = ca.SX.sym("h")
    second = ca.Function("d2", [h], [ca.hessian(ca.log(us76_density(h)), h)[0]])
    largest_jump = {}
    for step in (10.0, 5.0):
        z = np.arange(0.0, 300e3 + step / 2, step)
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
    """Strictly decreasing from -5 km to 2000 km (every 50 m), and still positive at 2000 km."""
    values = evaluate_on_grid(model, np.arange(-5e3, 2e6 + 1.0, 50.0))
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
        (
            {"model": "us62"},
            "atmosphere.model = 'us62': must be one of 'exponential', 'us76', 'none'",
        ),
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
        (
            {"sea_level_density": 0.0},
            "atmosphere.sea_level_density = 0 kg/m\\^3: must be positive "
            "\\(use model = 'none' for vacuum\\)",
        ),
        (
            {"model": "us76", "sea_level_density": 0},
            "atmosphere.sea_level_density = 0 kg/m\\^3: must be positive "
            "\\(use model = 'none' for vacuum\\)",
        ),
        (
            {"model": "none", "sea_level_density": -1.0},
            "atmosphere.sea_level_density = -1 kg/m\\^3: must be zero or positive",
        ),
        (
            {"model": "none", "wind": ((0.0, 5.0, 0.0),)},
            "atmosphere.wind = \\(\\(0.0, 5.0, 0.0\\),\\): model = 'none' is a vacuum, "
            "which has no wind; remove the wind rows",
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


# --- vacuum ------------------------------------------------------------------------------------
def test_vacuum_has_no_air_at_any_altitude_for_every_argument_type():
    """model="none": density and pressure exactly 0, temperature and speed of sound the
    sea-level placeholders (288.15 K, 340.29 m/s), for floats, arrays, SX, MX and DM."""
    vacuum = Atmosphere(model="none")
    assert not vacuum.has_air
    assert Atmosphere().has_air and Atmosphere(model="us76").has_air
    constants = {"density": 0.0, "pressure": 0.0, "temperature": 288.15,
                 "speed_of_sound": pytest.approx(340.29, abs=0.005)}
    grid = np.array([[-1e9, 0.0, 1e4], [1e5, 1e6, 1e9]])
    for name, value in constants.items():
        method = getattr(vacuum, name)
        for h in (-1e9, 0.0, 5e4, 1e9):
            result = method(h)
            assert isinstance(result, float) and result == value, (name, h)
        array = method(grid)
        assert isinstance(array, np.ndarray) and array.shape == grid.shape
        assert np.all(array == float(method(0.0)))
        for symbol in (ca.SX.sym("h"), ca.MX.sym("h")):
            expr = method(symbol)
            assert type(expr) is type(symbol) and not ca.depends_on(expr, symbol), name
            assert float(ca.Function("f", [symbol], [expr])(123.0)) == float(method(0.0))
        assert np.all(np.array(method(ca.DM([1.0, 2.0]))) == float(method(0.0)))
    h = ca.SX.sym("h")
    v = ca.SX.sym("v")
    q = 0.5 * vacuum.density(h) * v * v  # as aero.dynamic_pressure forms it
    assert q.is_zero()
    assert vacuum.wind_east_north(3.0) == (0.0, 0.0)


def test_vacuum_accepts_zero_sea_level_density():
    """For model="none" the (unused) exponential density may be 0."""
    assert Atmosphere(model="none", sea_level_density=0.0).density(0.0) == 0.0
