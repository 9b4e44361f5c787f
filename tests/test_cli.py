"""The ``ascent-opt`` command line, in-process (``main([...])``) and as a real process."""

import json
import subprocess
import sys

import pytest

from ascent_opt.cli import main
from ascent_opt.problem import bundled_problems, load_problem

REQUIRED_KEYS = {
    "problem", "success", "final_time", "final_mass", "final_altitude", "final_speed",
    "max_q", "max_q_time", "max_load_factor", "losses",
}
LOSS_KEYS = {"ideal", "gravity", "drag", "steering", "rotation"}

BAD_TOML = """
name = "bad"
[vehicle]
[[vehicle.stages]]
dry_mass = 100.0
propellant_mass = 900.0
thrust_vac = 30000.0
isp_vac = 0.0
"""


def strict_json(text):
    """Parse JSON, refusing the non-standard NaN / Infinity tokens."""
    return json.loads(text, parse_constant=lambda token: pytest.fail(f"non-JSON {token}"))


def run(capsys, *argv):
    """``(status, stdout, stderr)`` of ``main(argv)``."""
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(err, *fragments):
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("ascent-opt: error: ")
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err


def check_two_stage_document(doc):
    """The demo's JSON: keys, SI values and a closed speed budget."""
    assert REQUIRED_KEYS <= doc.keys()
    assert LOSS_KEYS <= doc["losses"].keys()
    assert doc["problem"] == "two_stage"
    assert doc["success"] is True
    problem = load_problem("two_stage")
    left = problem.vehicle.stages[-1].dry_mass + problem.vehicle.payload_mass  # all burnt
    assert doc["final_mass"] == pytest.approx(left, rel=1e-9)
    lo = doc["losses"]
    budget = lo["ideal"] - lo["gravity"] - lo["drag"] - lo["steering"] + lo["rotation"]
    assert budget == pytest.approx(lo["achieved"], rel=1e-3)
    assert lo["achieved"] == pytest.approx(doc["final_speed"], rel=1e-9)  # from rest
    # the demo flies sensibly: 150-250 km and several km/s at burn-out, q and n in SI
    assert 150e3 < doc["final_altitude"] < 250e3
    assert doc["final_speed"] > 3000.0
    assert 10e3 < doc["max_q"] < 100e3  # Pa
    assert 0.0 < doc["max_q_time"] < doc["final_time"]
    assert 1.0 < doc["max_load_factor"] < 10.0
    assert [e["name"] for e in doc["events"]].count("staging") == 1


# ---------------------------------------------------------------- simulate


def test_simulate_json_in_process(capsys):
    status, out, err = run(capsys, "simulate", "two_stage", "--json")
    assert status == 0 and err == ""
    check_two_stage_document(strict_json(out))


