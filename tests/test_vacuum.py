"""A problem with no atmosphere (``[atmosphere] model = "none"``) loads, flies and solves.

In a vacuum the dynamic pressure, drag, lift and the nozzle back-pressure loss must be exactly
0 (not merely small) everywhere in the models, the simulator and the optimizer. The vacuum
problem is `ascent200` (flat earth, constant g) without air and without its q limit, which
an airless flight cannot meet or violate.
"""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import ascent_opt
from ascent_opt import Atmosphere, load_problem
from ascent_opt.models.binding import model_for, stage_parameters
from ascent_opt.models.dynamics import flat_model, round_model
from ascent_opt.problem import Problem, resolve_problem_path

VACUUM = Atmosphere(model="none")


@pytest.fixture(scope="module")
def vacuum_problem():
    """`ascent200` in a vacuum, q limit removed; flat earth with constant g as bundled."""
    p = load_problem("ascent200")
    assert (p.model, p.flat_gravity) == ("flat", "constant")
    return dataclasses.replace(
        p, atmosphere=VACUUM,
        limits=dataclasses.replace(p.limits, max_dynamic_pressure=math.inf))


def test_vacuum_problem_loads_from_toml(tmp_path):
    """The TOML table ``[atmosphere] model = "none"`` becomes ``Atmosphere(model="none")``,
    and the vacuum keeps no q limit it could not meet anyway."""
    text = resolve_problem_path("ascent200").read_text()
    assert '[atmosphere]\nmodel = "exponential"' in text
    path = tmp_path / "vacuum.toml"
    path.write_text(text.replace('[atmosphere]\nmodel = "exponential"',
                                 '[atmosphere]\nmodel = "none"'))
    p = load_problem(path)
    assert p.atmosphere == VACUUM
    assert not p.atmosphere.has_air
    assert p.atmosphere.density(1e4) == 0.0


@pytest.mark.parametrize("kind", ["flat", "round"])
def test_models_have_no_aerodynamic_force_and_no_back_pressure_loss(kind):
    """flat and round model Functions in a vacuum: q and drag exactly 0, thrust the vacuum
    thrust (throttle * thrust_vac) although the nozzle has an exit area, Mach finite, and
    xdot exactly that of air acting on no area through a nozzle with none."""
    if kind == "flat":
        vacuum, air = (flat_model(None, a, 0.3, "constant") for a in (VACUUM, Atmosphere()))
        x = ca.DM([2000.0, 0.5, 3e4, 1e4, 5e4])
        u = ca.DM([0.8, 0.1])
    else:
        vacuum, air = (round_model(None, a, 0.3) for a in (VACUUM, Atmosphere()))
        x = ca.DM([6.4e6, 1e5, 2e5, 100.0, 7000.0, 300.0, 5e4])
        u = ca.DM([0.8, 0.6, 0.8, 0.0])
    # thrust_vac, mass_flow, exit_area, reference_area, lift_curve_slope (, vertical)
    p = ca.DM.zeros(vacuum.f.size1_in("p"))
    p[:5] = [1.5e6, 500.0, 2.0, 10.0, 2.0]
    out = vacuum.f(t=0.0, x=x, u=u, p=p)
    for name in ("density", "dynamic_pressure", "drag", "q_alpha", "drag_loss_rate"):
        assert float(out[name]) == 0.0, name
    assert float(out["lift"]) <= 1e-9  # the round model reports |lift| regularized by 1e-9 N
    assert float(out["thrust"]) == 0.8 * 1.5e6
    assert np.isfinite(float(out["mach"])) and float(out["mach"]) > 0.0
    no_area = ca.DM(p)
    no_area[2], no_area[3] = 0.0, 0.0
    reference = air.f(t=0.0, x=x, u=u, p=no_area)
    np.testing.assert_allclose(np.array(out["xdot"]), np.array(reference["xdot"]),
                               rtol=1e-15, atol=0.0)


@pytest.mark.parametrize("kind", ["flat", "cartesian"])
def test_vacuum_flight_has_exactly_zero_q_and_drag_loss(vacuum_problem, kind):
    """The open-loop gravity turn flies to burn-out with max q and drag loss exactly 0,
    and thrust equal to the vacuum thrust throughout (both flat-earth state sets)."""
    flight = ascent_opt.simulate(dataclasses.replace(vacuum_problem, model=kind))
    summary = flight.summary()
    assert flight.success, flight.message
    assert summary["max_q"] == 0.0
    assert summary["losses"]["drag"] == 0.0
    assert np.all(flight["dynamic_pressure"] == 0.0)
    assert np.all(flight["drag_loss"] == 0.0)
    assert np.all(np.isfinite(flight["mach"]))
    stage = vacuum_problem.vehicle.stages[0]
    np.testing.assert_array_equal(flight["thrust"], flight["throttle"] * stage.thrust_vac)


def test_vacuum_back_pressure_loss_is_zero_where_air_would_cost_thrust(vacuum_problem):
    """A stage with a sea-level thrust below its vacuum thrust loses nothing in a vacuum
    (and does lose at lift-off in the exponential atmosphere)."""
    stage = vacuum_problem.vehicle.stages[0]
    lossy = dataclasses.replace(stage, thrust_sl=0.9 * stage.thrust_vac)
    vehicle = dataclasses.replace(vacuum_problem.vehicle, stages=(lossy,))
    cases = ((VACUUM, stage.thrust_vac), (Atmosphere(), 0.9 * stage.thrust_vac))
    for atmosphere, expected in cases:
        problem = dataclasses.replace(vacuum_problem, vehicle=vehicle, atmosphere=atmosphere)
        model = model_for(problem)
        p = stage_parameters(problem, 0)
        x = ca.DM([10.0, math.pi / 2, 0.0, 0.0, 1e5])
        thrust = float(model.f(t=0.0, x=x, u=ca.DM([1.0, 0.0]), p=p)["thrust"])
        assert thrust == pytest.approx(expected, rel=1e-12), atmosphere.model


@pytest.mark.parametrize("kind", ["flat", "cartesian"])
def test_vacuum_problem_solves_with_zero_drag_loss(vacuum_problem, kind):
    """The optimizer converges and its re-flight verifies; drag loss and max q exactly 0.
    Without drag the final speed beats the one in air (5102 m/s, the ascent200 reference)."""
    solution = ascent_opt.solve(dataclasses.replace(vacuum_problem, model=kind))
    assert solution.success, solution.verdict.text()
    summary = solution.summary()
    assert summary["losses"]["drag"] == 0.0
    assert summary["max_q"] == 0.0
    assert np.all(solution.resimulation["drag_loss"] == 0.0)
    assert summary["final_speed"] > 5102.4 + 100.0


def test_problem_default_atmosphere_has_air():
    """Problems keep their air unless they say otherwise."""
    assert Problem.__dataclass_fields__["atmosphere"].default_factory().has_air


def test_model_inputs_plot_says_vacuum(recwarn):
    """The model-inputs figure of a vacuum problem draws no density curve and says so."""
    from ascent_opt import load_problem
    from ascent_opt.plotting import plot_problem

    fig = plot_problem(load_problem("vacuum_linear_tangent"))
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert "vacuum (model = 'none')" in texts
    assert not [w for w in recwarn if "no positive values" in str(w.message)]
