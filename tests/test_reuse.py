"""Build once, solve many: problems of one structure share one parametric NLP and solver
(ascent_opt.nlp.reuse), with the answers of rebuilt solves, their own verdicts and
re-flights, a cache entry per structure, and warm starts that save iterations."""

import dataclasses

import numpy as np
import pytest

from ascent_opt import HermiteSimpson, load_problem, solve
from ascent_opt.nlp.reuse import SolverCache, drag_ratio, structure
from ascent_opt.validation import ProblemError

MESH = HermiteSimpson(40)
TIGHT = {"tol": 1e-10}


@pytest.fixture(scope="module")
def ascent200():
    return load_problem("ascent200")


def with_stage(problem, k=0, **changes):
    stages = list(problem.vehicle.stages)
    stages[k] = dataclasses.replace(stages[k], **changes)
    return problem.replace(vehicle=dataclasses.replace(problem.vehicle, stages=tuple(stages)))


def dispersed(base, factors):
    st = base.vehicle.stages[0]
    return [with_stage(base, thrust_vac=st.thrust_vac * a, isp_vac=st.isp_vac * b,
                       drag_coefficient=st.drag_coefficient * c) for a, b, c in factors]


def assert_same(a, b, rtol=1e-8):
    """The objective and every final state equal to ``rtol`` (of the state's scale)."""
    assert a.converged and b.converged
    assert abs(a.objective - b.objective) <= rtol * abs(a.objective)
    scale = {"V": 7.8e3, "gamma": 1.0, "h": 6.4e5, "range": 6.4e5, "m": a.final["m"]}
    for k, v in a.final.items():
        assert abs(v - b.final[k]) <= rtol * scale.get(k, max(abs(v), 1.0)), k
    assert a.outcome == b.outcome and a.method == b.method


def test_reused_solves_equal_rebuilt_ones(ascent200):
    cases = dispersed(ascent200, [(1.0, 1.0, 1.0), (1.02, 0.995, 1.0), (0.98, 1.008, 1.0),
                                  (1.01, 1.0, 1.07), (0.99, 0.993, 0.92)])
    cache = SolverCache()
    for case in cases:
        # at IPOPT's default tol (1e-8) two solves of one NLP from other starts agree to
        # ~1e-7 in the objective (benchmarks/bench_reuse.py): compare both at 1e-10
        assert_same(solve(case, MESH, ipopt=TIGHT), solve(case, MESH, reuse=cache))
    # the first mesh, the refined one and the refined one's finer mesh (the discretization
    # estimate), each built once; C_D folded into the area. The first case is solved on
    # the given mesh and its refinement, the others start on the refined mesh (same_mesh)
    # and verify there: two reused solves each (the case and its finer mesh)
    assert cache.builds == 3 and len(cache.entries) == 3
    assert cache.hits == 2 * (len(cases) - 1)


def test_two_stage_q_max_is_a_parameter():
    base = load_problem("two_stage")
    cache = SolverCache()
    for q in (60e3, 50e3, 45e3):
        case = base.replace(limits=dataclasses.replace(base.limits, max_dynamic_pressure=q))
        got = solve(case, MESH, reuse=cache)
        assert_same(solve(case, MESH, ipopt=TIGHT), got)
        assert got.resim_max_path_violation <= 0.01
    assert cache.builds == len(cache.entries)
    assert cache.hits >= 2


def test_other_structures_get_their_own_entry(ascent200):
    cache = SolverCache()  # the NLPs alone (not re-flown, so no finer solve either)
    solve(ascent200, MESH, reuse=cache, resimulate=False)
    assert cache.builds == 1
    solve(ascent200, HermiteSimpson(30), reuse=cache, resimulate=False)  # another mesh
    assert cache.builds == 2
    two = load_problem("two_stage")  # another stage count
    solve(two, MESH, reuse=cache, resimulate=False)
    assert cache.builds == 3 and len(cache.entries) == 3
    heavier = with_stage(ascent200, dry_mass=ascent200.vehicle.stages[0].dry_mass + 100.0)
    assert structure(heavier) != structure(ascent200)  # masses are no parameters
    thrust = with_stage(ascent200, thrust_vac=2.0e6)
    assert structure(thrust) == structure(ascent200)
    solve(thrust, MESH, reuse=cache, resimulate=False)
    assert cache.builds == 3 and cache.hits == 1


