"""compare(): free steering vs the best gravity turn vs a hand-picked one, and the lecture's
vertical-launch sweep. ascent200 on Hermite-Simpson with 40 intervals per phase.

Each candidate is a restriction of the one before (a gravity turn is a free-steering
trajectory with alpha = 0; a hand-picked gravity turn is a gravity turn with the pitch-over
pinned), so the objective (maximize final speed) can only get worse down the list and,
with the same propellant burnt, the total loss can only grow.
"""

import dataclasses
import json
import math
import re

import pytest

from ascent_opt import Guidance, HermiteSimpson, ProblemError, load_problem, solve
from ascent_opt.cli import main
from ascent_opt.compare import (
    BEST_GRAVITY_TURN,
    FREE,
    HAND_PICKED,
    LECTURE_DRAG_LOSS,
    TABLE_ROWS,
    Comparison,
    ComparisonRow,
    best_gravity_turn,
    compare,
    hand_picked_problem,
    loss_sweep,
    vertical_launch,
    vertical_launch_losses,
)

MESH = HermiteSimpson(40)
HAND = (300.0, 10.0)  # m/s, deg: feasible (the best gravity turn: 141.5 m/s, 4.7 deg)


@pytest.fixture(scope="module")
def problem():
    return load_problem("ascent200")


@pytest.fixture(scope="module")
def result(problem):
    return compare(problem, hand_picked=HAND, method=MESH)


def test_candidates_rank_as_restrictions(result, problem):
    assert isinstance(result, Comparison)
    assert result.labels == (FREE, BEST_GRAVITY_TURN, HAND_PICKED)
    assert result.success
    free, best, hand = result.rows
    assert free.steering == "free" and best.steering == "gravity_turn"
    # losses: free < best gravity turn < hand-picked (the published peer values: ~1684,
    # ~1984, ~2031 m/s at this mesh)
    assert free.losses["total_loss"] < best.losses["total_loss"] < hand.losses["total_loss"]
    assert best.losses["total_loss"] - free.losses["total_loss"] > 200.0
    assert hand.losses["total_loss"] - best.losses["total_loss"] > 10.0
    assert free.final_speed > best.final_speed > hand.final_speed
    # ascent200 peer reference (fine mesh): V(tf) ~ 5102.4 m/s, tf ~ 285.5 s
    assert free.final_speed == pytest.approx(5102.4, abs=5.0)
    assert free.final_time == pytest.approx(285.5, abs=5.0)
    for r in result.rows:
        # same propellant, same model: the same ideal delta-V, closed budgets
        assert r.losses["ideal"] == pytest.approx(free.losses["ideal"], rel=1e-4)
        assert r.losses["ideal"] - r.losses["total_loss"] == pytest.approx(
            r.final_speed - problem.initial.speed, abs=1e-3)
        assert r.objective == pytest.approx(r.final_speed, rel=1e-12)
        assert r.final_altitude == pytest.approx(200e3, abs=1e-3)
        assert r.final_flight_path_angle == pytest.approx(0.0, abs=1e-6)
        # limits hold at the collocation points: q <= 40 kPa, axial n <= 5
        assert r.max_q <= 40e3 * (1 + 1e-6)
        assert r.max_axial_load_factor <= 5.0 * (1 + 1e-6)
        assert 0.0 < r.max_q_time < r.final_time and 5e3 < r.max_q_altitude < 30e3
        assert r.losses["rotation"] == 0.0  # flat Earth
    assert free.max_q == pytest.approx(40e3, rel=1e-5)  # the q limit is active
    assert free.pitchover_angle is None and free.losses["steering"] > 10.0
    assert best.losses["steering"] == 0.0 and hand.losses["steering"] == 0.0
    # the best of the pitch-over starts (the direct solve stops at the 300 m/s bound)
    assert best.objective == pytest.approx(4806.86, abs=0.05)
    assert best.pitchover_speed == pytest.approx(141.5, abs=0.5)
    assert best.pitchover_angle == pytest.approx(4.68, abs=0.05)
    assert (hand.pitchover_speed, hand.pitchover_angle) == pytest.approx(HAND, abs=1e-6)


def test_best_gravity_turn_is_never_worse_than_the_hand_picked_one(problem):
    """The pitch-over problem has several local optima: from the problem's own guess IPOPT
    finds one at the 300 m/s bound (4800.9 m/s), worse than the hand-picked (150 m/s, 5 deg)
    turn (4803.6 m/s). Without pitch-over starts, compare then solves the best gravity turn
    again from the hand-picked solution and finds 4806.9 m/s at (141.5 m/s, 4.7 deg); the
    restriction order holds."""
    result = compare(problem, hand_picked=(150.0, 5.0), method=MESH, pitchover_starts=())
    assert result.success
    free, best, hand = result.rows
    assert hand.objective == pytest.approx(4803.6, abs=0.5)
    assert best.objective > 4806.0
    assert best.pitchover_speed < 250.0  # not the optimum at the bound found directly
    assert free.objective > best.objective > hand.objective
    direct = solve(problem, MESH, "gravity_turn")
    assert direct.objective < hand.objective  # the case the re-solve is for


