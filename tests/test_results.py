"""Result files: JSON and CSV of a Trajectory and of a Solution, loaded back equal.

Floats are written with 17 significant digits, so a round trip is exact; the tests allow
1e-12 relative anyway, as the issue states.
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
    load_problem,
    load_result,
    save_result,
    simulate,
    solve,
)
from ascent_opt.cli import main
from ascent_opt.results import result_document, series_units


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
    """Summaries equal, NaN equal to NaN."""
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        elif isinstance(x, dict):
            same_summary(x, y)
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
    assert text.startswith("# ascent_opt.result v1 (CSV)")
    df = pd.read_csv(path, comment="#")
    assert list(df.columns[:4]) == ["time [s]", "phase [-]", *[
        f"{n} [{series_units(traj)[n]}]" for n in list(traj.series)[:2]]]
    assert "dynamic_pressure [Pa]" in df.columns and "V [m/s]" in df.columns
    assert len(df) == len(traj.time)
    np.testing.assert_allclose(df["altitude [m]"].to_numpy(), traj["altitude"], rtol=1e-12)
    meta = dict(line[2:].split(": ", 1) for line in text.splitlines()[1:]
                if line.startswith("# "))
    assert json.loads(meta["summary"])["final_mass"] == traj.summary()["final_mass"]
    assert json.loads(meta["problem"])["name"] == "two_stage"


def test_json_is_strict_and_documented(flight, tmp_path):
    problem, traj = flight
    path = save_result(traj, tmp_path / "t.json", problem=problem)
    doc = json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert doc["format"] == "ascent_opt.result" and doc["version"] == 1
    assert doc["problem"]["limits"]["max_axial_load_factor"] == "inf"  # strict JSON
    assert set(result_document(traj)) == set(doc)
    assert result_document(traj)["problem"] is None  # a Trajectory alone has no problem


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