def test_verdict_and_reflight_are_the_cases_own(ascent200):
    cache = SolverCache(same_mesh=False)  # the case alone verifies on the given mesh
    solve(ascent200, MESH, reuse=cache)
    lower = ascent200.replace(limits=dataclasses.replace(ascent200.limits,
                                                         max_dynamic_pressure=30e3))
    got, rebuilt = solve(lower, MESH, reuse=cache), solve(lower, MESH, ipopt=TIGHT)
    assert cache.hits >= 1
    assert got.problem is lower
    check = [c for c in got.verdict.checks if c.name == "max_dynamic_pressure"]
    assert check and check[0].ok
    assert float(np.max(got.resimulation["dynamic_pressure"])) <= 30e3 * 1.01
    assert float(np.max(rebuilt.resimulation["dynamic_pressure"])) > 29e3  # it is active
    assert_same(rebuilt, got)
    assert got.verdict.checks == rebuilt.verdict.checks or got.outcome == rebuilt.outcome


def test_warm_start_saves_iterations(ascent200):
    cases = dispersed(ascent200, [(1.0, 1.0, 1.0), (1.01, 1.002, 1.03), (0.99, 0.998, 0.97),
                                  (1.015, 0.996, 1.05)])
    counts = {}
    for name, cache in (("guess", SolverCache(warm_start="guess")),
                        ("nearest", SolverCache())):
        counts[name] = sum(solve(c, MESH, reuse=cache).iterations for c in cases[1:])
        assert cache.builds == 3  # the given mesh, its refinement and that one's finer mesh
    assert counts["nearest"] < 0.7 * counts["guess"], counts


def test_frozen_cache_builds_nothing_and_learns_nothing(ascent200):
    cache = SolverCache()
    solve(ascent200, MESH, reuse=cache)
    cache.freeze()
    builds, finished = cache.builds, [len(e.finished) for e in cache.entries.values()]
    case = dispersed(ascent200, [(1.02, 1.0, 1.04)])[0]
    first = solve(case, MESH, reuse=cache)
    assert [len(e.finished) for e in cache.entries.values()] == finished
    assert solve(case, MESH, reuse=cache).objective == first.objective  # order-free
    other = solve(ascent200, HermiteSimpson(30), reuse=cache, refine=False)
    assert cache.builds == builds and cache.misses == 1
    plain = solve(ascent200, HermiteSimpson(30), refine=False)
    assert other.objective == plain.objective and np.array_equal(other.raw["z"], plain.raw["z"])


def test_a_failed_reused_solve_is_a_rebuilt_failure(ascent200):
    cache, short = SolverCache(), {"max_iter": 4}
    solve(ascent200, MESH, reuse=cache, refine=False)
    solve(ascent200, MESH, reuse=cache, refine=False, ipopt=short)  # its structure, cached
    hard = ascent200.replace(limits=dataclasses.replace(ascent200.limits,
                                                        max_dynamic_pressure=20e3))
    got, plain = solve(hard, MESH, reuse=cache, ipopt=short), solve(hard, MESH, ipopt=short)
    assert cache.hits >= 1  # tried on the shared NLP, then solved afresh
    assert not got.converged and got.status == plain.status
    assert got.verdict == plain.verdict and got.diagnosis == plain.diagnosis


