"""Plots of the wind-loads analysis (ascent_opt.loads): the lines carry the report's numbers
in display units (kPa deg, deg, calibers, km), limits sit at the limits, the budget's bars
are its rows, and nothing touches pyplot. One report (two_stage, two wind cases) per module."""

import dataclasses as dc
import io
import math

import matplotlib.pyplot as plt  # only to check that no pyplot figure is made
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ascent_opt.loads import wind_loads
from ascent_opt.models.winds import DesignWind, MeasuredWind, design_cases
from ascent_opt.plotting import (
    JET_STREAM_BAND,
    loads_dashboard,
    plot_alpha,
    plot_budget,
    plot_gust_response,
    plot_poles,
    plot_q_alpha,
    plot_static_margin,
    plot_trim,
    plot_winds,
)
from ascent_opt.problem import load_problem
from ascent_opt.tvc import LECTURE_BUDGETS, TVCBudget

GIMBAL = 6.0  # deg
MAX_Q_ALPHA = 300e3  # Pa deg
KPA_DEG = math.degrees(1.0) / 1e3  # Pa rad -> kPa deg


@pytest.fixture(scope="module")
def report():
    problem = load_problem("two_stage")
    problem = problem.replace(limits=dc.replace(problem.limits, max_gimbal_angle=GIMBAL,
                                                max_q_alpha=MAX_Q_ALPHA))
    head, _, cross, _ = design_cases()
    return wind_loads(problem, winds=[head, cross])


@pytest.fixture(autouse=True)
def no_pyplot(monkeypatch):
    """plt.show() is never called and no pyplot figure is left open."""
    def refuse(*args, **kwargs):
        raise AssertionError("plt.show() called")

    monkeypatch.setattr(plt, "show", refuse)
    before = plt.get_fignums()
    yield
    assert plt.get_fignums() == before


def labelled(ax):
    """``{label: Line2D}`` of the lines that are in the legend."""
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def hline(ax, value, ls="--"):
    return [ln for ln in ax.get_lines() if len(ln.get_ydata()) == 2
            and np.allclose(ln.get_ydata(), value) and ln.get_linestyle() == ls
            and ln.get_xdata()[0] != ln.get_xdata()[1]]


def vline(ax, value, ls="--"):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2
            and np.allclose(ln.get_xdata(), value) and ln.get_linestyle() == ls]


def texts(ax):
    return " | ".join(t.get_text() for t in ax.texts)


def test_winds_one_line_per_profile_directions_merged():
    cases = design_cases()
    ax = plot_winds(cases)
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    lines = labelled(ax)
    assert list(lines) == ["95 % jet stream (head, tail, cross left, cross right)"]
    (line,) = lines.values()
    speed, km = line.get_xdata(), line.get_ydata()
    np.testing.assert_allclose(speed, cases[0].speed(km * 1e3), rtol=1e-12)
    rows_h = np.array([r[0] for r in cases[0].rows(90.0)])
    # the gust's rows are drawn, not stepped over
    assert np.max(np.min(np.abs(rows_h[:, None] - km[None, :] * 1e3), axis=1)) < 1e-6
    assert max(speed) == pytest.approx(max(cases[0].speed(rows_h)), rel=1e-12)
    assert cases[0].peak_speed < max(speed) < cases[0].peak_speed + cases[0].gust_amplitude
    assert km[0] == 0.0 and km[-1] == pytest.approx(cases[0].top / 1e3)
    assert ax.get_xlabel() == "Wind speed [m/s]" and ax.get_ylabel() == "Altitude [km]"
    (band,) = [p for p in ax.patches if p.get_label().startswith("jet stream")]
    ys = band.get_path().transformed(band.get_patch_transform()).vertices[:, 1]
    assert (min(ys), max(ys)) == pytest.approx((JET_STREAM_BAND[0] / 1e3,
                                                JET_STREAM_BAND[1] / 1e3))


