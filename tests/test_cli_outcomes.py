"""The command line says what a result is worth: exit 0 only for a verified answer, 1 for
an inaccurate or failed one (its JSON still printed), 2 for bad input (one line naming
it, no traceback), 130 for Ctrl-C (at once, one line, no result file)."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from ascent_opt.cli import main
from ascent_opt.problem import resolve_problem_path


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_verified_solve_exits_0_and_says_so(capsys):
    code, out, _ = run(capsys, "solve", "goddard_cops", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["success"] is True and doc["outcome"] == "verified"
    assert doc["verdict"].startswith("verified")


def test_inaccurate_solve_exits_1_with_the_misses_in_words(capsys):
    code, out, _ = run(capsys, "solve", "two_stage_leo", "--no-refine")
    assert code == 1
    assert out.splitlines()[0].startswith("two_stage_leo: INACCURATE (IPOPT Solve_Succeeded")
    assert "the re-flight misses (not a verified answer):" in out
    assert "re-flown q exceeds max_dynamic_pressure by" in out


def test_failed_round_earth_solve_exits_1_with_its_json(capsys):
    code, out, err = run(capsys, "solve", "delta3", "--max-iter", "5", "--json")
    assert code == 1 and err == ""
    doc = json.loads(out)
    assert doc["outcome"] == "failed" and doc["status"] == "Maximum_Iterations_Exceeded"
    assert doc["verdict"].startswith("failed: IPOPT Maximum_Iterations_Exceeded")


def test_flight_into_the_ground_exits_1(capsys):
    code, out, _ = run(capsys, "simulate", "two_stage_leo")
    assert code == 1 and "ground impact" in out and "(FAILED)" in out


def test_results_are_written_atomically_and_never_over_the_problem(tmp_path, capsys):
    """A problem file may end in .json too (any name is a path); --out never replaces it."""
    problem = tmp_path / "p.json"
    problem.write_text(resolve_problem_path("goddard_cops").read_text())
    before = problem.read_text()
    code, _, err = run(capsys, "solve", str(problem), "--out", str(problem))
    assert code == 2 and "is the problem file that was read" in err
    assert problem.read_text() == before
    code, _, _ = run(capsys, "solve", str(problem), "--out", str(tmp_path / "r.json"))
    assert code == 0 and json.loads((tmp_path / "r.json").read_text())["success"] is True
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json", "r.json"]  # no temp


BAD_CLI = [
    (["solve", "ascent200", "--nodes", "0"], "--nodes 0: must be a positive integer"),
    (["solve", "ascent200", "--nodes", "2.5"], "invalid int value"),
    (["solve", "two_stage", "--method", "trapezoidal", "--nodes", "99999"],
     "--nodes 99999: the NLP would need about"),
    (["solve", "ascent200", "--method", "simpson"], "invalid choice: 'simpson'"),
    (["solve", "ascent200", "--steering", "sideways"], "invalid choice: 'sideways'"),
    (["solve", "ascent200", "--mesh-tolerance", "-1"], "--mesh-tolerance -1.0: must be positive"),
    (["solve", "ascent200", "--max-iter", "-2"], "--max-iter -2: must be zero or a positive"),
    (["solve", "ascent200", "--log", "/nonexistent-dir/ipopt.log"],
     "--log '/nonexistent-dir/ipopt.log': the directory '/nonexistent-dir' does not exist"),
    (["solve", "ascent200", "--out", "/nonexistent-dir/r.json"], "does not exist"),
    (["solve", "ascent200", "--out", "r.txt"], "--out 'r.txt': the file name must end in"),
    (["solve", "ascent200", "--plot", "r.jpg"], "--plot 'r.jpg': the file name must end in"),
    (["simulate", "ascent200", "--out", "/"], "--out '/'"),
    (["compare", "ascent200", "--pitchover", "5", "1"], "must exceed the initial speed"),
    (["compare", "ascent200", "--out", "/nonexistent-dir/c.csv"], "does not exist"),
    (["validate", "no_such_problem"], "is neither a file nor a bundled problem"),
    (["validate", "/dev/zero"], "is a device"),
    (["validate", "/"], "is a directory"),
    (["simulate", "missing.toml"], "does not exist"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
]


@pytest.mark.parametrize("argv, match", BAD_CLI, ids=[" ".join(a) for a, _ in BAD_CLI])
def test_bad_command_lines_are_one_named_line(argv, match, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert match in err
    assert "Traceback" not in err and "Traceback" not in out
    lines = [ln for ln in err.splitlines() if ln.startswith("ascent-opt: error:")]
    assert len(lines) == 1
    assert list(tmp_path.iterdir()) == []  # nothing written


def solve_in_subprocess(tmp_path):
    """A solve big enough to be interrupted mid-IPOPT: two_stage on Trapezoidal(3000)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "ascent_opt", "solve", "two_stage", "--method", "trapezoidal",
         "--nodes", "3000", "--progress", "--out", str(tmp_path / "r.json")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)


def wait_for_ipopt(proc):
    for line in proc.stderr:  # the first IPOPT iteration: the solve is under way
        if line.startswith("ipopt iter"):
            return
    raise AssertionError("the solve never started iterating")


@pytest.mark.parametrize("presses", [1, 2])
def test_ctrl_c_stops_the_solve_at_once(tmp_path, presses):
    """Measured: 0.1-1 s from SIGINT to exit (one Trapezoidal(3000) iteration); before,
    the run went on into the elastic diagnosis and exited 0 with success true."""
    proc = solve_in_subprocess(tmp_path)
    wait_for_ipopt(proc)
    t0 = time.perf_counter()
    for _ in range(presses):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.05)
    out, err = proc.communicate(timeout=60)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 130
    assert err.rstrip().splitlines()[-1] == "ascent-opt: interrupted"
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert out == ""
    assert not (tmp_path / "r.json").exists()
    assert elapsed < 30
