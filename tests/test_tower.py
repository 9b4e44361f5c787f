"""A vertical rise only when the problem asks for it: tower clearance by speed or height,
stated in the problem, the same on both flat models."""

import dataclasses

import pytest

from ascent_opt import load_problem, solve
from ascent_opt.problem import InitialState
from ascent_opt.validation import ProblemError


def from_rest(model, **tower):
    p = load_problem("ascent200")
    return p.replace(model=model, initial=dataclasses.replace(p.initial, speed=0.0, **tower))


def test_polar_model_refuses_free_steering_from_rest_without_a_tower():
    with pytest.raises(ProblemError, match="a start from rest needs a vertical rise: set "
                                           "initial.tower_speed or initial.tower_height"):
        solve(from_rest("flat"))


@pytest.mark.parametrize("tower, end", [({"tower_speed": 20.0}, ("speed", 20.0)),
                                        ({"tower_height": 50.0}, ("altitude", 50.0))])
def test_tower_clearance_is_the_same_on_both_flat_models(tower, end):
    """Measured: 5073.324 m/s (rise to 20 m/s, 3.32 s) and 5072.974 m/s (to 50 m, 4.08 s)
    on both models; with no tower the Cartesian optimum is 5074.50 m/s."""
    polar, cart = solve(from_rest("flat", **tower)), solve(from_rest("cartesian", **tower))
    assert polar.success and cart.success
    for sol in (polar, cart):
        assert [ph.name for ph in sol.plan] == ["tower_clearance", "burn_stage1"]
        assert sol.plan[0].ends_at == end
        speed, altitude = sol.resimulation.sample("air_speed", sol.phases[0].time[-1]), \
            sol.resimulation.sample("altitude", sol.phases[0].time[-1])
        assert (speed if end[0] == "speed" else altitude) == pytest.approx(end[1], rel=1e-3)
    assert cart.objective == pytest.approx(polar.objective, abs=0.05)
    no_tower = solve(from_rest("cartesian"))
    assert no_tower.objective > cart.objective  # the tower costs speed


@pytest.mark.parametrize("kwargs, match", [
    ({"tower_speed": -1.0}, "initial.tower_speed = -1 m/s: must be zero or positive"),
    ({"tower_speed": 20.0, "tower_height": 50.0}, "give one of them"),
    ({"speed": 30.0, "tower_speed": 20.0}, "must exceed the initial speed 30 m/s"),
])
def test_bad_towers_are_refused(kwargs, match):
    with pytest.raises(ProblemError, match=match):
        InitialState(**kwargs)


def test_the_output_states_the_tower(tmp_path, capsys):
    """The JSON and the text report say where the vertical rise ended."""
    import json

    from ascent_opt.cli import main

    text = (tmp_path / "tower.toml")
    p = load_problem("ascent200")
    from ascent_opt.problem import resolve_problem_path

    body = resolve_problem_path("ascent200").read_text().replace(
        'model = "flat"', 'model = "cartesian"').replace("[initial]",
                                                          "[initial]\ntower_height = 50.0")
    text.write_text(body)
    assert p.initial.speed == 10.0  # the file's own start, kept
    assert main(["solve", str(text), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["tower_clearance"]["until"] == "altitude"
    assert doc["tower_clearance"]["value"] == pytest.approx(50.0)
    assert doc["phases"][0]["name"] == "tower_clearance"
    assert main(["solve", str(text)]) == 0
    assert "vertical rise clearing the tower: to 50 m altitude" in capsys.readouterr().out
