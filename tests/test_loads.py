"""Wind loads, stability and the thrust-vector budget (ascent_opt.loads, moments,
stability): the issue's closed forms and the bundled vehicles."""

import dataclasses as dc
import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ascent_opt.airframe import Airframe
from ascent_opt.loads import wind_loads
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.models.moments import moment_function, trim_angle
from ascent_opt.models.winds import DesignWind, MeasuredWind, design_cases
from ascent_opt.problem import Guidance, Limits, Problem, load_problem
from ascent_opt.simulation.simulate import simulate
from ascent_opt.simulation.windcases import fly_attitude_program
from ascent_opt.stability import AttitudeLoop, Instant
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage, Vehicle

AIRFRAME = Airframe(reference_length=2.0, center_of_pressure=9.0, cg_full=6.0, cg_empty=7.0,
                    inertia_full=4e5, inertia_empty=2e5, gimbal_station=0.5,
                    normal_force_slope=2.5)


def vertical(model="flat", airframe=AIRFRAME, wind=()):
    stage = Stage(dry_mass=1000.0, propellant_mass=9000.0, thrust_vac=2.5e5, isp_vac=280.0,
                  thrust_sl=2.3e5, reference_area=3.0, drag_coefficient=0.3,
                  airframe=airframe, name="booster")
    return Problem(Vehicle((stage,), payload_mass=500.0), model=model,
                   guidance=Guidance(program="vertical"), atmosphere=Atmosphere(wind=wind))


def test_trim_angle_matches_the_closed_form_at_constant_q_and_alpha():
    """T sin(delta) (x_cg - x_g) = C_N_alpha q S alpha (x_cp - x_cg), x_cg linear in the
    propellant burned."""
    problem = vertical()
    f = moment_function(problem, 0)
    q, alpha, thrust, m = 30e3, math.radians(3.0), 2.4e5, 7000.0
    out = f(q, 1.2, alpha, 400.0, thrust, m)
    x_cg = 6.0 + (7.0 - 6.0) * (10500.0 - m) / 9000.0
    expected = math.asin(2.5 * q * 3.0 * alpha * (9.0 - x_cg) / (thrust * (x_cg - 0.5)))
    assert float(np.ravel(trim_angle(out[8]))[0]) == pytest.approx(expected, rel=1e-9)
    assert float(out[0]) == pytest.approx(x_cg, rel=1e-12)
    assert float(out[2]) == pytest.approx((x_cg - 9.0) / 2.0, rel=1e-12)  # calibers
    assert np.isnan(trim_angle(5.0))  # |ratio| > 1: the engine cannot trim


@pytest.mark.parametrize("model", ["flat", "cartesian"])
def test_q_alpha_in_a_steady_crosswind_on_a_vertical_flight(model):
    """q alpha = q atan(w / V), q = rho (V^2 + w^2) / 2 of the total air speed."""
    w = 20.0
    cross = MeasuredWind("north 20 m/s", ((0.0, 0.0, w), (1e5, 0.0, w)))  # azimuth 90: across
    report = wind_loads(vertical(model), winds=[cross])
    case = report.cases[0]
    fl = case.flight
    V = np.asarray(fl["air_speed"])  # in-plane air speed: the climb rate
    rho = np.asarray(fl["density"])
    moving = V > 50.0
    expected = 0.5 * rho * (V**2 + w**2) * np.arctan(w / V)
    np.testing.assert_allclose(case["q_alpha"][moving], expected[moving], rtol=1e-9)
    assert np.max(np.abs(report.nominal["q_alpha"])) < 1e-6 * np.max(expected)


def test_q_alpha_in_a_steady_crosswind_on_the_round_earth():
    """The round model flies the cross wind in 3-D: with no aerodynamic force on the point
    mass the vertical flight still meets it at atan(w / V) (to the Coriolis drift)."""
    w = 20.0
    problem = vertical("round")
    stage = dc.replace(problem.vehicle.stages[0], drag_coefficient=0.0)
    problem = problem.replace(vehicle=dc.replace(problem.vehicle, stages=(stage,)))
    case = wind_loads(problem, winds=[MeasuredWind("north", ((0.0, 0.0, w), (1e5, 0.0, w)))])
    fl = case.cases[0].flight
    V, q = np.asarray(fl["air_speed"]), np.asarray(fl["dynamic_pressure"])
    moving = (V > 200.0) & (np.asarray(fl["altitude"]) < 15e3)  # below, the drift is small
    climb = np.sqrt(V**2 - w**2)
    np.testing.assert_allclose(case.cases[0]["q_alpha"][moving],
                               (q * np.arctan(w / climb))[moving], rtol=2e-2)