def test_winds_keep_distinct_profiles_and_measured_tables():
    table = ((0.0, 3.0, 4.0), (10e3, 30.0, 40.0), (20e3, 0.0, 5.0))
    measured = MeasuredWind("balloon 12Z", table)
    steady = [w.steady() for w in design_cases()]
    named = DesignWind(name="my 99 % case", peak_speed=95.0, percentile=99.0)
    ax = plot_winds([*design_cases(), *steady, named, measured], top=25e3)
    lines = labelled(ax)
    assert list(lines) == ["95 % jet stream (head, tail, cross left, cross right)",
                           "95 % jet stream, steady (head, tail, cross left, cross right)",
                           "my 99 % case", "balloon 12Z"]
    m = lines["balloon 12Z"]
    h = m.get_ydata() * 1e3
    expected = np.hypot(np.interp(h, [0, 10e3, 20e3], [3, 30, 0]),
                        np.interp(h, [0, 10e3, 20e3], [4, 40, 5]))
    np.testing.assert_allclose(m.get_xdata(), expected, rtol=1e-12)
    assert m.get_xdata().max() == pytest.approx(50.0)
    assert ax.get_ylim() == pytest.approx((0.0, 25.0))
    assert 95.0 < max(lines["my 99 % case"].get_xdata()) < 95.0 + 9.0


def test_winds_mark_the_flight_near_the_jet_stream(report):
    fl = report.nominal.flight
    ax = plot_winds([c.wind for c in report.cases], flight=fl)
    k = int(np.argmax(fl["dynamic_pressure"]))
    assert hline(ax, fl["altitude"][k] / 1e3, ls=":")
    assert "max q" in texts(ax) and "Mach 1" in texts(ax) and "max drag" in texts(ax)


def test_q_alpha_lines_are_the_report_in_kpa_deg(report):
    ax = plot_q_alpha(report)
    lines = labelled(ax)
    assert list(lines) == ["nominal (no wind)"] + [c.name for c in report.cases]
    for case in (report.nominal, *report.cases):
        line = lines["nominal (no wind)" if case is report.nominal else case.name]
        np.testing.assert_allclose(line.get_xdata(), case["time"])
        peak = np.nanmax(np.abs(case["q_alpha"])) * KPA_DEG
        assert np.nanmax(line.get_ydata()) == pytest.approx(peak, rel=1e-12)
        # the lines are the samples; a wind case's peak is located between them
        assert peak <= case.summary()["max_q_alpha"] / 1e3 <= peak * 1.005
    assert hline(ax, MAX_Q_ALPHA / 1e3)
    assert "300 kPa·deg" in texts(ax)
    assert ax.get_ylabel() == "|q·α| [kPa·deg]" and ax.get_xlabel() == "Time [s]"
    assert ax.get_ylim()[1] > MAX_Q_ALPHA / 1e3
    # the x axis ends shortly after the air does (q below 1 % of its max), not at orbit
    assert ax.get_xlim()[1] < 0.5 * report.nominal["time"][-1]


def test_q_alpha_without_a_limit(report):
    free = dc.replace(report, problem=report.problem.replace(
        limits=dc.replace(report.problem.limits, max_q_alpha=math.inf)))
    ax = plot_q_alpha(free)
    assert not [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]


def test_trim_lines_limit_and_budget(report):
    ax = plot_trim(report)
    lines = labelled(ax)
    for case in report.cases:
        y = lines[case.name].get_ydata()
        np.testing.assert_allclose(y, np.abs(np.degrees(case["trim"])), equal_nan=True)
        assert np.nanmax(y) <= case.summary()["max_trim"] <= np.nanmax(y) * 1.005
    assert hline(ax, GIMBAL)
    assert hline(ax, report.budget.total, ls=":")
    assert "gimbal range 6°" in texts(ax)
    assert ax.get_ylabel() == "|Trim gimbal angle| [deg]"
    assert "cannot trim" not in texts(ax)


def test_trim_without_a_gimbal_range(report):
    ax = plot_trim(dc.replace(report, max_gimbal_angle=math.inf))
    assert not hline(ax, GIMBAL) and hline(ax, report.budget.total, ls=":")