def test_best_gravity_turn_starts_find_the_better_local_optimum(problem):
    """Pinned pitch-over speeds at 1/4, 1/2, 3/4 of (20, 300) m/s converge to 4803.9,
    4803.8, 4802.9 m/s; the free turn warm-started from the best of them reaches 4806.9 m/s,
    where the direct solve stops at the 300 m/s bound with 4800.9 m/s."""
    direct = best_gravity_turn(problem, MESH, starts=())
    best = best_gravity_turn(problem, MESH)
    assert direct.success and best.success
    assert direct.objective == pytest.approx(4800.90, abs=0.05)
    assert direct.pitchover_speed == pytest.approx(300.0, abs=1e-3)
    assert best.objective == pytest.approx(4806.86, abs=0.05)
    assert best.problem == problem and best.steering == "gravity_turn"
    with pytest.raises(ProblemError, match=r"starts = \(0.5, 1.5\).*1.5 is not"):
        best_gravity_turn(problem, MESH, starts=(0.5, 1.5))
    tilted = problem.replace(initial=dataclasses.replace(problem.initial, flight_path_angle=85.0))
    only = best_gravity_turn(tilted, MESH)  # no vertical rise: the direct solve alone
    assert only.pitchover_speed is None


def test_rows_are_immutable_and_named(result):
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.rows = ()
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.rows[0].final_speed = 0.0
    assert result[HAND_PICKED] is result.rows[2]
    with pytest.raises(KeyError, match="candidates: free steering, best gravity turn"):
        result["nope"]


def test_table_has_one_column_per_candidate(result):
    text = result.table()
    lines = text.splitlines()
    assert lines[0] == "ascent200: maximize final_speed, HermiteSimpson(intervals=40)"
    assert re.split(r"\s{2,}", lines[1].strip()) == [FREE, BEST_GRAVITY_TURN, HAND_PICKED]
    names = [line[: len(max(TABLE_ROWS, key=len))].rstrip() for line in lines[2:]]
    assert names == list(TABLE_ROWS)
    for name in ("final mass [kg]", "final speed [m/s]", "final time [s]", "ideal delta-V [m/s]",
                 "gravity loss [m/s]", "drag loss [m/s]", "steering loss [m/s]",
                 "Earth rotation [m/s]", "total loss [m/s]", "max q [kPa]",
                 "max load factor [g0]", "pitch-over speed [m/s]", "pitch-over angle [deg]"):
        assert name in TABLE_ROWS

    def cells(name):
        line = next(ln for ln in lines if ln.startswith(name + " "))
        return line[len(name):].split()

    total = [float(c) for c in cells("total loss [m/s]")]
    assert total == pytest.approx([r.losses["total_loss"] for r in result.rows], abs=0.06)
    q = [float(c) for c in cells("max q [kPa]")]
    assert q == pytest.approx([r.max_q / 1e3 for r in result.rows], abs=0.006)
    assert cells("pitch-over angle [deg]")[0] == "-"  # free steering has no kick
    assert cells("verdict") == ["verified", "verified", "verified"]
    assert "-0.0" not in text


def test_to_dict_is_strict_json(result, problem):
    doc = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert doc["problem"] == "ascent200" and doc["success"] is True
    assert [r["label"] for r in doc["rows"]] == list(result.labels)
    assert doc["rows"][0]["losses"]["total_loss"] == result.rows[0].losses["total_loss"]
    assert doc["units"]["max_q"] == "Pa"
    assert doc["units"]["final_flight_path_angle"] == "deg"
    assert doc["units"]["max_load_factor"] == "g0" and doc["units"]["objective"] == "m/s"
    assert doc["nondimensional"] is False
    assert doc["definition"]["limits"]["max_dynamic_pressure"] == 40000.0
    assert "solution" not in doc["rows"][0]


