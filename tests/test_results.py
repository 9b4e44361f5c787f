"""Result files: JSON and CSV of a Trajectory and of a Solution, loaded back equal.

The files hold surface units (angles in degrees, load factors in g0); loading converts
back to SI and radians. Floats are written exactly, and a degree conversion there and
back costs at most an ulp or two; the tests allow 1e-12 relative, as the issue states.
"""

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from ascent_opt import (
    HermiteSimpson,
    LoadedResult,
    bundled_problems,
    load_problem,
    load_result,
    save_result,
    simulate,
    solve,
)
from ascent_opt.cli import main
from ascent_opt.problem import to_dict
from ascent_opt.results import (
    FORMAT,
    dumps,
    result_document,
    series_units,
    surface_units,
)


@pytest.fixture(scope="module")
def flight():
    problem = load_problem("two_stage")
    return problem, simulate(problem)


@pytest.fixture(scope="module")
def solution():
    sol = solve(load_problem("ascent200"), HermiteSimpson(20), "gravity_turn")
    assert sol.success
    return sol


def same_summary(a, b):
    """Summaries equal (floats to 1e-12 relative), NaN equal to NaN."""
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        elif isinstance(x, float):
            assert y == pytest.approx(x, rel=1e-12, abs=1e-300), k
        elif isinstance(x, dict):
            same_summary(x, y)
        elif isinstance(x, list) and x and isinstance(x[0], dict):
            assert len(x) == len(y), k
            for u, v in zip(x, y, strict=True):
                same_summary(u, v)
        else:
            assert x == y, k


