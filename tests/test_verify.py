"""A success is a verified answer: every solve's verdict comes from its independent CVODES
re-flight, and nothing is called a success that the re-flight does not bear out.

The re-flight checks here are written out independently of :mod:`ascent_opt.nlp.verify`
(straight from the re-flown series, the problem's limits and targets, and the orbit
elements), so a bug in the verdict cannot hide a false success.
"""

import dataclasses
import math

import numpy as np
import pytest

from ascent_opt import HermiteSimpson, Radau, Trapezoidal, load_problem, solve
from ascent_opt.models.orbit import elements_from_state
from ascent_opt.nlp.refine import interval_errors
from ascent_opt.nlp.verify import OUTCOMES
from ascent_opt.problem import Verification, bundled_problems
from ascent_opt.validation import ProblemError

TOL = Verification()  # the documented defaults: 1 %, 0.1 %, 0.1 deg


def reflown_misses(sol):
    """Path-limit excesses and target misses of the re-flight, computed from scratch:
    ``{name: miss / allowed}`` (above 1: outside the tolerance)."""
    p, tr, tol = sol.problem, sol.resimulation, sol.problem.verification
    out = {}
    for field, series, two_sided in (("max_dynamic_pressure", "dynamic_pressure", False),
                                     ("max_load_factor", "load_factor", False),
                                     ("max_axial_load_factor", "load_factor_axial", False),
                                     ("max_q_alpha", "q_alpha", True)):
        limit = getattr(p.limits, field) * (math.pi / 180 if field == "max_q_alpha" else 1.0)
        if math.isfinite(limit):
            x = np.abs(tr[series]) if two_sided else tr[series]
            out[field] = max(np.max(x) / limit - 1.0, 0.0) / tol.path_limit
    tg, R = p.target, p.earth.radius
    vc = math.sqrt(p.earth.mu / R)

    def miss(name, value, allowed):
        want = getattr(tg, name)
        if want is not None:
            lo, hi = (want, want) if np.isscalar(want) else want
            out[name] = max(lo - value, value - hi, 0.0) / allowed

    def rel(name, floor):
        want = getattr(tg, name)
        return tol.target * max(np.max(np.abs(want)), floor) if want is not None else 1.0

    if p.model == "flat":
        miss("altitude", tr["h"][-1], rel("altitude", 1e-2 * R))
        miss("speed", tr["V"][-1], rel("speed", 1e-2 * vc))
        miss("flight_path_angle", math.degrees(tr["gamma"][-1]), tol.angle)
        miss("vx", tr["V"][-1] * math.cos(tr["gamma"][-1]), rel("vx", 1e-2 * vc))
        miss("vy", tr["V"][-1] * math.sin(tr["gamma"][-1]), rel("vy", 1e-2 * vc))
    elif p.model == "cartesian":
        miss("altitude", tr["y"][-1], rel("altitude", 1e-2 * R))
        miss("vx", tr["vx"][-1], rel("vx", 1e-2 * vc))
        miss("vy", tr["vy"][-1], rel("vy", 1e-2 * vc))
        miss("speed", math.hypot(tr["vx"][-1], tr["vy"][-1]), rel("speed", 1e-2 * vc))
    else:
        r = np.array([tr[n][-1] for n in ("rx", "ry", "rz")])
        v = np.array([tr[n][-1] for n in ("vx", "vy", "vz")])
        el = elements_from_state(r, v, p.earth.mu)
        a, e = el["a"], el["e"]
        miss("inclination", math.degrees(el["i"]), tol.angle)
        miss("perigee_altitude", a * (1 - e) - R, rel("perigee_altitude", 1e-2 * R))
        miss("apogee_altitude", a * (1 + e) - R, rel("apogee_altitude", 1e-2 * R))
        miss("altitude", np.linalg.norm(r) - R, rel("altitude", 1e-2 * R))
    return out


def assert_no_false_success(sol):
    assert sol.outcome in OUTCOMES
    assert sol.success == (sol.outcome == "verified")
    if sol.success:
        worst = reflown_misses(sol)
        assert all(m <= 1.0 + 1e-9 for m in worst.values()), worst
        assert sol.resim_max_path_violation <= sol.problem.verification.path_limit
        veh = sol.problem.vehicle
        assert all(d <= 1e-6 * veh.mass_at_ignition(ph.stage)
                   for d, ph in zip(mass_deficits(sol), sol.plan, strict=True))
    if sol.outcome == "inaccurate":
        assert sol.converged and sol.verdict.reasons
    if sol.outcome == "failed":
        assert not sol.converged and sol.verdict.reasons[0].startswith("IPOPT ")


