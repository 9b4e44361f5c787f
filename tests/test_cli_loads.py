"""``ascent-opt loads``: a problem's attitude program through the design winds, in one
command."""

import json
import math

import pytest

from ascent_opt.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def strict_json(text):
    return json.loads(text, parse_constant=lambda token: pytest.fail(f"non-JSON {token}"))


def test_loads_of_the_guidance_program_as_json(capsys, tmp_path):
    out_file = tmp_path / "loads.json"
    status, out, err = run(capsys, "loads", "two_stage", "--simulate", "--json",
                           "--out", str(out_file))
    assert status == 0 and not err
    doc = strict_json(out)
    assert doc == strict_json(out_file.read_text())
    assert doc["nominal_from"] == "guidance program"
    assert [c["name"].split(", ")[1] for c in doc["cases"]] == [
        "head wind", "tail wind", "cross left wind", "cross right wind"]
    budget = doc["budget"]
    items = [v for k, v in budget.items() if k != "total" and not k.startswith("pitch")]
    steady, random = items[0], items[1:]
    assert budget["total"] == pytest.approx(steady + math.sqrt(sum(v * v for v in random)))
    worst = max(doc["cases"], key=lambda c: c["max_q_alpha"])
    assert doc["worst_case"] == worst["name"]
    assert doc["stability"]["static"] == "statically unstable"
    assert doc["success"] == doc["flyable"]


def test_loads_text_names_the_verdict_and_the_gimbal(capsys, tmp_path):
    problem = tmp_path / "tight.toml"
    from ascent_opt.problem import PROBLEMS_DIR

    text = (PROBLEMS_DIR / "two_stage.toml").read_text()
    assert text.count("gimbal_range = 6.0") == 1
    problem.write_text(text.replace("gimbal_range = 6.0", "gimbal_range = 0.5", 1))
    status, out, err = run(capsys, "loads", str(problem), "--simulate")
    assert status == 1, err
    assert "NOT flyable: budget" in out and "exceeds the 0.5 deg gimbal" in out
    assert "thrust-vector budget" in out and "statically unstable" in out


def test_loads_with_a_wind_file(capsys, tmp_path):
    winds = tmp_path / "winds.toml"
    winds.write_text('[[case]]\nkind = "design"\ndirection = "tail"\npeak_speed = 50.0\n'
                     '[[case]]\nkind = "table"\nname = "calm"\n'
                     'rows = [[0.0, 0.0, 0.0], [30000.0, 0.0, 0.0]]\n')
    status, out, err = run(capsys, "loads", "two_stage", "--simulate", "--winds", str(winds),
                           "--json")
    assert status == 0, err
    doc = strict_json(out)
    assert len(doc["cases"]) == 2 and doc["cases"][1]["name"] == "calm"
    # calm air: the re-flown program's interpolation error only (the wind case: ~1e5 Pa deg)
    assert doc["cases"][1]["max_q_alpha"] < 50.0 < doc["cases"][0]["max_q_alpha"] / 1e3


@pytest.mark.parametrize("argv, message", [
    (["lecture_gravity_drag"], "has no airframe data"),
    (["two_stage", "--out", "x.csv"], "must end in .json"),
    (["two_stage", "--winds", "no_such_file.toml"], "no_such_file.toml"),
    (["two_stage", "--nodes", "5"], "--method and --nodes pick the solve's mesh"),
])
def test_loads_bad_input_is_one_line(capsys, argv, message):
    status, out, err = run(capsys, "loads", *argv, "--simulate")
    assert status == 2 and not out
    assert err.startswith("ascent-opt: error: ") and message in err and err.count("\n") == 1


def test_loads_of_a_flight_that_fails_is_a_failure_not_bad_input(capsys):
    """two_stage_leo's own guidance program hits the ground: exit 1, one line, no report."""
    status, out, err = run(capsys, "loads", "two_stage_leo", "--simulate")
    assert status == 1 and not out
    assert err.startswith("ascent-opt: error: the guidance program's flight fails (ground")
    assert err.count("\n") == 1


