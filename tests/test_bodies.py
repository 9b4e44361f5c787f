"""Other bodies than the Earth: the Moon and Mars as [body] presets, each with its own gravity
and atmosphere, apart from the standard gravity that converts Isp to mass flow.

References: NASA NSSDC Moon and Mars Fact Sheets (D. R. Williams) for mu, R, the rotation
period and the Mars atmosphere; the rocket equation, vis-viva and ``a = sqrt(gamma R T)`` as
closed forms written out here, independently of the package's models.
"""

import math
import textwrap

import casadi as ca
import numpy as np
import pytest

from ascent_opt import simulate, solve
from ascent_opt.cli import main
from ascent_opt.earth import Body, Earth
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.models.binding import stage_parameters
from ascent_opt.problem import load_problem, problem_from_dict, resolve_problem_path, to_dict
from ascent_opt.validation import ProblemError, read_toml

G_STANDARD = 9.80665  # m/s^2, by definition
# NASA Moon Fact Sheet: GM 4902.8 km^3/s^2, volumetric mean radius 1737.4 km, 655.720 h.
MU_MOON, R_MOON, DAY_MOON = 4.9028e12, 1737.4e3, 655.720 * 3600.0
# NASA Mars Fact Sheet: GM 42828 km^3/s^2, 3389.5 km, 24.6229 h; 6.36 mb, ~210 K,
# scale height 11.1 km, mean molecular weight 43.34 g/mol.
MU_MARS, R_MARS, DAY_MARS = 4.2828e13, 3389.5e3, 24.6229 * 3600.0
P_MARS, T_MARS, H_MARS, R_GAS_MARS, GAMMA_MARS = 636.0, 210.0, 11.1e3, 8.314462618 / 0.04334, 1.29


def _problem_toml(tmp_path, body, atmosphere="", thrust=15570.0, model="flat"):
    path = tmp_path / "p.toml"
    path.write_text(textwrap.dedent(f"""\
        model = "{model}"
        stop_altitude = 5000.0
        {body}
        {atmosphere}
        [guidance]
        program = "vertical"
        [vehicle]
        [[vehicle.stages]]
        dry_mass = 2315.0
        propellant_mass = 2180.0
        thrust_vac = {thrust}
        isp_vac = 311.0
        reference_area = 0.0
        """))
    return path


# ------------------------------------------------------------------ presets and loading


def test_presets_are_the_fact_sheet_constants():
    moon, mars = Body(name="moon"), Body(name="mars")
    assert (moon.mu, moon.radius) == (MU_MOON, R_MOON)
    assert (mars.mu, mars.radius) == (MU_MARS, R_MARS)
    assert moon.rotation_rate == pytest.approx(2 * math.pi / DAY_MOON, rel=1e-12)  # 2.66e-6
    assert mars.rotation_rate == pytest.approx(7.0882e-5, rel=1e-4)
    assert moon.surface_gravity == pytest.approx(1.624, abs=1e-3)  # fact sheet 1.62
    assert mars.surface_gravity == pytest.approx(3.728, abs=1e-3)  # 3.71 net of the spin
    assert moon.g0 == mars.g0 == G_STANDARD
    # The Earth keeps its meaning: g0 is its surface gravity too (the lecture's 9.807).
    assert Earth() == Body() and Earth().surface_gravity == G_STANDARD
    assert Earth(g0=9.807).surface_gravity == 9.807


def test_lunar_ascent_stage_with_lunar_tw_2_1_loads(tmp_path):
    """The LM-like stage: 15.57 kN over 4495 kg is T/W 0.353 under 9.80665 m/s^2, refused
    on the Earth; under lunar gravity mu / R^2 it is 2.13 and the problem loads."""
    tw_moon = 15570.0 / (4495.0 * MU_MOON / R_MOON**2)
    problem = load_problem(_problem_toml(tmp_path, '[body]\nname = "moon"'))
    assert problem.atmosphere.model == "none"  # the Moon's own, given no [atmosphere]
    assert problem.liftoff_thrust_to_weight == pytest.approx(tw_moon, rel=1e-12)
    assert round(tw_moon, 1) == 2.1
    with pytest.raises(ProblemError, match=r"thrust-to-weight = 0\.353 .* on earth"):
        load_problem(_problem_toml(tmp_path, "[earth]", '[atmosphere]\nmodel = "none"'))
    bundled = load_problem("lunar_ascent")
    assert bundled.liftoff_thrust_to_weight == pytest.approx(tw_moon, rel=1e-12)


