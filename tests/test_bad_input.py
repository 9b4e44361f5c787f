"""Bad input is refused at construction or load time with a ProblemError whose one-line message
names the field, the value and the fix; never another exception, never a silent clip.

Valid bases are the bundled problems (``ascent200``: single stage, T/W 1.6 at full throttle,
min_throttle 0.3; ``two_stage_leo``: round model). Every case here builds or loads only: no
solve, no simulation.
"""

import copy
import math
import os
import tomllib

import pytest

from ascent_opt import compare, simulate, solve
from ascent_opt.earth import Earth, LaunchSite
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.nlp.transcription import HermiteSimpson, Radau, Trapezoidal
from ascent_opt.problem import (
    Guidance,
    Limits,
    Problem,
    Target,
    load_problem,
    problem_from_dict,
    resolve_problem_path,
)
from ascent_opt.validation import ProblemError
from ascent_opt.vehicle import Stage, Vehicle

DELETE = object()


def assert_refused(build, match):
    """``build()`` raises a ProblemError matching ``match``, its message one line."""
    with pytest.raises(ProblemError, match=match) as info:
        build()
    assert "\n" not in str(info.value)


def bundled_dict(name):
    """A bundled problem as the nested dict tomllib reads from its file."""
    return tomllib.loads(resolve_problem_path(name).read_text(encoding="utf-8"))


BASES = {name: bundled_dict(name) for name in ("ascent200", "two_stage_leo")}


def changed(changes, base="ascent200"):
    """The base problem's dict with ``changes``: dotted paths ("vehicle.stages.0.dry_mass")
    to new values (DELETE removes the key); missing tables are created."""
    data = copy.deepcopy(BASES[base])
    for path, value in changes.items():
        *head, last = path.split(".")
        node = data
        for key in head:
            node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
        if isinstance(node, list):
            node[int(last)] = value
        elif value is DELETE:
            del node[last]
        else:
            node[last] = value
    return data


@pytest.mark.parametrize("base", sorted(BASES))
def test_the_bases_are_valid(base):
    assert isinstance(problem_from_dict(changed({}, base)), Problem)


def ascent200():
    return load_problem("ascent200")


def stage(**changes):
    kwargs = {"dry_mass": 100.0, "propellant_mass": 900.0, "thrust_vac": 3e4, "isp_vac": 300.0,
              "name": "s1", **changes}
    return Stage(**kwargs)


def vehicle():
    return Vehicle(stages=(stage(),))


# ---------------------------------------------------------------- problem dicts

PITCH = {"guidance.program": "pitch_table"}