def assert_same_flight(loaded, traj):
    assert isinstance(loaded, LoadedResult)
    assert list(loaded.series) == list(traj.series)
    np.testing.assert_allclose(loaded.time, traj.time, rtol=1e-12, atol=0)
    for name, values in traj.series.items():
        np.testing.assert_allclose(loaded[name], values, rtol=1e-12, atol=1e-300, err_msg=name)
    np.testing.assert_array_equal(loaded.phase, traj.phase)
    assert loaded.phase_names == traj.phase_names
    assert loaded.events == traj.events
    assert loaded.losses == traj.losses
    assert loaded.model == traj.model and loaded.success == traj.success


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_trajectory_round_trip(tmp_path, flight, suffix):
    problem, traj = flight
    path = save_result(traj, tmp_path / f"two_stage{suffix}", problem=problem, source="here")
    loaded = load_result(path)
    assert_same_flight(loaded, traj)
    assert loaded.message == traj.message == "burn-out"
    same_summary(loaded.summary(), traj.summary())
    assert loaded.kind == "trajectory" and loaded.nodes == () and loaded.source == "here"
    assert loaded.problem == problem  # the exact inputs, rebuilt and validated
    assert loaded.units["V"] == "m/s" and loaded.units["dynamic_pressure"] == "Pa"
    assert loaded.units["gravity_loss"] == "m/s" and loaded.units["time"] == "s"
    assert loaded.units["gamma"] == "rad"  # the loaded arrays are SI, radians
    # a Trajectory-like immutable object
    with pytest.raises(dataclasses.FrozenInstanceError):
        loaded.time = None
    with pytest.raises(ValueError):
        loaded["V"][0] = 0.0
    assert loaded.sample("V", 100.0) == pytest.approx(traj.sample("V", 100.0), rel=1e-12)
    assert loaded.at_max("dynamic_pressure") == traj.at_max("dynamic_pressure")
    df = loaded.to_pandas()
    assert list(df.columns) == ["phase", *traj.series]
    np.testing.assert_allclose(df["m"].to_numpy(), traj["m"], rtol=1e-12)


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_solution_round_trip(tmp_path, solution, suffix):
    loaded = load_result(save_result(solution, tmp_path / f"sol{suffix}"))
    assert_same_flight(loaded, solution.resimulation)  # the re-flight is the time series
    same_summary(loaded.summary(), solution.summary())  # the optimizer's own summary
    assert loaded.kind == "solution" and loaded.message == solution.status
    assert loaded.problem == solution.problem
    assert [n.name for n in loaded.nodes] == [ph.name for ph in solution.phases]
    for saved, ph in zip(loaded.nodes, solution.phases, strict=True):
        np.testing.assert_allclose(saved.time, ph.time, rtol=1e-12)
        for k in ph.states:
            np.testing.assert_allclose(saved.states[k], ph.states[k], rtol=1e-12, atol=1e-300)
        for k in ph.outputs:
            np.testing.assert_allclose(saved.outputs[k], ph.outputs[k], rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(saved.controls["throttle"], ph.controls["throttle"],
                                   rtol=1e-12)


def test_csv_is_a_spreadsheet_table_with_units(tmp_path, flight):
    problem, traj = flight
    path = save_result(traj, tmp_path / "t.csv", problem=problem)
    text = path.read_text()
    assert text.startswith("# ascent_opt.result v2 (CSV)")
    df = pd.read_csv(path, comment="#")
    units = surface_units(traj.model)
    assert list(df.columns[:4]) == ["time [s]", "phase [-]", *[
        f"{n} [{units[n]}]" for n in list(traj.series)[:2]]]
    assert "dynamic_pressure [Pa]" in df.columns and "V [m/s]" in df.columns
    assert len(df) == len(traj.time)
    np.testing.assert_allclose(df["altitude [m]"].to_numpy(), traj["altitude"], rtol=1e-12)
    meta = dict(line[2:].split(": ", 1) for line in text.splitlines()[1:]
                if line.startswith("# "))
    assert json.loads(meta["final_mass"]) == traj.summary()["final_mass"]
    assert json.loads(meta["definition"])["name"] == "two_stage"
    assert json.loads(meta["problem"]) == "two_stage"


def test_csv_angles_are_degrees_and_load_factors_g0(tmp_path, flight):
    """Every angle column is in degrees and says so; the Trajectory stays in radians."""
    problem, traj = flight
    df = pd.read_csv(save_result(traj, tmp_path / "t.csv", problem=problem), comment="#")
    for name in ("gamma", "alpha", "flight_path_angle"):
        assert f"{name} [deg]" in df.columns, name
        assert f"{name} [rad]" not in df.columns
        np.testing.assert_allclose(df[f"{name} [deg]"].to_numpy(), np.degrees(traj[name]),
                                   rtol=1e-12, atol=1e-12, err_msg=name)
    assert "q_alpha [Pa deg]" in df.columns
    np.testing.assert_allclose(df["q_alpha [Pa deg]"].to_numpy(), np.degrees(traj["q_alpha"]),
                               rtol=1e-12, atol=1e-9)
    assert "load_factor [g0]" in df.columns and "load_factor_axial [g0]" in df.columns
    np.testing.assert_allclose(df["load_factor [g0]"].to_numpy(), traj["load_factor"],
                               rtol=1e-12)
    assert traj["gamma"][0] == pytest.approx(math.pi / 2)  # inside: radians


def test_json_is_strict_and_documented(flight, tmp_path):
    problem, traj = flight
    path = save_result(traj, tmp_path / "t.json", problem=problem)
    doc = json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert doc["format"] == "ascent_opt.result" and doc["version"] == 2
    assert doc["definition"]["limits"]["max_axial_load_factor"] == "inf"  # strict JSON
    assert doc["problem"] == "two_stage" and doc["nondimensional"] is False
    assert set(result_document(traj)) == set(doc)
    assert result_document(traj)["definition"] is None  # a Trajectory alone has no problem
    assert result_document(traj)["problem"] is None
    # angles in degrees, each unit stated
    assert doc["units"]["final_flight_path_angle"] == "deg"
    assert doc["final_flight_path_angle"] == pytest.approx(
        math.degrees(traj["flight_path_angle"][-1]), rel=1e-12)
    assert doc["units"]["gamma"] == "deg" and doc["units"]["alpha"] == "deg"
    np.testing.assert_allclose(doc["flight"]["series"]["gamma"], np.degrees(traj["gamma"]),
                               rtol=1e-12)
    assert doc["units"]["max_load_factor"] == "g0" and doc["units"]["load_factor"] == "g0"
    assert doc["units"]["path_limits"]["max_angle_of_attack"] == "deg"
    assert doc["path_limits"]["max_angle_of_attack"]["limit"] == pytest.approx(
        problem.limits.max_angle_of_attack)  # the problem's own number, deg


def test_solution_nodes_are_saved_in_degrees(tmp_path, solution):
    doc = json.loads(save_result(solution, tmp_path / "sol.json").read_text())
    assert doc["kind"] == "solution" and doc["units"]["objective"] == "m/s"
    node, phase = doc["flight"]["nodes"][-1], solution.phases[-1]
    np.testing.assert_allclose(node["states"]["gamma"], np.degrees(phase.states["gamma"]),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(node["outputs"]["alpha"], np.degrees(phase.outputs["alpha"]),
                               rtol=1e-12, atol=1e-12)
    assert doc["units"]["resim_final_error"]["gamma"] == "deg"
    assert doc["resim_final_error"]["gamma"] == pytest.approx(
        math.degrees(solution.resim_final_error["gamma"]), rel=1e-12, abs=1e-300)


def test_the_one_encoder_writes_strict_json_with_null():
    text = dumps({"nan": math.nan, "inf": np.float64(np.inf), "n": np.int64(3),
                  "a": np.array([1.0, np.nan]), "t": (True, np.bool_(False))})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON {c}")) == {
        "nan": None, "inf": None, "n": 3, "a": [1.0, None], "t": [True, False]}


def test_nonfinite_series_come_back_as_nan(tmp_path, flight):
    problem, traj = flight
    series = dict(traj.series)
    series["gamma"] = np.where(traj.time > traj.time[-1] / 2, np.nan, traj["gamma"])
    holed = dataclasses.replace(traj, series=series)
    for suffix in (".json", ".csv"):
        loaded = load_result(save_result(holed, tmp_path / f"holed{suffix}", problem=problem))
        np.testing.assert_array_equal(np.isnan(loaded["gamma"]), np.isnan(series["gamma"]))
        ok = ~np.isnan(series["gamma"])
        np.testing.assert_allclose(loaded["gamma"][ok], series["gamma"][ok], rtol=1e-12)


def test_a_summary_document_is_refused_by_name(tmp_path, capsys):
    path = tmp_path / "summary.json"
    assert main(["simulate", "two_stage", "--out", str(path)]) == 0
    capsys.readouterr()
    with pytest.raises(ValueError, match="holds no time series"):
        load_result(path)


def version_1_text(traj, problem):
    """A version 1 file as the earlier writer wrote it: SI and radians, summary nested,
    non-finite numbers as strings."""
    def encode(v):
        if isinstance(v, dict):
            return {k: encode(x) for k, x in v.items()}
        if isinstance(v, list):
            return [encode(x) for x in v]
        if isinstance(v, float) and not math.isfinite(v):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return v

    b = traj.losses
    doc = {"format": FORMAT, "version": 1, "kind": "trajectory", "model": traj.model,
           "success": traj.success, "message": traj.message, "summary": traj.summary(),
           "losses": {k: getattr(b, k) for k in ("ideal", "gravity", "drag", "steering",
                                                 "rotation", "achieved")},
           "phase_names": list(traj.phase_names),
           "events": [{"name": e.name, "time": e.time} for e in traj.events],
           "units": {"time": "s", "phase": "-", **series_units(traj)},
           "time": traj.time.tolist(), "phase": traj.phase.tolist(),
           "series": {k: v.tolist() for k, v in traj.series.items()}, "nodes": None,
           "problem": to_dict(problem), "source": None}
    return json.dumps(encode(doc))


def test_version_1_files_still_load(tmp_path, flight):
    problem, traj = flight
    path = tmp_path / "old.json"
    path.write_text(version_1_text(traj, problem))
    loaded = load_result(path)
    assert_same_flight(loaded, traj)
    same_summary(loaded.summary(), traj.summary())
    assert loaded.problem == problem


def test_bad_paths_and_objects(tmp_path, flight):
    _, traj = flight
    with pytest.raises(ValueError, match="must end in .json or .csv"):
        save_result(traj, tmp_path / "t.txt")
    with pytest.raises(TypeError, match="give a Trajectory or a Solution"):
        save_result({"V": [1.0]}, tmp_path / "t.json")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="not an ascent_opt.result file"):
        load_result(other)
    with pytest.raises(ValueError, match="must end in .json or .csv"):
        load_result(tmp_path / "t.txt")