@pytest.mark.parametrize("name", bundled_problems())
def test_every_bundled_problem_is_verified_at_its_defaults(name):
    sol = solve(load_problem(name))
    assert sol.success, sol.verdict.text()
    assert sol.outcome == "verified"
    assert_no_false_success(sol)
    assert sol.summary()["outcome"] == "verified"


def tight_q(problem, factor=0.5):
    lim = problem.limits
    return problem.replace(limits=dataclasses.replace(
        lim, max_dynamic_pressure=lim.max_dynamic_pressure * factor))


SWEEP = [
    ("ascent200", HermiteSimpson(2)), ("ascent200", HermiteSimpson(5)),
    ("ascent200", Trapezoidal(5)), ("ascent200", Trapezoidal(10)), ("ascent200", Radau(1, 3)),
    ("ascent200", Radau(2, 4)), ("goddard_cops", HermiteSimpson(3)),
    ("goddard_cops", Trapezoidal(8)), ("goddard_cops", Radau(1, 2)),
    ("goddard_cops", Radau(2, 4)), ("two_stage", HermiteSimpson(4)),
    ("two_stage", Trapezoidal(6)), ("lecture_drag_tw3", HermiteSimpson(2)),
    ("lecture_gravity_drag", Trapezoidal(5)), ("delta3", Radau(1, 2)), ("delta3", Radau(2, 3)),
]


@pytest.mark.parametrize("refine", [False, True], ids=["single mesh", "refined"])
@pytest.mark.parametrize("name, method", SWEEP, ids=[f"{n}-{m!r}" for n, m in SWEEP])
def test_coarse_meshes_never_report_a_false_success(name, method, refine):
    """Measured (single mesh): all inaccurate but delta3 Radau(1, 2) and Radau(2, 3), which
    the refinement then verifies, and goddard Radau(1, 2); refined, ascent200 stays
    inaccurate from these meshes (the near-vertical start of the polar model), goddard
    HS(3) and Trapezoidal(8) verify."""
    sol = solve(load_problem(name), method, refine=refine)
    assert_no_false_success(sol)


@pytest.mark.parametrize("name", ["ascent200", "two_stage", "two_stage_leo"])
def test_halved_q_limit_never_reports_a_false_success(name):
    sol = solve(tight_q(load_problem(name)))
    assert_no_false_success(sol)


def test_tight_q_on_the_round_earth_is_inaccurate_and_says_why():
    """two_stage_leo with q <= 20 kPa on its default mesh: IPOPT converges, but the thrust
    direction chatters on the q arc and the re-flight breaks the limit (measured +12.9 %,
    apogee 260 km for 200 km)."""
    sol = solve(tight_q(load_problem("two_stage_leo"), 20e3 / 45e3), refine=False)
    assert sol.converged and sol.status == "Solve_Succeeded"
    assert sol.outcome == "inaccurate" and not sol.success
    text = sol.verdict.text()
    assert "re-flown q exceeds max_dynamic_pressure by" in text
    assert "apogee altitude misses target.apogee_altitude" in text
    misses = reflown_misses(sol)
    assert misses["max_dynamic_pressure"] == pytest.approx(12.85, abs=0.3)  # % (README)
    assert misses["apogee_altitude"] > 10
    doc = sol.summary()
    assert doc["success"] is False and doc["outcome"] == "inaccurate"
    assert any(not c["ok"] and c["name"] == "max_dynamic_pressure" for c in doc["checks"])


def test_stalled_refinement_says_so_and_keeps_its_best_pass():
    """Goddard on Radau(8, 4): the throttle polynomial through the singular arc re-flies
    badly however fine the mesh; the refinement stops and says why."""
    sol = solve(load_problem("goddard_cops"), Radau(8, 4))
    assert not sol.success and sol.outcome == "inaccurate"
    assert "stalled" in sol.refinement or "budget" in sol.refinement
    assert sol.refinement in sol.verdict.reasons
    nodes = [h[0] for h in sol.mesh_history]
    assert nodes == sorted(nodes) and len(nodes) >= 3
    assert sol.verdict.worst() == pytest.approx(min(h[2] for h in sol.mesh_history))