def test_wind_relative_drag_is_the_calm_drag_when_the_wind_is_zero():
    problem = load_problem("two_stage")
    nominal = simulate(problem)
    zero = dc.replace(problem.atmosphere, wind=((0.0, 0.0, 0.0), (5e4, 0.0, 0.0)))
    calm, still = (fly_attitude_program(problem, nominal, a) for a in (problem.atmosphere, zero))
    # the same to the integration tolerance and the regularization of the windy air speed,
    # sqrt(V^2 + (1e-3 m/s)^2)
    np.testing.assert_allclose(still["drag"], calm["drag"], rtol=1e-6, atol=1e-5)
    assert np.max(calm["drag"]) > 1e5  # there is drag to compare


def test_stability_verdict_flips_when_the_centre_of_pressure_moves_behind_the_cg():
    unstable = wind_loads(vertical(), winds=[])
    behind = dc.replace(AIRFRAME, center_of_pressure=4.0)  # cg 6 to 7 m: cp aft of it
    stable = wind_loads(vertical(airframe=behind), winds=[])
    assert unstable.stability.static == "statically unstable"
    assert unstable.stability.min_static_margin == pytest.approx(-1.5, abs=0.51)  # (6..7 - 9)/2
    assert stable.stability.static == "statically stable"
    assert stable.stability.min_static_margin > 0.99  # (6 - 4) / 2 = 1 caliber at least
    assert stable.stability.worst.time_to_double == math.inf
    assert unstable.stability.dynamic == stable.stability.dynamic == "dynamically damped"


def test_time_to_double_matches_the_open_loop_divergence():
    at = Instant(60.0, M_alpha=8e6, M_alpha_dot=0.0, M_delta=-2e7, inertia=5e6)
    rate = math.sqrt(8e6 / 5e6)
    assert at.divergence_rate == pytest.approx(rate, rel=1e-12)
    # I alpha'' = M_alpha alpha from the pure divergent mode: alpha doubles at t2
    sol = solve_ivp(lambda t, y: [y[1], at.M_alpha / at.inertia * y[0]], (0.0, 5.0),
                    [1.0, rate], rtol=1e-11, atol=1e-12, dense_output=True,
                    events=lambda t, y: y[0] - 2.0)
    assert sol.t_events[0][0] == pytest.approx(at.time_to_double, rel=1e-7)
    assert at.time_to_double == pytest.approx(math.log(2.0) / rate, rel=1e-12)


def test_closed_loop_poles_are_the_roots_of_the_characteristic_polynomial():
    at = Instant(60.0, M_alpha=8e6, M_alpha_dot=-3e5, M_delta=-2e7, inertia=5e6)
    loop = AttitudeLoop.placed(at, natural_frequency=1.5, damping=0.6)
    poles = loop.poles(at)
    for s in poles:  # I s^2 + (T l Kd - M_alpha_dot) s + (T l Kp - M_alpha) = 0
        assert abs(5e6 * s**2 + (2e7 * loop.Kd + 3e5) * s + (2e7 * loop.Kp - 8e6)) < 1e-6 * 5e6
    assert np.abs(poles) == pytest.approx([1.5, 1.5], rel=1e-9)
    assert -poles.real / np.abs(poles) == pytest.approx([0.6, 0.6], rel=1e-9)
    other = Instant(70.0, M_alpha=1.2e7, M_alpha_dot=-3e5, M_delta=-2e7, inertia=4e6)
    a2, a1, a0 = loop.characteristic(other)
    disc = np.sqrt(complex(a1**2 - 4 * a2 * a0))
    assert sorted(loop.poles(other), key=lambda z: z.imag) == pytest.approx(
        sorted([(-a1 + disc) / (2 * a2), (-a1 - disc) / (2 * a2)], key=lambda z: z.imag))