def test_isp_converts_with_standard_gravity_on_every_body(tmp_path):
    """Mass flow T / (Isp 9.80665) on the Earth, the Moon and Mars alike."""
    mdot = 15570.0 / (311.0 * G_STANDARD)
    for body in ("[earth]", '[body]\nname = "moon"', '[body]\nname = "mars"'):
        p = load_problem(_problem_toml(tmp_path, body, thrust=15570.0 * 3.0))
        stage = p.vehicle.stages[0]
        assert stage_parameters(p, 0)[1] == pytest.approx(3.0 * mdot, rel=1e-14), body
        assert stage.burn_time(p.body.g0) == pytest.approx(2180.0 / (3.0 * mdot), rel=1e-14)


def test_flat_model_gravity_is_the_bodys(tmp_path):
    """A vertical flat-model flight on the Moon: gravity loss rate g sin(90 deg) = mu / R^2."""
    p = load_problem(_problem_toml(tmp_path, '[body]\nname = "moon"'))
    flight = simulate(p)
    assert flight.success, flight.message
    assert np.allclose(flight["gravity_loss_rate"], MU_MOON / R_MOON**2, rtol=1e-12)


@pytest.mark.parametrize("sections, match", [
    ('[earth]\n[body]\nname = "moon"', r"\[body\] and \[earth\] both given"),
    ('[body]\nname = "venus"', r"body\.name = 'venus': must be one of 'earth', 'moon', 'mars'"),
    ('[body]\nname = "custom"\nmu = 1e13', r"body\.name = 'custom' needs body\.radius"),
    ('[body]\nname = "custom"\nmu = 1e13\nradius = 1e6',
     r"'custom' has no atmosphere of its own: give \[atmosphere\] model"),
    ('[body]\nname = "mars"\n[atmosphere]\nmodel = "us76"',
     r"atmosphere\.model = 'us76' is not an atmosphere of body 'mars': give 'mars' or "
     r"'isothermal' or 'none'"),
    ('[body]\nname = "moon"\n[atmosphere]\nmodel = "exponential"',
     r"atmosphere\.model = 'exponential' is not an atmosphere of body 'moon': give 'none'"),
    ('[atmosphere]\nmodel = "mars"', r"'mars' is not an atmosphere of body 'earth'"),
    ('[body]\nname = "moon"\nsurface_gravity = -1.0', r"body\.surface_gravity = -1"),
    # the old workaround: the Moon's gravity as g0 (with Isp scaled by 9.80665 / 1.62)
    ('[body]\nname = "moon"\ng0 = 1.62', r"body\.g0 = 1\.62 m/s\^2 on moon: g0 is the standard "
     r"gravity .* the gravity of moon is body\.surface_gravity \(default mu / R\^2 = 1\.624"),
])
def test_bad_bodies_are_refused(tmp_path, sections, match):
    with pytest.raises(ProblemError, match=match):
        load_problem(_problem_toml(tmp_path, sections))


def test_custom_body_and_overrides(tmp_path):
    """A custom body: its gravity mu / R^2 unless given; a preset's fields overridable."""
    p = load_problem(_problem_toml(tmp_path, '[body]\nname = "custom"\nmu = 1e12\n'
                                   'radius = 1e6\n[atmosphere]\nmodel = "none"'))
    assert (p.body.surface_gravity, p.body.rotation_rate) == (1.0, 0.0)
    moon = Body(name="moon", surface_gravity=1.62, j2=2.027e-4)
    assert (moon.surface_gravity, moon.j2, moon.mu) == (1.62, 2.027e-4, MU_MOON)


@pytest.mark.parametrize("name", ["lunar_ascent", "mars_ascent"])
def test_bundled_body_problems_round_trip(name):
    """Written with a [body] table; the JSON document (an "earth" table) reads back equal."""
    assert "body" in read_toml(resolve_problem_path(name), "problem")
    p = load_problem(name)
    assert problem_from_dict(to_dict(p)) == p


