"""Wind profiles: the air-relative velocity of both models, and flights through wind."""

import math

import casadi as ca
import numpy as np
import pytest

from ascent_opt.earth import Earth, LaunchSite, pad_state
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.models.dynamics import flat_model, round_model
from ascent_opt.problem import Guidance, Problem
from ascent_opt.simulation.simulate import simulate
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage, Vehicle

JET = ((0.0, 5.0, 0.0), (12e3, 60.0, 0.0), (20e3, 10.0, 0.0))  # east wind, jet at 12 km


def test_wind_profile_is_interpolated_within_its_rows():
    atm = Atmosphere(wind=JET)
    east, north = atm.wind_east_north(np.array([-1e4, 0.0, 6e3, 12e3, 16e3, 1e6]))
    assert east[1] == pytest.approx(5.0, abs=0.5) and east[3] == pytest.approx(60.0, abs=1.0)
    assert east[2] == pytest.approx(32.5, abs=0.5)  # linear between the rows
    assert east[0] == pytest.approx(5.0, abs=1e-2) and east[-1] == pytest.approx(10.0, abs=1e-2)
    assert np.all((east >= 5.0 - 1e-9) & (east <= 60.0 + 1e-9)) and np.allclose(north, 0.0)


def test_flat_model_air_velocity_with_a_tailwind():
    """Vertical flight (gamma = 90 deg) at V through a 30 m/s wind along the range: the air
    speed is sqrt(V^2 + w^2), drag opposes the air flow: along the velocity D V / V_air."""
    atm = Atmosphere(wind=((0.0, 30.0, 0.0), (1e5, 30.0, 0.0)))
    model = flat_model(Earth(g0=9.807), atm, 0.3, "constant", 90.0)
    V, h, m = 200.0, 3000.0, 1e4
    x = ca.DM([V, math.pi / 2, h, 0.0, m])
    out = model.f(t=0, x=x, u=ca.DM([0.0, 0.0]), p=ca.DM([0, 0, 0, 2.0, 0, 1.0, 0]))
    v_air = math.hypot(V, 30.0)
    assert float(out["air_speed"]) == pytest.approx(v_air, rel=1e-9)
    rho = float(atm.density(h))
    drag = 0.3 * 0.5 * rho * v_air**2 * 2.0
    assert float(out["drag"]) == pytest.approx(drag, rel=1e-9)
    assert float(out["xdot"][0]) == pytest.approx(-drag * V / v_air / m - 9.807, rel=1e-9)
    # the cross-flow drag pushes the vehicle downrange, with the wind: gamma falls
    assert float(out["xdot"][1]) == pytest.approx(-drag * 30.0 / v_air / (m * V), rel=1e-6)


def test_round_model_air_velocity_on_the_pad_is_minus_the_wind():
    """On the pad the vehicle moves with the surface: the air flows past it at the wind speed."""
    atm = Atmosphere(wind=((0.0, 12.0, -5.0), (1e4, 12.0, -5.0)))
    site = LaunchSite(latitude=28.5, longitude=10.0)
    r, v = pad_state(site)
    model = round_model(Earth(), atm, 0.5)
    v_air = np.asarray(model.air_velocity(np.concatenate([r, v, [1e4]]))).ravel()
    assert np.linalg.norm(v_air) == pytest.approx(13.0, rel=1e-6)  # |(12, -5)|
    east = np.array([-math.sin(math.radians(10)), math.cos(math.radians(10)), 0.0])
    assert v_air @ east == pytest.approx(-12.0, rel=1e-6)


def _launcher(wind):
    stage = Stage(dry_mass=3000.0, propellant_mass=27000.0, thrust_vac=6.0e5, isp_vac=300.0,
                  reference_area=3.0, drag_coefficient=0.4)
    return Problem(Vehicle((stage,)), atmosphere=Atmosphere(wind=wind),
                   guidance=Guidance(pitchover_speed=60.0, pitchover_angle=3.0))


def test_head_and_tail_winds_through_a_gravity_turn():
    """A 40 m/s headwind raises max q (air speed adds up; measured 58.5 vs 55.7 kPa calm); a
    tailwind pushes the open-loop turn over and ends faster (5524 vs 5417 m/s); near the
    vertical both add drag (cross flow). The speed budget closes in every case."""
    calm = simulate(_launcher(()))
    tail = simulate(_launcher(((0.0, 40.0, 0.0), (3e4, 40.0, 0.0))))  # blowing downrange
    head = simulate(_launcher(((0.0, -40.0, 0.0), (3e4, -40.0, 0.0))))
    assert head.at_max("dynamic_pressure")[1] > 1.03 * calm.at_max("dynamic_pressure")[1]
    assert tail["V"][-1] > calm["V"][-1] + 50.0
    assert min(tail.losses.drag, head.losses.drag) > 1.03 * calm.losses.drag
    for tr in (calm, tail, head):
        assert abs(tr.losses.closure_error) < 1e-6 * tr.losses.achieved


def test_bad_wind_rows_are_refused():
    with pytest.raises(ProblemError, match="atmosphere.wind altitudes .* must increase"):
        Atmosphere(wind=((1e3, 1.0, 0.0), (0.0, 2.0, 0.0)))
    with pytest.raises(ProblemError, match=r"rows must be \[altitude m, east m/s, north m/s\]"):
        Atmosphere(wind=((0.0, 1.0),))
    with pytest.raises(ProblemError, match=r"atmosphere.wind\[0\] = nan"):
        Atmosphere(wind=((0.0, float("nan"), 0.0),))
