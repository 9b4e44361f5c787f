"""Limits and targets no flight can meet are refused when the problem is built, at once,
with the field, its value and the bound (a load factor limit below the lift-off thrust over
weight used to run 3,000 IPOPT iterations, 403 s, before failing).

The bounds here are computed from the problem files' numbers by hand: thrust over weight,
q = rho V^2 / 2, v^2 = 2 a h, the rocket equation and the energy of an orbit."""

import math
import time
from dataclasses import replace

import pytest

from ascent_opt.earth import Earth
from ascent_opt.problem import Target, bundled_problems, load_problem
from ascent_opt.validation import ProblemError

G0 = 9.80665


def changed(name, section, **fields):
    """The bundled problem ``name`` with fields of one section changed (validated again)."""
    problem = load_problem(name)
    return problem.replace(**{section: replace(getattr(problem, section), **fields)})


def refused(name, section, match, **fields):
    start = time.perf_counter()
    with pytest.raises(ProblemError, match=match) as info:
        changed(name, section, **fields)
    assert time.perf_counter() - start < 1.0
    return str(info.value)


def test_every_bundled_problem_still_loads():
    for name in bundled_problems():
        assert load_problem(name).name == name


# two_stage: 118 t at lift-off, 1.77 MN at sea level, stages that do not throttle
TWO_STAGE_MASS = 8000.0 + 85000.0 + 2000.0 + 20000.0 + 3000.0
TWO_STAGE_TW = 1.77e6 / (TWO_STAGE_MASS * G0)  # 1.5296


def test_a_load_factor_limit_below_the_lift_off_thrust_to_weight_is_refused_at_once():
    assert TWO_STAGE_TW == pytest.approx(1.5296, abs=1e-4)
    message = refused("two_stage", "limits", r"limits.max_load_factor = 0.5: below 1.53, the "
                      r"least load factor at the start \(thrust of stage 'first stage' at its "
                      r"lowest throttle \(full throttle: it does not throttle\), 1.77e\+06 N",
                      max_load_factor=0.5)
    assert f"{TWO_STAGE_MASS * G0:.4g} N" in message
    refused("two_stage", "limits", r"max_load_factor = 1.5: below 1.53", max_load_factor=1.5)
    assert changed("two_stage", "limits", max_load_factor=1.53).limits.max_load_factor == 1.53


def test_a_throttled_start_bounds_the_axial_load_factor_by_its_lowest_throttle():
    """ascent200 starts at 10 m/s at sea level at its 0.3 throttle floor: n >= (0.3 T - D) /
    (m0 g0) with D = q S C_D, q = 1.225 * 10^2 / 2 (T_sl = T_vac: no back pressure)."""
    drag = 0.5 * 1.225 * 10.0**2 * 10.0 * 0.3
    least = (0.3 * 1882944.0 - drag) / (120000.0 * 9.807)
    assert least == pytest.approx(0.47984, abs=1e-5)
    refused("ascent200", "limits", r"limits.max_axial_load_factor = 0.479: below 0.4799, .*"
            r"\(min_throttle = 0.3\)", max_axial_load_factor=0.479)
    assert changed("ascent200", "limits", max_axial_load_factor=0.4799)


def test_a_load_factor_below_gravity_cannot_climb_to_the_target():
    """From 10 m/s straight up, a sensed acceleration of 0.9 g0 rises at most
    v^2 / (2 (g - 0.9 g0)) = 50.98 m (ascent200: g = g0 = 9.807 m/s^2), not 200 km."""
    rise = 10.0**2 / (2 * (9.807 - 0.9 * 9.807))
    message = refused("ascent200", "limits", r"limits.max_load_factor = 0.9: .* below gravity",
                      max_load_factor=0.9)
    assert f"rises at most {rise:.4g} m above its start" in message
    assert "target.altitude = 200000 m is not reachable" in message
    assert changed("ascent200", "limits", max_load_factor=1.01)


