"""Multi-stage ascent to orbit on the round rotating Earth: Delta III and a LEO launcher.

Delta III: Benson; Betts, *Practical Methods for Optimal Control*, 2nd ed. (2010),
Example 6.15 (also the GPOPS-II launch example): final mass 7529.712 kg, final time
924.139 s (yapss: 7529.712287 kg).
"""

import json
import math

import numpy as np
import pytest

from ascent_opt import HermiteSimpson, Radau, load_problem, solve
from ascent_opt.cli import main
from ascent_opt.models.orbit import elements_from_state

REFERENCE_MASS = 7529.712  # kg, Betts 2010 Ex. 6.15
REFERENCE_TIME = 924.139  # s


@pytest.fixture(scope="module")
def delta3():
    problem = load_problem("delta3")
    return problem, solve(problem, Radau(5, 5))


def _elements(problem, states):
    r = np.array([states[n] for n in ("rx", "ry", "rz")])
    v = np.array([states[n] for n in ("vx", "vy", "vz")])
    return elements_from_state(r, v, problem.earth.mu)


def test_delta3_reproduces_the_published_optimum(delta3):
    problem, sol = delta3
    assert sol.success and sol.status == "Solve_Succeeded"
    assert sol.objective == pytest.approx(REFERENCE_MASS, abs=0.05)
    assert sol.final_time == pytest.approx(REFERENCE_TIME, abs=0.05)
    # four phases, staging at the published times
    ends = [float(ph.time[-1]) for ph in sol.phases]
    np.testing.assert_allclose(ends[:3], [75.2, 150.4, 261.0], atol=1e-9)


def test_delta3_reaches_the_target_orbit_collocated_and_reflown(delta3):
    problem, sol = delta3
    tg = problem.target
    el = _elements(problem, sol.final)
    assert el["a"] == pytest.approx(tg.semi_major_axis, rel=1e-9)
    assert el["e"] == pytest.approx(tg.eccentricity, abs=1e-9)
    for key, ref in (("i", tg.inclination), ("raan", tg.raan),
                     ("argp", tg.argument_of_perigee)):
        assert math.degrees(el[key]) == pytest.approx(ref, abs=1e-7)
    tr = sol.resimulation  # CVODES, the optimal controls, from the pad
    el_r = _elements(problem, {n: tr[n][-1] for n in ("rx", "ry", "rz", "vx", "vy", "vz")})
    errors = {"a (m)": el_r["a"] - tg.semi_major_axis, "e": el_r["e"] - tg.eccentricity,
              "i (deg)": math.degrees(el_r["i"]) - tg.inclination,
              "raan (deg)": math.degrees(el_r["raan"]) - tg.raan,
              "argp (deg)": math.degrees(el_r["argp"]) - tg.argument_of_perigee}
    print("re-flown element errors:", errors)
    assert abs(errors["a (m)"]) < 500.0
    assert abs(errors["e"]) < 1e-5
    assert max(abs(errors[k]) for k in ("i (deg)", "raan (deg)", "argp (deg)")) < 1e-3
    assert abs(sol.resim_final_error["m"]) < 1e-3


def test_delta3_loss_budget(delta3):
    """Inertial speed budget: ideal - gravity - drag - steering + rotation = achieved."""
    problem, sol = delta3
    b = sol.losses
    assert b.rotation == pytest.approx(
        problem.earth.rotation_rate * problem.earth.radius * math.cos(math.radians(28.5)),
        rel=1e-9)
    assert abs(b.closure_error) < 1e-3 * b.achieved
    assert b.ideal == pytest.approx(sum(
        s.isp_vac * problem.earth.g0 * math.log(problem.vehicle.mass_at_ignition(k) / (
            problem.vehicle.mass_at_ignition(k) - s.propellant_mass))
        for k, s in enumerate(problem.vehicle.stages[:3])) + problem.vehicle.stages[3].isp_vac
        * problem.earth.g0 * math.log(problem.vehicle.mass_at_ignition(3) / sol.objective),
        rel=1e-6)


def test_delta3_methods_agree():
    """Hermite-Simpson on 4 x 30 intervals agrees with the Radau optimum to 0.5 kg."""
    sol = solve(load_problem("delta3"), HermiteSimpson(30), resimulate=False)
    assert sol.converged
    assert sol.objective == pytest.approx(REFERENCE_MASS, abs=0.5)


def test_delta3_from_the_cli(capsys):
    code = main(["solve", "delta3", "--method", "lgr", "--nodes", "5", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["success"]
    assert doc["objective"] == pytest.approx(REFERENCE_MASS, abs=0.1)
    assert doc["final_time"] == pytest.approx(REFERENCE_TIME, abs=0.1)


def test_leo_launcher_from_high_latitude():
    """Two stages to a 200 km circular orbit at 65 deg from 62.9 deg N under q <= 45 kPa."""
    problem = load_problem("two_stage_leo")
    sol = solve(problem, Radau(10, 4))
    assert sol.success
    el = _elements(problem, sol.final)
    R = problem.earth.radius
    assert el["a"] * (1 - el["e"]) - R == pytest.approx(200e3, abs=1e-3)
    assert el["a"] * (1 + el["e"]) - R == pytest.approx(200e3, abs=1e-3)
    assert math.degrees(el["i"]) == pytest.approx(65.0, abs=1e-7)
    assert sol.summary()["max_q"] <= 45e3 * (1 + 1e-6)
    assert sol.resim_max_path_violation < 0.03
    dry = problem.vehicle.stages[1].dry_mass + problem.vehicle.payload_mass
    assert dry < sol.objective < problem.vehicle.mass_at_ignition(1)


def test_mesh_refinement_meets_its_tolerance():
    """Goddard from a coarse Hermite-Simpson mesh: refinement drives the largest interval
    error estimate below the tolerance, and the optimum moves toward the fine-mesh value."""
    problem = load_problem("goddard_cops")
    coarse = solve(problem, HermiteSimpson(10), resimulate=False)
    fine = solve(problem, HermiteSimpson(10), mesh_tolerance=1e-6)
    assert fine.success
    nodes, errors, _ = zip(*fine.mesh_history, strict=True)
    assert errors[-1] <= 1e-6 < errors[0]
    assert list(nodes) == sorted(nodes)
    assert max(fine.mesh_errors) <= 1e-6
    reference = 0.0128366  # Trapezoidal(400) and HermiteSimpson(400), see test_optimize
    assert abs(fine.objective - reference) < abs(coarse.objective - reference)
