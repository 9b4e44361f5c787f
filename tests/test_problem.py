"""Problem definitions: Python API == TOML, bundled problems, pickling, refused input.

Every refusal is pinned by its message: it must name the field and the bad value.
"""

import math
import pickle

import pytest

from ascent_opt.earth import Earth
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.problem import (
    Guidance,
    Limits,
    Problem,
    Target,
    bundled_problems,
    load_problem,
    problem_from_dict,
)
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage, Vehicle

EXPECTED_BUNDLED = {
    "lecture_gravity_drag",
    "lecture_drag_tw2",
    "lecture_drag_tw3",
    "lecture_drag_tw4",
    "two_stage",
}

CD_TABLE = ((0.0, 0.3), (0.8, 0.35), (1.1, 0.55), (2.0, 0.4), (5.0, 0.3))

#: One problem using most sections, as TOML ...
FULL_TOML = """
name = "api_vs_toml"
description = "A test problem."
model = "flat"
flat_gravity = "inverse_square"
stop_altitude = 120000.0
objective = "minimize total_loss"
max_time = 900

[earth]
g0 = 9.807

[atmosphere]
model = "us76"

[guidance]
program = "gravity_turn"
pitchover_speed = 70.0
pitchover_angle = 3.5

[limits]
max_dynamic_pressure = 60000.0
max_load_factor = inf

[target]
altitude = 200000.0
flight_path_angle = 0.0

[vehicle]
name = "test rocket"
payload_mass = 3000.0

[[vehicle.stages]]
name = "first"
dry_mass = 8000.0
propellant_mass = 85000.0
thrust_vac = 1950000.0
thrust_sl = 1770000.0
isp_vac = 300.0
reference_area = 10.75
drag_coefficient = [[0.0, 0.3], [0.8, 0.35], [1.1, 0.55], [2.0, 0.4], [5.0, 0.3]]
coast_after = 5.0

[[vehicle.stages]]
name = "second"
dry_mass = 2000
propellant_mass = 20000
thrust_vac = 320000
isp_vac = 340
"""


def full_problem_api():
    """... and the same problem written in Python."""
    first = Stage(dry_mass=8000.0, propellant_mass=85000.0, thrust_vac=1.95e6, thrust_sl=1.77e6,
                  isp_vac=300.0, reference_area=10.75, drag_coefficient=CD_TABLE,
                  coast_after=5.0, name="first")
    second = Stage(dry_mass=2000.0, propellant_mass=20000.0, thrust_vac=3.2e5, isp_vac=340.0,
                   name="second")
    return Problem(
        vehicle=Vehicle(stages=(first, second), payload_mass=3000.0, name="test rocket"),
        name="api_vs_toml",
        description="A test problem.",
        model="flat",
        flat_gravity="inverse_square",
        earth=Earth(g0=9.807),
        atmosphere=Atmosphere(model="us76"),
        guidance=Guidance(program="gravity_turn", pitchover_speed=70.0, pitchover_angle=3.5),
        limits=Limits(max_dynamic_pressure=6e4, max_load_factor=math.inf),
        target=Target(altitude=2e5, flight_path_angle=0.0),
        objective="minimize total_loss",
        stop_altitude=1.2e5,
        max_time=900.0,
    )