def test_list_shows_the_body_problems(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "lunar_ascent" in out and "mars_ascent" in out


# ------------------------------------------------------------------ the Mars atmosphere


@pytest.mark.parametrize("h", [0.0, 10.0e3])
def test_mars_atmosphere_is_the_closed_form(h):
    """p = p0 exp(-h / H), T = 210 K, rho = p / (R T), a = sqrt(gamma R T) at 0 and 10 km."""
    atm = Atmosphere(model="mars")
    p = P_MARS * math.exp(-h / H_MARS)
    assert float(atm.pressure(h)) == pytest.approx(p, rel=1e-14)
    assert float(atm.temperature(h)) == T_MARS
    assert float(atm.density(h)) == pytest.approx(p / (R_GAS_MARS * T_MARS), rel=1e-14)
    a = math.sqrt(GAMMA_MARS * R_GAS_MARS * T_MARS)
    assert float(atm.speed_of_sound(h)) == pytest.approx(a, rel=1e-14)
    assert a == pytest.approx(227.97, abs=0.01)  # Earth's sea-level 340.29 m/s
    assert float(atm.pressure(0.0)) != 101325.0


def test_isothermal_atmosphere_of_a_custom_body(tmp_path):
    """A given body's air: rho0 exp(-h / H), p = rho R T, a = sqrt(gamma R T) (here
    Titan-like numbers: 5.4 kg/m^3, H = 20 km, 94 K, N2 296.8 J/(kg K), gamma 1.4)."""
    air = ('[atmosphere]\nmodel = "isothermal"\nsea_level_density = 5.4\nscale_height = '
           '20e3\nisothermal_temperature = 94.0\ngas_constant = 296.8\ngamma = 1.4')
    p = load_problem(_problem_toml(tmp_path, '[body]\nname = "custom"\nmu = 8.978e12\n'
                                   'radius = 2574.7e3\n' + air))
    atm, h = p.atmosphere, 15e3
    rho = 5.4 * math.exp(-h / 20e3)
    assert float(atm.density(h)) == pytest.approx(rho, rel=1e-14)
    assert float(atm.pressure(h)) == pytest.approx(rho * 296.8 * 94.0, rel=1e-14)
    assert float(atm.speed_of_sound(h)) == pytest.approx(math.sqrt(1.4 * 296.8 * 94.0),
                                                         rel=1e-14)
    assert float(atm.temperature(h)) == 94.0
    # surface pressure 150.7 kPa; no sea-level thrust given, so no back-pressure loss
    assert p.liftoff_thrust_to_weight == pytest.approx(
        15570.0 / (4495.0 * 8.978e12 / 2574.7e3**2), rel=1e-12)
    with pytest.raises(ProblemError, match=r"atmosphere\.gamma = 0\.5: must lie in \[1, 2\]"):
        Atmosphere(model="isothermal", gamma=0.5)


def test_mars_atmosphere_is_finite_and_smooth_everywhere():
    """Values, first and second derivatives finite from -1e9 m to +1e9 m (what IPOPT sees)."""
    h = ca.SX.sym("h")
    atm = Atmosphere(model="mars")
    for quantity in (atm.density(h), atm.pressure(h), atm.speed_of_sound(h)):
        d1 = ca.jacobian(quantity, h)
        d2 = ca.jacobian(d1, h)
        f = ca.Function("f", [h], [quantity, d1, d2])
        for x in (-1e9, -1e5, 0.0, 1e4, 1e6, 1e9):
            assert all(np.isfinite(float(v)) for v in f(x)), x


# ------------------------------------------------------------------ the bundled ascents


def _rocket_equation(isp, m0, mf):
    return isp * G_STANDARD * math.log(m0 / mf)


def _vis_viva(mu, r, perigee_radius, apogee_radius):
    return math.sqrt(mu * (2.0 / r - 2.0 / (perigee_radius + apogee_radius)))


def _check_ascent(problem, sol, mu, radius, isp, back_pressure=None):
    """The verified optimum against closed forms: the rocket equation (Isp 9.80665) less the
    back-pressure loss, the integral of ``A_e p(h) / m`` (quadrature of the re-flight; 0 in
    vacuum), the burn time at full throttle (mass flow T / (Isp 9.80665)), vis-viva at the
    final radius."""
    assert sol.outcome == "verified", sol.verdict.text()
    flight = sol.resimulation
    stage = problem.vehicle.stages[0]
    m0, mf = problem.vehicle.liftoff_mass, flight["m"][-1]
    loss = 0.0
    if back_pressure is not None:
        loss = np.trapezoid(stage.exit_area * back_pressure(flight["altitude"]) / flight["m"],
                            flight.time)
        assert loss > 0.1  # m/s
    ideal = _rocket_equation(isp, m0, mf) - loss
    assert flight.losses.ideal == pytest.approx(ideal, rel=1e-6)
    assert np.allclose(flight["throttle"], 1.0)  # not throttleable: min_throttle = 1
    mdot = stage.thrust_vac / (isp * G_STANDARD)
    assert flight.time[-1] == pytest.approx((m0 - mf) / mdot, rel=1e-6)
    tg = problem.target
    rp, ra = radius + tg.perigee_altitude, radius + tg.apogee_altitude
    r = flight["radius"][-1]
    assert flight["speed"][-1] == pytest.approx(_vis_viva(mu, r, rp, ra), rel=1e-5)
    return flight


def test_lunar_ascent_solves_against_closed_forms():
    """Insertion at perigee (16.7 km) at the vis-viva speed 1687.3 m/s, above the circular
    speed sqrt(mu / r) = 1671.8 m/s; the ideal delta-v (rocket equation) exceeds the speed
    gained by the losses of an airless ascent: gravity and steering only, no drag."""
    problem = load_problem("lunar_ascent")
    sol = solve(problem)
    flight = _check_ascent(problem, sol, MU_MOON, R_MOON, 311.0)
    rp, ra = R_MOON + 16.7e3, R_MOON + 83.0e3
    assert flight["radius"][-1] == pytest.approx(rp, abs=100.0)  # inserts at perigee
    assert flight["speed"][-1] == pytest.approx(1687.3, abs=0.2)
    assert _vis_viva(MU_MOON, rp, rp, ra) > math.sqrt(MU_MOON / rp) == pytest.approx(1671.8,
                                                                                     abs=0.1)
    losses = flight.losses
    assert losses.drag == 0.0 and 0.0 < losses.gravity < 200.0
    pad_speed = 2 * math.pi / DAY_MOON * R_MOON  # 4.62 m/s, due East at the equator
    assert losses.rotation == pytest.approx(pad_speed, rel=1e-6)
    assert abs(losses.closure_error) < 1e-3


def test_mars_ascent_solves_with_mars_air():
    """The Mars ascent: closed forms as on the Moon; in the air the Mach number is the air
    speed over the Mars speed of sound (228 m/s, not the Earth's 340) and the thrust is
    T_vac - A_e p_mars(h) with A_e = (T_vac - T_sl) / 101325 Pa."""
    problem = load_problem("mars_ascent")
    assert problem.atmosphere.model == "mars"
    sol = solve(problem)
    flight = _check_ascent(problem, sol, MU_MARS, R_MARS, 300.0,
                           back_pressure=lambda h: P_MARS * np.exp(-h / H_MARS))
    h = flight["altitude"]
    a = math.sqrt(GAMMA_MARS * R_GAS_MARS * T_MARS)
    assert np.allclose(flight["mach"], flight["air_speed"] / a, rtol=1e-12)
    assert flight["mach"].max() > 3.0  # supersonic in the thin air: C_D(Mach) matters
    exit_area = (4000.0 - 3600.0) / 101325.0
    pressure = P_MARS * np.exp(-h / H_MARS)
    assert np.allclose(flight["thrust"], 4000.0 - exit_area * pressure, rtol=1e-12)
    assert np.allclose(flight["density"], pressure / (R_GAS_MARS * T_MARS), rtol=1e-12)
    assert flight.losses.drag > 0.0
    assert abs(flight.losses.closure_error) < 1e-2
