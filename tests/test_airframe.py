"""Moment data of the stacks (Airframe): built from Python or a [vehicle.stages.airframe]
table, refused with a message naming the field, its value and the fix, carried by the
bundled problems whose stages fly in the air."""

import dataclasses
import math
import pickle
import tomllib

import casadi as ca
import numpy as np
import pytest

from ascent_opt.airframe import Airframe, mach_table
from ascent_opt.problem import (
    Limits,
    load_problem,
    problem_from_dict,
    resolve_problem_path,
    to_dict,
)
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage

GOOD = {"reference_length": 3.7, "center_of_pressure": 20.0, "cg_full": 11.3,
        "cg_empty": 17.9, "inertia_full": 8.85e6, "inertia_empty": 2.48e6,
        "gimbal_station": 2.0}
CP_TABLE = [[0.0, 21.0], [0.8, 20.5], [1.2, 19.5], [2.0, 20.0], [5.0, 20.5]]


def airframe(**changes):
    return Airframe(**{**GOOD, **changes})


def stage(**changes):
    return Stage(**{"dry_mass": 8e3, "propellant_mass": 85e3, "thrust_vac": 1.95e6,
                    "isp_vac": 300.0, "name": "first", **changes})


# ---------------------------------------------------------------- construction


def test_construction_defaults_and_tables_stored_as_tuples():
    a = airframe(center_of_pressure=CP_TABLE, normal_force_slope=np.array([[0, 2.3], [1, 2.8]]))
    assert a.center_of_pressure == tuple(tuple(float(v) for v in r) for r in CP_TABLE)
    assert a.normal_force_slope == ((0.0, 2.3), (1.0, 2.8))
    assert (a.thrust_misalignment, a.thrust_dispersion, a.cg_offset) == (0.25, 0.03, 0.0)
    assert airframe().normal_force_slope is None and airframe().center_of_pressure == 20.0
    hash(a)
    assert pickle.loads(pickle.dumps(a)) == a
    assert dataclasses.replace(a, cg_full=12.0).cg_full == 12.0
    # numpy scalars and ints are stored as plain numbers
    b = airframe(cg_full=np.float64(11.3), inertia_full=np.int64(8_850_000))
    assert type(b.cg_full) is float and type(b.inertia_full) is float
    assert b == airframe(inertia_full=8.85e6)


def test_where_is_not_a_field():
    a, b = airframe(), Airframe(**GOOD, where="stage 'first'.airframe")
    assert a == b and hash(a) == hash(b)
    assert "where" not in {f.name for f in dataclasses.fields(Airframe)}
    assert "where" not in to_dict(a)


def test_linear_cg_and_inertia_smooth_tables_and_margin():
    a = airframe(center_of_pressure=CP_TABLE)
    assert a.cg(0.0) == 11.3 and a.cg(1.0) == pytest.approx(17.9)
    assert a.cg(0.5) == pytest.approx(14.6)
    assert a.inertia(0.5) == pytest.approx((8.85e6 + 2.48e6) / 2)
    assert a.cp(1.2) == pytest.approx(19.5, abs=0.1)  # a rounded corner
    assert a.cp(10.0) == pytest.approx(20.5, abs=1e-4)
    assert a.cp(0.4) == pytest.approx(20.75, abs=2e-3)
    assert a.static_margin(1.2, 1.0) == pytest.approx((17.9 - 19.5) / 3.7, abs=0.03)
    assert a.gimbal_arm(0.0) == pytest.approx(9.3)
    assert a.cn_alpha(1.0, 2.5) == 2.5  # None: the stage's lift_curve_slope
    assert airframe(normal_force_slope=2.2).cn_alpha(1.0, 2.5) == 2.2
    mach = ca.SX.sym("mach")
    assert ca.Function("cp", [mach], [a.cp(mach)])(1.2).full().item() == pytest.approx(a.cp(1.2))


def test_stage_carries_an_airframe_and_stays_hashable():
    s = stage(airframe=airframe(), lift_curve_slope=3.0)
    assert s.airframe == airframe() and stage().airframe is None
    hash(s)
    assert pickle.loads(pickle.dumps(s)) == s


def test_an_airframe_needs_a_normal_force_slope():
    """The moments about the cg need C_N_alpha: the stage's lift-curve slope or the
    airframe's own table; with neither the static margin would be that of no force."""
    with pytest.raises(ProblemError, match="lift_curve_slope = 0 and no airframe.normal_force"):
        stage(airframe=airframe())
    assert stage(airframe=airframe(normal_force_slope=2.5)).airframe.normal_force_slope


# ---------------------------------------------------------------- refused input