def test_compare_json_and_solve_json_share_units(result, problem):
    """``compare --json`` and ``solve --json`` give the same quantity in the same unit and
    the same number: both documents built from the free-steering solution."""
    from ascent_opt.cli import comparison_document, result_document

    compared = comparison_document(result)
    solved = result_document(problem, result[FREE].solution)
    shared = set(compared["units"]) & set(solved["units"])
    assert {"final_flight_path_angle", "max_load_factor", "max_q", "final_altitude",
            "objective", "losses", "pitchover_angle"} <= shared
    for key in shared:
        assert compared["units"][key] == solved["units"][key], key
    row = compared["rows"][0]
    for key in ("final_flight_path_angle", "final_altitude", "final_speed", "objective"):
        assert row[key] == pytest.approx(solved[key], rel=1e-12, abs=1e-12), key
    best = comparison_document(result)["rows"][1]
    assert best["pitchover_angle"] == pytest.approx(
        result_document(problem, result[BEST_GRAVITY_TURN].solution)["pitchover_angle"])


def test_table_units_come_from_the_units_table(result):
    """Each row name carries the display unit of its field (deg, g0, km, kPa)."""
    from ascent_opt.compare import ROW_UNITS
    from ascent_opt.results import surface_units

    units = surface_units()
    for key in ROW_UNITS:
        if key != "objective":
            assert ROW_UNITS[key] == units[key], key
    assert ROW_UNITS["final_flight_path_angle"] == "deg"
    assert ROW_UNITS["max_load_factor"] == ROW_UNITS["max_axial_load_factor"] == "g0"
    assert "final flight-path angle [deg]" in TABLE_ROWS and "max q [kPa]" in TABLE_ROWS


def test_a_failed_candidate_is_marked(result, problem):
    """A solve stopped by IPOPT's iteration limit is a failed candidate: the comparison says
    so and the table marks its column and prints its status."""
    failed = solve(hand_picked_problem(problem, HAND), MESH, "gravity_turn",
                   ipopt={"max_iter": 3})
    assert not failed.success
    assert failed.status == "Maximum_Iterations_Exceeded"
    broken = Comparison(problem, MESH, result.rows[:2]
                        + (ComparisonRow.from_solution(HAND_PICKED, failed),))
    assert not broken.success
    text = broken.table()
    assert "hand-picked FAILED" in text.splitlines()[1]
    assert re.search(r"^verdict\s+verified\s+verified\s+failed$", text, re.M)
    assert f"hand-picked: failed (IPOPT {failed.status})" in text


def test_hand_picked_inputs(problem):
    pinned = hand_picked_problem(problem, Guidance(pitchover_speed=120.0, pitchover_angle=3.0))
    assert pinned.pitchover_speed_bounds == (120.0, 120.0)
    assert pinned.pitchover_angle_bounds == (3.0, 3.0)
    assert pinned.guidance.program == "gravity_turn"
    assert hand_picked_problem(problem, (120.0, 3.0)).pitchover_speed_bounds == (120.0, 120.0)
    with pytest.raises(ProblemError, match="give a Guidance or a pair"):
        hand_picked_problem(problem, "fast")
    with pytest.raises(ProblemError, match="must exceed the initial speed 10 m/s"):
        hand_picked_problem(problem, (5.0, 3.0))
    with pytest.raises(ProblemError, match="pitchover_angle"):
        hand_picked_problem(problem, (100.0, 95.0))
    tilted = problem.replace(initial=dataclasses.replace(problem.initial, flight_path_angle=80.0))
    with pytest.raises(ProblemError, match="no pitch-over to pick"):
        hand_picked_problem(tilted, (100.0, 3.0))


def test_vertical_launch_reproduces_the_lecture_table():
    """Stengel MAE 342, "Typical velocity loss due to drag during launch": vertical launch,
    constant T/W, C_D S/m = 0.0002 m^2/kg, to 80 km: 336 / 474 / 581 m/s (2 %); equal to the
    independent integration of tests/test_lecture.py (333.128 / 471.113 / 576.994, 1e-5)."""
    reference = {2.0: 333.128, 3.0: 471.113, 4.0: 576.994}
    for tw, lecture in LECTURE_DRAG_LOSS.items():
        p = vertical_launch(tw)
        s = p.vehicle.stages[0]
        assert s.drag_coefficient * s.reference_area / p.vehicle.liftoff_mass == pytest.approx(2e-4)
        assert p.vehicle.thrust_to_weight(p.earth.g0) == pytest.approx(tw)
        drag = vertical_launch_losses(tw).drag
        assert drag == pytest.approx(lecture, rel=0.02)
        assert drag == pytest.approx(reference[tw], rel=1e-5)
    with pytest.raises(ProblemError, match="must exceed 1"):
        vertical_launch(0.9)


