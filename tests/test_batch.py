"""Batch simulation of open-loop dispersions (simulation.batch) against simulate, flight by
flight: final state and time, max q and load factor, losses, outcome and events."""

import dataclasses

import numpy as np
import pytest

from ascent_opt import load_problem, simulate
from ascent_opt.simulation.batch import simulate_batch
from ascent_opt.validation import ProblemError

KEYS = ("final_time", "final_mass", "final_altitude", "final_speed", "max_q", "max_q_time",
        "max_load_factor", "max_load_factor_time")


def dispersed(problem, n, seed, cd=False):
    """``n`` copies of ``problem`` with thrust, Isp, masses, pitch-over speed and angle
    (and, with ``cd``, the drag coefficient) dispersed by a few percent."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        stages = []
        for s in problem.vehicle.stages:
            k = rng.uniform(0.9, 1.1)
            drag = (s.drag_coefficient * k if np.isscalar(s.drag_coefficient)
                    else tuple((m, c * k) for m, c in s.drag_coefficient)) if cd else None
            stages.append(dataclasses.replace(
                s, thrust_vac=s.thrust_vac * rng.uniform(0.98, 1.02),
                thrust_sl=None if s.thrust_sl is None else s.thrust_sl * rng.uniform(0.97, 1.0),
                isp_vac=s.isp_vac * rng.uniform(0.99, 1.01),
                dry_mass=s.dry_mass * rng.uniform(0.97, 1.03),
                propellant_mass=s.propellant_mass * rng.uniform(0.99, 1.01),
                drag_coefficient=s.drag_coefficient if drag is None else drag))
        g = dataclasses.replace(
            problem.guidance,
            pitchover_speed=problem.guidance.pitchover_speed * rng.uniform(0.95, 1.05),
            pitchover_angle=problem.guidance.pitchover_angle * rng.uniform(0.95, 1.05))
        out.append(problem.replace(
            vehicle=dataclasses.replace(problem.vehicle, stages=tuple(stages)), guidance=g))
    return out


def assert_agrees(problems, result, rtol=1e-9):
    assert len(result) == len(problems)
    for i, p in enumerate(problems):
        tr = simulate(p)
        s, b = tr.summary(), result.summary(i)
        assert b["success"] == s["success"] and b["message"] == s["message"], i
        assert [e["name"] for e in b["events"]] == [e["name"] for e in s["events"]]
        np.testing.assert_allclose([e["time"] for e in b["events"]],
                                   [e["time"] for e in s["events"]], rtol=rtol)
        for k in KEYS:
            assert b[k] == pytest.approx(s[k], rel=rtol), (i, k, b[k], s[k])
        x = np.array([tr[n][-1] for n in result.state_names])
        np.testing.assert_allclose(result.final_state[i], x, rtol=rtol, atol=1e-9)
        np.testing.assert_allclose(list(b["losses"].values()),
                                   [tr[n][-1] for n in b["losses"]], rtol=rtol, atol=1e-9)
    assert not result.alone.any()


def test_two_stage_dispersions_fly_as_simulate_does():
    problems = dispersed(load_problem("two_stage"), 6, 1)
    result = simulate_batch(problems, jit=False)
    assert_agrees(problems, result, rtol=0)  # the same integrations: bit for bit
    assert result.success.all()


def test_worker_processes_and_chunks_give_the_same_numbers():
    """70 flights: a full mapped chunk and a padded one; flown here and on 2 processes."""
    from ascent_opt.simulation.batch import CHUNK

    problems = dispersed(load_problem("two_stage"), CHUNK + 6, 7)
    here = simulate_batch(problems, jit=False)
    shared = simulate_batch(problems, jit=False, workers=2)
    assert_agrees(problems, here, rtol=0)
    for field in ("final_state", "final_time", "max_q", "max_q_time", "max_load_factor",
                  "losses", "success"):
        np.testing.assert_array_equal(getattr(shared, field), getattr(here, field))
    assert shared.messages == here.messages and shared.events == here.events


def test_a_share_whose_process_dies_is_flown_here(monkeypatch):
    import os

    from ascent_opt.forking import fork_context
    from ascent_opt.simulation import batch

    if fork_context() is None:
        pytest.skip("worker processes are forked on Linux only")
    problems = dispersed(load_problem("two_stage"), 5, 8)
    monkeypatch.setattr(batch._Share, "_main", staticmethod(lambda conn, *args: os._exit(3)))
    assert_agrees(problems, simulate_batch(problems, jit=False, workers=2), rtol=0)
    with pytest.raises(ProblemError, match="workers = 0"):
        simulate_batch(problems, workers=0)


def test_workers_where_forking_is_unsafe_fly_here_and_say_so():
    import threading

    problems = dispersed(load_problem("two_stage"), 3, 9)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        with pytest.warns(RuntimeWarning, match="flown in this process"):
            result = simulate_batch(problems, jit=False, workers=2)
    finally:
        stop.set()
        other.join()
    assert_agrees(problems, result, rtol=0)


def test_compiled_model_gives_the_same_numbers():
    problems = dispersed(load_problem("two_stage"), 3, 2)
    a = simulate_batch(problems, jit=False)
    b = simulate_batch(problems * 6, jit=True)  # 18 flights of one model: compiled
    np.testing.assert_array_equal(np.tile(a.final_state, (6, 1)), b.final_state)
    np.testing.assert_array_equal(np.tile(a.max_q, 6), b.max_q)


def test_drag_coefficient_dispersions():
    """By model: exact. Folded into the reference area (a constant C_D, ascent200, and a
    scaled C_D(Mach) table, two_stage): equal to rounding, so CVODES's steps may differ
    and the results agree to the integration tolerance."""
    problems = dispersed(load_problem("ascent200"), 3, 3, cd=True)
    assert_agrees(problems, simulate_batch(problems, jit=False), rtol=0)
    assert_agrees(problems, simulate_batch(problems, jit=False, fold_drag=True), rtol=1e-7)
    problems = dispersed(load_problem("two_stage"), 3, 4, cd=True)
    assert_agrees(problems, simulate_batch(problems, jit=False, fold_drag=True), rtol=1e-7)


def test_ground_impact_and_success_in_one_batch():
    base = load_problem("ascent200")
    dive = base.replace(guidance=dataclasses.replace(base.guidance, pitchover_speed=50.0))
    problems = [base, dive, base]
    result = simulate_batch(problems, jit=False)
    assert list(result.success) == [True, False, True]
    assert result.messages[1].startswith("ground impact")
    assert_agrees(problems, result, rtol=0)


@pytest.mark.parametrize("name", ["delta3", "two_stage_leo"])
def test_round_earth_dispersions(name):
    problems = dispersed(load_problem(name), 2, 5)
    assert_agrees(problems, simulate_batch(problems, jit=False, workers=2))


def test_series_are_the_trajectory_samples():
    problems = dispersed(load_problem("two_stage"), 2, 6)
    result = simulate_batch(problems, jit=False, series=True)
    for p, s in zip(problems, result.series, strict=True):
        tr = simulate(p)
        np.testing.assert_array_equal(s["time"], tr.time)
        np.testing.assert_array_equal(s["dynamic_pressure"], tr["dynamic_pressure"])
        np.testing.assert_array_equal(s["drag_loss"], tr["drag_loss"])
        np.testing.assert_array_equal(s["phase"], tr.phase)


def test_mismatched_structure_is_named():
    base = load_problem("two_stage")
    other = base.replace(guidance=dataclasses.replace(base.guidance, program="vertical"))
    with pytest.raises(ProblemError, match=r"problems\[1\] guidance.program = 'vertical'"):
        simulate_batch([base, other])
    with pytest.raises(ProblemError, match=r"problems\[1\] model"):
        simulate_batch([base, load_problem("delta3")])
    with pytest.raises(ProblemError, match="empty"):
        simulate_batch([])
    with pytest.raises(ProblemError, match=r"problems\[0\].*must be a Problem"):
        simulate_batch(["two_stage"])


@pytest.mark.parametrize("guidance", [
    {"program": "pitch_rate", "pitchover_speed": 60.0, "pitch_rate": 0.6, "pitch_duration": 12.0},
    {"program": "pitch_table", "pitch_table": ((8.0, 90.0), (30.0, 70.0), (90.0, 40.0))},
])
def test_pitch_programs_fly_as_simulate_flies_them(guidance):
    """The batch flies the simulator's own stage logic, pitch programs included."""
    from ascent_opt import Guidance

    base = load_problem("two_stage")
    base = base.replace(guidance=Guidance(**guidance))
    problems = [base, base.replace(vehicle=dataclasses.replace(base.vehicle,
                                                               payload_mass=2500.0))]
    assert_agrees(problems, simulate_batch(problems, jit=False))


def _batch_in_a_daemon(problems, queue):
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate_batch(problems, jit=False, workers=2)
    queue.put(([result.summary(i)["final_speed"] for i in range(len(problems))],
               [str(w.message) for w in caught]))


def test_workers_in_a_daemonic_process_fly_here_and_say_so():
    """A study's worker (daemonic) may not start processes: the batch flies its flights
    itself with a warning instead of failing every flight."""
    import multiprocessing

    problems = dispersed(load_problem("two_stage"), 3, 11)
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_batch_in_a_daemon, args=(problems, queue), daemon=True)
    proc.start()
    speeds, warned = queue.get(timeout=120)
    proc.join()
    assert speeds == [simulate(p).summary()["final_speed"] for p in problems]
    assert any("may start processes" in w for w in warned)
