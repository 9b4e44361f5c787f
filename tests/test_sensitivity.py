"""Sensitivities at an optimum (ascent_opt.sensitivity) against central differences of
re-solves on the same mesh."""

import math

import pytest

from ascent_opt import HermiteSimpson, load_problem, solve
from ascent_opt.nlp.sensitivity import SensitivityError
from ascent_opt.sensitivity import default_inputs, sensitivities
from ascent_opt.study import get_path, set_path

MESH, TIGHT = HermiteSimpson(60), {"tol": 1e-10}


@pytest.fixture(scope="module")
def ascent200():
    problem = load_problem("ascent200")
    return problem, solve(problem, MESH, refine=False, ipopt=TIGHT)


def resolved_rate(problem, path, relative):
    value = get_path(problem, path)
    h = relative * value
    ends = [solve(set_path(problem, path, value + s * h), MESH, refine=False,
                  ipopt=TIGHT).objective for s in (-1, 1)]
    return (ends[1] - ends[0]) / (2 * h)


@pytest.mark.parametrize("path, relative", [
    ("vehicle.stages[0].thrust_vac", 1e-3),
    ("vehicle.stages[0].isp_vac", 1e-3),
    ("vehicle.stages[0].dry_mass", 1e-3),
    ("limits.max_dynamic_pressure", 5e-4),
])
def test_sensitivities_match_central_differences_of_re_solves(ascent200, path, relative):
    problem, solution = ascent200
    assert solution.success
    rate = sensitivities(solution, [path])[path]
    assert rate == pytest.approx(resolved_rate(problem, path, relative), rel=1e-3)


def test_the_limit_sensitivity_is_its_shadow_price_and_defaults(ascent200):
    problem, solution = ascent200
    rates = sensitivities(solution)
    assert set(rates) == set(default_inputs(problem))
    assert "vehicle.payload_mass" in rates  # 0 kg: differenced one-sided
    assert rates["limits.max_dynamic_pressure"] == pytest.approx(
        solution.shadow_prices["max_dynamic_pressure"], rel=1e-6)
    assert rates["vehicle.payload_mass"] < 0 < rates["vehicle.stages[0].isp_vac"]
    assert all(math.isfinite(v) for v in rates.values())


def test_a_solve_that_did_not_converge_has_no_sensitivities(ascent200):
    problem, _ = ascent200
    failed = solve(problem, MESH, refine=False, ipopt={"max_iter": 2})
    with pytest.raises(SensitivityError, match="did not converge"):
        sensitivities(failed)