def test_leaving_the_pad_of_the_rotating_earth_needs_its_gravity_less_the_centripetal():
    """two_stage_leo, made throttleable to 0.5: the start's thrust bound allows n = 0.99, but
    at 62.9 deg N the vehicle must push harder than mu / R^2 - (Omega R cos L)^2 / R."""
    e = Earth()
    need = e.mu / e.radius**2 - (e.rotation_rate * e.radius * math.cos(math.radians(62.9)))**2 \
        / e.radius
    leo = load_problem("two_stage_leo")
    stages = (replace(leo.vehicle.stages[0], min_throttle=0.5), *leo.vehicle.stages[1:])
    leo = leo.replace(vehicle=replace(leo.vehicle, stages=stages))
    with pytest.raises(ProblemError, match=r"max_load_factor = 0.99: .* below the pad's gravity "
                                           r"less its rotation's centripetal acceleration "
                                           rf"\({need:.4g} m/s\^2\): the vehicle cannot lift off"):
        leo.replace(limits=replace(leo.limits, max_load_factor=0.99))
    assert leo.replace(limits=replace(leo.limits, max_load_factor=need / G0 + 1e-3))


def test_a_dynamic_pressure_limit_below_the_start_is_refused():
    q0 = 0.5 * 1.225 * 10.0**2
    refused("ascent200", "limits", rf"limits.max_dynamic_pressure = 60 Pa: below {q0:.5g} Pa, "
            r"the dynamic pressure of the initial state \(initial.speed = 10 m/s",
            max_dynamic_pressure=60.0)
    assert changed("ascent200", "limits", max_dynamic_pressure=62.0)


def test_a_dynamic_pressure_limit_below_q_at_the_tower_is_refused():
    """ascent200 at full throttle (T/W 1.6) rising to a 150 m/s tower speed: the rise
    accelerates at (1.6 m0 g0 - q_max S C_D) / m0 - g or more, so it reaches 150 m/s by
    h = (150^2 - 10^2) / (2 a) and q there is at least rho(h) 150^2 / 2 (rho = 1.225
    exp(-h / 9042))."""
    problem = load_problem("ascent200")
    stage = replace(problem.vehicle.stages[0], min_throttle=1.0)
    problem = problem.replace(vehicle=replace(problem.vehicle, stages=(stage,)),
                              initial=replace(problem.initial, tower_speed=150.0))
    q_max = 10000.0
    accel = (1882944.0 - q_max * 10.0 * 0.3) / 120000.0 - 9.807
    h = (150.0**2 - 10.0**2) / (2 * accel)
    q = 0.5 * 1.225 * math.exp(-h / 9042.0) * 150.0**2
    assert q == pytest.approx(11061, rel=1e-3) and q > q_max
    with pytest.raises(ProblemError, match=rf"max_dynamic_pressure = 10000 Pa: below {q:.5g} "
                                           r"Pa, the least dynamic pressure where the flight "
                                           r"leaves its tower at initial.tower_speed = 150 m/s"):
        problem.replace(limits=replace(problem.limits, max_dynamic_pressure=q_max))
    assert problem.replace(limits=replace(problem.limits, max_dynamic_pressure=14000.0))


def _ideal(stages, payload):
    """Rocket equation over (dry, propellant, isp) stages, c = isp g0."""
    total, above = 0.0, payload
    for dry, prop, isp in reversed(stages):
        m0 = above + dry + prop
        total += isp * G0 * math.log(m0 / (m0 - prop))
        above = m0
    return total


def test_a_target_beyond_the_ideal_delta_v_is_refused():
    """two_stage: ideal delta-v 9115 m/s; rising 20,000 km against constant gravity from
    rest needs at least sqrt(2 g0 h) = 19806 m/s."""
    ideal = _ideal([(8000.0, 85000.0, 300.0), (2000.0, 20000.0, 340.0)], 3000.0)
    assert ideal == pytest.approx(9115, abs=1)
    least = math.sqrt(2 * G0 * 2e7)
    message = refused("two_stage", "target", r"target.altitude = 2e\+07 m: needs a delta-v of "
                      rf"at least {least:.5g} m/s", altitude=2e7)
    assert f"ideal delta-v {ideal:.5g} m/s" in message
    assert changed("two_stage", "target", altitude=3e6)  # sqrt(2 g0 h) = 7670 m/s


