"""Attitude programs flown again through another atmosphere (simulation.windcases)."""

import numpy as np
import pytest

from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.problem import load_problem
from ascent_opt.simulation.simulate import simulate
from ascent_opt.simulation.windcases import fly_attitude_program


@pytest.mark.parametrize("name", ["two_stage", "delta3"])
def test_calm_air_reflies_the_nominal(name):
    """Same atmosphere: the program flown again is the nominal flight (flat polar model
    with a vertical rise, kick and staging; round Earth with four phases)."""
    problem = load_problem(name)
    nominal = simulate(problem)
    again = fly_attitude_program(problem, nominal, problem.atmosphere)
    assert again.success and again.phase_names == nominal.phase_names
    assert again.phase_stages == nominal.phase_stages
    for key, rel in (("altitude", 1e-4), ("m", 1e-9)):
        assert again[key][-1] == pytest.approx(nominal[key][-1], rel=rel)
    q_again = np.interp(nominal.time, again.time, again["dynamic_pressure"])
    assert q_again.max() == pytest.approx(nominal["dynamic_pressure"].max(), rel=1e-4)
    assert again["dynamic_pressure"].max() >= nominal["dynamic_pressure"].max()  # denser
    assert again.time[-1] == pytest.approx(nominal.time[-1], rel=1e-12)


def test_head_wind_raises_q_and_alpha_while_the_attitude_holds():
    problem = load_problem("two_stage")
    nominal = simulate(problem)
    az = problem.site.azimuth
    rows = tuple((h, -30.0 * np.sin(np.radians(az)), -30.0 * np.cos(np.radians(az)))
                 for h in (0.0, 50e3))  # 30 m/s against the flight at every altitude
    windy = Atmosphere(model=problem.atmosphere.model, wind=rows)
    case = fly_attitude_program(problem, nominal, windy)
    assert case.success
    assert case["dynamic_pressure"].max() > 1.01 * nominal["dynamic_pressure"].max()
    pitch_nominal = nominal["gamma"] + nominal["alpha"]
    t = np.linspace(20.0, 100.0, 9)  # the attitude is the program's, not the wind's
    np.testing.assert_allclose(np.interp(t, case.time, case["gamma"] + case["alpha"]),
                               np.interp(t, nominal.time, pitch_nominal), atol=1e-3)
    assert np.max(np.abs(case["angle_of_attack"][case.time > 20])) > np.radians(1.0)
    assert np.max(np.abs(nominal["angle_of_attack"][nominal.time > 20])) < 1e-6