DICT_CASES = [
    # 1. a guidance throttle that cannot lift the vehicle, or is below the stage's floor
    ("throttle zero", {"guidance.throttle": 0.0},
     r"guidance\.throttle = 0: lift-off thrust-to-weight at this throttle is 0\.000, the "
     r"vehicle cannot leave the pad; raise guidance\.throttle to 0\.626 or more"),
    ("throttle too low to lift", {"guidance.throttle": 0.3},
     r"guidance\.throttle = 0\.3: lift-off thrust-to-weight at this throttle is 0\.480"),
    ("throttle at T/W exactly 1", {"guidance.throttle": 0.625},
     r"guidance\.throttle = 0\.625: lift-off thrust-to-weight at this throttle is 1\.000"),
    ("throttle below min_throttle",
     {"guidance.throttle": 0.7, "vehicle.stages.0.min_throttle": 0.8},
     r"guidance\.throttle = 0\.7 is below stage 'stage1'\.min_throttle = 0\.8: the engine "
     r"cannot throttle that deep; raise guidance\.throttle to 0\.8 or more"),
    ("throttle above 1", {"guidance.throttle": 1.5},
     r"guidance\.throttle = 1\.5: must lie in \[0, 1\]"),
    ("throttle a bool", {"guidance.throttle": True},
     r"guidance\.throttle = True: must be a number"),
    # 2. pitch tables
    ("pitch table negative time", {**PITCH, "guidance.pitch_table": [[-5, 90], [20, 80]]},
     r"guidance\.pitch_table time = -5 s: must be zero or positive"),
    ("pitch above 90 deg", {**PITCH, "guidance.pitch_table": [[5, 90], [20, 95]]},
     r"guidance\.pitch_table pitch = 95 deg at 20 s: must lie in \[-90, 90\] deg"),
    ("pitch below -90 deg", {**PITCH, "guidance.pitch_table": [[5, -100], [20, 80]]},
     r"guidance\.pitch_table pitch = -100 deg at 5 s: must lie in \[-90, 90\] deg"),
    ("negative time with another program", {"guidance.pitch_table": [[-1, 90], [20, 80]]},
     r"guidance\.pitch_table time = -1 s"),
    ("pitch table row of 3", {**PITCH, "guidance.pitch_table": [[5, 90, 1], [20, 80, 1]]},
     r"guidance\.pitch_table = .*: rows must be \[time s, pitch deg\] \(2 numbers\)"),
    ("pitch table a number", {**PITCH, "guidance.pitch_table": 5},
     r"guidance\.pitch_table = 5: must be a list of \[time s, pitch deg\] rows"),
    ("pitch table a row not a list", {**PITCH, "guidance.pitch_table": [5, [20, 80]]},
     r"guidance\.pitch_table = \[5, \[20, 80\]\]: rows must be \[time s, pitch deg\]"),
    ("pitch table string entry", {**PITCH, "guidance.pitch_table": [[5, "up"], [20, 80]]},
     r"guidance\.pitch_table\[0\] = 'up': must be a number"),
    ("pitch table nan", {**PITCH, "guidance.pitch_table": [[5, math.nan], [20, 80]]},
     r"guidance\.pitch_table\[0\] = nan: must be a finite number"),
    ("pitch table times not increasing", {**PITCH, "guidance.pitch_table": [[20, 90], [5, 80]]},
     r"guidance\.pitch_table times \[20\.0, 5\.0\] must increase strictly"),
    ("pitch table of one row", {**PITCH, "guidance.pitch_table": [[5, 90]]},
     r"guidance\.pitch_table = \[\[5, 90\]\]: give at least 2 \[time s, pitch deg\] rows"),
    # 3. stop and start altitudes
    ("target below the ground", {"target.altitude": -5.0},
     r"target\.altitude = -5 m: must be zero or positive"),
    ("stop below the start", {"initial.altitude": 1000.0, "stop_altitude": 500.0},
     r"stop_altitude = 500 m is not above the start altitude 1000 m \(initial\.altitude\): the "
     r"flight would end at once; raise stop_altitude above 1000 m or leave it out"),
    ("stop at the start", {"stop_altitude": 0.0},
     r"stop_altitude = 0 m is not above the start altitude 0 m \(initial\.altitude\)"),
    ("stop below ground", {"stop_altitude": -10.0},
     r"stop_altitude = -10 m is not above the start altitude 0 m"),
    ("stop nan", {"stop_altitude": math.nan}, r"stop_altitude = nan: must be a finite number"),
    ("stop a string", {"stop_altitude": "high"}, r"stop_altitude = 'high': must be a number"),
    ("tilted at rest", {"initial.speed": 0.0, "initial.flight_path_angle": 70.0},
     r"initial\.flight_path_angle = 70 deg with initial\.speed = 0 m/s: on the 'flat' model"),
    ("negative initial altitude", {"initial.altitude": -1.0},
     r"initial\.altitude = -1 m: must be zero or positive"),
    # 4. pitch-over bounds that are not a pair
    ("speed bounds a number", {"pitchover_speed_bounds": 5},
     r"pitchover_speed_bounds = 5: give \[lower, upper\] in m/s"),
    ("speed bounds a string", {"pitchover_speed_bounds": "fast"},
     r"pitchover_speed_bounds = 'fast': give \[lower, upper\] in m/s"),
    ("speed bounds a table", {"pitchover_speed_bounds": {"lower": 20}},
     r"pitchover_speed_bounds = \{'lower': 20\}: give \[lower, upper\]"),
    ("angle bounds of 3", {"pitchover_angle_bounds": [1, 2, 3]},
     r"pitchover_angle_bounds = \[1, 2, 3\]: give \[lower, upper\] in deg"),
    ("angle bounds None", {"pitchover_angle_bounds": None},
     r"pitchover_angle_bounds = None: give \[lower, upper\] in deg"),
    ("angle bounds reversed", {"pitchover_angle_bounds": [10, 5]},
     r"pitchover_angle_bounds = \[10\.0, 5\.0\]: lower bound exceeds upper bound; swap them"),
    ("angle bound above 90", {"pitchover_angle_bounds": [0, 100]},
     r"pitchover_angle_bounds = 100 deg: must lie in \[0, 90\] in deg"),
    # 9. found by fuzzing: integers beyond the float range, None where a list is expected
    ("integer beyond float range", {"max_time": 10**400},
     r"max_time = 1000.*: must be a finite number in s"),
    ("huge integer in a stage", {"vehicle.stages.0.drag_coefficient": [[0, 0.3], [10**400, 1]]},
     r"stage 'stage1'\.drag_coefficient = 1000.*: must be a finite number"),
    ("wind None", {"atmosphere.wind": None},
     r"atmosphere\.wind = None: must be a list of \[altitude m, east m/s, north m/s\] rows"),
    ("wind a number", {"atmosphere.wind": 5}, r"atmosphere\.wind = 5: must be a list"),
    ("fairing stage None", {"vehicle.fairing_stage": None},
     r"vehicle\.fairing_stage = None: must be a whole number"),
    # 7. types: strings where strings belong, numbers (not bool, not str) where numbers belong
    ("name a number", {"name": 5}, r"name = 5: must be a string"),
    ("description a list", {"description": ["a"]}, r"description = \['a'\]: must be a string"),
    ("model a number", {"model": 1}, r"model = 1: must be a string"),
    ("steering None", {"steering": None}, r"steering = None: must be a string"),
    ("objective a number", {"objective": 1}, r"objective = 1: must be a string"),
    ("max_time a bool", {"max_time": True}, r"max_time = True: must be a number in s"),
    ("stage name a number", {"vehicle.stages.0.name": 7}, r"stage\.name = 7: must be a string"),
    ("vehicle name a table", {"vehicle.name": {}}, r"vehicle\.name = \{\}: must be a string"),
    ("isp a string", {"vehicle.stages.0.isp_vac": "300"},
     r"stage 'stage1'\.isp_vac = '300': must be a number in s"),
    ("drag table with a bool", {"vehicle.stages.0.drag_coefficient": [[0, True], [1, 0.3]]},
     r"stage 'stage1'\.drag_coefficient = True: must be a number"),
    ("drag table with a string", {"vehicle.stages.0.drag_coefficient": [[0, "0.3"], [1, 0.3]]},
     r"stage 'stage1'\.drag_coefficient = '0\.3': must be a number"),
    ("earth g0 a bool", {"earth.g0": True}, r"earth\.g0 = True: must be a number"),
    ("atmosphere scale height a string", {"atmosphere.scale_height": "9042"},
     r"atmosphere\.scale_height = '9042': must be a number in m"),
    ("earth a number", {"earth": 5}, r"\[earth\] must be a table, got 5"),
    ("stages a table", {"vehicle.stages": {"a": 1}},
     r"\[vehicle\]\.stages = \{'a': 1\}: must be an array of \[\[vehicle\.stages\]\]"),
    # existing checks: negative masses, unknown keys, bad keywords, NaN, inf
    ("negative dry mass", {"vehicle.stages.0.dry_mass": -1.0},
     r"stage 'stage1'\.dry_mass = -1 kg: must be zero or positive"),
    ("negative propellant", {"vehicle.stages.0.propellant_mass": -5.0},
     r"stage 'stage1'\.propellant_mass = -5 kg: must be positive"),
    ("negative payload", {"vehicle.payload_mass": -5.0},
     r"vehicle\.payload_mass = -5 kg: must be zero or positive"),
    ("unknown top-level key", {"colour": "red"}, r"unknown key 'colour' in the top level"),
    ("unknown section key", {"limits.max_qq": 1.0}, r"unknown key 'max_qq' in \[limits\]"),
    ("unknown stage key", {"vehicle.stages.0.thrust": 1.0},
     r"unknown key 'thrust' in \[\[vehicle\.stages\]\] 'stage1'"),
    ("missing isp", {"vehicle.stages.0.isp_vac": DELETE},
     r"missing field 'isp_vac' in \[\[vehicle\.stages\]\] 'stage1'"),
    ("bad objective", {"objective": "maximise final_speed"},
     r"objective = 'maximise final_speed': write 'maximize <q>' or 'minimize <q>'"),
    ("bad model", {"model": "spherical"},
     r"model = 'spherical': must be one of 'flat', 'cartesian', 'round'"),
    ("bad steering", {"steering": "loose"},
     r"steering = 'loose': must be one of 'gravity_turn', 'free', 'vertical'"),
    ("bad atmosphere model", {"atmosphere.model": ["us76"]},
     r"atmosphere\.model = \['us76'\]: must be one of 'exponential', 'us76'"),
    ("nan thrust", {"vehicle.stages.0.thrust_vac": math.nan},
     r"stage 'stage1'\.thrust_vac = nan: must be a finite number in N"),
    ("inf isp", {"vehicle.stages.0.isp_vac": math.inf},
     r"stage 'stage1'\.isp_vac = inf: must be a finite number in s"),
    ("inf max_time", {"max_time": math.inf}, r"max_time = inf: must be a finite number in s"),
    ("nan target altitude", {"target.altitude": math.nan},
     r"target\.altitude = nan: must be a finite number in m"),
    ("nan limit", {"limits.max_dynamic_pressure": math.nan},
     r"limits\.max_dynamic_pressure = nan Pa: must be positive \(or inf for no limit\)"),
    ("limit a bool", {"limits.max_load_factor": True},
     r"limits\.max_load_factor = True: must be a number"),
]


