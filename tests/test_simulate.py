"""Tests of :func:`ascent_opt.simulation.simulate.simulate`: loss budget, events, results,
determinism.

Oracles: the speed budget V_f - V_0 = ideal - gravity - drag - steering (+ rotation) of
:mod:`ascent_opt.simulation.losses` (exact for the model, so it closes to integration
error), the burn time propellant / mass flow, and the event definitions of
:mod:`ascent_opt.simulation.simulate`.
"""

import concurrent.futures
import dataclasses
import math
import multiprocessing
import pickle

import numpy as np
import pytest

from ascent_opt.earth import Earth, LaunchSite
from ascent_opt.models.binding import model_for, stage_parameters
from ascent_opt.problem import Guidance, Problem
from ascent_opt.simulation.losses import LOSS_SERIES
from ascent_opt.simulation.simulate import simulate
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage, Vehicle

G0 = 9.80665
CD_TABLE = ((0.0, 0.30), (0.8, 0.32), (1.0, 0.45), (1.2, 0.50), (2.0, 0.38), (4.0, 0.28),
            (8.0, 0.24))
PITCH_TABLE = ((6.0, 90.0), (20.0, 80.0), (40.0, 60.0))


def stages(two=True, table=False, back_pressure=False, coast=5.0):
    """A 25 t first stage (T/W 1.9) and a 4.4 t second stage, 0.5 t payload."""
    cd = CD_TABLE if table else 0.3
    s1 = Stage(dry_mass=2e3, propellant_mass=23e3, thrust_vac=5.5e5,
               thrust_sl=5.0e5 if back_pressure else None, isp_vac=300.0, reference_area=1.0,
               drag_coefficient=cd, lift_curve_slope=2.0, coast_after=coast if two else 0.0,
               name="first")
    s2 = Stage(dry_mass=4e2, propellant_mass=4e3, thrust_vac=8e4, isp_vac=340.0,
               reference_area=1.0, drag_coefficient=cd, name="second")
    return (s1, s2) if two else (s1,)


def problem(model="flat", two=True, table=False, back_pressure=False, program="gravity_turn",
            **kwargs):
    guidance = Guidance(program=program, pitchover_speed=50.0, pitchover_angle=3.0,
                        pitch_rate=0.3, pitch_duration=15.0, pitch_table=PITCH_TABLE)
    kwargs.setdefault("site", LaunchSite(latitude=28.5, longitude=-80.6))
    return Problem(vehicle=Vehicle(stages(two, table, back_pressure), payload_mass=500.0),
                   model=model, guidance=guidance, **kwargs)


# ---------------------------------------------------------------- loss budget

BUDGET_CASES = [
    (model, two, table, bp, program)
    for model, programs in (("flat", ("gravity_turn", "pitch_rate", "pitch_table")),
                            ("round", ("gravity_turn",)))
    for program in programs
    for two in (False, True)
    for table in (False, True)
    for bp in (False, True)
]


@pytest.mark.parametrize(("model", "two", "table", "bp", "program"), BUDGET_CASES)
def test_loss_budget_closes(model, two, table, bp, program):
    """ideal - gravity - drag - steering + rotation == achieved, within 0.1 % of the ideal
    delta-V as specified, and in fact within 1e-6 relative (observed 1e-12 .. 2e-8: the
    budget is exact for the model, only integration error remains)."""
    tr = simulate(problem(model, two, table, bp, program))
    assert tr.success is True and tr.message == "burn-out"
    # a possible flight: time runs forward from 0, the mass never rises
    assert tr.time[0] == 0.0 and np.all(np.diff(tr.time) >= 0)
    assert np.all(np.diff(tr["m"]) <= 0)
    b = tr.losses
    assert abs(b.closure_error) < 1e-3 * b.ideal
    assert abs(b.closure_error) < 1e-6 * b.ideal
    assert b.ideal - b.total_loss + b.rotation == pytest.approx(b.achieved, rel=1e-6)
    assert b.gravity > 0 and b.drag > 0 and b.steering >= 0
    if program != "gravity_turn":  # alpha != 0 during the pitch program
        assert b.steering > 1e-3
    if model == "flat":
        assert b.rotation == 0.0 and (b.steering == 0.0) == (program == "gravity_turn")
    else:
        assert b.rotation == pytest.approx(Earth().rotation_rate * Earth().radius
                                           * math.cos(math.radians(28.5)), abs=2e-3)
    # the cumulative loss series end at the budget's numbers; the round model's steering
    # budget also holds the inertial speed change at the instantaneous pitch-over kick
    ideal, gravity, drag, steering = (tr[n][-1] for n in LOSS_SERIES)
    assert (ideal, gravity, drag) == pytest.approx((b.ideal, b.gravity, b.drag), rel=1e-12)
    speed = tr["speed"] if model == "round" else tr["V"]
    ends = np.flatnonzero(np.diff(tr.phase)) if model == "round" else []
    kick = sum(speed[e] - speed[e + 1] for e in ends)
    assert steering + kick == pytest.approx(b.steering, rel=1e-12, abs=1e-12)


