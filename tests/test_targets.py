"""Targets on the whole flight: bounds on the final time and an exact final mass, held by
the NLP and checked on the re-flight like every other target."""

import dataclasses

import pytest

from ascent_opt import load_problem, solve
from ascent_opt.validation import ProblemError


@pytest.fixture(scope="module")
def ascent200():
    return load_problem("ascent200")


def with_target(problem, **changes):
    return problem.replace(target=dataclasses.replace(problem.target, **changes))


def test_final_time_bounds_are_held(ascent200):
    """Unbounded, ascent200's optimum flies 285.1 s for 5102.1 m/s; capped at 280 s it
    flies 280 s for 5099.4 m/s."""
    free = solve(ascent200)
    capped = solve(with_target(ascent200, final_time=[200.0, 280.0]))
    assert free.success and capped.success
    assert free.final_time > 284.0
    assert capped.final_time == pytest.approx(280.0, abs=1e-3)
    assert capped.resimulation.time[-1] == pytest.approx(280.0, abs=1e-3)
    assert capped.objective < free.objective
    assert "target.final_time" in [c.name for c in capped.verdict.checks]


def test_final_mass_as_an_equality(ascent200):
    """Keeping 500 kg of propellant (final mass 12500 kg) costs 135 m/s of final speed."""
    sol = solve(with_target(ascent200, final_mass=12500.0))
    assert sol.success, sol.verdict.text()
    assert sol.final["m"] == pytest.approx(12500.0, abs=1e-3)
    assert sol.resimulation["m"][-1] == pytest.approx(12500.0, rel=1e-3)
    assert sol.objective == pytest.approx(4967.3, abs=1.0)


@pytest.mark.parametrize("changes, match", [
    ({"final_time": -5.0}, "target.final_time = -5 s: must be positive"),
    ({"final_time": [300.0, 200.0]}, "target.final_time = \\[300.0, 200.0\\]: lower bound"),
    ({"final_mass": 0.0}, "target.final_mass = 0 kg: must be positive"),
])
def test_bad_flight_targets_are_refused(ascent200, changes, match):
    with pytest.raises(ProblemError, match=match):
        with_target(ascent200, **changes)


def test_targets_of_your_own_on_any_final_quantity(ascent200):
    """targets(q): a final mass and a downrange bound, held and checked on the re-flight.
    Measured: 4960.23 m/s with the range capped at 500 km (unbounded: 4967.3 m/s)."""
    import math

    sol = solve(ascent200, targets=lambda q: {
        "final mass": (q["m"], 12500.0, 12500.0), "downrange": (q["range"], -math.inf, 5e5)})
    assert sol.success, sol.verdict.text()
    assert sol.final["m"] == pytest.approx(12500.0, abs=1e-3)
    assert sol.final["range"] <= 5e5 * (1 + 1e-8)  # IPOPT tolerance
    assert sol.resimulation["range"][-1] <= 5e5 * 1.001
    assert {"targets.final mass", "targets.downrange"} <= {c.name for c in sol.verdict.checks}
    assert sol.objective == pytest.approx(4960.2, abs=1.0)


@pytest.mark.parametrize("targets, match", [
    (lambda q: [q["m"]], "targets\\(q\\) returned list"),
    (lambda q: {"m": q["m"]}, "targets: 'm' = "),
    (lambda q: {"m": (q["m"], 2.0, 1.0)}, "lower must not exceed upper"),
])
def test_bad_targets_callables_are_refused(ascent200, targets, match):
    with pytest.raises(ProblemError, match=match):
        solve(ascent200, targets=targets)
