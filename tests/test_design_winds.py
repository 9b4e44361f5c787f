"""Design wind profiles (models.winds): shape, shear, gust, rows for the atmosphere, TOML cases."""

import math
import os

import numpy as np
import pytest

from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.models.winds import (
    DIRECTIONS,
    DesignWind,
    MeasuredWind,
    design_cases,
    load_wind_cases,
)
from ascent_opt.validation import ProblemError

H = np.arange(0.0, 30000.5, 1.0)  # 1 m grid from the ground to the default top [m]


def test_defaults_and_derived_name():
    w = DesignWind()
    assert (w.peak_speed, w.peak_altitude, w.percentile, w.gust_amplitude) == (75, 12e3, 95, 9)
    assert w.name == "95 % jet stream, head wind"
    assert w.gust_start == 12e3 - 300.0  # default gust ends at the peak
    named = DesignWind(direction="cross_left", percentile=99).name
    assert named == "99 % jet stream, cross left wind"


@pytest.mark.parametrize("kw", [{}, dict(peak_speed=95.0, peak_altitude=13e3, shear=0.04,
                                         surface_speed=0.0, top=25e3)])
def test_peak_speed_at_the_peak_and_nowhere_more(kw):
    w = DesignWind(**kw)
    steady = w.steady()
    assert steady.speed(w.peak_altitude) == pytest.approx(w.peak_speed, abs=1e-12)
    assert steady.speed(H).max() == pytest.approx(w.peak_speed, abs=1e-9)
    assert w.speed(0.0) == pytest.approx(w.surface_speed, abs=1e-12)
    assert w.speed(w.top) == w.speed(w.top + 5e3) == pytest.approx(w.surface_speed, abs=1e-12)
    # gust far below the peak: the maximum is still the peak speed
    low = DesignWind(**kw, gust_altitude=3000.0)
    assert low.speed(H).max() == pytest.approx(w.peak_speed, abs=1e-9)
    # gust centred on the peak: the maximum is peak + A, at the peak
    centred = DesignWind(**kw, gust_altitude=w.peak_altitude - 150.0)
    assert centred.speed(H).max() == pytest.approx(w.peak_speed + 9.0, abs=1e-9)
    assert H[np.argmax(centred.speed(H))] == w.peak_altitude
    # default gust (ending at the peak) overlaps the build-up: between peak and peak + A
    assert w.peak_speed < w.speed(H).max() < w.peak_speed + 9.0


@pytest.mark.parametrize("kw", [{}, dict(shear=0.01), dict(peak_speed=40.0, shear=0.05)])
def test_steepest_slope_of_the_steady_profile_is_the_shear(kw):
    w = DesignWind(**kw).steady()
    slope = np.abs(np.diff(w.speed(H)))  # per 1 m
    assert slope.max() <= w.shear * (1 + 1e-9)
    assert slope.max() >= w.shear * 0.995
    i = np.argmax(slope)
    assert abs(H[i] - w.peak_altitude) <= 1.0  # steepest just at the peak


def test_gust_adds_exactly_its_amplitude_at_its_middle_and_nothing_outside():
    w = DesignWind(gust_amplitude=9.0, gust_thickness=200.0, gust_altitude=8000.0)
    steady = w.steady()
    assert w.gust_only(8100.0) == pytest.approx(9.0, abs=1e-12)
    assert w.speed(8100.0) - steady.speed(8100.0) == pytest.approx(9.0, abs=1e-12)
    assert w.gust_only(8050.0) == pytest.approx(4.5, abs=1e-12)
    outside = np.array([0.0, 7999.0, 8000.0, 8200.0, 8201.0, 12e3, 3e4])
    assert np.allclose(w.gust_only(outside), 0.0, atol=1e-12)
    assert np.allclose(w.speed(H) - steady.speed(H), w.gust_only(H), atol=1e-12)


def test_steady_has_no_gust_and_keeps_the_profile():
    w = DesignWind(direction="tail", peak_speed=60.0)
    s = w.steady()
    assert s.gust_amplitude == 0.0 and np.all(s.gust_only(H) == 0.0)
    assert (s.peak_speed, s.direction) == (60.0, "tail")
    assert s.name == "95 % jet stream, tail wind, steady"
    assert DesignWind(name="KSC design").steady().name == "KSC design (steady)"