def test_gust_response_settles_and_its_peak_scales_with_the_gust():
    at = Instant(60.0, M_alpha=8e6, M_alpha_dot=-3e5, M_delta=-2e7, inertia=5e6)
    loop = AttitudeLoop.placed(at)
    t = np.linspace(0.0, 15.0, 3001)
    gust = np.where((t > 1) & (t < 2), 0.01 * (1 - np.cos(2 * np.pi * (t - 1))) / 2, 0.0)
    e1, d1 = loop.gust_response(at, t, gust)
    e2, d2 = loop.gust_response(at, t, 2 * gust)
    assert np.max(np.abs(d1)) > 1e-4 and np.max(np.abs(d2)) == pytest.approx(
        2 * np.max(np.abs(d1)), rel=1e-6)  # linear
    assert abs(e1[-1]) < 1e-3 * np.max(np.abs(e1))  # damped out after 13 s at 2 rad/s


def test_budget_and_gimbal_verdict_of_a_design_wind():
    problem = load_problem("two_stage")
    wind = DesignWind(direction="head")
    report = wind_loads(problem, winds=[wind])
    b = report.budget
    assert b.total == pytest.approx(b.steady_winds + math.sqrt(
        b.gusts**2 + b.thrust_misalignment**2 + b.thrust_and_weights**2), rel=1e-12)
    steady = report.steady_cases[0]
    assert b.steady_winds == pytest.approx(steady.summary()["max_trim"], rel=1e-9)
    assert report.flyable
    tight = problem.replace(limits=Limits(max_gimbal_angle=0.5 * b.total))
    assert not wind_loads(tight, winds=[wind]).flyable


@pytest.mark.parametrize("name", ["two_stage", "delta3"])
def test_bundled_vehicles_meet_the_jet_stream_near_max_q(name):
    problem = load_problem(name)
    report = wind_loads(problem)
    worst = max(report.cases, key=lambda c: c.summary()["max_q_alpha"]).summary()
    assert 8e3 < worst["max_q_alpha_altitude"] < 16e3  # the jet stream's 10-15 km
    assert report.stability.static == "statically unstable"
    assert 0.3 < report.budget.total < 10.0  # deg: the lecture's table is 1.5 to 2.7
    assert all(c.flight.success for c in report.cases)


def test_the_readme_figures():
    """README, "Winds, loads and the thrust-vector budget": the numbers it quotes."""
    from ascent_opt import solve

    two_stage = load_problem("two_stage")
    assert wind_loads(two_stage).budget.total == pytest.approx(2.49, abs=0.005)
    delta3 = load_problem("delta3")
    optimum = solve(delta3)
    report = wind_loads(delta3, optimum.resimulation)
    assert optimum.success and not report.flyable and report.max_gimbal_angle == 6.0
    assert report.budget.total == pytest.approx(8.60, abs=0.005)
    nominal = report.nominal.summary()
    assert nominal["max_alpha"] == pytest.approx(22.5, abs=0.05)
    assert nominal["max_q_alpha_mach"] == pytest.approx(1.4, abs=0.05)
    limited = delta3.replace(limits=dc.replace(delta3.limits, max_q_alpha=150e3))
    sol = solve(limited)
    assert sol.success and sol.objective == pytest.approx(7496.2, abs=0.05)
    again = wind_loads(limited, sol.resimulation)
    assert again.budget.total == pytest.approx(3.77, abs=0.005) and again.flyable


def test_an_optimum_designed_through_the_wind_keeps_its_q_alpha_limit_in_it():
    """ascent200 with q alpha <= 150 kPa deg: the optimum for calm air breaks the limit in a
    head-wind jet stream; the optimum designed through that wind keeps it there."""
    from ascent_opt import solve

    problem = load_problem("ascent200")
    jet = MeasuredWind("jet, head", ((0.0, -10.0, 0.0), (12e3, -60.0, 0.0), (20e3, -10.0, 0.0)))
    limits = dc.replace(problem.limits, max_q_alpha=150e3)
    calm = problem.replace(limits=limits)
    windy = calm.replace(atmosphere=dc.replace(problem.atmosphere, wind=jet.rows()))
    for_calm, through = solve(calm), solve(windy)
    assert for_calm.success and through.success
    in_jet = wind_loads(calm, for_calm.resimulation, winds=[jet]).cases[0].summary()
    assert in_jet["max_q_alpha"] > 2.0 * 150e3
    kept = wind_loads(windy, through.resimulation, winds=[jet]).cases[0].summary()
    assert kept["max_q_alpha"] <= 150e3 * (1 + windy.verification.path_limit)
    assert 0 < for_calm.objective - through.objective < 100.0  # m/s: what designing for it costs