def test_ideal_delta_v_is_rocket_equation_per_stage():
    """In vacuum (no back-pressure) the ideal term is sum Isp g0 ln(m_ignition / m_burnout)
    over the stages (Tsiolkovsky), to 1e-7 relative."""
    p = problem("flat", two=True)
    tr = simulate(p)
    v = p.vehicle
    expected = 0.0
    for k, s in enumerate(v.stages):
        m_ign = v.mass_at_ignition(k)
        expected += s.isp_vac * G0 * math.log(m_ign / (m_ign - s.propellant_mass))
    assert tr.losses.ideal == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("program", ["pitch_rate", "pitch_table"])
def test_round_pitch_programs_turn_in_the_launch_plane(program):
    """A pitch program on the round Earth turns the thrust from vertical toward the launch
    azimuth as on the flat model: the flight heads east for azimuth 90 deg, and its
    flight-path angle follows the programmed pitch while alpha stays small."""
    p = problem("round")
    g = dataclasses.replace(p.guidance, program=program, pitch_rate=0.5, pitch_duration=20.0,
                            pitch_table=((5.0, 90.0), (25.0, 80.0)))
    tr = simulate(p.replace(guidance=g))
    assert tr.success, tr.message
    k = tr.phase_names.index("pitch_over" if program == "pitch_rate" else "pitch_program")
    end = np.flatnonzero(tr.phase == k)[-1]
    r = np.array([tr[n][end] for n in ("rx", "ry", "rz")])
    v_rel = np.asarray(model_for(p.replace(guidance=g)).air_velocity(
        np.array([tr[n][end] for n in ("rx", "ry", "rz", "vx", "vy", "vz", "m")]))).ravel()
    east = np.array([-r[1], r[0], 0.0]) / np.hypot(r[0], r[1])
    assert v_rel @ east > 0  # turned toward the east
    assert np.degrees(tr["flight_path_angle"][end]) < 89.0


# ---------------------------------------------------------------- events


def _phase_end(tr, name, what):
    """Value of series ``what`` at the last sample of phase ``name``."""
    k = tr.phase_names.index(name)
    return tr[what][np.flatnonzero(tr.phase == k)[-1]]


def _lecture_like(drag_coefficient):
    """100 kg, 1961 N (T/W 2 for g0 = 9.807), Isp 1e7 s, S = 0.1 m^2 (Stengel's example)."""
    earth = Earth(g0=9.807)
    prop = 100.0 * 1961.4 / (1e7 * 9.807)
    s = Stage(dry_mass=100.0 - prop, propellant_mass=prop, thrust_vac=1961.4, isp_vac=1e7,
              reference_area=0.1, drag_coefficient=drag_coefficient)
    return Problem(vehicle=Vehicle((s,)), earth=earth,
                   guidance=Guidance(pitchover_speed=50.0, pitchover_angle=2.0))