@pytest.mark.parametrize("changes, match", [pytest.param(c, m, id=i) for i, c, m in DICT_CASES])
def test_bad_problem_dict_is_refused(changes, match):
    assert_refused(lambda: problem_from_dict(changed(changes)), match)


ROUND_CASES = [
    ("stop below the pad", {"site.altitude": 100.0, "stop_altitude": 50.0},
     r"stop_altitude = 50 m is not above the start altitude 100 m \(site\.altitude\)"),
    ("negative site altitude", {"site.altitude": -3.0},
     r"site\.altitude = -3 m: must be zero or positive"),
    ("site latitude a string", {"site.latitude": "28.5"},
     r"site\.latitude = '28\.5': must be a number in deg"),
]


@pytest.mark.parametrize("changes, match", [pytest.param(c, m, id=i) for i, c, m in ROUND_CASES])
def test_bad_round_problem_dict_is_refused(changes, match):
    assert_refused(lambda: problem_from_dict(changed(changes, "two_stage_leo")), match)


def test_problem_from_something_not_a_dict_is_refused():
    with pytest.raises(ProblemError, match=r"problem = \[1, 2\]: must be a table \(dict\)"):
        problem_from_dict([1, 2])


# ---------------------------------------------------------------- TOML files


def write(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


ASCENT200_TOML = resolve_problem_path("ascent200").read_text(encoding="utf-8")

TOML_CASES = [
    ("nested arrays 100000 deep", "a = " + "[" * 100000,
     r"bad\.toml: not valid TOML: nested too deeply to parse"),
    ("nested inline tables", "a = " + "{b = " * 5000,
     r"bad\.toml: not valid TOML: nested too deeply to parse"),
    ("integer of 5000 digits", "stop_altitude = " + "9" * 5000 + "\n" + ASCENT200_TOML,
     r"bad\.toml: not valid TOML: an integer of more digits than Python reads \(4300\)"),
    ("hex integer beyond floats", "stop_altitude = 0x" + "f" * 300 + "\n" + ASCENT200_TOML,
     r"stop_altitude = \d+\.\.\.\d+: must be a finite number in m"),
    ("not TOML", "name = \n", r"bad\.toml: not valid TOML"),
    ("a date for a number", "stop_altitude = 1979-05-27\n" + ASCENT200_TOML,
     r"stop_altitude = datetime\.date\(1979, 5, 27\): must be a number in m"),
    ("stop altitude below the start", "stop_altitude = -1.0\n" + ASCENT200_TOML,
     r"stop_altitude = -1 m is not above the start altitude 0 m \(initial\.altitude\)"),
    ("pitch-over bounds a number", "pitchover_speed_bounds = 5\n" + ASCENT200_TOML,
     r"pitchover_speed_bounds = 5: give \[lower, upper\] in m/s"),
    ("guidance throttle zero", ASCENT200_TOML.replace("throttle = 1.0", "throttle = 0.0"),
     r"guidance\.throttle = 0: lift-off thrust-to-weight at this throttle is 0\.000"),
]


@pytest.mark.parametrize("text, match", [pytest.param(t, m, id=i) for i, t, m in TOML_CASES])
def test_bad_toml_text_is_refused(tmp_path, text, match):
    path = write(tmp_path, text)
    assert_refused(lambda: load_problem(path), match)


def test_not_utf8_is_refused(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes(b"\xff\xfename = 'x'\n")
    with pytest.raises(ProblemError, match=r"bad\.toml: not valid TOML: 'utf-8' codec"):
        load_problem(path)


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path):
    """Real problem files are a few kB; more than 1 MiB is refused (a comment-only file)."""
    path = write(tmp_path, "# padding\n" * 110_000)
    with pytest.raises(ProblemError, match=r"problem file '.*bad\.toml' is larger than the 1 MiB "
                                           r"limit"):
        load_problem(path)


def test_a_directory_is_refused(tmp_path):
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(ProblemError, match=r"problem file '.*folder\.toml' is a directory: give "
                                           r"the path of a regular \.toml file"):
        load_problem(folder)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_an_endless_device_is_refused_without_reading():
    """/dev/zero used to be read until memory ran out (9.6 GB)."""
    with pytest.raises(ProblemError, match=r"problem file '/dev/zero' is a device"):
        load_problem("/dev/zero")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    with pytest.raises(ProblemError, match=r"problem file '.*pipe\.toml' is a FIFO"):
        load_problem(fifo)


@pytest.mark.parametrize("name_or_path, match", [
    (None, r"problem = None: give the path of a \.toml file or the name of a bundled problem"),
    (5, r"problem = 5: give the path"),
    ("x" * 5000, r"problem 'x+\.\.\.x+': cannot be opened \(File name too long\)"),
])
def test_bad_problem_names_are_refused(name_or_path, match):
    assert_refused(lambda: load_problem(name_or_path), match)


# ---------------------------------------------------------------- Python API


API_CASES = [
    # 7. section fields must be instances of their dataclasses
    ("vehicle None", lambda: Problem(vehicle=None),
     r"vehicle = None: must be an instance of Vehicle; build it with Vehicle\(\.\.\.\)"),
    ("limits a dict", lambda: Problem(vehicle=vehicle(), limits={"max_dynamic_pressure": 1}),
     r"limits = \{'max_dynamic_pressure': 1\}: must be an instance of Limits"),
    ("earth a string", lambda: Problem(vehicle=vehicle(), earth="earth"),
     r"earth = 'earth': must be an instance of Body \(the Earth or another body\)"),
    ("guidance None", lambda: Problem(vehicle=vehicle(), guidance=None),
     r"guidance = None: must be an instance of Guidance"),
    ("target a number", lambda: Problem(vehicle=vehicle(), target=200e3),
     r"target = 200000\.0: must be an instance of Target"),
    ("verification a dict", lambda: Problem(vehicle=vehicle(), verification={}),
     r"verification = \{\}: must be an instance of Verification"),
    ("site swapped with initial",
     lambda: Problem(vehicle=vehicle(), site=ascent200().initial),
     r"site = InitialState\(.*\): must be an instance of LaunchSite"),
    ("replace with a wrong section", lambda: ascent200().replace(atmosphere="us76"),
     r"atmosphere = 'us76': must be an instance of Atmosphere"),
    ("stages None", lambda: Vehicle(stages=None),
     r"vehicle\.stages = None: must be a list or tuple of Stage"),
    ("stages a string", lambda: Vehicle(stages="s1"),
     r"vehicle\.stages = 's1': must be a list or tuple of Stage"),
    ("stages hold a number", lambda: Vehicle(stages=[stage(), 1]),
     r"vehicle\.stages holds 1: each entry must be a Stage"),
    ("no stages", lambda: Vehicle(stages=[]), r"vehicle\.stages is empty: give at least one"),
    ("fairing stage a float", lambda: Vehicle(stages=(stage(), stage()), fairing_stage=0.5,
                                              fairing_mass=10.0),
     r"vehicle\.fairing_stage = 0\.5: must be a whole number"),
    ("stage mass a bool", lambda: stage(dry_mass=True),
     r"stage 's1'\.dry_mass = True: must be a number in kg"),
    ("stage name None", lambda: stage(name=None), r"stage\.name = None: must be a string"),
    ("stage thrust complex", lambda: stage(thrust_vac=3e4 + 1j),
     r"stage 's1'\.thrust_vac = \(30000\+1j\): must be a number in N"),
    ("stage coast a string", lambda: stage(coast_after="5"),
     r"stage 's1'\.coast_after = '5': must be a number in s"),
    ("stage min_throttle bytes", lambda: stage(min_throttle=b"1"),
     r"stage 's1'\.min_throttle = b'1': must be a number"),
    ("earth mu nan", lambda: Earth(mu=math.nan), r"earth\.mu = nan: must be a finite number"),
    ("earth rotation inf", lambda: Earth(rotation_rate=math.inf),
     r"earth\.rotation_rate = inf: must be a finite number in rad/s"),
    ("earth radius a bool", lambda: Earth(radius=True), r"earth\.radius = True: must be a number"),
    ("atmosphere density a bool", lambda: Atmosphere(sea_level_density=False),
     r"atmosphere\.sea_level_density = False: must be a number"),
    ("atmosphere wind a string", lambda: Atmosphere(wind="calm"),
     r"atmosphere\.wind = 'calm': must be a list"),
    ("site azimuth a string", lambda: LaunchSite(azimuth="east"),
     r"site\.azimuth = 'east': must be a number in deg"),
    ("guidance pitch rate None", lambda: Guidance(pitch_rate=None),
     r"guidance\.pitch_rate = None: must be a number in deg/s"),
    ("limits a string number", lambda: Limits(max_q_alpha="5"),
     r"limits\.max_q_alpha = '5': must be a number in Pa deg"),
    ("target bounds of 3", lambda: Target(altitude=(1.0, 2.0, 3.0)),
     r"target\.altitude = \(1\.0, 2\.0, 3\.0\): give a number or \[lower, upper\] in m"),
    ("simulate a name", lambda: simulate("ascent200"),
     r"problem = 'ascent200': give a Problem \(load_problem\(name or path\) reads one\)"),
    ("compare a name", lambda: compare("ascent200"), r"problem = 'ascent200': give a Problem"),
    ("compare a round problem", lambda: compare(load_problem("delta3")),
     r"problem 'delta3' has model = 'round': compare sets free steering beside gravity turns"),
    ("solve negative refinements", lambda: solve(load_problem("ascent200"), max_refinements=-1),
     r"max_refinements = -1: must be a whole number, 0 or more"),
    ("solve refine a string", lambda: solve(load_problem("ascent200"), refine="no"),
     r"refine = 'no': must be True or False"),
    ("throttle that cannot lift",
     lambda: Problem(vehicle=vehicle(), guidance=Guidance(throttle=0.25)),
     r"guidance\.throttle = 0\.25: lift-off thrust-to-weight at this throttle is 0\.765, the "
     r"vehicle cannot leave the pad; raise guidance\.throttle to 0\.327 or more"),
]


@pytest.mark.parametrize("build, match", [pytest.param(b, m, id=i) for i, b, m in API_CASES])
def test_bad_construction_is_refused(build, match):
    assert_refused(build, match)


# ---------------------------------------------------------------- transcriptions

TRANSCRIPTION_CASES = [
    ("HS 2.5", lambda: HermiteSimpson(2.5),
     r"HermiteSimpson\(intervals=2\.5\): must be a whole number, at least 1"),
    ("HS 0", lambda: HermiteSimpson(0), r"HermiteSimpson\(intervals=0\): need at least 1"),
    ("HS True", lambda: HermiteSimpson(True),
     r"HermiteSimpson\(intervals=True\): must be a whole number"),
    ("HS a string", lambda: HermiteSimpson("40"),
     r"HermiteSimpson\(intervals='40'\): must be a whole number"),
    ("HS huge", lambda: HermiteSimpson(10**12),
     r"HermiteSimpson\(intervals=1000000000000\): at most 100000"),
    ("HS midpoint controls a string", lambda: HermiteSimpson(10, midpoint_controls="no"),
     r"HermiteSimpson\(midpoint_controls='no'\): must be True or False"),
    ("HS nan break", lambda: HermiteSimpson(breaks=[0.0, math.nan, 1.0]),
     r"HermiteSimpson: breaks must increase from 0 to 1"),
    ("HS breaks a string", lambda: HermiteSimpson(breaks="0 1"),
     r"HermiteSimpson: breaks must increase from 0 to 1"),
    ("trapezoidal -1", lambda: Trapezoidal(-1), r"Trapezoidal\(intervals=-1\): need at least 1"),
    ("trapezoidal None", lambda: Trapezoidal(None),
     r"Trapezoidal\(intervals=None\): must be a whole number"),
    ("Radau 0 segments", lambda: Radau(0, 4), r"Radau\(segments=0\): need at least 1"),
    ("Radau degree 0", lambda: Radau(4, 0), r"Radau\(degree=0\): need at least 1"),
    ("Radau degree 2.5", lambda: Radau(4, 2.5),
     r"Radau\(degree=2\.5\): must be a whole number, at least 1"),
    ("Radau degree True", lambda: Radau(4, True), r"Radau\(degree=True\): must be a whole number"),
    ("Radau segments False", lambda: Radau(False, 4),
     r"Radau\(segments=False\): must be a whole number"),
    ("Radau degree 10", lambda: Radau(4, 10), r"Radau\(degree=10\): at most 9"),
]


@pytest.mark.parametrize("build, match",
                         [pytest.param(b, m, id=i) for i, b, m in TRANSCRIPTION_CASES])
def test_bad_transcription_arguments_are_refused(build, match):
    assert_refused(build, match)


def test_transcriptions_keep_their_accepted_arguments():
    """Whole floats and numpy integers still count; refined meshes are still built."""
    import numpy as np

    assert HermiteSimpson(40.0) == HermiteSimpson(40)
    assert Radau(np.int64(3), np.int64(4)) == Radau(3, 4)
    refined = Radau(degree=3, breaks=[0.0, 0.5, 1.0]).refined([0])
    assert refined.segments == 3 and refined.degree == 3
    assert HermiteSimpson(4, midpoint_controls=np.bool_(True)).midpoint_controls is True
