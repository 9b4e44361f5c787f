"""The loads' peaks are located between the samples of a wind case's flight: checked
against the same case flown again with output every 0.01 s and the model's outputs and
moment Functions evaluated on that dense grid (no located peak involved)."""

import dataclasses as dc
import functools
import math

import casadi as ca
import numpy as np
import pytest

from ascent_opt.loads import wind_loads
from ascent_opt.models import aero
from ascent_opt.models.moments import moment_function, trim_angle
from ascent_opt.problem import load_problem
from ascent_opt.simulation.simulate import simulate
from ascent_opt.simulation.windcases import fly_attitude_program, refly

DENSE = 0.01  # s


@functools.cache
def flown(name):
    """The problem, its guidance program's flight and the loads report of the default
    design winds."""
    problem = load_problem(name)
    nominal = simulate(problem)
    return problem, nominal, wind_loads(problem, nominal)


def dense_loads(problem, nominal, wind):
    """Max |q alpha| (Pa rad) and max |trim| (rad) of ``wind``'s case flown with output
    every DENSE s: q and alpha from the model's outputs (with the cross wind, the total
    angle and air speed, as a cross wind adds sideslip to the planar model), the trim from
    the stage's moment Function, sample by sample."""
    atmosphere = dc.replace(problem.atmosphere, wind=wind.rows(problem.site.azimuth))
    fl = fly_attitude_program(problem, nominal, atmosphere, spacing=DENSE)
    assert fl.success and np.max(np.diff(fl.time)) <= DENSE * (1 + 1e-9)
    q, alpha, v = (np.asarray(fl[n]) for n in ("dynamic_pressure", "angle_of_attack",
                                               "air_speed"))
    cross = np.asarray(atmosphere.wind_along_across(fl["altitude"], problem.site.azimuth)[1])
    a_t, v_t = _total(alpha, v, cross)
    q_t = q * (v_t / v) ** 2
    trims = []
    for i, stage in enumerate(fl.phase_stages):
        f = moment_function(problem, stage)
        idx = np.flatnonzero(fl.phase == i)
        if f is None:
            continue
        out = f(q_t[idx], np.asarray(fl["mach"])[idx], a_t[idx], v_t[idx],
                np.asarray(fl["thrust"])[idx], np.asarray(fl["m"])[idx])
        trims.append(trim_angle(np.asarray(out[8]).ravel()))
    return float(np.max(np.abs(q_t * a_t))), float(np.max(np.abs(np.concatenate(trims))))


def _total(alpha, speed, cross):
    """The total angle of attack and air speed of the model's cross-wind formula."""
    a, v, w = (ca.SX.sym(n) for n in "avw")
    f = ca.Function("total", [a, v, w], list(aero.with_cross_wind(a, v, w)))
    return (np.asarray(o, dtype=float).ravel() for o in f(alpha, speed, cross))


@pytest.mark.parametrize("name", ["two_stage", "ascent200"])
def test_tail_wind_peaks_match_a_dense_flight(name):
    """two_stage's tail wind: q alpha 220.3 kPa deg and trim 1.342 deg on the 0.01 s grid,
    where the flight's own samples (every 0.58 s) gave 201.8 and 1.233 (-8.4 %, -8.1 %);
    ascent200's (every 1.43 s): 325.8 and 2.845 against 308.1 and 2.689."""
    problem, nominal, report = flown(name)
    case = next(c for c in report.cases if c.name.endswith("tail wind"))
    q_alpha, trim = dense_loads(problem, nominal, case.wind)
    got = case.summary()
    # to 0.1 %: two_stage's samples every 0.1 s alone are 0.2 % low, its own 0.58 s 8 %
    assert math.radians(got["max_q_alpha"]) == pytest.approx(q_alpha, rel=1e-3)
    assert math.radians(got["max_trim"]) == pytest.approx(trim, rel=1e-3)
    # a located peak lies between the samples: never below the largest of them
    assert case.peak("q_alpha")[1] >= np.nanmax(np.abs(case["q_alpha"]))


def test_steady_winds_item_matches_a_dense_flight():
    """Item 1 of the budget, the largest trim through the steady design winds: two_stage's
    2.162 deg (its samples gave 2.134)."""
    problem, nominal, report = flown("two_stage")
    dense = max(dense_loads(problem, nominal, c.wind)[1] for c in report.steady_cases)
    assert report.budget.steady_winds == pytest.approx(math.degrees(dense), rel=5e-3)


def test_a_reflight_from_a_sample_is_the_flight():
    """refly flies the case's own law from a sample: it lands on the next samples."""
    problem = load_problem("two_stage")
    nominal = simulate(problem)
    atmosphere = dc.replace(problem.atmosphere, wind=((0.0, 20.0, 5.0), (3e4, 60.0, 15.0)))
    fl = fly_attitude_program(problem, nominal, atmosphere)
    k = int(np.argmax(fl["dynamic_pressure"]))
    ts, series = refly(problem, nominal, fl, atmosphere, k, float(fl.time[k + 2] - fl.time[k]))
    assert ts[0] == fl.time[k] and ts[-1] == pytest.approx(fl.time[k + 2], abs=1e-9)
    for name in ("V", "gamma", "h", "m", "dynamic_pressure", "angle_of_attack"):
        assert series[name][-1] == pytest.approx(fl[name][k + 2], rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("spacing", [0.0, -0.1, math.nan])
def test_an_output_spacing_must_be_positive(spacing):
    problem = load_problem("two_stage")
    with pytest.raises(ValueError, match=rf"spacing = {spacing!r} s: give a positive"):
        fly_attitude_program(problem, simulate(problem), problem.atmosphere, spacing=spacing)