def test_error_estimate_bounds_the_reflight_miss_as_the_mesh_is_refined():
    """Goddard (bang, singular arc, coast) on Hermite-Simpson: the interval error estimates,
    flown with the solution's own control interpolant (so they see the throttle switches
    as the re-flight does), add up to more than the re-flight's final-altitude miss, and
    both fall with the mesh. Measured (relative to the altitude gained): estimate
    1.3e-3 / 9.1e-5 / 8.0e-6, re-flight miss 6.6e-5 / 2.0e-5 / 1.4e-6 on 10 / 20 / 40."""
    problem = load_problem("goddard_cops")
    estimate, miss = [], []
    for n in (10, 20, 40):
        sol = solve(problem, HermiteSimpson(n), refine=False)
        assert sol.converged
        tr = sol.resimulation
        gain = np.ptp(tr["h"])
        estimate.append(sum(float(e.sum()) for e in interval_errors(sol)))
        miss.append(abs(tr["h"][-1] - sol.final["h"]) / gain)
    assert all(m <= e for m, e in zip(miss, estimate, strict=True))
    assert estimate[0] > 3 * estimate[1] > 9 * estimate[2]
    assert miss[0] > 3 * miss[2]


def test_looser_tolerances_per_problem_change_the_verdict():
    """The same converged solve is inaccurate at the defaults and verified when the problem
    allows a 1 % target miss ([verification] in the problem file)."""
    problem = load_problem("ascent200")
    strict = solve(problem, HermiteSimpson(100, midpoint_controls=True), refine=False)
    assert strict.outcome == "inaccurate"  # measured: altitude 250 m off of 200 km
    loose = solve(problem.replace(verification=Verification(target=1e-2)),
                  HermiteSimpson(100, midpoint_controls=True), refine=False)
    assert loose.outcome == "verified"
    assert loose.objective == pytest.approx(strict.objective, rel=1e-12)


def test_acceptable_level_counts_only_if_verified():
    """IPOPT's Solved_To_Acceptable_Level is converged, and a success only if verified."""
    sol = solve(load_problem("goddard_cops"), HermiteSimpson(40), refine=False,
                ipopt={"tol": 1e-30, "acceptable_tol": 1e-4, "acceptable_iter": 2,
                       "max_iter": 200})
    assert sol.status == "Solved_To_Acceptable_Level"
    assert sol.converged
    assert sol.outcome in ("verified", "inaccurate")
    assert_no_false_success(sol)


def test_unverified_without_a_reflight_is_not_a_success():
    sol = solve(load_problem("goddard_cops"), HermiteSimpson(20), resimulate=False)
    assert sol.converged and not sol.success and sol.outcome == "unverified"


def test_failed_round_earth_solve_stays_a_failure():
    """Today's continuation turned this into a ProblemError about the steering mode."""
    sol = solve(load_problem("delta3"), ipopt={"max_iter": 5})
    assert sol.outcome == "failed" and not sol.converged
    assert sol.verdict.reasons[0] == "IPOPT Maximum_Iterations_Exceeded"
    assert len(sol.verdict.reasons) >= 2  # the diagnosis, or that nothing is violated


def test_solution_arrays_are_read_only_and_summary_is_a_copy():
    sol = solve(load_problem("goddard_cops"), HermiteSimpson(20))
    ph = sol.phases[0]
    for a in (ph.time, ph.states["h"], ph.controls["throttle"], ph.outputs["dynamic_pressure"],
              sol.raw["z"]):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 1.0
    doc = sol.summary()
    doc["resim_final_error"]["h"] = 99.0
    doc["losses"]["ideal"] = -1.0
    assert sol.resim_final_error["h"] != 99.0 and sol.losses.ideal != -1.0