def write(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------- API == TOML


def test_toml_and_python_api_give_equal_problems(tmp_path):
    from_toml = load_problem(write(tmp_path, FULL_TOML, "api_vs_toml.toml"))
    from_api = full_problem_api()
    assert from_toml == from_api
    assert hash(from_toml) == hash(from_api)
    assert from_toml.vehicle.stages[0].drag_coefficient == CD_TABLE  # list rows -> tuples


def test_problem_from_dict_matches_toml(tmp_path):
    import tomllib

    assert problem_from_dict(tomllib.loads(FULL_TOML)) == full_problem_api()


def test_name_defaults_to_file_stem(tmp_path):
    text = FULL_TOML.replace('name = "api_vs_toml"\n', "", 1)
    assert load_problem(write(tmp_path, text, "my_rocket.toml")).name == "my_rocket"


def test_wet_mass_is_converted_to_propellant_mass(tmp_path):
    text = FULL_TOML.replace("dry_mass = 2000\npropellant_mass = 20000",
                             "dry_mass = 2000\nwet_mass = 22000")
    assert load_problem(write(tmp_path, text, "wet.toml")) == full_problem_api()


# ---------------------------------------------------------------- bundled problems


def test_bundled_problem_names():
    assert EXPECTED_BUNDLED <= set(bundled_problems())


@pytest.mark.parametrize("name", bundled_problems())
def test_bundled_problem_loads_and_validates(name):
    problem = load_problem(name)
    assert isinstance(problem, Problem)
    assert problem.name == name
    assert problem.description.strip()
    if name in EXPECTED_BUNDLED:
        assert "Stengel" in problem.description  # ours cite the lecture
    assert problem.liftoff_thrust_to_weight > 1.0  # on its own body
    assert problem.replace() == problem  # validating again accepts it


@pytest.mark.parametrize("name", sorted(EXPECTED_BUNDLED - {"two_stage"}))
def test_lecture_problems_hold_the_lecture_constants(name):
    """Stengel MAE 342: flat earth, g0 = 9.807, H = 9042 m, C_D S / m = 0.0002 m^2/kg,
    mass constant (T/W drifts by < 2e-4 over the burn), flight to 80 km."""
    p = load_problem(name)
    stage = p.vehicle.stages[0]
    assert (p.model, p.earth.g0, p.atmosphere.model) == ("flat", 9.807, "exponential")
    assert p.atmosphere.scale_height == 9042.0
    assert p.stop_altitude == 80000.0
    assert p.vehicle.liftoff_mass == pytest.approx(100.0)
    assert stage.drag_coefficient * stage.reference_area / p.vehicle.liftoff_mass == (
        pytest.approx(0.0002))
    assert stage.propellant_mass / p.vehicle.liftoff_mass < 2e-4
    assert stage.burn_time(p.earth.g0) >= 290.0  # burns past 80 km


@pytest.mark.parametrize("tw", [2, 3, 4])
def test_lecture_drag_table_thrust_to_weight(tw):
    p = load_problem(f"lecture_drag_tw{tw}")
    assert p.guidance.program == "vertical"
    assert p.vehicle.thrust_to_weight(p.earth.g0) == pytest.approx(tw, rel=1e-9)


def test_lecture_gravity_drag_thrust():
    p = load_problem("lecture_gravity_drag")
    assert p.vehicle.stages[0].thrust_vac == 1960.0  # lecture: Thrust = 1960, T/W = 2
    assert p.guidance.program == "gravity_turn"


def test_two_stage_demo_vehicle():
    p = load_problem("two_stage")
    first, second = p.vehicle.stages
    assert p.atmosphere.model == "us76"
    assert 1.3 < p.vehicle.thrust_to_weight(p.earth.g0) < 1.7
    assert len(first.drag_coefficient) >= 4
    assert first.thrust_sl < first.thrust_vac and second.thrust_sl < second.thrust_vac


@pytest.mark.parametrize("name", bundled_problems())
def test_problems_are_picklable_and_hashable(name):
    problem = load_problem(name)
    copy = pickle.loads(pickle.dumps(problem))
    assert copy == problem
    assert hash(copy) == hash(problem)
    assert len({problem, copy}) == 1


# ---------------------------------------------------------------- refused input

STAGE = {
    "name": '"s1"',
    "dry_mass": "100.0",
    "propellant_mass": "900.0",
    "thrust_vac": "30000.0",
    "isp_vac": "300.0",
    "reference_area": "1.0",
    "drag_coefficient": "0.3",
}


def bad_toml(top="", sections="", stage=None, vehicle=""):
    """A valid problem, changed: ``stage`` entries override STAGE (None removes a key)."""
    rows = {**STAGE, **(stage or {})}
    stage_lines = "\n".join(f"{k} = {v}" for k, v in rows.items() if v is not None)
    return (f'name = "bad"\n{top}\n{sections}\n'
            f"[vehicle]\npayload_mass = 10.0\n{vehicle}\n"
            f"[[vehicle.stages]]\n{stage_lines}\n")


def test_bad_toml_base_is_valid(tmp_path):
    assert load_problem(write(tmp_path, bad_toml())).name == "bad"


BAD_INPUT = {
    "unknown top-level key": (
        bad_toml(top='colour = "red"'), r"unknown key 'colour' in the top level"),
    "unknown key in a section": (
        bad_toml(sections="[limits]\nmax_qq = 1.0"), r"unknown key 'max_qq' in \[limits\]"),
    "unknown key in a stage": (
        bad_toml(stage={"thrust": "1.0"}),
        r"unknown key 'thrust' in \[\[vehicle.stages\]\] 's1'"),
    "unknown key in the vehicle": (
        bad_toml(vehicle="colour = 1"), r"unknown key 'colour' in \[vehicle\]"),
    "missing isp_vac": (
        bad_toml(stage={"isp_vac": None}),
        r"missing field 'isp_vac' in \[\[vehicle.stages\]\] 's1'"),
    "missing vehicle": ('name = "bad"\nmodel = "flat"\n', r"missing section \[vehicle\]"),
    "nan thrust": (
        bad_toml(stage={"thrust_vac": "nan"}),
        r"stage 's1'\.thrust_vac = nan: must be a finite number in N"),
    "inf propellant": (
        bad_toml(stage={"propellant_mass": "inf"}),
        r"stage 's1'\.propellant_mass = inf: must be a finite number in kg"),
    "inf max_time": (bad_toml(top="max_time = inf"), r"max_time = inf: must be a finite number"),
    "nan limit": (
        bad_toml(sections="[limits]\nmax_dynamic_pressure = nan"),
        r"limits\.max_dynamic_pressure = nan Pa: must be positive \(or inf for no limit\)"),
    "nan guidance": (
        bad_toml(sections="[guidance]\npitchover_speed = nan"),
        r"guidance\.pitchover_speed = nan: must be a finite number in m/s"),
    "string for a number": (
        bad_toml(stage={"dry_mass": '"heavy"'}),
        r"stage 's1'\.dry_mass = 'heavy': must be a number in kg"),
    "negative dry mass": (
        bad_toml(stage={"dry_mass": "-1.0"}),
        r"stage 's1'\.dry_mass = -1 kg: must be zero or positive"),
    "negative payload": (
        bad_toml(vehicle="payload_mass = -5.0").replace("payload_mass = 10.0\n", ""),
        r"vehicle\.payload_mass = -5 kg: must be zero or positive"),
    "dry mass >= wet mass": (
        bad_toml(stage={"propellant_mass": None, "dry_mass": "150.0", "wet_mass": "100.0"}),
        r"stage 's1'\.dry_mass = 150 kg >= wet_mass = 100 kg"),
    "dry mass == wet mass": (
        bad_toml(stage={"propellant_mass": None, "wet_mass": "100.0"}),
        r"stage 's1'\.dry_mass = 100 kg >= wet_mass = 100 kg"),
    "wet and propellant mass": (
        bad_toml(stage={"wet_mass": "1000.0"}), r"give propellant_mass or wet_mass, not both"),
    "zero isp": (
        bad_toml(stage={"isp_vac": "0.0"}), r"stage 's1'\.isp_vac = 0 s: must be positive"),
    "negative isp": (
        bad_toml(stage={"isp_vac": "-300.0"}), r"stage 's1'\.isp_vac = -300 s: must be positive"),
    "sea-level thrust above vacuum": (
        bad_toml(stage={"thrust_sl": "40000.0"}),
        r"stage 's1'\.thrust_sl = 40000 N exceeds thrust_vac = 30000 N"),
    "T/W below 1 at lift-off": (
        bad_toml(stage={"thrust_vac": "9000.0"}),
        r"vehicle lift-off thrust-to-weight = 0\.909 \(stage 's1'"),
    "non-increasing Mach": (
        bad_toml(stage={"drag_coefficient": "[[0, 0.3], [1.0, 0.4], [0.5, 0.5], [2.0, 0.3]]"}),
        r"drag_coefficient: Mach numbers \[0\.0, 1\.0, 0\.5, 2\.0\] must increase strictly"),
    "short drag table": (
        bad_toml(stage={"drag_coefficient": "[[0, 0.3]]"}),
        r"drag_coefficient = .*: must be a number or a table of at least 2 \[mach, C_D\] rows"),
    "bad objective": (
        bad_toml(top='objective = "maximise final_mass"'),
        r"objective = 'maximise final_mass': write 'maximize <q>' or 'minimize <q>'"),
    "unknown objective quantity": (
        bad_toml(top='objective = "maximize payload"'), r"objective = 'maximize payload'"),
    "bad guidance program": (
        bad_toml(sections='[guidance]\nprogram = "loop"'),
        r"guidance\.program = 'loop': must be one of 'gravity_turn', 'pitch_rate'"),
    "pitch table too short": (
        bad_toml(sections='[guidance]\nprogram = "pitch_table"\npitch_table = [[10.0, 80.0]]'),
        r"guidance\.pitch_table = .*: give at least 2 \[time s, pitch deg\] rows"),
    "bad model": (bad_toml(top='model = "spherical"'), r"model = 'spherical': must be one of"),
    "bad atmosphere model": (
        bad_toml(sections='[atmosphere]\nmodel = "venus"'),
        r"atmosphere\.model = 'venus': must be one of 'exponential', 'us76'"),
    "negative scale height": (
        bad_toml(sections="[atmosphere]\nscale_height = -1.0"),
        r"atmosphere\.scale_height = -1 m: must be positive"),
    "not TOML": ("name = \n", r"not valid TOML"),
}


@pytest.mark.parametrize("text, match", BAD_INPUT.values(), ids=BAD_INPUT.keys())
def test_bad_toml_is_refused_with_a_precise_message(tmp_path, text, match):
    with pytest.raises(ProblemError, match=match):
        load_problem(write(tmp_path, text))


def test_missing_file_and_unknown_name_are_refused(tmp_path):
    with pytest.raises(ProblemError, match=r"problem file '.*nothing\.toml' does not exist"):
        load_problem(tmp_path / "nothing.toml")
    with pytest.raises(ProblemError, match=r"'no_such_problem' is neither a file nor a bundled"):
        load_problem("no_such_problem")


def _stage(**changes):
    kwargs = {"dry_mass": 100.0, "propellant_mass": 900.0, "thrust_vac": 3e4, "isp_vac": 300.0,
              "name": "s1", **changes}
    return Stage(**kwargs)


API_BAD_INPUT = {
    "nan dry mass": (lambda: _stage(dry_mass=math.nan), r"dry_mass = nan: must be a finite"),
    "inf thrust": (lambda: _stage(thrust_vac=math.inf), r"thrust_vac = inf: must be a finite"),
    "negative propellant": (
        lambda: _stage(propellant_mass=-1.0), r"propellant_mass = -1 kg: must be positive"),
    "zero isp": (lambda: _stage(isp_vac=0.0), r"stage 's1'\.isp_vac = 0 s: must be positive"),
    "dry >= wet": (
        lambda: Stage.from_wet_mass(100.0, 100.0, thrust_vac=3e4, isp_vac=300.0, name="s1"),
        r"stage 's1'\.dry_mass = 100 kg >= wet_mass = 100 kg"),
    "decreasing Mach": (
        lambda: _stage(drag_coefficient=((0, 0.3), (2, 0.4), (1, 0.5), (3, 0.3))),
        r"Mach numbers \[0\.0, 2\.0, 1\.0, 3\.0\] must increase strictly"),
    "no stages": (lambda: Vehicle(stages=()), r"vehicle\.stages is empty"),
    "T/W < 1": (
        lambda: Problem(vehicle=Vehicle(stages=(_stage(thrust_vac=5e3),))),
        r"lift-off thrust-to-weight = 0\.510"),
    "bad objective": (
        lambda: Problem(vehicle=Vehicle(stages=(_stage(),)), objective="max final_mass"),
        r"objective = 'max final_mass'"),
    "bad program": (lambda: Guidance(program="spiral"), r"guidance\.program = 'spiral'"),
    "throttle above 1": (
        lambda: Guidance(throttle=1.5), r"guidance\.throttle = 1\.5: must lie in \[0, 1\]"),
}


@pytest.mark.parametrize("build, match", API_BAD_INPUT.values(), ids=API_BAD_INPUT.keys())
def test_bad_input_is_refused_at_construction(build, match):
    with pytest.raises(ProblemError, match=match):
        build()


def test_replace_validates_again():
    problem = full_problem_api()
    with pytest.raises(ProblemError, match=r"max_time = -1 s: must be positive"):
        problem.replace(max_time=-1.0)


def test_to_dict_round_trips_every_bundled_problem():
    """problem_from_dict(to_dict(p)) == p, infinite limits written as "inf" included."""
    from ascent_opt.problem import problem_from_dict, to_dict

    for name in bundled_problems():
        p = load_problem(name)
        assert problem_from_dict(to_dict(p)) == p, name


def test_every_model_name_has_a_model():
    from ascent_opt.models import dynamics
    from ascent_opt.problem import MODELS

    assert MODELS == tuple(dynamics.MODELS) == tuple(dynamics.DEFAULTS)


@pytest.mark.parametrize("inclination, ok", [(62.9, True), (117.1, True), (90.0, True),
                                             (150.0, False), (117.2, False), (62.8, False)])
def test_reachable_inclinations_from_a_latitude_lie_between_l_and_180_minus_l(inclination, ok):
    """From 62.9 deg N a direct ascent reaches 62.9 <= i <= 117.1 deg; a retrograde orbit is
    refused because its mirror 180 - i lies below the latitude, and the message says so."""
    leo = load_problem("two_stage_leo")
    target = Target(perigee_altitude=200e3, apogee_altitude=200e3, inclination=inclination)
    if ok:
        assert leo.replace(target=target).target.inclination == inclination
    elif inclination > 90:
        mirror = f"{180 - inclination:g}"
        with pytest.raises(ProblemError, match=(
                rf"target.inclination = {inclination:g} deg \(retrograde\): its mirror 180 - i "
                rf"= {mirror} deg is below the site latitude 62.9 deg.*reaches 62.9 <= i <= "
                r"117.1 deg; lower the inclination to 117.1 deg or less")):
            leo.replace(target=target)
    else:
        with pytest.raises(ProblemError, match=r"target.inclination = 62.8 deg is below the "
                                               r"site latitude 62.9 deg"):
            leo.replace(target=target)