BAD = {
    "negative reference length": (
        {"reference_length": -1.0}, r"airframe\.reference_length = -1 m: must be positive"),
    "NaN cg": ({"cg_full": math.nan}, r"airframe\.cg_full = nan: must be a finite number in m"),
    "cg below the base": (
        {"cg_empty": 0.0},
        r"airframe\.cg_empty = 0 m: must be positive; stations are measured forward from the "
        r"base"),
    "bool inertia": ({"inertia_full": True}, r"airframe\.inertia_full = True: must be a number"),
    "string inertia": (
        {"inertia_empty": "2e6"}, r"airframe\.inertia_empty = '2e6': must be a number"),
    "zero inertia": ({"inertia_empty": 0}, r"airframe\.inertia_empty = 0 kg m\^2: must be pos"),
    "inf cp": (
        {"center_of_pressure": math.inf}, r"airframe\.center_of_pressure = inf: must be a fin"),
    "cp a string": (
        {"center_of_pressure": "20"}, r"airframe\.center_of_pressure = '20': must be a number"),
    "short cp table": (
        {"center_of_pressure": [[0.0, 20.0]]},
        r"center_of_pressure = \[\[0\.0, 20\.0\]\]: must be a number or a table of at least 2 "
        r"\[mach, x_cp m\] rows"),
    "cp table of three columns": (
        {"center_of_pressure": [[0, 20, 1], [1, 21, 1]]}, r"at least 2 \[mach, x_cp m\] rows"),
    "cp table Mach decreasing": (
        {"center_of_pressure": [[0, 20], [2, 21], [1, 22]]},
        r"center_of_pressure: Mach numbers \[0\.0, 2\.0, 1\.0\] must increase strictly"),
    "cp table with a negative station": (
        {"center_of_pressure": [[0, 20], [1, -1]]},
        r"center_of_pressure = .*: table entries must be finite, the Mach numbers zero or "
        r"positive and each x_cp m positive"),
    "cp table with a bool": (
        {"center_of_pressure": [[0, True], [1, 20]]},
        r"center_of_pressure = True: must be a number"),
    "gimbal ahead of the cg": (
        {"gimbal_station": 12.0},
        r"airframe\.gimbal_station = 12 m is not below the centre of gravity \(cg_full = "
        r"11\.3 m, cg_empty = 17\.9 m\): the gimbal must be aft of the cg, else the engine "
        r"cannot trim; .* below 11\.3 m"),
    "negative gimbal": ({"gimbal_station": -0.5}, r"gimbal_station = -0\.5 m: must be zero"),
    "zero normal-force slope": (
        {"normal_force_slope": 0.0}, r"airframe\.normal_force_slope = 0 1/rad: must be positive"),
    "normal-force table with NaN": (
        {"normal_force_slope": [[0, 2.0], [1, math.nan]]},
        r"normal_force_slope = nan: must be a finite number"),
    "normal-force slope a table": (
        {"normal_force_slope": {"a": 1}}, r"normal_force_slope = \{'a': 1\}: must be a number"),
    "misalignment negative": (
        {"thrust_misalignment": -0.1},
        r"thrust_misalignment = -0\.1 deg: must lie in \[0, 90\] in deg"),
    "dispersion 1": (
        {"thrust_dispersion": 1.0},
        r"thrust_dispersion = 1: must lie in \[0, 1\), the 3-sigma thrust shortfall"),
    "dispersion a bool": ({"thrust_dispersion": False}, r"thrust_dispersion = False: must be a"),
    "negative cg offset": ({"cg_offset": -0.01}, r"cg_offset = -0\.01 m: must be zero or pos"),
    "cg offset beyond the arm": ({"cg_offset": 100.0},
                                 r"cg_offset = 100 m: must be less than the shortest gimbal arm"),
}


@pytest.mark.parametrize("changes, match", BAD.values(), ids=BAD.keys())
def test_bad_airframe_is_refused_with_a_precise_message(changes, match):
    with pytest.raises(ProblemError, match=match):
        airframe(**changes)


def test_messages_start_with_the_given_path():
    with pytest.raises(ProblemError, match=r"^stage 'first'\.airframe\.cg_empty = -40 m"):
        Airframe(**{**GOOD, "cg_empty": -40.0}, where="stage 'first'.airframe")


@pytest.mark.parametrize("value", [{"cg_full": 1.0}, 5.0, "airframe", [GOOD]])
def test_stage_refuses_an_airframe_of_another_type(value):
    with pytest.raises(ProblemError, match=r"stage 'first'\.airframe = .*: must be an Airframe"):
        stage(airframe=value)


def test_mach_table_keeps_the_drag_messages():
    assert mach_table("cd", [[0, 0.3], [1, 0.5]], "C_D") == ((0.0, 0.3), (1.0, 0.5))
    with pytest.raises(ProblemError, match=r"cd = .*: table entries must be finite and non-neg"):
        mach_table("cd", [[0, 0.3], [1, -0.5]], "C_D")
    with pytest.raises(ProblemError, match=r"at least 2 \[mach, C_D\] rows"):
        mach_table("cd", [[0, 0.3]], "C_D")