def test_loads_of_an_unverified_optimum_are_no_success(capsys):
    """A one-interval trapezoidal mesh cannot be refined to a verified optimum: its loads
    are reported, with success false, the outcome and the reasons, and exit 1."""
    status, out, _ = run(capsys, "loads", "two_stage", "--method", "trapezoidal", "--nodes",
                         "1", "--json")
    doc = strict_json(out)
    assert status == 1 and doc["success"] is False and doc["outcome"] != "verified"
    assert doc["reasons"] and doc["nominal_from"] == f"optimum ({doc['outcome']})"


def test_loads_of_a_stage_flown_in_the_air_without_airframe_data(capsys, tmp_path):
    """two_stage with its [vehicle.stages.airframe] table on the second stage: the budget
    of 64-191 km fits the gimbal, but the first stage flies the jet stream unanalysed:
    NOT analysed, exit 1, in the text and the JSON."""
    from ascent_opt.problem import PROBLEMS_DIR

    text = (PROBLEMS_DIR / "two_stage.toml").read_text()
    head, rest = text.split("[vehicle.stages.airframe]\n")
    table, second = rest.split("\n[[vehicle.stages]]\n")
    problem = tmp_path / "moved.toml"
    problem.write_text(f"{head}\n[[vehicle.stages]]\n{second}\n"
                       f"[vehicle.stages.airframe]\n{table}\n")
    status, out, err = run(capsys, "loads", str(problem), "--simulate")
    assert status == 1, err
    verdict = out.strip().splitlines()[-1]
    assert verdict.startswith("NOT analysed: stage 'first stage' (1 of 2) flies in the air")
    assert "without airframe data" in verdict and "flyable" not in verdict
    status, out, err = run(capsys, "loads", str(problem), "--simulate", "--json")
    doc = strict_json(out)
    assert status == 1 and doc["success"] is False and doc["flyable"] is False
    assert doc["outcome"] == "not analysed" and doc["reasons"] == [doc["verdict"]]
    [entry] = doc["not_analysed"]
    assert entry["name"] == "first stage" and entry["stage"] == 0
    assert entry["min_altitude"] < 12e3 < entry["max_altitude"] < 64e3  # the jet stream
    assert (f"from {entry['min_altitude'] / 1e3:.1f} to {entry['max_altitude'] / 1e3:.1f} km"
            in doc["verdict"])


def test_loads_without_a_gimbal_range_is_not_analysed(capsys, tmp_path):
    """ascent200 with no gimbal_range (nor limits.max_gimbal_angle): its budget, the same
    3.31 deg as with the 6 deg gimbal (the range does not enter it), is held against
    nothing, so the vehicle is not called flyable: NOT analysed, exit 1 (it was flyable,
    exit 0, with the verdict line saying no gimbal range was given)."""
    from ascent_opt.problem import PROBLEMS_DIR

    text = (PROBLEMS_DIR / "ascent200.toml").read_text()
    assert "max_gimbal_angle" not in text and text.count("\ngimbal_range = 6.0") == 1
    problem = tmp_path / "no_gimbal.toml"
    problem.write_text(text.replace("\ngimbal_range = 6.0", "\n", 1))
    status, out, err = run(capsys, "loads", str(problem), "--simulate", "--json")
    doc = strict_json(out)
    assert status == 1 and doc["success"] is False and doc["flyable"] is False
    assert doc["outcome"] == "not analysed" and doc["max_gimbal_angle"] is None
    assert doc["verdict"].startswith("NOT analysed: budget 3.31 deg, no gimbal range given")
    assert doc["reasons"] == [doc["verdict"]] and doc["not_analysed"] == []
    status, bundled, err = run(capsys, "loads", "ascent200", "--simulate", "--json")
    assert status == 0 and strict_json(bundled)["budget"] == doc["budget"]