def test_simulate_json_subprocess(tmp_path):
    """The real entry point: ``python -m ascent_opt``; stdout is exactly one JSON document."""
    proc = subprocess.run(
        [sys.executable, "-m", "ascent_opt", "simulate", "two_stage", "--json"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    check_two_stage_document(strict_json(proc.stdout))


def test_simulate_defaults_to_the_demo_problem(capsys):
    status, out, _ = run(capsys, "simulate", "--json")
    assert status == 0 and strict_json(out)["problem"] == "two_stage"


def test_simulate_human_summary(capsys):
    status, out, err = run(capsys, "simulate", "lecture_drag_tw2")
    assert status == 0 and err == ""
    for text in ("lecture_drag_tw2: reached stop altitude", "altitude", "80.000 km",
                 "flight-path angle", "90.00 deg", "max dynamic pressure", "kPa",
                 "max load factor", "ideal (rocket)", "gravity loss", "drag loss",
                 "steering loss", "Earth rotation", "total loss", "achieved", "closure error",
                 "events", "stop_altitude"):
        assert text in out, text
    # Stengel's drag-loss table, T/W = 2: 336 m/s; our model ~333 m/s
    drag = float(out.split("drag loss")[1].split()[0])
    assert drag == pytest.approx(-333.0, abs=5.0)


def test_simulate_out_writes_the_same_json(tmp_path, capsys):
    path = tmp_path / "run.json"
    status, out, _ = run(capsys, "simulate", "two_stage", "--json", "--out", str(path))
    assert status == 0
    assert strict_json(path.read_text()) == strict_json(out)


def test_simulate_out_without_json_prints_the_summary(tmp_path, capsys):
    path = tmp_path / "run.json"
    status, out, _ = run(capsys, "simulate", "two_stage", "--out", str(path))
    assert status == 0 and "velocity budget" in out
    check_two_stage_document(strict_json(path.read_text()))


@pytest.mark.parametrize("name", ["two_stage", "lecture_drag_tw2"])
def test_simulate_plot_writes_a_png(tmp_path, capsys, name):
    path = tmp_path / f"{name}.png"
    status, _, err = run(capsys, "simulate", name, "--plot", str(path))
    assert status == 0, err
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000


def test_simulate_a_toml_path(tmp_path, capsys):
    path = tmp_path / "copy.toml"
    path.write_text(load_problem_text("lecture_drag_tw3"))
    status, out, _ = run(capsys, "simulate", str(path), "--json")
    doc = strict_json(out)
    assert status == 0 and doc["problem"] == "lecture_drag_tw3"
    assert doc["source"] == str(path)


def load_problem_text(name):
    from ascent_opt.problem import resolve_problem_path

    return resolve_problem_path(name).read_text()


# ---------------------------------------------------------------- bad input: status 2


def test_bad_problem_file(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_TOML)
    for command in ("simulate", "validate"):
        status, out, err = run(capsys, command, str(path))
        assert status == 2 and out == ""
        assert_one_line_error(err, "isp_vac = 0 s: must be positive")


def test_unknown_problem_name(capsys):
    status, out, err = run(capsys, "simulate", "no_such_problem")
    assert status == 2 and out == ""
    assert_one_line_error(err, "'no_such_problem' is neither a file nor a bundled problem")


def test_missing_file(tmp_path, capsys):
    status, _, err = run(capsys, "simulate", str(tmp_path / "missing.toml"))
    assert status == 2
    assert_one_line_error(err, "missing.toml' does not exist")


def test_invalid_toml_syntax(tmp_path, capsys):
    path = tmp_path / "broken.toml"
    path.write_text("name = \n[vehicle\n")
    status, _, err = run(capsys, "validate", str(path))
    assert status == 2
    assert_one_line_error(err, "not valid TOML")


def test_unwritable_out_and_wrong_suffix(tmp_path, capsys):
    status, _, err = run(capsys, "simulate", "two_stage", "--out",
                         str(tmp_path / "no" / "such" / "dir.json"))
    assert status == 2
    assert_one_line_error(err, "dir.json")
    status, _, err = run(capsys, "simulate", "two_stage", "--plot", str(tmp_path / "p.jpg"))
    assert status == 2
    assert_one_line_error(err, "--plot", "must end in .png or .pdf or .svg")


@pytest.mark.parametrize("suffix, magic", [(".pdf", b"%PDF"), (".svg", b"<?xml")])
def test_plot_writes_pdf_and_svg_by_extension(capsys, tmp_path, suffix, magic):
    path = tmp_path / f"flight{suffix}"
    status, _, _ = run(capsys, "simulate", "two_stage", "--plot", str(path))
    assert status == 0 and path.read_bytes().startswith(magic)


def test_bad_input_subprocess_has_no_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_TOML)
    proc = subprocess.run([sys.executable, "-m", "ascent_opt", "simulate", str(path), "--json"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert_one_line_error(proc.stderr, "isp_vac")


@pytest.mark.parametrize("argv", [[], ["fly"], ["simulate", "--frobnicate"],
                                  ["simulate", "a", "b"]])
def test_usage_errors_exit_2(capsys, argv):
    status, _, err = run(capsys, *argv)
    assert status == 2
    assert_one_line_error(err, "--help")


def test_help_exits_0(capsys):
    status, out, _ = run(capsys, "simulate", "--help")
    assert status == 0 and "--plot FILE.png" in out


# ---------------------------------------------------------------- validate, list


def test_validate(capsys):
    status, out, err = run(capsys, "validate", "two_stage")
    assert (status, out, err) == (0, "ok: two_stage\n", "")


def test_validate_json(capsys):
    status, out, _ = run(capsys, "validate", "lecture_gravity_drag", "--json")
    doc = strict_json(out)
    assert status == 0
    assert doc["valid"] is True and doc["problem"] == "lecture_gravity_drag"
    assert doc["liftoff_thrust_to_weight"] == pytest.approx(1960.0 / (100.0 * 9.807))


def test_validate_json_invalid(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_TOML)
    status, out, err = run(capsys, "validate", str(path), "--json")
    doc = strict_json(out)
    assert status == 2 and doc["valid"] is False and "isp_vac" in doc["error"]
    assert_one_line_error(err, "isp_vac")


def test_list(capsys):
    status, out, err = run(capsys, "list")
    assert status == 0 and err == ""
    for name in bundled_problems():
        assert name in out
        assert load_problem(name).description.split()[0] in out


def test_list_json(capsys):
    status, out, _ = run(capsys, "list", "--json")
    rows = strict_json(out)["problems"]
    assert status == 0
    assert [r["name"] for r in rows] == bundled_problems()
    assert all(r["description"] for r in rows)


def test_solve_progress_goes_to_stderr_only(capfd):
    """--progress prints IPOPT iterations on stderr; --json stdout stays one JSON document."""
    import json as _json

    from ascent_opt.cli import main as _main

    code = _main(["solve", "goddard_cops", "--nodes", "20", "--progress", "--json"])
    out, err = capfd.readouterr()
    assert code == 0
    assert _json.loads(out)["success"] is True
    lines = [ln for ln in err.splitlines() if ln.startswith("ipopt iter")]
    # two IPOPT runs: the solve, then its finer mesh (the discretization estimate)
    starts = [k for k, ln in enumerate(lines) if ln.startswith("ipopt iter    0 ")]
    assert len(starts) == 2
    assert starts[1] == _json.loads(out)["iterations"] + 1


# ---------------------------------------------------------------- units at the surface


def test_json_angles_are_degrees(capsys):
    """The JSON final flight-path angle is in degrees (the Trajectory holds radians)."""
    import math

    from ascent_opt import simulate

    status, out, _ = run(capsys, "simulate", "two_stage", "--json")
    doc = strict_json(out)
    traj = simulate(load_problem("two_stage"))
    assert status == 0 and doc["units"]["final_flight_path_angle"] == "deg"
    assert doc["final_flight_path_angle"] == pytest.approx(
        math.degrees(traj["flight_path_angle"][-1]), rel=1e-12)
    status, out, _ = run(capsys, "simulate", "lecture_drag_tw2", "--json")
    assert strict_json(out)["final_flight_path_angle"] == pytest.approx(90.0)  # vertical


def test_load_factor_is_g0_in_csv_json_and_plots(tmp_path, capsys):
    """The load factor has one unit, g0, in the CSV header, the JSON units and the plots."""
    import pandas as pd

    from ascent_opt.plotting import axis_label, dashboard
    from ascent_opt.results import load_result

    csv, png = tmp_path / "f.csv", tmp_path / "f.png"
    status, out, _ = run(capsys, "simulate", "two_stage", "--json")
    doc = strict_json(out)
    assert status == 0
    assert doc["units"]["max_load_factor"] == doc["units"]["max_axial_load_factor"] == "g0"
    assert doc["units"]["path_limits"]["max_load_factor"] == "g0"
    assert run(capsys, "simulate", "two_stage", "--out", str(csv))[0] == 0
    columns = pd.read_csv(csv, comment="#").columns
    assert "load_factor [g0]" in columns and "load_factor_axial [g0]" in columns
    assert not any(c.endswith("[-]") and "load_factor" in c for c in columns)
    assert axis_label("load_factor") == "Total load factor [g0]"
    assert axis_label("load_factor_axial") == "Axial load factor [g0]"
    fig = dashboard(load_result(csv))
    by_title = {a.get_title(): a for a in fig.axes}
    assert by_title["Load factor"].get_ylabel() == "Load factor [g0]"
    fig.savefig(png)


def test_goddard_text_says_nondimensional(capsys):
    """goddard_cops (R = mu = g0 = 1) is nondimensional: no km, no m/s, and it says so."""
    status, out, _ = run(capsys, "simulate", "goddard_cops")
    assert status == 0
    assert "nondimensional" in out and " km" not in out and "m/s" not in out
    assert "90.00 deg" in out  # angles stay in degrees
    status, out, _ = run(capsys, "solve", "goddard_cops", "--nodes", "20")
    assert status == 0
    assert "nondimensional" in out and " km" not in out and "m/s" not in out and "kPa" not in out
    altitude = next(line for line in out.splitlines() if "final altitude" in line)
    assert altitude.split()[2:] == [altitude.split()[2], "(nondimensional)"]
    assert float(altitude.split()[2]) == pytest.approx(0.01283, rel=1e-2)  # COPS: h(T) - 1
    status, out, _ = run(capsys, "solve", "goddard_cops", "--nodes", "20", "--json")
    doc = strict_json(out)
    assert doc["nondimensional"] is True
    assert doc["units"]["final_altitude"] == doc["units"]["final_speed"] == "nondimensional"
    assert doc["units"]["final_flight_path_angle"] == "deg"
    assert doc["units"]["solve_seconds"] == "s"  # wall-clock time is still in seconds


def test_dimensional_text_has_display_units(capsys):
    status, out, _ = run(capsys, "simulate", "two_stage")
    assert status == 0 and "nondimensional" not in out
    assert " km" in out and " kPa" in out and " m/s" in out and " deg" in out


def test_a_failed_solve_with_a_csv_out_reports_and_fails(tmp_path, capsys):
    """A failed solve has no re-flight to tabulate: the report is printed, no CSV is
    written, one line says so, and the exit status is the solve's (1), not bad input; the
    most violated constraints carry units (angles in degrees, residuals marked scaled)."""
    out = tmp_path / "failed.csv"
    status, text, err = run(capsys, "solve", "ascent200", "--max-iter", "0", "--out", str(out))
    assert status == 1 and not out.exists()
    assert "FAILED" in text and "no CSV written" in err and err.count("\n") == 1
    assert "target.flight_path_angle by" in text and " deg" in text and "(scaled)" in text
    assert " rad" not in text
    status, _, err = run(capsys, "solve", "ascent200", "--no-refine", "--mesh-tolerance", "1e-6")
    assert status == 2 and "give one or the other" in err


def test_the_log_holds_every_solve_pass(tmp_path, capsys):
    """A coarse mesh is solved again on refined ones (after a gravity-turn continuation):
    --log keeps every IPOPT run, not the last alone, and a second run replaces the file."""
    log = tmp_path / "ipopt.log"
    status, text, _ = run(capsys, "solve", "ascent200", "--nodes", "20", "--log", str(log))
    assert status == 0 and "refinements" in text
    runs = log.read_text().count("EXIT:")
    assert runs >= 3
    run(capsys, "solve", "ascent200", "--nodes", "20", "--log", str(log))
    assert log.read_text().count("EXIT:") == runs


def test_simulate_text_marks_an_exceeded_path_limit(tmp_path, capsys):
    """An open-loop flight is not held to the limits, but the text says which it exceeds
    (two_stage's q peak against a 30 kPa limit) and which it keeps."""
    from ascent_opt.problem import resolve_problem_path

    path = tmp_path / "tight.toml"
    path.write_text(resolve_problem_path("two_stage").read_text().replace(
        "max_dynamic_pressure = 60000.0", "max_dynamic_pressure = 30000.0", 1))
    assert load_problem(path).limits.max_dynamic_pressure == 30000.0
    status, text, _ = run(capsys, "simulate", str(path))
    lines = {s.split()[0]: s for s in text.splitlines() if s.startswith("  max_")}
    assert status == 0 and "EXCEEDED" in lines["max_dynamic_pressure"]
    assert float(lines["max_dynamic_pressure"].split()[1]) > 100.0
    assert "EXCEEDED" not in lines["max_load_factor"]