def test_cli_out_csv(tmp_path, capsys, flight):
    problem, traj = flight
    path = tmp_path / "run.csv"
    assert main(["simulate", "two_stage", "--out", str(path)]) == 0
    assert f"results written to {path}" in capsys.readouterr().out
    loaded = load_result(path)
    assert_same_flight(loaded, traj)
    assert loaded.problem == problem and loaded.source.endswith("two_stage.toml")
    assert main(["simulate", "two_stage", "--out", str(tmp_path / "run.txt")]) == 2
    assert "must end in .json or .csv" in capsys.readouterr().err


def test_a_written_file_has_the_permissions_of_a_new_file(tmp_path):
    """Written through a temporary file and a rename, a result file still gets 0666 less
    the umask (a temporary file is 0600), also when it replaces one."""
    import os
    import stat

    from ascent_opt.results import write_atomic

    old = os.umask(0o022)
    try:
        path = tmp_path / "out.json"
        write_atomic(path, "{}")
        assert stat.S_IMODE(path.stat().st_mode) == 0o644
        os.umask(0o077)
        write_atomic(path, "{}")
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_a_nondimensional_csv_names_its_time_so(tmp_path):
    """COPS Goddard is nondimensional: its CSV's time column says so, as its units do."""
    from ascent_opt import load_problem, simulate

    problem = load_problem("goddard_cops")
    path = save_result(simulate(problem), tmp_path / "g.csv", problem=problem)
    header = next(line for line in path.read_text().splitlines() if not line.startswith("#"))
    assert header.startswith("time [nondimensional],phase [-],altitude [nondimensional]")
    assert load_result(path).time.size > 10