@pytest.mark.parametrize("kwargs, match", [
    ({"method": "hs"}, "method = 'hs'"),
    ({"method": [HermiteSimpson(10), 3]}, "method = 3"),
    ({"steering": "sideways"}, "steering = 'sideways'"),
    ({"continuation": "sometimes"}, "continuation = 'sometimes'"),
    ({"mesh_tolerance": -1e-6}, "mesh_tolerance = -1e-06"),
    ({"ipopt": {"tool": 1e-8}}, "ipopt option tool = 1e-08: not an IPOPT option"),
    ({"ipopt": {"mu_strategy": "fast"}}, "mu_strategy = 'fast': not a valid setting; "
     "valid: monotone, adaptive"),
    ({"ipopt": {"max_iter": -3}}, "max_iter = -3: out of range"),
    ({"ipopt": {"tol": "small"}}, "tol = 'small': wrong type"),
    ({"ipopt": ["tol", 1e-8]}, "ipopt = "),
])
def test_solve_refuses_bad_arguments_by_name(kwargs, match, capfd):
    with pytest.raises(ProblemError, match=match.replace("(", r"\(").replace(")", r"\)")):
        solve(load_problem("goddard_cops"), **kwargs)
    out, _ = capfd.readouterr()
    assert "Valid Settings" not in out and "###" not in out  # not IPOPT's manual page


def test_every_path_limit_is_checked_on_the_reflight():
    """q alpha (constrained by the NLP) and the angle of attack (on the round Earth not an
    NLP constraint) are both checked between nodes. Measured: ascent200 with q alpha <=
    2000 Pa rad (114592 Pa deg, the unit of the limit) re-flies to 1915 Pa rad, verified;
    delta3 with alpha <= 10 deg re-flies to 24.8 deg just after lift-off, inaccurate."""
    p = load_problem("ascent200")
    limit = 2000.0 * 180.0 / math.pi  # Pa deg
    sol = solve(p.replace(limits=dataclasses.replace(p.limits, max_q_alpha=limit)))
    assert sol.success
    assert np.max(np.abs(sol.resimulation["q_alpha"])) <= 2000.0 * 1.01
    assert "max_q_alpha" in [c.name for c in sol.verdict.checks]
    p = load_problem("delta3")
    sol = solve(p.replace(limits=dataclasses.replace(p.limits, max_angle_of_attack=10.0)),
                refine=False)
    assert sol.outcome == "inaccurate"
    assert "re-flown angle of attack exceeds max_angle_of_attack by" in sol.verdict.text()


def test_a_reflight_the_integrator_cannot_fly_is_inaccurate_not_an_exception(monkeypatch):
    from ascent_opt.simulation import reflight
    from ascent_opt.simulation.simulate import SimulationError

    def fails(solution):
        raise SimulationError("integrator failed in phase burn at t = 1.0 s: "
                              "CV_TOO_MUCH_WORK")

    monkeypatch.setattr(reflight, "fly_controls", fails)
    sol = solve(load_problem("goddard_cops"), HermiteSimpson(20))
    assert sol.converged and sol.outcome == "inaccurate" and sol.resimulation is None
    assert sol.verdict.reasons == ("the re-flight failed: integrator failed in phase burn at "
                                   "t = 1.0 s: CV_TOO_MUCH_WORK",)
    assert sol.summary()["outcome"] == "inaccurate"


def test_an_unmet_mesh_tolerance_is_no_verified_answer():
    """A mesh tolerance the refinement budget cannot reach: the re-flight meets every
    target, but the accuracy asked for is not there, so the answer is inaccurate, says so,
    and is the pass with the smallest error estimate."""
    sol = solve(load_problem("goddard_cops"), HermiteSimpson(10), mesh_tolerance=1e-12)
    assert sol.converged and not sol.success and sol.outcome == "inaccurate"
    assert any("above mesh_tolerance 1e-12" in r for r in sol.verdict.reasons)
    errors = [h[1] for h in sol.mesh_history]
    assert max(sol.mesh_errors) == pytest.approx(min(errors), rel=1e-12)
    met = solve(load_problem("goddard_cops"), HermiteSimpson(10), mesh_tolerance=1e-6)
    assert met.success and max(met.mesh_errors) <= 1e-6


def mass_deficits(sol):
    """Per phase of the re-flight, how far (kg) its mass falls below the burn-out mass of
    the phase's stage (dry mass, stages above, payload, fairing), written out from the
    vehicle's numbers: positive where it burns propellant that is not there."""
    veh, tr = sol.problem.vehicle, sol.resimulation
    out = []
    for i, ph in enumerate(sol.plan):
        k = ph.stage
        carried = sum(s.dry_mass + s.propellant_mass for s in veh.stages[k + 1:])
        fairing = veh.fairing_mass if k <= veh.fairing_stage else 0.0
        floor = veh.stages[k].dry_mass + carried + veh.payload_mass + fairing
        out.append(floor - float(np.min(tr["m"][tr.phase == i])))
    return out