# ---------------------------------------------------------------- problem files

BASE_TOML = """
name = "airframe"
[vehicle]
payload_mass = 3000.0

[[vehicle.stages]]
name = "first"
dry_mass = 8000.0
propellant_mass = 85000.0
thrust_vac = 1950000.0
thrust_sl = 1770000.0
isp_vac = 300.0
reference_area = 10.75
lift_curve_slope = 2.5

[vehicle.stages.airframe]
reference_length = 3.7
center_of_pressure = [[0.0, 21.0], [0.8, 20.5], [1.2, 19.5], [2.0, 20.0], [5.0, 20.5]]
cg_full = 11.3
cg_empty = 17.9
inertia_full = 8.85e6
inertia_empty = 2.48e6
gimbal_station = 2.0
{extra}
[[vehicle.stages]]
name = "second"
dry_mass = 2000.0
propellant_mass = 20000.0
thrust_vac = 320000.0
isp_vac = 340.0
"""


def write(tmp_path, text):
    path = tmp_path / "airframe.toml"
    path.write_text(text)
    return path


def test_a_subtable_builds_the_stage_airframe(tmp_path):
    p = load_problem(write(tmp_path, BASE_TOML.format(extra="cg_offset = 0.05")))
    first, second = p.vehicle.stages
    assert first.airframe == airframe(center_of_pressure=CP_TABLE, cg_offset=0.05)
    assert second.airframe is None
    assert problem_from_dict(to_dict(p)) == p
    assert pickle.loads(pickle.dumps(p)) == p
    hash(p)


def test_wet_mass_stages_take_an_airframe_too(tmp_path):
    text = BASE_TOML.format(extra="").replace("propellant_mass = 85000.0", "wet_mass = 93000.0")
    assert load_problem(write(tmp_path, text)).vehicle.stages[0].airframe.cg_full == 11.3


BAD_TOML = {
    "unknown key": (
        "x_cg = 3.0",
        r"unknown key 'x_cg' in \[vehicle.stages.airframe\] of stage 'first'; allowed keys: "
        r"reference_length, center_of_pressure, cg_full, .*, cg_offset, gimbal_range$"),
    "where is no key": ('where = "x"', r"unknown key 'where' in \[vehicle.stages.airframe\]"),
    "bad value names the stage": (
        "thrust_dispersion = -0.1", r"^stage 'first'\.airframe\.thrust_dispersion = -0\.1"),
    "a nested table": (
        "cg_offset = 0.0\n[vehicle.stages.airframe.extra]",
        r"unknown key 'extra' in \[vehicle.stages.airframe\] of stage 'first'"),
}


@pytest.mark.parametrize("extra, match", BAD_TOML.values(), ids=BAD_TOML.keys())
def test_bad_airframe_tables_are_refused(tmp_path, extra, match):
    with pytest.raises(ProblemError, match=match):
        load_problem(write(tmp_path, BASE_TOML.format(extra=extra)))


def test_missing_field_and_wrong_type_in_a_problem(tmp_path):
    text = BASE_TOML.format(extra="").replace("cg_empty = 17.9\n", "")
    with pytest.raises(ProblemError, match=r"missing field 'cg_empty' in "
                                           r"\[vehicle.stages.airframe\] of stage 'first'"):
        load_problem(write(tmp_path, text))
    data = tomllib.loads(BASE_TOML.format(extra=""))
    data["vehicle"]["stages"][0]["airframe"] = 3.0
    with pytest.raises(ProblemError, match=r"stage 'first'\.airframe = 3\.0: must be an Airfr"):
        problem_from_dict(data)
    data["vehicle"]["stages"][0]["airframe"] = None  # as to_dict writes a stage without one
    assert problem_from_dict(data).vehicle.stages[0].airframe is None
    data["vehicle"]["stages"][0]["airframe"] = {**GOOD, "gimbal_station": 20.0}
    with pytest.raises(ProblemError, match=r"^stage 'first'\.airframe\.gimbal_station = 20 m "
                                           r"is not below the centre of gravity"):
        problem_from_dict(data)


# ---------------------------------------------------------------- bundled problems

