"""Fuzzing the simulator: any problem that validates flies to an honest outcome.

Hypothesis, derandomized, scales the numbers that shape a flight (thrust, masses, drag,
pitch-over, throttle, stop altitude, initial state) of bundled problems by factors from
0.01 to 100. Whatever validates must simulate without an exception and without an
impossible result: a success ends at burn-out or its stop altitude, forward in time, with
the mass never rising; a failure names its event.
"""

import dataclasses

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ascent_opt import load_problem, simulate
from ascent_opt.validation import ProblemError

FUZZ = settings(derandomize=True, max_examples=60, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])

BASES = ("ascent200", "two_stage", "lecture_gravity_drag", "two_stage_leo")
KNOBS = ("thrust_vac", "propellant_mass", "dry_mass", "isp_vac", "reference_area",
         "pitchover_speed", "pitchover_angle", "throttle", "stop_altitude", "initial_speed")
FAILURES = {"no_liftoff", "ground_impact", "burnout", "integrator_failure",
            "time_not_advancing", "time_reversal", "mass_rise"}
FACTORS = st.sampled_from([0.01, 0.1, 0.5, 0.9, 1.0, 1.1, 2.0, 10.0, 100.0])


def mutate(problem, knob, factor):
    g, s0 = problem.guidance, problem.vehicle.stages[0]
    if knob in ("pitchover_speed", "pitchover_angle", "throttle"):
        value = getattr(g, knob) * factor
        return problem.replace(guidance=dataclasses.replace(g, **{knob: value}))
    if knob == "stop_altitude":
        return problem.replace(stop_altitude=(problem.stop_altitude or 1e5) * factor)
    if knob == "initial_speed":
        ini = problem.initial
        return problem.replace(initial=dataclasses.replace(ini, speed=(ini.speed + 1) * factor))
    stage = dataclasses.replace(s0, **{knob: getattr(s0, knob) * factor})
    return problem.replace(vehicle=dataclasses.replace(
        problem.vehicle, stages=(stage,) + problem.vehicle.stages[1:]))


@FUZZ
@given(st.sampled_from(BASES), st.lists(st.tuples(st.sampled_from(KNOBS), FACTORS),
                                        min_size=1, max_size=3))
def test_any_valid_problem_flies_to_an_honest_outcome(base, changes):
    problem = load_problem(base)
    try:
        for knob, factor in changes:
            problem = mutate(problem, knob, factor)
    except ProblemError:
        return  # refused at construction, naming the field: fine
    traj = simulate(problem)
    assert isinstance(traj.message, str) and traj.message
    t, m = traj.time, traj["m"]
    assert np.all(np.isfinite(t)) and np.all(np.diff(t) >= 0)
    assert np.all(np.diff(m) <= 1e-9 * m[0])
    if traj.success:
        assert t[-1] > 0
        assert traj.message in ("burn-out", "reached stop altitude")
        assert abs(traj.losses.closure_error) < 1e-3 * max(traj.losses.ideal, 1.0)
    else:
        assert traj.events[-1].name in FAILURES
