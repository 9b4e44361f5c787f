"""Tests of how a simulated flight ends: ``Trajectory.success`` and ``message``.

A flight is a success only if it ends as planned (burn-out of the last stage, or the stop
altitude when one is set). Every other ending is unsuccessful, named in ``message`` and as
the last event. Problems the validation would refuse are built by changing a validated
problem with ``object.__setattr__``, as a caller bypassing validation could.
"""

import dataclasses
import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from ascent_opt import bundled_problems, load_problem
from ascent_opt.simulation.reflight import reflight_outcome
from ascent_opt.simulation.simulate import (
    Flight,
    SimulationError,
    _impossible,
    initial_state,
    liftoff_thrust_to_weight,
    simulate,
)


def _bypass(obj, **changes):
    """Set frozen fields without validation."""
    for name, value in changes.items():
        object.__setattr__(obj, name, value)


def _assert_possible(tr):
    """What any returned flight satisfies: time never runs backwards and never goes below
    0, the mass never rises (staging drops are falls)."""
    assert tr.time[0] == 0.0 and np.all(np.diff(tr.time) >= 0)
    assert np.all(np.diff(tr["m"]) <= 1e-6 * tr["m"][0])


#: Each bundled problem at its defaults: only two_stage_leo (an optimizer problem whose
#: guidance is only the initial guess) does not fly as planned.
BUNDLED = {
    "ascent200": (True, "burn-out"),
    "delta3": (True, "burn-out"),
    "goddard_cops": (True, "burn-out"),
    "lecture_drag_tw2": (True, "reached stop altitude"),
    "lecture_drag_tw3": (True, "reached stop altitude"),
    "lecture_drag_tw4": (True, "reached stop altitude"),
    "lecture_gravity_drag": (True, "reached stop altitude"),
    "two_stage": (True, "burn-out"),
    "two_stage_leo": (False, "ground impact at t = 252.9 s"),
    "vacuum_linear_tangent": (True, "burn-out"),
    "lunar_ascent": (True, "burn-out"),
    "mars_ascent": (True, "burn-out"),
}


def test_bundled_problem_outcomes():
    assert set(BUNDLED) == set(bundled_problems())
    for name, (success, message) in BUNDLED.items():
        tr = simulate(load_problem(name))
        assert (tr.success, tr.message) == (success, message), name
        _assert_possible(tr)


def test_flight_into_the_ground():
    """ascent200 pitching over at 50 m/s instead of its 20.9 m/s turns too early and dives
    into the ground at 146.2 s, before burn-out at 168.75 s."""
    p = load_problem("ascent200")
    p = p.replace(guidance=dataclasses.replace(p.guidance, pitchover_speed=50.0))
    tr = simulate(p)
    assert tr.success is False
    assert tr.message == "ground impact at t = 146.2 s"
    assert tr.events[-1].name == "ground_impact" and tr.events[-1].time == tr.time[-1]
    assert tr.event_time("burnout") is None
    assert abs(tr["altitude"][-1]) < 1e-3 and tr["altitude"].max() > 1e3
    s = tr.summary()
    assert s["success"] is False and s["message"] == tr.message
    _assert_possible(tr)


@pytest.mark.parametrize(("name", "throttle", "expected"), [
    ("two_stage", 0.6, "thrust-to-weight 0.918 < 1 at guidance throttle 0.6"),
    ("two_stage", 0.0, "thrust-to-weight 0 < 1 at guidance throttle 0"),
    ("two_stage_leo", 0.6, "thrust-to-weight 0.814 < 1 at guidance throttle 0.6"),
])
def test_vehicle_that_cannot_leave_the_pad(name, throttle, expected):
    """Thrust at the guidance throttle below the lift-off weight is found at t = 0, before
    integrating: the trajectory is the pad state alone, with a ``no_liftoff`` event."""
    p = load_problem(name)
    _bypass(p.guidance, throttle=throttle)
    tr = simulate(p)
    assert tr.success is False
    assert tr.message == "cannot leave the pad: " + expected
    assert [(e.name, e.time) for e in tr.events] == [("no_liftoff", 0.0)]
    assert tr.time.tolist() == [0.0] and tr.phase_names == ("pad",)
    np.testing.assert_array_equal(tr["m"], [p.vehicle.liftoff_mass])
    assert tr.summary()["final_time"] == 0.0