#: The numbers of the bundled files: x_cp, cg_full, cg_empty per stage with moment data.
BUNDLED = {
    "delta3": {"6 boosters + stage 1": (20.5, 10.6, 11.95), "3 boosters + stage 1":
               (23.2, 12.35, 15.1), "stage 1": (25.5, 15.8, 21.8)},
    "two_stage": {"first stage": (CP_TABLE, 11.3, 17.9)},
    "two_stage_leo": {"first": (22.4, 12.55, 20.2)},
    "ascent200": {"stage1": (15.6, 10.8, 9.0)},
}


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_stacks_are_statically_unstable_as_their_comments_say(name):
    problem = load_problem(name)
    assert problem_from_dict(to_dict(problem)) == problem
    expected = BUNDLED[name]
    assert {s.name for s in problem.vehicle.stages if s.airframe is not None} == set(expected)
    for s in problem.vehicle.stages:
        if s.airframe is None:
            continue
        a = s.airframe
        cp, cg_full, cg_empty = expected[s.name]
        assert (a.cg_full, a.cg_empty) == (cg_full, cg_empty)
        cps = [r[1] for r in cp] if isinstance(cp, list) else [cp]
        assert a.center_of_pressure == (tuple(map(tuple, cp)) if isinstance(cp, list) else cp)
        assert min(cps) > max(cg_full, cg_empty)  # cp ahead of the cg: unstable throughout
        for mach in (0.0, 0.9, 1.2, 3.0, 8.0):
            for burned in (0.0, 0.5, 1.0):
                assert a.static_margin(mach, burned) < 0
        # the reference length is the diameter of the stage's reference area
        assert math.pi * a.reference_length**2 / 4 == pytest.approx(s.reference_area, rel=0.01)
        assert a.gimbal_station < min(a.cg_full, a.cg_empty)
        assert a.cn_alpha(0.5, s.lift_curve_slope) > 0
        # I_yy = m L^2 / 12 of the comments: the inertia falls with the mass, in proportion
        assert a.inertia_full > a.inertia_empty


def test_delta3_first_stacks_and_their_published_size():
    stages = load_problem("delta3").vehicle.stages
    assert [s.airframe is not None for s in stages] == [True, True, True, False]
    first = stages[0].airframe
    assert first.center_of_pressure > first.cg_full  # x_cp 20.5 m > cg 10.6 m at lift-off
    assert first.reference_length == 4.0  # the 4 m fairing: reference area 4 pi m^2
    # the cg rises as stage 1 empties, each stack's burn-out below the next one's ignition
    cgs = [(s.airframe.cg_full, s.airframe.cg_empty) for s in stages[:3]]
    assert all(a < b for a, b in cgs)
    # I_yy = m L^2 / 12 with L = 35 m and the file's masses at ignition
    vehicle = load_problem("delta3").vehicle
    for k, s in enumerate(stages[:3]):
        m0 = vehicle.mass_at_ignition(k)
        assert s.airframe.inertia_full == pytest.approx(m0 * 35.0**2 / 12, rel=0.005)
        assert s.airframe.inertia_empty == pytest.approx(
            (m0 - s.propellant_mass) * 35.0**2 / 12, rel=0.005)


@pytest.mark.parametrize("name, length", [("two_stage", 30.0), ("two_stage_leo", 32.0),
                                          ("ascent200", 24.0)])
def test_inertias_are_the_uniform_rod_estimates_of_the_comments(name, length):
    vehicle = load_problem(name).vehicle
    s = vehicle.stages[0]
    m0 = vehicle.mass_at_ignition(0)
    assert s.airframe.inertia_full == pytest.approx(m0 * length**2 / 12, rel=0.005)
    assert s.airframe.inertia_empty == pytest.approx(
        (m0 - s.propellant_mass) * length**2 / 12, rel=0.005)
    assert f"L = {length:g} m" in resolve_problem_path(name).read_text()


# ---------------------------------------------------------------- gimbal limit


def test_max_gimbal_angle():
    assert Limits().max_gimbal_angle == math.inf
    assert Limits(max_gimbal_angle=6).max_gimbal_angle == 6.0
    assert type(Limits(max_gimbal_angle=np.float32(6.0)).max_gimbal_angle) is float
    assert Limits(max_gimbal_angle="inf").max_gimbal_angle == math.inf  # as to_dict writes
    for bad, match in ((0.0, r"= 0 deg: must be positive \(or inf for no limit\)"),
                       (-5.0, r"= -5 deg: must be positive"), (math.nan, r"= nan deg"),
                       (True, r"= True: must be a number in deg"),
                       ("6", r"= '6': must be a number in deg")):
        with pytest.raises(ProblemError, match=r"limits\.max_gimbal_angle " + match):
            Limits(max_gimbal_angle=bad)


def test_max_gimbal_angle_from_a_problem_file_round_trips(tmp_path):
    text = BASE_TOML.format(extra="").replace("[vehicle]", "[limits]\nmax_gimbal_angle = 6.0\n"
                                              "\n[vehicle]", 1)
    p = load_problem(write(tmp_path, text))
    assert p.limits.max_gimbal_angle == 6.0
    assert problem_from_dict(to_dict(p)) == p
    assert to_dict(Limits())["max_gimbal_angle"] == "inf"