def test_event_locator_returns_exact_root():
    """On g(dt) = dt - 0.25 sampled on a grid the locator returns 0.25: the cubic through
    the grid values is exact for a linear g, and an exact hit g = 0 ends the search on the
    root, not on a bracket end."""
    from ascent_opt.simulation.simulate import locate_steps

    def _locate(g_at, ts, g, k):  # each step the locator asks for, evaluated at once
        steps = locate_steps(ts, g, k)
        try:
            dt = next(steps)
            while True:
                dt = steps.send(g_at(dt))
        except StopIteration as done:
            return done.value

    def g_at(dt):
        return dt - 0.25, np.array([[dt]]), np.array([[dt]])

    ts = np.array([-1.0, 0.0, 1.0, 2.0])
    dt, x, q = _locate(g_at, ts, ts - 0.25, 1)
    assert dt == pytest.approx(0.25, abs=1e-12)
    assert x[0] == pytest.approx(0.25, abs=1e-12)

    def g_curved(dt):  # a crossing the cubic guess misses: the iteration must finish it
        return np.expm1(3 * dt) - 1.0, np.array([[dt]]), np.array([[dt]])

    grid = np.array([-1.0, 0.0, 1.0, 2.0])
    dt, x, q = _locate(g_curved, grid, np.expm1(3 * grid) - 1.0, 1)
    assert dt == pytest.approx(np.log(2.0) / 3, rel=1e-9)


PITCHOVER_CASES = [
    pytest.param(lambda: problem("flat"), id="flat"),
    pytest.param(lambda: problem("flat", table=True, back_pressure=True), id="flat-table-bp"),
    pytest.param(lambda: problem("round"), id="round"),
    pytest.param(lambda: problem("round", two=True, table=True), id="round-table"),
    pytest.param(lambda: _lecture_like(0.2), id="lecture-drag"),
    pytest.param(lambda: _lecture_like(0.0), id="lecture-no-drag"),
]


@pytest.mark.parametrize("case", PITCHOVER_CASES)
def test_pitchover_event(case):
    """The vertical rise ends at the ``pitchover`` event, when the air speed crosses
    ``pitchover_speed``: the rise's last sample is at or just past it (the locator returns the
    right end of its bracket; less than one output step of speed beyond), the earlier samples
    are below it, and gamma starts the turn ``pitchover_angle`` off vertical (1e-6 deg).
    The 1e-6 m/s location is asserted by ``test_events_located_to_spec``."""
    p = case()
    tr = simulate(p)
    rise = np.flatnonzero(tr.phase == 0)
    t_po = tr.event_time("pitchover")
    assert tr.phase_names[0] == "vertical_rise" and t_po == tr.time[rise[-1]]
    speed = tr["air_speed"][rise]
    assert speed[-1] >= p.guidance.pitchover_speed > speed[-2]
    assert speed[-1] - p.guidance.pitchover_speed <= speed[-2] - speed[-3]
    if p.model == "flat":  # vertical = 1 holds gamma (round: Coriolis tilts v_rel ~0.1 deg)
        assert np.all(tr["gamma"][rise] == math.pi / 2)
    k = rise[-1] + 1
    assert tr.time[k] == t_po
    assert math.degrees(tr["flight_path_angle"][k]) == pytest.approx(
        90.0 - p.guidance.pitchover_angle, abs=1e-6)


STOP_CASES = [(model, two, stop, po) for model in ("flat", "round") for two in (False, True)
              for stop in (5e3, 40e3, 120e3) for po in (40.0, 60.0)]


def _stop_problem(model, two, stop, po):
    p = problem(model, two=two, table=True, back_pressure=True, stop_altitude=stop)
    return p.replace(guidance=dataclasses.replace(p.guidance, pitchover_speed=po))


@pytest.mark.parametrize("case", STOP_CASES[::5])
def test_stop_altitude_event(case):
    """``stop_altitude`` ends the flight: message, event at the final time, every earlier
    sample below the altitude and the last one at or just past it (within one output step).
    The 1e-3 m location is asserted by ``test_events_located_to_spec``."""
    tr = simulate(_stop_problem(*case))
    stop = case[2]
    assert tr.success is True and tr.message == "reached stop altitude"
    assert tr.event_time("stop_altitude") == tr.time[-1]
    h = tr["altitude"]
    assert np.all(h[:-1] < stop) and h[-1] >= stop
    assert h[-1] - stop <= h[-2] - h[-3]