def test_blowing_toward_each_direction():
    toward = {d: DesignWind(direction=d).blowing_toward(90.0) for d in DIRECTIONS}
    assert toward == {"head": 270.0, "tail": 90.0, "cross_left": 0.0, "cross_right": 180.0}
    assert DesignWind(direction="cross_right").blowing_toward(350.0) == pytest.approx(80.0)
    assert DesignWind(direction="head").blowing_toward(-30.0) == pytest.approx(150.0)


def test_rows_reproduce_speed_and_direction():
    w = DesignWind()
    sign = {"head": (-1, 0), "tail": (1, 0), "cross_left": (0, 1), "cross_right": (0, -1)}
    for d, (se, sn) in sign.items():
        rows = np.array(DesignWind(direction=d).rows(90.0))
        h, east, north = rows.T
        s = w.speed(h)
        assert np.allclose(east, se * s, atol=1e-9) and np.allclose(north, sn * s, atol=1e-9)
    h = np.array([r[0] for r in w.rows(90.0)])
    assert h[0] == 0.0 and h[-1] == w.top and len(h) <= 150
    assert np.all(np.diff(h) > 0) and np.diff(h).max() <= 500.0
    across = np.diff(h[(h >= w.gust_start) & (h <= w.gust_start + w.gust_thickness)])
    assert across.max() <= w.gust_thickness / 8 and len(across) >= 8
    assert w.peak_altitude in h
    # north-bound launch, head wind: blows toward the south
    rows = np.array(w.rows(0.0))
    assert np.allclose(rows[:, 2], -w.speed(rows[:, 0]), atol=1e-9)


def test_atmosphere_with_design_rows_reproduces_the_speed():
    w = DesignWind()
    atm = Atmosphere(wind=w.rows(90.0))
    h = np.array([0.0, 2000.0, 6000.0, 9000.0, 11000.0, 11850.0, 12000.0, 14000.0, 20000.0,
                  29000.0, 45000.0])
    east, north = atm.wind_east_north(h)
    assert np.allclose(-east, w.speed(h), atol=0.1)
    assert np.allclose(north, 0.0, atol=1e-9)
    assert -east[5] == pytest.approx(w.steady().speed(11850.0) + 9.0, abs=0.1)  # mid-gust


def test_design_cases_are_the_four_directions():
    cases = design_cases(peak_speed=95.0, percentile=99)
    assert tuple(c.direction for c in cases) == DIRECTIONS
    assert all(c.peak_speed == 95.0 and c.percentile == 99 for c in cases)
    assert len({c.name for c in cases}) == 4
    with pytest.raises(ProblemError, match="unknown field 'direction'"):
        design_cases(direction="head")
    with pytest.raises(ProblemError, match="unknown field 'speed'"):
        design_cases(speed=3.0)


def test_measured_wind():
    m = MeasuredWind("sonde", ((0.0, 3.0, 4.0), (1000.0, 6.0, 8.0)))
    assert m.speed(500.0) == pytest.approx(7.5)
    assert np.allclose(m.speed(np.array([-10.0, 0.0, 1000.0, 5e3])), [5.0, 5.0, 10.0, 10.0])
    assert m.rows(90.0) == m.table == ((0.0, 3.0, 4.0), (1000.0, 6.0, 8.0))
    for table, match in [(((0.0, 1.0, 2.0),), "at least 2 rows"),
                         (((0.0, 1, 2), (0.0, 1, 2)), "increase strictly"),
                         (((0.0, 1, 2), (10.0, math.nan, 2)), "finite"),
                         (((0.0, 1), (10.0, 1)), "rows must be")]:
        with pytest.raises(ProblemError, match=f"wind.table.*{match}"):
            MeasuredWind("bad", table)