def test_an_orbit_beyond_the_ideal_delta_v_is_refused():
    """two_stage_leo to a circular orbit at 40,000 km radius: sqrt(2 (mu/R - mu/2a)) less
    the pad's speed Omega R cos L exceeds the ideal delta-v by more than 2 %."""
    leo = load_problem("two_stage_leo")
    e = Earth()
    ideal = sum(s.thrust_vac / s.mass_flow_at(G0) * math.log(
        leo.vehicle.mass_at_ignition(k) / (leo.vehicle.mass_at_ignition(k) - s.propellant_mass))
        for k, s in enumerate(leo.vehicle.stages))
    pad = e.rotation_rate * e.radius * math.cos(math.radians(62.9))
    least = math.sqrt(2 * (e.mu / e.radius - e.mu / 8e7)) - pad
    assert least > 1.02 * ideal
    target = Target(semi_major_axis=4e7, eccentricity=0.0)
    with pytest.raises(ProblemError, match=r"target.semi_major_axis = 4e\+07 m: needs a "
                                           rf"delta-v of at least {least:.5g} m/s"):
        leo.replace(target=target)


def test_the_pad_gravity_is_the_models_with_j2():
    """With J2 the radial gravity at 62.9 deg N is mu / R^2 (1 + 1.5 J2 (1 - 3 sin^2 L)),
    0.2 % below mu / R^2: a limit 0.05 % above the pad's need is accepted (a bound leaving J2
    out would refuse it), 0.05 % below is refused."""
    leo = load_problem("two_stage_leo")
    j2 = 1.08263e-3
    earth = replace(leo.earth, j2=j2)
    stages = (replace(leo.vehicle.stages[0], min_throttle=0.5), *leo.vehicle.stages[1:])
    leo = leo.replace(earth=earth, vehicle=replace(leo.vehicle, stages=stages))
    lat = math.radians(62.9)
    need = (earth.mu / earth.radius**2 * (1 + 1.5 * j2 * (1 - 3 * math.sin(lat)**2))
            - (earth.rotation_rate * math.cos(lat))**2 * earth.radius)
    assert need < 0.998 * (earth.mu / earth.radius**2
                           - (earth.rotation_rate * math.cos(lat))**2 * earth.radius)
    n = need / earth.g0
    assert leo.replace(limits=replace(leo.limits, max_load_factor=n * 1.0005))
    with pytest.raises(ProblemError, match=r"cannot lift off"):
        leo.replace(limits=replace(leo.limits, max_load_factor=n * 0.9995))


def test_the_climb_bound_takes_the_gravity_of_the_target_altitude():
    """ascent200 with inverse-square gravity: below 200 km gravity is at least mu / (R +
    200 km)^2 = 9.21 m/s^2, so 0.9 g0 climbs at most 10^2 / (2 (g - 0.9 g0)) m; 0.95 g0
    exceeds that gravity and is not refused by this bound."""
    base = load_problem("ascent200").replace(flat_gravity="inverse_square")
    e = base.earth
    g = e.mu / (e.radius + 2e5) ** 2
    assert g == pytest.approx(9.21, abs=0.01)
    rise = 10.0**2 / (2 * (g - 0.9 * e.g0))
    with pytest.raises(ProblemError, match=rf"below gravity \({g:.4g} m/s\^2 or more up to "
                                           rf"200000 m\), so the flight rises at most "
                                           rf"{rise:.4g} m"):
        base.replace(limits=replace(base.limits, max_load_factor=0.9))
    assert base.replace(limits=replace(base.limits, max_load_factor=0.95))