def test_events_located_to_spec():
    """Over 24 flights (flat/round, 1/2 stages, stop at 5/40/120 km, pitch-over at 40/60
    m/s, C_D table and back-pressure): the pitch-over happens at the pitch-over speed to
    1e-6 m/s and the flight stops at the stop altitude to 1e-3 m; plus two ground impacts
    located to 1e-3 m. (The locator's own tolerance, 1e-10 of the grid step, is ~1e-7 m.)"""
    misses = []
    for case in STOP_CASES:
        tr = simulate(_stop_problem(*case))
        rise_end = np.flatnonzero(tr.phase == 0)[-1]
        dv = tr["air_speed"][rise_end] - case[3]
        dh = tr["altitude"][-1] - case[2]
        if abs(dv) > 1e-6:
            misses.append((case, "pitchover speed", dv))
        if abs(dh) > 1e-3:
            misses.append((case, "stop altitude", dh))
    for model in ("flat", "round"):
        tr = simulate(_falling(model, 30.0))
        if abs(tr["altitude"][-1]) > 1e-3:
            misses.append((model, "ground impact", tr["altitude"][-1]))
    assert not misses, misses


@pytest.mark.parametrize("throttle", [1.0, 0.9])
def test_burnout_staging_and_coast(throttle):
    """Two stages with a 5 s coast: burn-out times are propellant / (throttle mass flow)
    (+ the coast), staging drops exactly the first stage's dry mass, and the coast keeps the
    mass constant for exactly ``coast_after``."""
    p = problem("flat", two=True, table=True, back_pressure=True)
    p = p.replace(guidance=dataclasses.replace(p.guidance, throttle=throttle))
    s1, s2 = p.vehicle.stages
    tr = simulate(p)
    assert tr.message == "burn-out"
    assert tr.phase_names == ("vertical_rise", "gravity_turn", "coast", "gravity_turn")
    assert [e.name for e in tr.events] == ["pitchover", "burnout", "staging", "burnout"]
    t_b1 = s1.propellant_mass / (throttle * s1.thrust_vac / (s1.isp_vac * G0))
    t_b2 = s2.propellant_mass / (throttle * s2.thrust_vac / (s2.isp_vac * G0))
    burnouts = [e.time for e in tr.events if e.name == "burnout"]
    assert burnouts[0] == pytest.approx(t_b1, rel=1e-12)
    assert burnouts[1] == pytest.approx(t_b1 + s1.coast_after + t_b2, rel=1e-12)
    assert tr.event_time("staging") == burnouts[0]
    assert tr.time[-1] == burnouts[1]

    m0 = p.vehicle.liftoff_mass
    m_burnout = _phase_end(tr, "gravity_turn", "m")
    assert m_burnout == pytest.approx(m0 - s1.propellant_mass, rel=1e-9)
    coast = tr.phase == tr.phase_names.index("coast")
    m_coast = tr["m"][coast]
    assert m_burnout - m_coast[0] == pytest.approx(s1.dry_mass, rel=1e-12)
    np.testing.assert_allclose(m_coast, m_coast[0], rtol=1e-14)
    assert tr.time[coast][-1] - tr.time[coast][0] == pytest.approx(s1.coast_after, rel=1e-12)
    assert np.all(tr["throttle"][coast] == 0.0) and np.all(tr["thrust"][coast] == 0.0)
    assert tr["m"][-1] == pytest.approx(s2.dry_mass + p.vehicle.payload_mass, rel=1e-9)
    # the second stage's first point carries the dropped mass and the same time
    k = np.flatnonzero(tr.phase == tr.phase_names.index("gravity_turn"))[-1]
    assert tr.time[k] == tr.time[k + 1] and tr["m"][k] - tr["m"][k + 1] == pytest.approx(
        s1.dry_mass, rel=1e-12)


def _falling(model, kick):
    """T/W 1.2 at lift-off and a ``kick``-deg pitch-over at 20 m/s: it falls back."""
    s = Stage(dry_mass=2e3, propellant_mass=20e3, thrust_vac=1.2 * 22e3 * G0, isp_vac=300.0,
              reference_area=1.0, drag_coefficient=0.3)
    return Problem(vehicle=Vehicle((s,)), model=model,
                   guidance=Guidance(pitchover_speed=20.0, pitchover_angle=kick))