def test_load_wind_cases_round_trip(tmp_path):
    (tmp_path / "profile.csv").write_text(
        "altitude_m,east_m_s,north_m_s\n0,1.5,0\n5000,20,-3\n12000,40.25,-6\n")
    toml = tmp_path / "winds.toml"
    toml.write_text("""
[[case]]
kind = "design"
peak_speed = 90.0
percentile = 99
direction = "tail"
gust_altitude = 5000

[[case]]
peak_altitude = 11000

[[case]]
kind = "table"
name = "inline"
rows = [[0, 1, 2], [1000, 3, 4]]

[[case]]
kind = "table"
name = "measured"
file = "profile.csv"
""")
    a, b, c, d = load_wind_cases(toml)
    assert a == DesignWind(peak_speed=90.0, percentile=99, direction="tail", gust_altitude=5000)
    assert b == DesignWind(peak_altitude=11000)
    assert c == MeasuredWind("inline", ((0.0, 1.0, 2.0), (1000.0, 3.0, 4.0)))
    assert d == MeasuredWind("measured", ((0, 1.5, 0), (5000, 20, -3), (12000, 40.25, -6)))
    profile = tmp_path / "profile.csv"  # as a spreadsheet saves it: a byte-order mark first
    profile.write_bytes(b"\xef\xbb\xbf" + profile.read_bytes())
    assert load_wind_cases(toml)[3] == d
    assert Atmosphere(wind=d.rows(0.0)).wind == d.table


@pytest.mark.parametrize("body, files, match", [
    ('[[case]]\npeak_speed = 70\nspeed = 3\n', {}, r"#1: unknown key 'speed'"),
    ('[[case]]\nkind = "table"\nname = "m"\nfile = "nope.csv"\n', {}, r"#1 'm'.*nope.csv"),
    ('[[case]]\nkind = "table"\nrows = [[0, 1], [1, 2]]\n', {}, r"#1.*rows must be"),
    ('[[case]]\n[[case]]\nkind = "table"\nname = "x"\nrows = [[0, 1, 2]]\n', {},
     r"#2 'x'.*at least 2 rows"),
    ('[[case]]\nkind = "table"\nrows = [[0, 1, 2], [9, 1, 2]]\nfile = "a.csv"\n', {},
     r"#1.*not both"),
    ('[[case]]\nkind = "sonde"\n', {}, r"#1 kind = 'sonde'"),
    ('[[case]]\nname = "hi"\npeak_altitude = -3\n', {}, r"#1 'hi'.*wind.peak_altitude = -3 m"),
    ('[[case]]\nkind = "table"\nfile = "p.csv"\n', {"p.csv": "h,e,n\n0,1,2\n"},
     r"'p.csv': the header row must name the columns altitude_m, east_m_s, north_m_s "
     r"\(in any order\); its 3 cells lack altitude_m, east_m_s, north_m_s"),
    ('[[case]]\nkind = "table"\nfile = "p.csv"\n',
     {"p.csv": "altitude_m,east_m_s,north_m_s\n0,1,2\n10,x,2\n"},
     r"line 3 east_m_s: must be a number"),
    ('[[case]]\nkind = "table"\nfile = "p.csv"\n',  # a traceback (UnicodeDecodeError)
     {"p.csv": b"altitude_m,east_m_s,north_m_s\n0,\xff,2\n"},
     r"'p.csv': not a CSV file of UTF-8 text \(byte at position 32 cannot be decoded\)"),
    ('[[case]]\nkind = "table"\nfile = "p.csv"\n',  # a traceback (csv.Error)
     {"p.csv": "altitude_m,east_m_s,north_m_s\n0,1," + "9" * 200_000 + "\n"},
     r"'p.csv': not a CSV file \(field larger than field limit"),
    pytest.param('[[case]]\nkind = "table"\nfile = "/dev/zero"\n', {},  # "does not exist"
                 r"wind-profile file '/dev/zero' is a device: give the path of a regular",
                 marks=pytest.mark.skipif(
                     not os.path.exists("/dev/zero"), reason="needs /dev/zero")),
    ('wind = 3\n', {}, r"unknown key 'wind'"),
    ('', {}, r"no \[\[case\]\]"),
    ('[[case]\n', {}, r"not valid TOML"),
])
def test_load_wind_cases_errors_name_file_case_and_field(tmp_path, body, files, match):
    for name, content in files.items():
        f = tmp_path / name
        f.write_bytes(content) if isinstance(content, bytes) else f.write_text(content)
    toml = tmp_path / "cases.toml"
    toml.write_text(body)
    with pytest.raises(ProblemError, match=match) as info:
        load_wind_cases(toml)
    assert str(toml) in str(info.value)