def test_alpha_is_the_angle_in_the_air_in_deg(report):
    ax = plot_alpha(report)
    lines = labelled(ax)
    for case in report.cases:
        np.testing.assert_allclose(lines[case.name].get_ydata(),
                                   np.degrees(case["alpha_in_air"]))
        # the lines are the samples; the peak is located between them (here where q
        # crosses AIRBORNE of its max and alpha starts to count, the angle still falling)
        y = np.max(lines[case.name].get_ydata())
        assert y <= case.summary()["max_alpha"] <= y * 1.02
    assert ax.get_ylabel() == "Angle of attack [deg]"


def test_static_margin_of_the_nominal(report):
    ax = plot_static_margin(report)
    sm, q = report.nominal["static_margin"], report.nominal["dynamic_pressure"]
    judged = q > report.stability.min_q  # the verdict's part of the flight, solid
    line, pad = labelled(ax)["nominal"], labelled(ax)["nominal, q < 1 % of max q"]
    np.testing.assert_allclose(line.get_ydata(), np.where(judged, sm, np.nan), equal_nan=True)
    np.testing.assert_allclose(pad.get_ydata(), np.where(judged, np.nan, sm), equal_nan=True)
    assert pad.get_linestyle() == ":"
    assert np.nanmin(line.get_ydata()) == pytest.approx(report.stability.min_static_margin)
    assert np.nanmax(line.get_ydata()) < 0  # the bundled stack is statically unstable
    neutral = [ln for ln in ax.get_lines() if len(ln.get_ydata()) == 2
               and np.allclose(ln.get_ydata(), 0.0)]
    assert neutral
    assert any(a.get_text() == "neutral" for a in ax.texts)
    assert "unstable" in texts(ax)
    assert ax.get_ylabel() == "Static margin [calibers]"
    assert ax.get_title() == "Static margin: statically unstable"
    assert any("time to double" in t for t in labelled(ax))


def bar_widths(ax):
    return [p.get_width() for p in ax.patches]


def test_budget_bars_are_the_rows(report):
    ax = plot_budget(report.budget, limit=GIMBAL)
    rows = report.budget.rows()
    assert bar_widths(ax) == pytest.approx([v for _, v in rows], rel=1e-12)
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert [t.lower() for t in ticks] == [item.lower() for item, _ in rows]
    assert vline(ax, GIMBAL)
    assert ax.get_xlabel() == "Gimbal angle [deg]"
    assert ax.get_xlim()[1] > max(GIMBAL, report.budget.total)
    assert ax.yaxis_inverted()  # the lecture's order, top to bottom


@pytest.mark.parametrize("name,total", [("Apollo", 1.68), ("Voyager", 2.69), ("SSOPM", 1.49)])
def test_budget_of_the_lecture(name, total):
    budget = LECTURE_BUDGETS[name]
    ax = plot_budget(budget)
    assert bar_widths(ax)[-1] == pytest.approx(total, abs=0.005)
    assert ax.get_title().endswith(f"= {total:.2f}°")
    assert not [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    pitch = ax.patches[4]
    assert pitch.get_hatch() == "///"  # listed apart, not in the total
    assert f"{budget.steady_winds:.2f}°" in [t.get_text() for t in ax.texts]


def test_dashboard(report):
    fig = loads_dashboard(report)
    assert isinstance(fig, Figure) and len(fig.axes) == 6
    assert fig.get_suptitle() == f"two_stage: {report.verdict}"
    assert report.verdict.startswith("flyable") and "6 deg gimbal" in report.verdict
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[:4] == ["Design winds", "Wind load q·α", "Angle of attack in the wind",
                          "Trim gimbal angle"]
    assert titles[4].startswith("Static margin") and titles[5].startswith("Thrust-vector")
    assert [len(labelled(ax)) for ax in fig.axes[1:3]] == [3, 3]
    assert fig.legends and len(fig.legends[0].get_texts()) == 3
    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)  # the Agg backend draws it, no pyplot involved
    assert len(buf.getvalue()) > 10_000
    given = loads_dashboard(report, title="my $rocket: verdict", figsize=(12, 7))
    assert given.get_suptitle() == "my \\$rocket: verdict"
    assert tuple(given.get_size_inches()) == (12, 7)