@pytest.mark.parametrize("kick", [30.0, 60.0])
@pytest.mark.parametrize("model", ["flat", "round"])
def test_ground_impact(model, kick):
    """A vehicle that falls back (T/W 1.2, 30 or 60 deg kick at 20 m/s) ends at h = 0 before
    burn-out, descending steeply, with a ``ground_impact`` event and message, unsuccessful;
    the last sample is at or just below the ground, within one output step (1e-3 m: see
    ``test_events_located_to_spec``)."""
    p = _falling(model, kick)
    tr = simulate(p)
    assert tr.success is False
    assert tr.message == f"ground impact at t = {tr.time[-1]:.1f} s"
    assert tr.event_time("ground_impact") == tr.time[-1]
    assert tr.event_time("burnout") is None
    h = tr["altitude"]
    assert h[-1] <= 0.0 < h[-2] and -h[-1] <= h[-3] - h[-2]
    assert tr["flight_path_angle"][-1] < math.radians(-20.0)
    assert tr.time[-1] < p.vehicle.stages[0].burn_time(G0)
    assert h.max() > 50.0


# ---------------------------------------------------------------- the Trajectory object


@pytest.fixture(scope="module")
def two_stage():
    return simulate(problem("flat", two=True, table=True, back_pressure=True))


def test_trajectory_is_immutable(two_stage):
    tr = two_stage
    for name in ("V", "altitude", "dynamic_pressure", "gravity_loss"):
        with pytest.raises(ValueError, match="read-only"):
            tr[name][0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        tr.time[-1] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        tr.phase[0] = 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        tr.message = "changed"
    with pytest.raises(dataclasses.FrozenInstanceError):
        tr.losses.drag = 0.0
    with pytest.raises(KeyError, match="no series 'nope'; available: "):
        tr["nope"]


def test_trajectory_sample(two_stage):
    """``sample`` is linear interpolation in time: exact at grid points, the mean of the two
    neighbours at a midpoint, and linear in between (same as numpy.interp)."""
    tr = two_stage
    k = 37
    assert tr.sample("altitude", tr.time[k]) == tr["altitude"][k]
    mid = 0.5 * (tr.time[k] + tr.time[k + 1])
    assert tr.sample("V", mid) == pytest.approx(0.5 * (tr["V"][k] + tr["V"][k + 1]), rel=1e-14)
    t = np.linspace(1.0, tr.time[-1] - 1.0, 17)
    np.testing.assert_array_equal(tr.sample("m", t), np.interp(t, tr.time, tr["m"]))
    assert tr.sample("m", tr.time[-1]) == tr["m"][-1]


def test_trajectory_summary(two_stage):
    tr = two_stage
    s = tr.summary()
    assert set(s) == {
        "success", "message", "final_time", "final_mass", "final_altitude", "final_speed",
        "final_flight_path_angle", "max_q", "max_q_time", "max_q_altitude", "max_load_factor",
        "max_load_factor_time", "max_axial_load_factor", "losses", "events",
    }
    assert set(s["losses"]) == {"ideal", "gravity", "drag", "steering", "rotation", "achieved",
                                "total_loss"}
    assert s["final_speed"] == tr["V"][-1] and s["final_time"] == tr.time[-1]
    assert s["max_q"] == tr["dynamic_pressure"].max()
    assert s["success"] is True and s["message"] == "burn-out"
    assert [e["name"] for e in s["events"]] == ["pitchover", "burnout", "staging", "burnout"]


def test_drag_series_is_the_drag_force(two_stage):
    """The ``drag`` series is the model output drag (N), C_D(M) q S."""
    tr = two_stage
    p = problem("flat", two=True, table=True, back_pressure=True)
    model = model_for(p)
    x = np.vstack([tr[s.name] for s in model.states])
    u = np.vstack([tr[s.name] for s in model.controls])
    drag = np.asarray(model.f(t=0.0, x=x, u=u, p=stage_parameters(p, 0))["drag"]).ravel()
    first = tr.phase < 2
    np.testing.assert_allclose(tr["drag"][first], drag[first], rtol=1e-9)


# ---------------------------------------------------------------- determinism and processes


def _series_equal(a, b):
    assert a.series.keys() == b.series.keys()
    np.testing.assert_array_equal(a.time, b.time)
    for k in a.series:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert a.losses == b.losses and a.events == b.events and a.phase_names == b.phase_names


def test_no_hidden_state():
    """The same problem simulated twice, with another problem in between, gives bit-identical
    trajectories; so does a pickled and unpickled copy of the problem."""
    p = problem("round", two=True, table=True, back_pressure=True)
    first = simulate(p)
    simulate(problem("flat", program="pitch_table"))
    _series_equal(first, simulate(p))
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q is not p
    _series_equal(first, simulate(q))


POOL_PROBLEMS = [
    problem("flat", two=True, table=True, back_pressure=True),
    problem("flat", two=False, program="pitch_rate"),
    problem("round", two=True, table=True),
    problem("round", two=False, stop_altitude=30e3),
]


def test_process_pool_matches_serial():
    """Four pickled problems run by a 2-worker ProcessPoolExecutor (spawned workers) give the
    same numbers as serial runs, bit for bit."""
    serial = [simulate(p) for p in POOL_PROBLEMS]
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        parallel = list(pool.map(simulate, POOL_PROBLEMS))
    for a, b in zip(serial, parallel, strict=True):
        _series_equal(a, b)


def test_unpickled_trajectory_is_immutable(two_stage):
    tr = pickle.loads(pickle.dumps(two_stage))
    with pytest.raises(ValueError, match="read-only"):
        tr["V"][0] = 1.0


def test_fairing_is_jettisoned_at_its_staging():
    """A 500 kg fairing dropped at the first staging: the mass jump there is the first
    stage's dry mass plus the fairing, and stage 2 ignites at mass_at_ignition(1)."""
    p = problem("flat", two=True)
    v = dataclasses.replace(p.vehicle, fairing_mass=500.0, fairing_stage=0)
    tr = simulate(p.replace(vehicle=v))
    assert v.liftoff_mass == pytest.approx(p.vehicle.liftoff_mass + 500.0)
    t_stage = tr.event_time("staging")
    k = int(np.flatnonzero(tr.time == t_stage)[0])
    assert tr["m"][k] - tr["m"][k + 1] == pytest.approx(v.stages[0].dry_mass + 500.0, abs=1e-6)
    assert tr["m"][k + 1] == pytest.approx(v.mass_at_ignition(1), abs=1e-6)
    with pytest.raises(ProblemError, match="vehicle.fairing_stage = 1: the fairing is dropped"):
        dataclasses.replace(p.vehicle, fairing_mass=500.0, fairing_stage=1)


def test_a_given_guidance_is_flown_as_the_problems_own():
    """``simulate(problem, guidance)`` flies ``guidance`` throughout (its pitch table too),
    as the problem with that guidance would be flown."""
    from ascent_opt.problem import load_problem

    base = load_problem("two_stage")
    steep = Guidance(program="pitch_table", pitch_table=((8.0, 90.0), (30.0, 80.0), (90.0, 60.0)))
    low = Guidance(program="pitch_table", pitch_table=((8.0, 90.0), (30.0, 50.0), (90.0, 10.0)))
    for p in (base, base.replace(guidance=steep)):
        given, own = simulate(p, low), simulate(p.replace(guidance=low))
        np.testing.assert_array_equal(given["altitude"], own["altitude"])
        assert given.message == own.message


def test_a_tilted_tower_start_keeps_its_tilt_through_the_kick():
    """From rest on a tower tilted 86 deg: the rise holds 86 deg and the kick (3.5 deg from
    vertical) does not pitch the flight up to 86.5 deg; tilted 88 deg, it pitches over to
    86.5 deg as from the vertical."""
    import dataclasses

    from ascent_opt import load_problem

    base = load_problem("two_stage")
    kicked = 90.0 - base.guidance.pitchover_angle
    for tilt in (86.0, 88.0):
        tilted = base.replace(initial=dataclasses.replace(base.initial, flight_path_angle=tilt,
                                                          tower_speed=30.0))
        tr = simulate(tilted)
        assert tr.success
        gamma = np.degrees(tr["gamma"])
        assert np.max(gamma) == pytest.approx(tilt, abs=1e-9)
        turn = np.asarray(tr.phase) == tr.phase_names.index("gravity_turn")
        assert gamma[turn][0] == pytest.approx(min(tilt, kicked), abs=1e-9)