def test_liftoff_thrust_to_weight():
    """Flat model, constant gravity: throttle T_sl / (m0 g0) to 1e-9 (the smooth US76 fit's
    pressure at h = 0 is the sea-level pressure of the exit-area rule to 1e-10 relative,
    observed). Round model: the pad's gravity
    mu / R^2 (+ J2) instead of g0, within 1 %. None for a flat flight starting in flight."""
    p = load_problem("two_stage")
    g0 = p.earth.g0
    assert liftoff_thrust_to_weight(p, 0.6) == pytest.approx(
        0.6 * p.vehicle.thrust_to_weight(g0), rel=1e-9)
    leo = load_problem("two_stage_leo")
    assert liftoff_thrust_to_weight(leo, 1.0) == pytest.approx(
        leo.vehicle.thrust_to_weight(g0), rel=1e-2)
    _bypass(p.initial, speed=100.0)
    assert liftoff_thrust_to_weight(p, 0.6) is None


def test_stop_altitude_not_reached():
    """ascent200 burns out at 189.1 km: with stop_altitude = 250 km the flight is the same
    sample for sample, but it is not the planned one."""
    p = load_problem("ascent200")
    planned = simulate(p)
    tr = simulate(p.replace(stop_altitude=250e3))
    assert tr.success is False
    assert tr.message == "burn-out at t = 168.8 s at h = 189.1 km, below stop_altitude = 250.0 km"
    assert tr.events[-1].name == "burnout" and tr.events == planned.events
    np.testing.assert_array_equal(tr.time, planned.time)
    np.testing.assert_array_equal(tr["altitude"], planned["altitude"])


FAILING_FLIGHT = textwrap.dedent("""
    from ascent_opt import load_problem, simulate
    p = load_problem("two_stage")
    # 1 m/s upward (so not "on the pad") with no thrust: it falls at once and the
    # integration, asked for the whole "burn" of an unthrottled stage, fails
    object.__setattr__(p.initial, "speed", 1.0)
    object.__setattr__(p.guidance, "throttle", 0.0)
    tr = simulate(p)
    print(tr.success, len(tr.time), tr.events[-1].name)
    print(tr.message)
""")