def test_dashboard_titles_state_the_verdict(report):
    """No gimbal range, too small a range, and a case the engine cannot trim (shaded on the
    trim panel)."""
    none = dc.replace(report, max_gimbal_angle=math.inf)
    assert "no gimbal range given" in loads_dashboard(none).get_suptitle()
    small = dc.replace(report, max_gimbal_angle=1.0)
    assert not small.flyable
    assert loads_dashboard(small).get_suptitle() == f"two_stage: {small.verdict}"
    assert "NOT flyable" in small.verdict
    case = report.cases[0]
    trim = np.array(case["trim"])
    k = int(np.nanargmax(np.abs(trim)))
    trim[k:k + 3] = np.nan
    stuck = dc.replace(case, series={**case.series, "trim": trim})
    bad = dc.replace(report, cases=(stuck,) + report.cases[1:],
                     budget=TVCBudget(90.0, 0.0, 0.25, 0.0))
    assert not bad.flyable
    assert "cannot trim" in loads_dashboard(bad).get_suptitle()
    ax = plot_trim(bad)
    assert "cannot trim" in texts(ax)
    (span,) = [p for p in ax.patches]
    xs = span.get_path().transformed(span.get_patch_transform()).vertices[:, 0]
    assert (min(xs), max(xs)) == pytest.approx((case["time"][k], case["time"][k + 2]))


def test_poles_open_and_closed_loop(report):
    from ascent_opt.stability import AttitudeLoop

    ax = plot_poles(report)
    lines = labelled(ax)
    worst = report.stability.worst
    opened = lines[f"open loop, t = {worst.time:.0f} s"]
    expected = np.sort_complex(AttitudeLoop(0.0, 0.0).poles(worst))
    got = np.sort_complex(opened.get_xdata() + 1j * opened.get_ydata())
    np.testing.assert_allclose(got, expected)
    assert max(opened.get_xdata()) > 0  # statically unstable: a pole in the right half-plane
    closed = lines["closed loop at max q"]
    np.testing.assert_allclose(np.sort(closed.get_xdata()), np.sort(report.poles_max_q.real))
    np.testing.assert_allclose(np.sort(closed.get_ydata()), np.sort(report.poles_max_q.imag))
    assert max(closed.get_xdata()) < 0
    assert ax.get_xlabel() == "Real part [1/s]" and ax.get_ylabel() == "Imaginary part [rad/s]"
    assert any(f"{worst.time_to_double:.2f} s" in t for t in lines)


def test_gust_response_in_deg(report):
    ax = plot_gust_response(report)
    lines = labelled(ax)
    g = report.gust
    np.testing.assert_allclose(lines["gimbal angle"].get_ydata(), np.degrees(g["delta"]))
    np.testing.assert_allclose(lines["attitude error"].get_ydata(), np.degrees(g["error"]))
    np.testing.assert_allclose(lines["gust angle of attack"].get_ydata(),
                               np.degrees(g["gust_alpha"]))
    assert np.max(np.abs(lines["gimbal angle"].get_ydata())) == pytest.approx(
        report.budget.gusts, rel=1e-12)
    assert ax.get_title() == f"Gust response: {g['case']}"
    assert ax.get_ylabel() == "Angle [deg]"
    calm = dc.replace(report, gust={"time": np.zeros(2), "error": np.zeros(2),
                                    "delta": np.zeros(2), "case": ""})
    assert "no gust" in texts(plot_gust_response(calm))


def test_figure_functions_draw_into_a_given_figure(report):
    from matplotlib.figure import Figure

    from ascent_opt.plotting import dashboard, loads_dashboard, plot_problem

    for draw in (lambda f: loads_dashboard(report, fig=f),
                 lambda f: dashboard(report.nominal.flight, fig=f),
                 lambda f: plot_problem(report.problem, fig=f)):
        fig = Figure()
        assert draw(fig) is fig and len(fig.axes) >= 4