def test_drag_ratio_and_bad_reuse():
    assert drag_ratio(0.3, 0.3) == 1.0 and drag_ratio(0.6, 0.3) == pytest.approx(2.0)
    table = ((0.5, 0.2), (1.0, 0.4), (2.0, 0.3))
    assert drag_ratio(tuple((m, 1.5 * c) for m, c in table), table) == pytest.approx(1.5)
    assert drag_ratio(((0.5, 0.2), (1.0, 0.5), (2.0, 0.3)), table) is None
    assert drag_ratio(0.0, 0.3) is None and drag_ratio(0.3, table) is None
    with pytest.raises(ProblemError, match="reuse"):
        solve(load_problem("ascent200"), MESH, reuse="yes")
    with pytest.raises(ValueError, match="warm_start"):
        SolverCache(warm_start="neighbour")


def test_cases_start_on_the_mesh_their_structure_verified_on(ascent200):
    """same_mesh: a neighbour starts on the refined mesh the first case needed, verifies
    there in one solve and ends on the mesh (and answer) a rebuilt solve reaches."""
    first, near = dispersed(ascent200, [(1.0, 1.0, 1.0), (1.01, 1.002, 1.03)])
    cache = SolverCache()
    a = solve(first, MESH, reuse=cache)
    assert a.success and len(a.mesh_history) == 2  # it needed one refinement
    b = solve(near, MESH, reuse=cache)
    rebuilt = solve(near, MESH, ipopt=TIGHT)
    assert b.success and len(b.mesh_history) <= 1 and b.method == a.method  # no refinement
    assert b.method == rebuilt.method
    assert_same(rebuilt, b)
    assert SolverCache(same_mesh=False).mesh_for(first, MESH, "free") is None


def test_a_constant_drag_coefficient_is_a_parameter_even_with_trim(ascent200):
    """A constant C_D is the model parameter drag_factor: C_D dispersions share one NLP,
    also where the NLP reads the trim gimbal angle (no folding into the area there)."""
    limited = ascent200.replace(limits=dataclasses.replace(ascent200.limits,
                                                           max_gimbal_angle=5.0))
    cases = dispersed(limited, [(1.0, 1.0, 1.0), (1.0, 1.0, 1.08), (1.0, 1.0, 0.93)])
    cache = SolverCache(same_mesh=False)
    got = [solve(c, MESH, reuse=cache) for c in cases]
    # one build per mesh (the given one, its refinement and that one's finer mesh of the
    # discretization estimate), every other solve shared
    assert all(g.success for g in got) and len(cache.entries) == cache.builds == 3
    assert cache.hits == 3 * len(cases) - 3
    assert_same(solve(cases[2], MESH, ipopt=TIGHT), got[2])


def test_a_shared_solve_is_planned_for_its_own_numbers():
    """Thrust is an NLP parameter, so cases of one structure have other burn durations:
    a shared solve's plan is the case's (delta3's phases burn for fixed durations)."""
    from ascent_opt.phases import plan_phases

    base = load_problem("delta3")
    case = with_stage(base, thrust_vac=base.vehicle.stages[0].thrust_vac * 1.01)
    cache = SolverCache()
    solve(base, refine=False, reuse=cache)
    shared = solve(case, refine=False, reuse=cache)
    assert cache.hits == 2 and shared.converged  # the case and its finer mesh
    own = [p.duration for p in plan_phases(case, shared.steering)]
    assert [p.duration for p in shared.plan] == own
    assert own[0] != plan_phases(base, shared.steering)[0].duration


def test_a_shared_solve_pickles_without_its_cache(ascent200):
    """A Solution from a shared NLP travels between processes (a process pool returns it)
    and keeps no reference to the cache's NLPs and solvers."""
    import pickle

    cache = SolverCache()
    solve(ascent200, MESH, refine=False, reuse=cache)
    case = with_stage(ascent200, isp_vac=ascent200.vehicle.stages[0].isp_vac * 1.01)
    shared = solve(case, MESH, refine=False, reuse=cache)
    assert cache.hits == 1
    restored = pickle.loads(pickle.dumps(shared))
    assert restored.objective == shared.objective
    assert not any(isinstance(v, SolverCache) for v in vars(shared.raw["parametric"]).values())