def test_load_wind_cases_missing_file(tmp_path):
    with pytest.raises(ProblemError, match="wind-case file .*absent.toml. cannot be read"):
        load_wind_cases(tmp_path / "absent.toml")


@pytest.mark.parametrize("kw, match", [
    (dict(peak_altitude=-3.0), r"wind.peak_altitude = -3 m: must be positive"),
    (dict(peak_altitude=30000.0), r"wind.peak_altitude = 30000 m: must lie below top"),
    (dict(peak_speed=-1.0), r"wind.peak_speed = -1 m/s"),
    (dict(peak_speed=5.0), r"wind.peak_speed = 5 m/s: must be at least surface_speed"),
    (dict(surface_speed=math.inf), r"wind.surface_speed = inf: must be a finite"),
    (dict(peak_speed=True), r"wind.peak_speed = True: must be a number"),
    (dict(peak_speed="75"), r"wind.peak_speed = '75': must be a number"),
    (dict(shear=0.0), r"wind.shear = 0 1/s: must be positive"),
    (dict(shear=0.005), r"wind.shear = 0.005 1/s: cannot build up .* at least 0.00542"),
    (dict(top=14000.0), r"wind.top = 14000 m: too close above the peak"),
    (dict(gust_thickness=0.0), r"wind.gust_thickness = 0 m: must be positive"),
    (dict(gust_altitude=29800.0), r"wind.gust_altitude = 29800 m: the gust .* inside"),
    (dict(gust_altitude=-1.0), r"wind.gust_altitude = -1 m"),
    (dict(peak_altitude=200.0, peak_speed=12.0), r"gust_altitude = -100 m \(peak_altitude"),
    (dict(gust_altitude="low"), r"wind.gust_altitude = 'low'"),
    (dict(gust_amplitude=-9.0), r"wind.gust_amplitude = -9 m/s"),
    (dict(direction="up"), r"wind.direction = 'up': must be one of 'head'"),
    (dict(percentile=100.0), r"wind.percentile = 100: must lie strictly between 0 and 100"),
    (dict(percentile=0), r"wind.percentile = 0"),
    (dict(name=3), r"wind.name = 3: must be a string"),
])
def test_bad_design_inputs_name_the_field(kw, match):
    with pytest.raises(ProblemError, match=match):
        DesignWind(**kw)


def test_numpy_numbers_are_stored_as_floats():
    w = DesignWind(peak_speed=np.float32(80.0), top=np.int64(28000))
    assert type(w.peak_speed) is float and type(w.top) is float
    with pytest.raises(ProblemError, match="azimuth = 'east'"):
        w.rows("east")


@pytest.mark.parametrize("fields", [{"shear": 0.5}, {"top": 300000.0}])
def test_the_rows_flown_hold_a_steep_or_tall_profile(fields):
    """A build-up sharper than the row spacing (0.5 1/s; or 2.5 km rows under a 300 km
    top) gets rows across the peak: the rows interpolated match the profile to 0.5 m/s
    and keep its steepest slope to 10 %."""
    wind = DesignWind(**fields)
    rows = np.array(wind.rows(90.0))
    h, v = rows[:, 0], np.hypot(rows[:, 1], rows[:, 2])
    fine = np.linspace(0.0, wind.top, 200001)
    assert np.max(np.abs(np.interp(fine, h, v) - wind.speed(fine))) < 0.5
    assert np.max(np.abs(np.diff(v) / np.diff(h))) > 0.9 * wind.shear


def test_winds_faster_than_any_jet_stream_are_refused():
    with pytest.raises(ProblemError, match="above 200 m/s"):
        DesignWind(peak_speed=5000.0, shear=1.0)
    with pytest.raises(ProblemError, match=r"wind.table row at 1000 m: 2000 m/s"):
        MeasuredWind("fast", ((0.0, 0.0, 0.0), (1000.0, 2000.0, 0.0)))
