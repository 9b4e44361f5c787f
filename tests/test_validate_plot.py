"""``validate --plot`` draws user text (stage names) as written: a ``$`` is no mathtext."""

import tomllib

import pytest

from ascent_opt.cli import main
from ascent_opt.plotting import plot_problem
from ascent_opt.problem import load_problem, problem_from_dict, resolve_problem_path

NAMES = ["$\\frac$", "a$b", "$x^$", "fuel $5 $ 2"]


def _with_stage_name(name):
    data = tomllib.loads(resolve_problem_path("two_stage").read_text(encoding="utf-8"))
    data["vehicle"]["stages"][0]["name"] = name
    return data


@pytest.mark.parametrize("name", NAMES)
def test_validate_plot_draws_a_stage_name_with_dollars(tmp_path, capsys, name):
    """Each of these names used to raise a mathtext ParseException from savefig."""
    problem = tmp_path / "p.toml"
    body = resolve_problem_path("two_stage").read_text(encoding="utf-8")
    first = tomllib.loads(body)["vehicle"]["stages"][0]["name"]
    problem.write_text(body.replace(f'name = "{first}"', f"name = '{name}'", 1))  # literal
    assert load_problem(problem).vehicle.stages[0].name == name
    png = tmp_path / "inputs.png"
    assert main(["validate", str(problem), "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000
    capsys.readouterr()


@pytest.mark.parametrize("name", NAMES)
def test_the_legend_shows_the_stage_name_as_written(name):
    fig = plot_problem(problem_from_dict(_with_stage_name(name)))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[0].replace("\\$", "$") == name
    assert "$" not in labels[0].replace("\\$", "")  # every dollar escaped