def test_max_gimbal_angle_is_a_path_limit_of_the_optimizer():
    """The Delta III optimum trims up to 7.4 deg in still air; with max_gimbal_angle = 4 deg
    the optimizer keeps the trim angle within it (checked on the re-flight) for a few kg."""
    from ascent_opt import solve
    from ascent_opt.results import result_document

    problem = load_problem("delta3")
    limited = problem.replace(limits=dc.replace(problem.limits, max_gimbal_angle=4.0))
    sol = solve(limited)
    assert sol.success
    trim = np.degrees(np.arcsin(np.max(np.abs(sol.resimulation["trim_ratio"]))))
    assert 3.9 < trim <= 4.0 * (1 + limited.verification.path_limit)
    assert sol.objective == pytest.approx(7523.6, abs=0.05)  # README; unlimited: 7529.7
    entry = result_document(sol)["path_limits"]["max_gimbal_angle"]
    assert entry["limit"] == pytest.approx(4.0) and entry["peak"] == pytest.approx(trim)
    nominal = wind_loads(limited, sol.resimulation, winds=[]).nominal
    assert nominal.summary()["max_trim"] == pytest.approx(trim, rel=1e-9)  # one moment model


def test_a_gimbal_limit_needs_airframe_data_and_an_angle():
    from ascent_opt.validation import ProblemError

    bare = vertical(airframe=None)
    with pytest.raises(ProblemError, match="max_gimbal_angle = 5 deg needs airframe data"):
        bare.replace(limits=Limits(max_gimbal_angle=5.0))
    with pytest.raises(ProblemError, match=r"limits.max_gimbal_angle = 120 deg: must lie in"):
        Limits(max_gimbal_angle=120.0)
    with pytest.raises(ProblemError, match=r"airframe.gimbal_range = 95 deg: must lie in"):
        dc.replace(AIRFRAME, gimbal_range=95.0)


@pytest.mark.parametrize("name", ["two_stage", "delta3"])
def test_the_pitch_program_item_is_the_attitude_the_guidance_flies_in_wind(name):
    """Item 5 reads the model's ``pitch`` output (the thrust axis above the horizontal), the
    attitude the program flies. On the flat model the gravity turn holds the thrust on the
    inertial velocity, so a head wind changes the angle of attack, not the program, and
    the item stays what the calm flight gives (it was 4.90 deg instead of 0.011 on
    two_stage while the pitch was taken as gamma plus the aerodynamic angle of attack).
    From the pad a flight rises vertically first in a surface wind too."""
    p = load_problem(name)
    windy = p.replace(atmosphere=dc.replace(
        p.atmosphere, wind=DesignWind(direction="head", gust_amplitude=0.0).rows(p.site.azimuth)))
    flight = simulate(windy)
    assert flight.success and flight.phase_names[0] == "vertical_rise"  # from the pad, in wind
    if p.model == "flat":
        np.testing.assert_array_equal(flight["pitch"],
                                      flight["flight_path_angle"] + flight["alpha"])
        assert np.max(np.abs(flight["pitch"] - flight["flight_path_angle"]
                             - flight["angle_of_attack"])) > math.radians(1.0)
        calm = wind_loads(p).budget.pitch_program  # alpha = 0 to the inertial velocity:
        assert wind_loads(windy).budget.pitch_program == pytest.approx(calm, abs=0.05)
    else:  # the round gravity turn thrusts along the air flow: the wind turns the attitude
        u = np.vstack([flight["ux"], flight["uy"], flight["uz"]])
        r = np.vstack([flight["rx"], flight["ry"], flight["rz"]])
        np.testing.assert_allclose(
            flight["pitch"], np.arcsin(np.sum(u * r, axis=0) / np.linalg.norm(r, axis=0)),
            atol=1e-6)  # arcsin itself loses digits next to 90 deg


def test_an_unstable_attitude_loop_is_not_flyable_and_arguments_are_checked():
    """Gains that leave a closed-loop pole in the right half-plane make the vehicle NOT
    flyable, whatever the budget; bad arguments are refused by name."""
    problem = vertical()
    report = wind_loads(problem, winds=[], loop=AttitudeLoop(0.0, 0.0))
    assert max(np.real(report.poles_max_q)) > 0 and not report.loop_stable
    assert not report.flyable and "attitude loop" in report.verdict
    assert "unstable" in report.verdict
    calm = wind_loads(problem, winds=[])
    assert calm.loop_stable and "calm air alone" in calm.verdict
    for kwargs, words in [({"winds": DesignWind()}, "[wind] for one"),
                          ({"winds": ["head"]}, "DesignWind or MeasuredWind"),
                          ({"loop": (1.0, 1.0)}, "AttitudeLoop(Kp, Kd)"),
                          ({"nominal": "flight"}, "give a Trajectory")]:
        with pytest.raises(ProblemError, match=re.escape(words)):
            wind_loads(problem, **kwargs)
    with pytest.raises(ProblemError, match="AttitudeLoop.Kp = nan"):
        AttitudeLoop(math.nan, 1.0)