def test_loss_sweep_grid():
    sweep = loss_sweep([2.0, 3.0, 4.0], [1e-4, 2e-4])
    assert sweep.drag.shape == (2, 3) and sweep.gravity.shape == (2, 3)
    assert sweep.drag[1] == pytest.approx([333.128, 471.113, 576.994], rel=1e-5)
    assert (sweep.drag[0] < sweep.drag[1]).all()  # less C_D S/m, less drag loss
    assert (sweep.total == sweep.drag + sweep.gravity).all()
    with pytest.raises(ValueError):
        sweep.drag[0, 0] = 0.0  # frozen
    df = sweep.to_pandas()
    assert list(df.columns) == ["drag_parameter", "thrust_to_weight", "drag_loss", "gravity_loss",
                                "total_loss"]
    assert len(df) == 6 and math.isclose(df["drag_loss"].iloc[3], sweep.drag[1, 0])


# ---------------------------------------------------------------- the CLI


def test_cli_compare_json_csv_and_plot(tmp_path, capsys):
    out, plot = tmp_path / "cmp.csv", tmp_path / "cmp.png"
    status = main(["compare", "ascent200", "--nodes", "40", "--pitchover", "300", "10",
                   "--json", "--out", str(out), "--plot", str(plot)])
    stdout, err = capsys.readouterr()
    assert status == 0, err
    doc = json.loads(stdout)
    assert doc["success"] is True and doc["method"] == "HermiteSimpson(intervals=40)"
    totals = [r["losses"]["total_loss"] for r in doc["rows"]]
    assert totals[0] < totals[1] < totals[2]
    assert doc["source"].endswith("ascent200.toml")
    lines = out.read_text().splitlines()
    assert lines[0].startswith("label,steering,success,outcome,status,reasons,"
                               "objective [m/s],final_mass [kg]")
    assert "loss_total_loss [m/s]" in lines[0] and len(lines) == 4
    # the units of compare --json in the CSV header: angles in deg, load factors in g0
    header = lines[0].split(",")
    for key in ("final_flight_path_angle", "pitchover_angle", "max_load_factor", "max_q"):
        assert f"{key} [{doc['units'][key]}]" in header, key
    assert "final_flight_path_angle [deg]" in header and "max_load_factor [g0]" in header
    assert lines[3].startswith("hand-picked,gravity_turn,True,")
    assert plot.read_bytes().startswith(b"\x89PNG") and plot.stat().st_size > 50_000


def test_cli_compare_exit_codes(tmp_path, capsys):
    status = main(["compare", "ascent200", "--nodes", "20", "--max-iter", "3", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert status == 1  # the solves failed: the document still comes, marked
    assert doc["success"] is False
    assert all(r["reasons"] for r in doc["rows"] if not r["success"])  # what failed, named
    assert [r["status"] for r in doc["rows"]] == ["Maximum_Iterations_Exceeded"] * 2
    status = main(["compare", "ascent200", "--nodes", "20", "--max-iter", "3"])
    stdout = capsys.readouterr().out
    assert status == 1 and "free steering FAILED" in stdout
    assert "free steering: failed (IPOPT Maximum_Iterations_Exceeded)" in stdout
    status = main(["compare", "ascent200", "--pitchover", "-5", "10"])
    _, err = capsys.readouterr()
    assert status == 2 and err.startswith("ascent-opt: error: ")
    assert "guidance.pitchover_speed = -5 m/s" in err
    status = main(["compare", "ascent200", "--out", str(tmp_path / "x.txt")])
    _, err = capsys.readouterr()
    assert status == 2 and "must end in .json or .csv" in err
    assert main(["compare", "--help"]) == 0
    assert "--pitchover SPEED ANGLE" in capsys.readouterr().out


def test_the_order_holds_by_construction_when_a_re_solve_finds_nothing_better(problem,
                                                                              monkeypatch):
    """A best gravity turn worse than the hand-picked turn it contains, whose warm-started
    re-solve is no better, is replaced by that hand-picked turn (a feasible gravity turn)."""
    import importlib

    cmp = importlib.import_module("ascent_opt.compare")  # the module, not the function
    hand = solve(hand_picked_problem(problem, HAND), MESH, "gravity_turn")
    stuck = solve(problem, MESH, "gravity_turn", ipopt={"max_iter": 1})  # not converged
    assert hand.success and not stuck.converged
    monkeypatch.setattr(cmp, "solve", lambda *args, **kwargs: stuck)  # the re-solve fails
    assert cmp._not_worse_than(stuck, hand, {}) is hand
    far = dataclasses.replace(problem, pitchover_speed_bounds=(20.0, 200.0))  # 300 m/s out
    stuck_far = dataclasses.replace(stuck, problem=far)
    assert cmp._not_worse_than(stuck_far, hand, {}) is stuck_far  # not a point of its problem