def test_integrator_failure_is_one_line():
    """A CVODES failure (CV_TOO_MUCH_WORK) is an unsuccessful Trajectory with a one-line
    message, holding the flight so far (here the initial state only). Before, the same
    flight raised a RuntimeError after printing 142 845 lines of CVODES and CasADi warnings
    to stderr; now it prints none (a handful at most is allowed)."""
    run = subprocess.run([sys.executable, "-c", FAILING_FLIGHT], capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert len(run.stderr.splitlines()) <= 5, run.stderr[:2000]
    assert run.stdout.splitlines() == [
        "False 1 integrator_failure",
        "integrator failed in phase vertical_rise at t = 0.0 s: CV_TOO_MUCH_WORK",
    ]


def test_segment_raises_one_line_simulation_error():
    """A failing integration inside a segment raises a SimulationError (a RuntimeError:
    what ``fly_controls`` raises for a re-flight that cannot be integrated) after keeping
    the state where it stopped and adding the ``integrator_failure`` event."""
    p = load_problem("two_stage")
    _bypass(p.initial, speed=300.0, altitude=5e3, flight_path_angle=60.0)
    fl = Flight(p, 0.0, initial_state(p))
    with pytest.raises(SimulationError) as info:
        fl.segment("coast", 0, "along", 0.0, 1e15)
    assert isinstance(info.value, RuntimeError) and info.value.event == "integrator_failure"
    assert str(info.value) == "integrator failed in phase coast at t = 0.0 s: CV_TOO_MUCH_WORK"
    assert "\n" not in str(info.value)
    assert [e.name for e in fl.events] == ["integrator_failure"]
    assert fl.chunks[0][0].tolist() == [0.0]


def test_negative_pitch_table_times_are_not_flown():
    """A pitch table starting at t = -5 s (refused at load time) would make the vertical
    rise last -5 s: the flight stops at t = 0 instead of running time backwards."""
    p = load_problem("two_stage")
    _bypass(p.guidance, program="pitch_table", pitch_table=((-5.0, 90.0), (-1.0, 80.0)))
    tr = simulate(p)
    assert tr.success is False
    assert tr.message == ("time does not advance: phase vertical_rise would last -5.0 s from "
                          "t = 0.0 s")
    assert tr.events[-1].name == "time_not_advancing"
    _assert_possible(tr)


def test_no_phase_with_positive_duration():
    """No propellant: the burn lasts 0 s and the flight is over before it starts."""
    p = load_problem("lecture_gravity_drag")
    _bypass(p.vehicle.stages[0], propellant_mass=0.0)
    tr = simulate(p)
    assert tr.success is False
    assert tr.message == ("time does not advance: no phase has a positive duration (the "
                          "flight ends at t = 0.0 s)")
    assert tr.events[-1].name == "time_not_advancing"


def test_impossible_flights_are_named():
    """The last guard on every trajectory: time that runs backwards or ends negative, and
    a mass that rises, are impossible."""
    m = np.array([10.0, 9.0, 8.0])
    assert _impossible(np.array([0.0, 1.0, 2.0]), m) is None
    assert _impossible(np.array([0.0, -1.0, -2.0]), m) == (
        "time_reversal", 0.0, "impossible flight: time runs backwards at t = 0.0 s "
        "(final time -2.0 s)")
    assert _impossible(np.array([0.0, 1.0, 2.0]), np.array([10.0, 9.0, 9.5]))[2] == (
        "impossible flight: the mass rises at t = 1.0 s (by 0.5 kg)")
    assert _impossible(np.array([0.0, 0.0]), m[:2])[0] == "time_not_advancing"


def test_reflight_through_the_ground_is_reported():
    """A re-flight (``fly_controls``) has no stop events and flies on through the ground;
    its outcome names the first crossing of h = 0, linear between samples."""
    p = load_problem("two_stage")
    fl = Flight(p, 0.0, initial_state(p))
    fl.chunks = [(np.array([0.0, 1.0, 2.0]), {"altitude": np.array([0.0, 100.0, 50.0])}),
                 (np.array([2.0, 3.0]), {"altitude": np.array([50.0, -50.0])})]
    assert reflight_outcome(fl) == (False, "ground impact at t = 2.5 s (re-flown through the "
                                            "ground)")
    fl.chunks = fl.chunks[:1]
    assert reflight_outcome(fl) == (True, "burn-out")


def test_summary_is_plain_copies():
    """``summary()`` is plain Python (JSON as it is), rebuilt on each call: changing it
    changes nothing in the trajectory, whose arrays stay read-only, failed or not."""
    p = load_problem("ascent200")
    p = p.replace(guidance=dataclasses.replace(p.guidance, pitchover_speed=50.0))
    tr = simulate(p)
    s = tr.summary()
    assert json.loads(json.dumps(s)) == s

    def plain(v):
        if isinstance(v, dict):
            return all(isinstance(k, str) and plain(x) for k, x in v.items())
        if isinstance(v, list):
            return all(plain(x) for x in v)
        return type(v) in (bool, float, str) and (type(v) is not float or math.isfinite(v))

    assert plain(s)
    s["events"].append({"name": "x", "time": 0.0})
    s["losses"]["drag"] = -1.0
    assert tr.summary() != s and len(tr.summary()["events"]) == len(tr.events)
    for name in ("m", "altitude"):
        with pytest.raises(ValueError, match="read-only"):
            tr[name][-1] = 0.0