def _nulls(value, where="path_limits"):
    """Where ``value`` (nested dicts) holds None."""
    if isinstance(value, dict):
        return [w for k, v in value.items() for w in _nulls(v, f"{where}.{k}")]
    return [where] if value is None else []


@pytest.mark.parametrize("name", bundled_problems())
def test_path_limits_that_do_not_apply_are_left_out_not_null(name):
    """Before: ``path_limits.max_angle_of_attack.peak = null`` in every goddard_cops
    document (its air speed never exceeds 1 m/s, where an angle of attack is defined)."""
    from ascent_opt.pathlimits import MOVING

    problem = load_problem(name)
    traj = simulate(problem)
    doc = json.loads(dumps(result_document(traj, problem)))
    assert _nulls(doc["path_limits"]) == []
    undefined = float(np.max(traj["air_speed"])) <= MOVING
    assert ("max_angle_of_attack" in doc["path_limits"]) is not undefined
    assert doc["units"]["path_limits"].keys() == doc["path_limits"].keys()
    if name == "goddard_cops":
        assert undefined and doc["path_limits"] == {}


def test_a_solve_document_leaves_out_the_limit_that_does_not_apply():
    sol = solve(load_problem("goddard_cops"))
    doc = json.loads(dumps(result_document(sol, series=False)))
    assert max(sol.resimulation["air_speed"]) < 1.0 and doc["path_limits"] == {}