def test_a_reflight_burning_propellant_it_has_not_is_inaccurate():
    """ascent200 on Hermite-Simpson with free midpoint controls, 20 intervals, one mesh:
    every target and limit is met, but the re-flown stage ends 13.3 kg (measured) below
    its 12 t dry mass: a miss, whatever the other checks say."""
    sol = solve(load_problem("ascent200"), HermiteSimpson(20, midpoint_controls=True),
                refine=False)
    assert sol.converged
    deficit = mass_deficits(sol)[0]
    assert deficit == pytest.approx(13.3, abs=0.5)
    assert sol.problem.vehicle.stages[0].dry_mass - sol.resimulation["m"][-1] == \
        pytest.approx(deficit, abs=1e-6)
    check = {c.name: c for c in sol.verdict.checks}["propellant"]
    assert not check.ok and check.unit == "kg"
    assert check.miss == pytest.approx(deficit, rel=1e-9)
    assert sol.outcome == "inaccurate" and not sol.success
    assert any("13.3 kg below the burn-out mass of stage1" in r for r in sol.verdict.reasons)


@pytest.mark.parametrize("name", ["ascent200", "two_stage", "delta3"])
def test_verified_bundled_solves_keep_their_propellant(name):
    """Each stage's re-flown mass stays above its burn-out mass (within 1e-6 of its mass
    at ignition, the stated floor) and the propellant check says so."""
    sol = solve(load_problem(name))
    assert sol.success
    veh = sol.problem.vehicle
    floors = [1e-6 * veh.mass_at_ignition(ph.stage) for ph in sol.plan]
    assert all(d <= f for d, f in zip(mass_deficits(sol), floors, strict=True))
    check = {c.name: c for c in sol.verdict.checks}["propellant"]
    assert check.ok


#: COPS 3.0 (Dolan, More, Munson 2004), Goddard rocket: h(T) = 1.01283 from h(0) = 1, the
#: gain goddard_cops maximizes.
GODDARD_GAIN = 0.01283


def test_a_coarse_mesh_whose_reflight_agrees_is_not_verified_without_its_discretization():
    """Goddard on HermiteSimpson(8), one mesh: the re-flight agrees with the NLP (every
    re-flight check passes) but the NLP's optimum is 1.3 % below COPS's; the solve on the
    mesh twice as fine moves it by 1.24 % (measured), over the 0.1 % objective tolerance:
    inaccurate, and the check says how the error was estimated."""
    sol = solve(load_problem("goddard_cops"), HermiteSimpson(8), refine=False)
    actual = abs(sol.objective - GODDARD_GAIN) / GODDARD_GAIN
    assert actual > 1e-2
    checks = {c.name: c for c in sol.verdict.checks}
    assert all(c.ok for name, c in checks.items() if name != "objective discretization")
    check = checks["objective discretization"]
    assert not check.ok and sol.outcome == "inaccurate"
    assert check.method.startswith("finer mesh: every interval split in two")
    assert sol.finer.method == (HermiteSimpson(16),)
    assert check.miss / 100 == pytest.approx(
        abs(sol.finer.objective - sol.objective) / abs(sol.objective), rel=1e-9)
    assert 0.5 * actual < check.miss / 100 < 2 * actual
    assert sol.method == (HermiteSimpson(8),)  # refine=False keeps the given mesh


def test_refinement_goes_on_until_the_objective_is_accurate():
    """Goddard from HermiteSimpson(2): the refinement verified it 1.35 % below COPS's
    optimum (the re-flight agreed with a coarse NLP); the discretization estimate keeps
    it refining, to within 0.1 % of h(T) - 1 = 0.01283, with the estimate and its method
    in the summary and the CLI's text."""
    from ascent_opt.cli import format_solution, result_document

    problem = load_problem("goddard_cops")
    sol = solve(problem, HermiteSimpson(2))
    assert sol.success
    assert abs(sol.objective - GODDARD_GAIN) <= 1e-3 * GODDARD_GAIN
    check = next(c for c in sol.summary()["checks"] if c["name"] == "objective discretization")
    assert check["ok"] and check["miss"] <= check["allowed"] == pytest.approx(0.1)
    assert check["method"].startswith("finer mesh")
    text = format_solution(result_document(problem, sol))
    assert "discretization: objective discretization error estimate" in text
    assert "on a mesh twice as fine" in text