def airframe_moved_up(problem):
    """``problem`` with its first stage's airframe data on the second stage instead."""
    lower, upper = problem.vehicle.stages
    return problem.replace(vehicle=dc.replace(problem.vehicle, stages=(
        dc.replace(lower, airframe=None), dc.replace(upper, airframe=lower.airframe))))


def test_loads_of_an_upper_stage_airframe_are_placed_where_it_burns():
    """Airframe data on the second stage alone: the loop is placed at that stage's max q
    under thrust (the first stage's coast has no control moment)."""
    report = wind_loads(airframe_moved_up(load_problem("two_stage")))
    assert report.loop_stable and np.all(np.isfinite(report.poles_worst))


def test_a_stage_flown_in_the_air_without_airframe_data_is_not_analysed():
    """two_stage with its airframe data on the second stage: only 64-191 km are analysed
    (budget 0.26 deg), while the first stage flies the jet stream; the verdict is NOT
    analysed, naming the stage and where it flies in the air, never flyable."""
    problem = load_problem("two_stage")
    nominal = simulate(problem)
    report = wind_loads(airframe_moved_up(problem), nominal)
    assert report.budget.total < 0.3 < report.max_gimbal_angle  # what was analysed fits
    assert not report.flyable and report.outcome == "not analysed"
    # the air of the first stage: q above 10 % of max q, on the calm flight (the wind
    # cases add their own samples, so the report's range holds this one)
    q, h = np.asarray(nominal["dynamic_pressure"]), np.asarray(nominal["altitude"])
    first = np.isin(nominal.phase, [i for i, k in enumerate(nominal.phase_stages) if k == 0])
    air = first & (q > 0.1 * np.max(q))
    [(stage, name, lo, hi)] = report.unanalysed
    assert (stage, name) == (0, "first stage")
    assert lo <= np.min(h[air]) < 2e3 and 40e3 < np.max(h[air]) <= hi
    assert hi <= np.max(h[first])  # below staging
    assert report.verdict.startswith("NOT analysed: stage 'first stage' (1 of 2) flies in the "
                                     f"air (q above 10 % of max q) from {lo / 1e3:.1f} to "
                                     f"{hi / 1e3:.1f} km without airframe data")
    doc = report.summary()
    assert doc["success"] is False and doc["outcome"] == "not analysed"
    assert doc["reasons"] == [report.verdict]
    assert doc["not_analysed"] == [{"stage": 0, "name": "first stage", "min_altitude": lo,
                                    "max_altitude": hi}]
    # two_stage as bundled: the second stage meets at most 1.5 % of max q, above 64 km
    bundled = wind_loads(problem, nominal)
    assert bundled.unanalysed == () and bundled.outcome == "flyable"
    assert bundled.summary()["not_analysed"] == [] and bundled.summary()["reasons"] == []


def test_gusts_above_the_airframe_stages_are_said_to_be_unmet():
    """two_stage's first stage (airframe data on it alone) burns out near 64 km: a gust at
    80 km is never met, and the report says so instead of a silent 0."""
    report = wind_loads(load_problem("two_stage"),
                        winds=design_cases(gust_altitude=80000.0, top=100000.0))
    assert report.budget.gusts == 0.0 and "no gust response" in report.table()
    assert "lie outside the altitudes" in report.summary()["attitude_loop"]["gust_unmet"]
    assert wind_loads(load_problem("two_stage")).summary()["attitude_loop"]["gust_unmet"] is None


def test_wind_case_names_are_each_cases_own():
    """design_cases(name=...) names each direction; two winds of one name are refused
    (the report names its worst case by name)."""
    names = [w.name for w in design_cases(name="mine")]
    assert names == ["mine, head wind", "mine, tail wind", "mine, cross left wind",
                     "mine, cross right wind"]
    twin = DesignWind(name="same")
    with pytest.raises(ProblemError, match="two cases are named 'same'"):
        wind_loads(vertical(), winds=[twin, dc.replace(twin, direction="tail")])
