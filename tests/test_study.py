"""Trade studies (ascent_opt.study): paths into a problem, designs, serial against forked
and spawned workers, faults (a raising, a hanging and a dying case), store and resume, ``ascent-opt
sweep``."""

import dataclasses
import json
import math
import os
import subprocess
import sys
import time
from statistics import NormalDist

import numpy as np
import pytest

import ascent_opt.study as study_module
from ascent_opt import HermiteSimpson, ProblemError, load_problem
from ascent_opt.cli import main
from ascent_opt.study import (
    SOLVE_OUTPUTS,
    STUDIES_DIR,
    TIMING_COLUMNS,
    Normal,
    TruncatedNormal,
    Uniform,
    design_cases,
    get_path,
    load_study,
    read_table,
    set_path,
    study,
)

MESH = HermiteSimpson(40)
THRUST = "vehicle.stages[0].thrust_vac"
Q = "limits.max_dynamic_pressure"


@pytest.fixture(scope="module")
def ascent200():
    return load_problem("ascent200")


def untimed(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


# ---------------------------------------------------------------- tasks run by workers
# (top level: spawned workers import this module to unpickle them)


def echo(problem):
    """A cheap task: the varied inputs back."""
    return {"success": True, "q": problem.limits.max_dynamic_pressure}


def raising(problem):
    if problem.limits.max_dynamic_pressure == 200.0:
        raise ValueError("no good at q = 200")
    return echo(problem)


def hanging(problem):
    if problem.limits.max_dynamic_pressure == 200.0:
        time.sleep(600)
    return echo(problem)


def dying(problem):
    if problem.limits.max_dynamic_pressure == 200.0:
        os._exit(1)
    return echo(problem)


def counting(problem):
    """Counts its calls in the file named by $STUDY_COUNTER (one line per case); stops the
    study like a Ctrl-C at q = $STUDY_STOP_AT."""
    q = problem.limits.max_dynamic_pressure
    if str(q) == os.environ.get("STUDY_STOP_AT"):
        raise KeyboardInterrupt
    with open(os.environ["STUDY_COUNTER"], "a") as f:
        f.write(f"{q}\n")
    return echo(problem)


def flaky(problem):
    """Fails the case at q = $STUDY_FAIL_AT (a transient fault), else echoes."""
    q = problem.limits.max_dynamic_pressure
    return {**echo(problem), "success": str(q) != os.environ.get("STUDY_FAIL_AT")}


# ---------------------------------------------------------------- paths


def test_get_and_set_path(ascent200):
    assert get_path(ascent200, THRUST) == 1882944.0
    assert get_path(ascent200, Q) == 40000.0
    changed = set_path(ascent200, THRUST, 2.0e6)
    assert changed.vehicle.stages[0].thrust_vac == 2.0e6
    assert ascent200.vehicle.stages[0].thrust_vac == 1882944.0  # a copy
    assert changed.vehicle.stages[0].isp_vac == 300.0
    assert set_path(ascent200, Q, 3e4).limits.max_dynamic_pressure == 3e4
    assert set_path(ascent200, "guidance.pitchover_angle", 4).guidance.pitchover_angle == 4.0


@pytest.mark.parametrize("path, value, words", [
    (Q, -5.0, ["limits.max_dynamic_pressure", "-5", "positive"]),
    (THRUST, 1e5, ["vehicle.stages[0].thrust_vac = 100000.0", "thrust-to-weight"]),
    ("vehicle.stages[0].thrust", 1.0, ["'vehicle.stages[0].thrust'", "unknown field 'thrust'",
                                       "thrust_vac", "isp_vac"]),
    ("limits.q_max", 1.0, ["unknown field 'q_max' in limits", "max_dynamic_pressure"]),
    ("vehicle.stages[2].isp_vac", 1.0, ["index 2 out of range", "1 entries"]),
    ("limits[0]", 1.0, ["not a list"]),
    ("limits..x", 1.0, ["not a field name"]),
])
def test_bad_paths_and_values_name_them(ascent200, path, value, words):
    with pytest.raises(ProblemError) as e:
        set_path(ascent200, path, value)
    for w in words:
        assert w in str(e.value)


# ---------------------------------------------------------------- designs


def test_distributions_are_validated():
    for bad in (lambda: Uniform(1, 0), lambda: Normal(0, 0), lambda: Normal("a", 1),
                lambda: TruncatedNormal(0, 1, 2, 1), lambda: TruncatedNormal(0, 1, 50, 60)):
        with pytest.raises(ProblemError):
            bad()


def test_grid_is_the_cartesian_product_in_order():
    cases = design_cases({"a": [1, 2, 3], "b": [10.0, 20.0]})
    assert len(cases) == 6
    assert cases[0] == {"a": 1, "b": 10.0} and cases[1] == {"a": 1, "b": 20.0}
    assert cases[-1] == {"a": 3, "b": 20.0}
    with pytest.raises(ProblemError, match="leave n out"):
        design_cases({"a": [1]}, "grid", n=3)
    with pytest.raises(ProblemError, match="needs a list"):
        design_cases({"a": Uniform(0, 1)}, "grid")


def test_a_grid_beyond_max_cases_is_refused_before_it_is_built(monkeypatch):
    """A grid's size is the product of its value counts: 10 x 10 = 100 cases is within a
    limit of 100, 11 x 10 beyond it. A grid of 100^4 = 10^8 cases was built case by case
    (dict after dict, until memory ran out) instead of being refused as n = 10^8 is."""
    monkeypatch.setattr(study_module, "MAX_CASES", 100)
    assert len(design_cases({"a": list(range(10)), "b": list(range(10))})) == 100
    with pytest.raises(ProblemError, match=r"vary: a grid of 11 x 10 = 110 cases; at most 100 "):
        design_cases({"a": list(range(11)), "b": list(range(10))})
    monkeypatch.undo()
    values = [float(v) for v in range(100)]
    with pytest.raises(ProblemError, match=r"100 x 100 x 100 x 100 = 100,000,000 cases; at "
                                           r"most 1,000,000"):
        design_cases({p: values for p in "abcd"})


def test_lhs_hits_every_stratum_once_and_is_deterministic():
    n = 16
    vary = {"u": Uniform(10.0, 20.0), "x": Normal(300.0, 3.0),
            "t": TruncatedNormal(0.3, 0.1, 0.25, 0.4)}
    cases = design_cases(vary, "lhs", n, seed=7)
    assert len(cases) == n
    assert cases == design_cases(vary, "lhs", n, seed=7)
    assert cases != design_cases(vary, "lhs", n, seed=8)
    t = NormalDist(0.3, 0.1)
    a, b = t.cdf(0.25), t.cdf(0.4)
    strata = {
        "u": [int((c["u"] - 10.0) / 10.0 * n) for c in cases],
        "x": [int(NormalDist(300.0, 3.0).cdf(c["x"]) * n) for c in cases],
        "t": [int((t.cdf(c["t"]) - a) / (b - a) * n) for c in cases],
    }
    for name, hit in strata.items():
        assert sorted(hit) == list(range(n)), name
    assert all(0.25 <= c["t"] <= 0.4 for c in cases)


def test_montecarlo_case_k_depends_only_on_seed_and_k():
    vary = {"u": Uniform(0.0, 1.0), "x": Normal(0.0, 1.0), "c": [1, 2, 3]}
    ten = design_cases(vary, "montecarlo", 10, seed=3)
    assert len(ten) == 10
    assert design_cases(vary, "montecarlo", 4, seed=3) == ten[:4]
    assert design_cases(vary, "montecarlo", 10, seed=4) != ten
    assert {c["c"] for c in design_cases(vary, "montecarlo", 50)} == {1, 2, 3}
    for n in (None, 0, 2.5):
        with pytest.raises(ProblemError, match="positive integer"):
            design_cases(vary, "montecarlo", n)


# ---------------------------------------------------------------- running


def test_serial_and_two_workers_give_identical_tables(ascent200):
    vary = {Q: [35e3, 45e3], THRUST: [1.85e6, 1.95e6]}
    serial = study(ascent200, vary, method=MESH)
    pooled = study(ascent200, vary, method=MESH, workers=2)
    assert [r["case"] for r in serial.rows] == [0, 1, 2, 3]
    assert untimed(serial.rows) == untimed(pooled.rows)
    assert [r["objective"] for r in serial.rows] == [r["objective"] for r in pooled.rows]
    row = serial.rows[0]
    assert set(SOLVE_OUTPUTS) <= set(row) and row[Q] == 35e3 and row[THRUST] == 1.85e6
    assert all(r["success"] and r["outcome"] == "verified" and r["error"] == ""
               for r in serial.rows)
    assert math.isclose(row["max_q"], 35e3, rel_tol=0.011)
    s = serial.summary()
    assert s["cases"] == s["succeeded"] == s["ran"] == 4 and s["failed"] == 0
    assert s["cases_per_second"] > 0
    df = serial.to_pandas()
    assert list(df.index) == [0, 1, 2, 3] and df["objective"].tolist() == [
        r["objective"] for r in serial.rows]


def test_workers_fork_unless_other_threads_run(ascent200):
    """Forked workers (no other thread here) and spawned ones (a thread running) give the
    serial table."""
    import threading

    from ascent_opt.study import _pool_context

    vary = {Q: [100.0, 200.0, 300.0]}
    serial = study(ascent200, vary, task=echo)
    alone = sys.platform.startswith("linux") and threading.active_count() == 1
    assert _pool_context().get_start_method() == ("fork" if alone else "spawn")
    forked = study(ascent200, vary, task=echo, workers=2)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        assert _pool_context().get_start_method() == "spawn"
        spawned = study(ascent200, vary, task=echo, workers=2)
    finally:
        stop.set()
        other.join()
    assert untimed(forked.rows) == untimed(spawned.rows) == untimed(serial.rows)
    assert [r["q"] for r in spawned.rows] == [100.0, 200.0, 300.0]


def test_simulate_task(ascent200, tmp_path):
    result = study(ascent200, {THRUST: Uniform(1.8e6, 2.0e6)}, "montecarlo", n=3,
                   task="simulate")
    assert len(result.rows) == 3 and all(r["message"] for r in result.rows)
    assert all(r["final_altitude"] > 1e5 and r["loss_gravity"] > 0 for r in result.rows)
    path = result.to_csv(tmp_path / "sim.csv")
    assert read_table(path) == [{**r, "error": None} for r in result.rows]  # bit for bit


@pytest.mark.parametrize("task, words, kwargs", [
    (raising, "ValueError: no good at q = 200", {"workers": 1}),
    (raising, "ValueError: no good at q = 200", {"workers": 2}),
    (hanging, "timed out after 2 s", {"workers": 2, "timeout": 2.0}),
    (hanging, "timed out after 1.5 s", {"workers": 1, "timeout": 1.5}),
    (dying, "worker process died (exit code 1)", {"workers": 2}),
])
def test_faults_fail_their_case_and_spare_the_others(ascent200, task, words, kwargs):
    result = study(ascent200, {Q: [100.0, 200.0, 300.0, 400.0, 500.0]}, task=task, **kwargs)
    rows = result.rows
    assert [r["case"] for r in rows] == [0, 1, 2, 3, 4]
    assert rows[1]["success"] is False and words in rows[1]["error"]
    assert [r["q"] for r in rows if r["case"] != 1] == [100.0, 300.0, 400.0, 500.0]
    assert all(r["success"] and r["error"] == "" for r in rows if r["case"] != 1)
    assert result.summary()["failed"] == 1


def _study_in_a_daemon(problem, queue):
    try:
        study(problem, {Q: [100.0, 200.0]}, task=echo, workers=2)
        queue.put("ran")
    except ProblemError as e:
        queue.put(str(e))


def test_a_daemonic_process_cannot_run_workers_and_says_so(ascent200):
    """A study inside a study's (or Dask's) worker, which may not start processes, is
    refused with the reason instead of failing in multiprocessing."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_study_in_a_daemon, args=(ascent200, queue), daemon=True)
    proc.start()
    said = queue.get(timeout=60)
    proc.join()
    assert "workers = 2" in said and "daemonic process" in said


def test_invalid_case_is_a_failed_row(ascent200):
    # each value is valid alone; together the vehicle cannot lift off
    vary = {THRUST: [1.3e6, 1.9e6], "vehicle.stages[0].dry_mass": [12000.0, 30000.0]}
    result = study(ascent200, vary, task="simulate")
    assert [r["success"] for r in result.rows] == [True, False, True, True]
    assert "invalid case" in result.rows[1]["error"]
    assert "thrust-to-weight" in result.rows[1]["error"]


def test_resume_runs_only_the_missing_cases(ascent200, tmp_path, monkeypatch):
    counter = tmp_path / "calls.txt"
    monkeypatch.setenv("STUDY_COUNTER", str(counter))
    store = tmp_path / "store.csv"
    vary = {Q: [100.0, 200.0, 300.0, 400.0, 500.0]}
    monkeypatch.setenv("STUDY_STOP_AT", "300.0")
    with pytest.raises(KeyboardInterrupt):  # stopped at case 2: cases 0 and 1 stored
        study(ascent200, vary, task=counting, store=store)
    monkeypatch.delenv("STUDY_STOP_AT")
    assert [r["case"] for r in read_table(store)] == [0, 1]
    assert store.read_text().count("case,") == 1
    full = study(ascent200, vary, task=counting, store=store)
    assert counter.read_text().split() == ["100.0", "200.0", "300.0", "400.0", "500.0"]  # once
    assert [r["q"] for r in full.rows] == [100.0, 200.0, 300.0, 400.0, 500.0]
    assert full.summary()["ran"] == 3
    again = study(ascent200, vary, task=counting, store=store, workers=2)
    assert again.summary()["ran"] == 0 and len(counter.read_text().split()) == 5
    assert untimed(again.rows) == untimed(full.rows)
    assert [r["case"] for r in read_table(store)] == [0, 1, 2, 3, 4]
    with pytest.raises(ProblemError, match="another study"):
        study(ascent200, {Q: [100.0, 250.0, 300.0, 400.0, 500.0]}, task=counting, store=store)


def test_a_store_keeps_only_the_same_studys_rows(ascent200, tmp_path):
    """A resumed study keeps stored rows only if they were run with its task, method,
    sensitivities, varied paths and problem; a file that is no study table, or whose rows
    were another study's, is refused before anything is written to it; a row cut off by a
    kill is run again."""
    store = tmp_path / "store.csv"
    vary = {Q: [100.0, 200.0]}
    study(ascent200, vary, task=echo, store=store)
    text = store.read_text()
    assert text.splitlines()[0].split(",").count("success") == 1
    heavier = set_path(ascent200, "vehicle.payload_mass", 100.0)
    drag = set_path(ascent200, "vehicle.stages[0].drag_coefficient", 0.31)  # a model parameter
    for kwargs, words in [({"task": counting}, "test_study.echo there, test_study.counting here"),
                          ({"problem": heavier}, "problem"), ({"problem": drag}, "problem"),
                          ({"problem": set_path(ascent200, "limits.max_axial_load_factor", 4.0)},
                           "problem"),
                          ({"vary": {Q: [100.0, 200.0], THRUST: [1.9e6]}}, "inputs")]:
        with pytest.raises(ProblemError, match="another study's") as e:
            study(**{"problem": ascent200, "vary": vary, "task": echo, "store": store,
                     **kwargs})
        assert words in str(e.value)
        assert store.read_text() == text  # refused before writing
    other = tmp_path / "trajectory.csv"
    other.write_text("time,altitude\n0,1\n")
    with pytest.raises(ProblemError, match="not a study table"):
        study(ascent200, vary, task=echo, store=other)
    assert other.read_text() == "time,altitude\n0,1\n"
    full = tmp_path / "full.csv"
    full.write_text(text)
    for cut in (text.rindex(","), len(text) - 10):  # the last row cut off mid-line
        store.write_text(text[:cut])
        again = study(ascent200, vary, task=echo, store=store)
        assert again.summary()["ran"] == 1 and [r["q"] for r in again.rows] == [100.0, 200.0]
        assert untimed(read_table(store)) == untimed(read_table(full))
    keyless = tmp_path / "to_csv.csv"
    again.to_csv(keyless)
    with pytest.raises(ProblemError, match="carry no study key"):
        study(ascent200, vary, task=echo, store=keyless)


def test_inputs_valid_only_together_and_distributions_drawn_inside_are_accepted():
    """A value is checked alone, else in the first case that has it (a tilted start is
    valid only with a speed); a distribution by its median (its bounds are never drawn)."""
    two_stage = load_problem("two_stage")  # starts at rest, vertical
    vary = {"initial.speed": [10.0, 20.0], "initial.flight_path_angle": [85.0, 90.0]}
    assert len(study(two_stage, vary, task=echo).rows) == 4
    with pytest.raises(ProblemError, match="flight_path_angle = 85 deg with initial.speed = 0"):
        study(two_stage, {"initial.flight_path_angle": [85.0, 90.0]}, task=echo)
    lhs = {Q: Uniform(0.0, 5e4), "vehicle.stages[0].isp_vac": TruncatedNormal(300, 5, 0, 400)}
    assert len(study(two_stage, lhs, "lhs", n=3, task=echo).rows) == 3


def test_study_arguments_are_checked(ascent200):
    for kwargs, words in [({"task": "fly"}, "task = 'fly'"), ({"workers": 0}, "workers"),
                          ({"timeout": -1}, "timeout"), ({"vary": {}}, "vary"),
                          ({"vary": {"limits.q": [1.0]}}, "unknown field 'q'"),
                          ({"vary": {Q: [-1.0]}}, "max_dynamic_pressure = -1"),
                          ({"vary": {Q: Uniform(-100.0, -50.0)}, "design": "lhs", "n": 2},
                           "its median -75 is invalid: limits.max_dynamic_pressure = -75"),
                          ({"vary": {THRUST: [1.9e6], "vehicle.stages[00].thrust_vac": [2e6]}},
                           "name the same input"),
                          ({"vary": {Q: [1.0]}, "task": "simulate"}, "limits do not act"),
                          ({"seed": 7}, "a grid draws nothing"),
                          ({"design": "lhs", "n": 10**11}, "at most 1,000,000 cases"),
                          ({"method": "hs", "task": "solve"}, "method = 'hs'"),
                          ({"method": HermiteSimpson(20)}, "only a task = 'solve'"),
                          ({"method": HermiteSimpson(100000), "task": "solve"}, "GiB"),
                          ({"sensitivities": "no"}, "sensitivities = 'no'"),
                          ({"scheduler": "tcp://localhost:1", "workers": 2}, "with a scheduler"),
                          ({"store": "table.json"}, "ending in .csv"),
                          ({"store": "/nonexistent/t.csv"}, "does not exist")]:
        kw = {"vary": {Q: [1.0]}, "task": echo, **kwargs}
        with pytest.raises(ProblemError, match=words.replace("(", r"\(")):
            study(ascent200, **kw)
    with pytest.raises(ProblemError, match="give a Problem"):
        study("ascent200", {Q: [1.0]}, task=echo)


# ---------------------------------------------------------------- study files and the CLI


def test_bundled_study_file():
    spec = load_study(STUDIES_DIR / "ascent200_q_tw.toml")
    assert spec["problem"].name == "ascent200" and spec["method"] == MESH
    assert len(design_cases(spec["vary"], spec["design"])) == 9


def test_cli_sweep_of_the_bundled_study(capsys, tmp_path):
    out = tmp_path / "q_tw.csv"
    status = main(["sweep", str(STUDIES_DIR / "ascent200_q_tw.toml"), "--json",
                   "--out", str(out)])
    doc = json.loads(capsys.readouterr().out)
    assert status == 0
    assert len(doc["rows"]) == 9 and doc["summary"]["succeeded"] == 9
    assert len(read_table(out)) == 9
    status = main(["sweep", "ascent200_q_tw", "--out", str(out)])  # resumed: nothing to run
    text = capsys.readouterr().out
    assert status == 0 and "9 of 9 cases succeeded" in text and "0 run" in text


@pytest.mark.parametrize("body, words", [
    ('problem = "ascent200"\n[vary]\n"limits.q" = [1.0]\n',
     ['key vary."limits.q"', "unknown field 'q'"]),
    ('problem = "nope"\n[vary]\n"limits.max_dynamic_pressure" = [1.0]\n', ["key problem"]),
    ('problem = "ascent200"\ndesign = "lhs"\n[vary]\n'
     '"limits.max_dynamic_pressure" = {dist = "normal", mean = 4e4}\n',
     ['key vary."limits.max_dynamic_pressure"', "missing 'sd'"]),
    ('problem = "ascent200"\ndesign = "lhs"\n[vary]\n'
     '"limits.max_dynamic_pressure" = {dist = "normal", mean = 4e4, sd = 1e3}\n', ["key n"]),
    ('problem = "ascent200"\nmethod = {kind = "hs", nodes = 0}\n[vary]\n'
     '"limits.max_dynamic_pressure" = [1.0]\n', ["key method.nodes"]),
    ('problem = "ascent200"\nworkers = 3\n[vary]\n"limits.max_dynamic_pressure" = [1.0]\n',
     ["key workers", "allowed keys"]),
    ('problem = "ascent200"\n[vary]\nlimits.max_dynamic_pressure = [1.0]\n',
     ["key vary.limits", '"limits.max_dynamic_pressure" = [...]']),
    ('problem = "ascent200"\nseed = 7\n[vary]\n"limits.max_dynamic_pressure" = [1.0]\n',
     ["key seed", "a grid draws nothing"]),
    ('problem = "ascent200"\nname = 5\n[vary]\n"limits.max_dynamic_pressure" = [1.0]\n',
     ["key name", "must be a string"]),
    ('problem = "ascent200"\nmethod = {kind = "hs", nodes = 20, degree = 7}\n[vary]\n'
     '"limits.max_dynamic_pressure" = [1.0]\n', ["key method.degree", "only kind = 'lgr'"]),
    ('problem = "ascent200"\n', ["missing key 'vary'"]),
    ('problem = "ascent200"\n[vary\n', ["not valid TOML"]),
])
def test_cli_bad_study_file_is_one_line(capsys, tmp_path, body, words):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    status = main(["sweep", str(path)])
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("ascent-opt: error: ")
    for w in [str(path), *words]:
        assert w in err


def test_study_problem_path_is_relative_to_the_study_file(tmp_path, capsys):
    (tmp_path / "sub").mkdir()
    problem = STUDIES_DIR.parent / "problems" / "ascent200.toml"
    (tmp_path / "sub" / "mine.toml").write_text(
        problem.read_text().replace('name = "ascent200"', 'name = "mine"', 1))
    study_file = tmp_path / "sub" / "s.toml"
    study_file.write_text('problem = "mine.toml"\ntask = "simulate"\n[vary]\n'
                          '"guidance.pitchover_angle" = [4.0, 5.0]\n')
    status = main(["sweep", str(study_file), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert status == 0 and doc["problem"] == "mine" and len(doc["rows"]) == 2


def test_cli_sweep_exit_status_and_bad_flags(capsys, tmp_path):
    study_file = tmp_path / "s.toml"
    study_file.write_text('problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                          '"guidance.pitchover_speed" = [50.0, 150.0]\n')  # 50 m/s: the ground
    status = main(["sweep", str(study_file)])
    out, err = capsys.readouterr()
    assert status == 1 and "1 of 2 cases succeeded" in out
    for flags, words in [(["--out", str(tmp_path / "t.json")], "must end in .csv"),
                         (["--workers", "0"], "--workers 0"), (["--timeout", "0"], "--timeout"),
                         (["--out", str(tmp_path / "no" / "t.csv")], "does not exist")]:
        assert main(["sweep", str(study_file), *flags]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err


def test_cli_sweep_with_workers_as_a_process(tmp_path):
    """The command line as installed: worker processes from ``python -m ascent_opt``."""
    out = tmp_path / "q_tw.csv"
    run = subprocess.run([sys.executable, "-m", "ascent_opt", "sweep", "ascent200_q_tw",
                          "--workers", "2", "--timeout", "60", "--json", "--out", str(out)],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert doc["summary"]["succeeded"] == 9 and [r["case"] for r in doc["rows"]] == list(range(9))
    assert len(read_table(out)) == 9


# ---------------------------------------------------------------- sensitivities and plots


@pytest.fixture(scope="module")
def q_grid():
    problem = load_problem("ascent200")
    vary = {"limits.max_dynamic_pressure": [35e3, 45e3],
            "vehicle.stages[0].isp_vac": [290.0, 300.0]}
    return problem, study(problem, vary, method=HermiteSimpson(40), sensitivities=True)


def test_a_solve_study_reports_the_sensitivities_to_its_inputs(q_grid):
    from ascent_opt import solve
    from ascent_opt.sensitivity import sensitivities

    problem, result = q_grid
    row = result.rows[3]
    case = set_path(set_path(problem, "limits.max_dynamic_pressure", 45e3),
                    "vehicle.stages[0].isp_vac", 300.0)
    direct = sensitivities(solve(case, HermiteSimpson(40)), list(result.inputs))
    for path in result.inputs:
        assert row[f"d_objective/d_{path}"] == pytest.approx(direct[path], rel=1e-9)
    assert all(r["d_objective/d_vehicle.stages[0].isp_vac"] > 0 for r in result.rows)


def test_study_plots_draw_the_table(q_grid):
    from ascent_opt.plotting import (
        plot_carpet,
        plot_dispersion,
        plot_scatter_matrix,
        plot_sensitivities,
        plot_study,
    )

    _, result = q_grid
    ax = plot_carpet(result)
    xs, ys = ax.lines[0].get_data()
    assert sorted(zip(xs, ys, strict=True)) == sorted(
        (r["limits.max_dynamic_pressure"], r["vehicle.stages[0].isp_vac"]) for r in result.rows)
    assert ax.get_xlabel() == "limits.max_dynamic_pressure"
    assert plot_study(result).get_title() == ax.get_title()  # a 2 x 2 grid: the carpet
    hist = plot_dispersion(result)
    assert sum(p.get_height() for p in hist.containers[0]) == 4  # the bars, not the band
    bars = plot_sensitivities(result)
    mean = np.mean([r["d_objective/d_vehicle.stages[0].isp_vac"] for r in result.rows])
    assert bars.patches[1].get_width() == pytest.approx(mean)
    assert len(plot_scatter_matrix(result).axes) == 9


def test_the_table_and_the_study_figure_show_the_sensitivities(q_grid):
    from ascent_opt.plotting import study_figure

    _, result = q_grid
    head, *body = result.table().splitlines()
    assert head.split()[-4:] == ["d/d", "max_dynamic_pressure", "d/d", "isp_vac"]
    path = "vehicle.stages[0].isp_vac"
    assert float(body[3].split()[-1]) == pytest.approx(result.rows[3][f"d_objective/d_{path}"],
                                                       rel=1e-5)
    carpet, bars = study_figure(result)
    assert carpet.figure is bars.figure and carpet.get_xlabel() == result.inputs[0]
    mean = np.mean([r[f"d_objective/d_{path}"] for r in result.rows])
    percent = 0.01 * np.mean([r[path] for r in result.rows])
    assert bars.patches[1].get_width() == pytest.approx(mean * percent)
    assert "per 1 % of the input" in bars.get_xlabel()
    failed = dataclasses.replace(result, rows=[
        {**r, "success": False, f"d_objective/d_{path}": 1e9} if k == 0 else r
        for k, r in enumerate(result.rows)])
    rest = result.rows[1:]  # the succeeded cases alone
    assert study_figure(failed)[1].patches[1].get_width() == pytest.approx(
        np.mean([r[f"d_objective/d_{path}"] for r in rest])
        * 0.01 * np.mean([r[path] for r in rest]))
    plain = dataclasses.replace(result, rows=[
        {k: v for k, v in r.items() if not k.startswith("d_objective")} for r in result.rows])
    assert len(study_figure(plain)) == 1 and "d/d" not in plain.table()


def test_sweep_with_sensitivities_and_a_plot(tmp_path, capsys):
    png = tmp_path / "carpet.png"
    assert main(["sweep", "ascent200_q_tw", "--sensitivities", "--plot", str(png),
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert all(math.isfinite(r["d_objective/d_limits.max_dynamic_pressure"])
               for r in doc["rows"])
    assert png.read_bytes().startswith(b"\x89PNG")
    assert main(["sweep", "ascent200_q_tw", "--sensitivities", "--scheduler"]) == 2


def test_the_table_as_parquet(q_grid, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    _, result = q_grid
    back = pd.read_parquet(result.to_parquet(tmp_path / "study.parquet"))
    assert back["objective"].tolist() == [r["objective"] for r in result.rows]
    assert list(back.columns) == result.columns()


def test_study_and_wind_files_are_read_as_carefully_as_problem_files(tmp_path):
    """One reader for every TOML input: a directory or an oversized file is refused by name."""
    from ascent_opt.models.winds import load_wind_cases

    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(ProblemError, match=r"study file '.*folder\.toml' is a directory"):
        load_study(folder)
    big = tmp_path / "big.toml"
    big.write_text("#" * (2 << 20))
    with pytest.raises(ProblemError, match=r"wind-case file '.*big\.toml' is larger than the 1"):
        load_wind_cases(big)


def test_a_study_method_without_a_kind_is_the_problems_default_as_on_the_command_line(
        tmp_path):
    from ascent_opt.nlp.transcription import HermiteSimpson, Radau

    for problem, kind in (("delta3", Radau), ("ascent200", HermiteSimpson)):
        path = tmp_path / f"{problem}.toml"
        path.write_text(f'problem = "{problem}"\nmethod = {{nodes = 6}}\n'
                        '[vary]\n"limits.max_dynamic_pressure" = [40e3, 50e3]\n')
        method = load_study(path)["method"]
        assert type(method) is kind and method.count == 6


def test_study_plots_show_the_succeeded_cases_and_any_input():
    """The line over one input runs through the succeeded cases (failed ones marked on the
    axis); an input of words gets a histogram, not a traceback; a simulate study plots its
    final speed."""
    from ascent_opt.plotting import plot_study
    from ascent_opt.study import StudyResult

    def rows(inputs, outputs, task="solve"):
        table = [{"case": k, **i, **o, "error": ""} for k, (i, o) in
                 enumerate(zip(inputs, outputs, strict=True))]
        return StudyResult(table, tuple(inputs[0]), 1.0, len(table), task)

    line = plot_study(rows([{Q: 1.0}, {Q: 2.0}, {Q: 3.0}],
                           [{"objective": 10.0, "success": True},
                            {"objective": 20.0, "success": True},
                            {"objective": 1e4, "success": False}]))
    assert list(line.lines[0].get_ydata()) == [10.0, 20.0]
    assert list(line.lines[1].get_xdata()) == [3.0]  # the failed case, on the axis
    words = plot_study(rows([{"vehicle.name": "a"}, {"vehicle.name": "b"}],
                            [{"objective": 1.0, "success": True}] * 2))
    assert words.get_title() == "objective: 2 of 2 cases"
    grid = [{Q: q, THRUST: t} for q in (1.0, 2.0) for t in (3.0, 4.0)]
    flown = plot_study(rows(grid, [{"final_speed": v, "success": True} for v in range(4)],
                            task="simulate"))
    assert flown.get_title() == "final speed over the study"


def test_retry_failed_runs_the_stored_failures_again(ascent200, tmp_path, monkeypatch):
    store = tmp_path / "store.csv"
    vary = {Q: [100.0, 200.0, 300.0]}
    monkeypatch.setenv("STUDY_FAIL_AT", "200.0")
    first = study(ascent200, vary, task=flaky, store=store)
    assert [r["success"] for r in first.rows] == [True, False, True]
    monkeypatch.delenv("STUDY_FAIL_AT")
    kept = study(ascent200, vary, task=flaky, store=store)
    assert kept.summary()["ran"] == 0 and not kept.rows[1]["success"]
    retried = study(ascent200, vary, task=flaky, store=store, retry_failed=True)
    assert retried.summary()["ran"] == 1 and all(r["success"] for r in retried.rows)
    again = study(ascent200, vary, task=flaky, store=store)  # the new row replaced it
    assert again.summary()["ran"] == 0 and all(r["success"] for r in again.rows)
    assert main(["sweep", "ascent200_q_tw", "--retry-failed"]) == 2