def test_solve_json_reports_the_sensitivities(capsys):
    import json

    from ascent_opt.cli import main

    assert main(["solve", "ascent200", "--nodes", "60", "--sensitivities", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    rates = doc["sensitivities"]
    assert set(rates) == set(default_inputs(load_problem("ascent200")))
    assert rates["limits.max_dynamic_pressure"] == pytest.approx(
        doc["shadow_prices"]["max_dynamic_pressure"], rel=1e-6)
    assert main(["solve", "ascent200", "--nodes", "60", "--sensitivities"]) == 0
    assert "vehicle.stages[0].isp_vac" in capsys.readouterr().out


def test_a_shared_nlp_gives_the_rates_of_its_parameters_from_their_multipliers(
        ascent200, monkeypatch):
    """On a shared parametric NLP (solve(..., reuse=)), the inputs that are NLP parameters
    are differentiated through IPOPT's lam_p, with no assembly; the others (a mass moves
    the structure) as before. Both agree with the assembled Lagrangian."""
    from ascent_opt.nlp import sensitivity as nlp_sensitivity
    from ascent_opt.nlp.reuse import SolverCache

    problem, solution = ascent200
    cache = SolverCache()
    solve(problem, MESH, refine=False, ipopt=TIGHT, reuse=cache)
    case = set_path(problem, "vehicle.stages[0].isp_vac", 1.01 * get_path(
        problem, "vehicle.stages[0].isp_vac"))
    shared = solve(case, MESH, refine=False, ipopt=TIGHT, reuse=cache)
    assert shared.converged and "lam_p" in shared.raw and "lam_p" not in solution.raw
    parameters = ["vehicle.stages[0].thrust_vac", "vehicle.stages[0].isp_vac",
                  "vehicle.stages[0].drag_coefficient", "limits.max_dynamic_pressure"]
    assembled = sensitivities(replace_raw(shared, lam_p=None), parameters + [
        "vehicle.stages[0].dry_mass"])

    def no_assembly(*args, **kwargs):
        raise AssertionError("an NLP parameter's rate assembled the NLP")

    with monkeypatch.context() as m:
        m.setattr(nlp_sensitivity, "build", no_assembly)
        from_multipliers = sensitivities(shared, parameters)
        with pytest.raises(AssertionError, match="assembled"):
            sensitivities(shared, ["vehicle.stages[0].dry_mass"])
    for path in parameters:
        assert from_multipliers[path] == pytest.approx(assembled[path], rel=1e-7)
    import pickle

    assert sensitivities(pickle.loads(pickle.dumps(shared)), parameters) == from_multipliers
    assert sensitivities(shared, ["vehicle.stages[0].dry_mass"])[
        "vehicle.stages[0].dry_mass"] == assembled["vehicle.stages[0].dry_mass"]


def replace_raw(solution, **changes):
    """``solution`` with entries of its raw results changed (None: removed)."""
    import dataclasses

    raw = {k: v for k, v in {**solution.raw, **changes}.items() if v is not None}
    return dataclasses.replace(solution, raw=raw)


def test_each_sensitivity_comes_with_its_discretization_error_estimate(capsys):
    """ascent200 on its default mesh (HermiteSimpson(100)): d/d thrust and d/d q_max are
    exact for that NLP but 1.5 % and 1.1 % (measured) from their values on HermiteSimpson
    (300); the estimate, their change on the mesh twice as fine the verdict solved, is
    within a factor 3 of that; the CLI reports it in its table and its JSON."""
    import json

    from ascent_opt.cli import main
    from ascent_opt.sensitivity import sensitivity_errors

    problem = load_problem("ascent200")
    paths = ["vehicle.stages[0].thrust_vac", "limits.max_dynamic_pressure"]
    sol = solve(problem)
    assert sol.success and sol.method == (HermiteSimpson(100),)
    rates = sensitivities(sol, paths)
    errors = sensitivity_errors(sol, rates)
    fine = solve(problem, HermiteSimpson(300), resimulate=False)  # the reference
    converged = sensitivities(fine, paths)
    for path in paths:
        actual = abs(rates[path] - converged[path])
        assert actual > 5e-3 * abs(converged[path])
        assert actual / 3 < errors[path] < 3 * actual, path
    assert main(["solve", "ascent200", "--sensitivities", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for path in paths:
        assert doc["sensitivity_errors"][path] == pytest.approx(errors[path], rel=1e-6)
    assert main(["solve", "ascent200", "--sensitivities"]) == 0
    out = capsys.readouterr().out
    assert "error: discretization error estimate" in out
    row = next(line for line in out.splitlines() if "limits.max_dynamic_pressure" in line
               and "m/s" not in line)
    assert float(row.split()[2]) == pytest.approx(errors[paths[1]], rel=0.05)


def test_no_error_estimate_without_a_finer_solve(ascent200):
    """A solve with no discretization estimate (not re-flown) has NaN error estimates."""
    from ascent_opt.sensitivity import sensitivity_errors

    problem, _ = ascent200
    sol = solve(problem, MESH, resimulate=False)
    rates = sensitivities(sol, ["limits.max_dynamic_pressure"])
    assert math.isnan(sensitivity_errors(sol, rates)["limits.max_dynamic_pressure"])


def test_a_study_reports_each_sensitivity_with_its_error_estimate():
    """A solve study's rows carry each rate's discretization error estimate beside it, the
    change of the rate on its case's finer mesh, as a solve of that case alone gives it."""
    from ascent_opt.sensitivity import sensitivity_errors
    from ascent_opt.study import study

    problem = load_problem("ascent200")
    path = "limits.max_dynamic_pressure"
    result = study(problem, {path: [45e3]}, method=MESH, sensitivities=True)
    row = result.rows[0]
    case = set_path(problem, path, 45e3)
    alone = solve(case, MESH)
    errors = sensitivity_errors(alone, sensitivities(alone, [path]))
    assert row["success"] and errors[path] > 0
    assert row[f"d_objective_error/d_{path}"] == pytest.approx(errors[path], rel=1e-3)
