"""Plots: what each function draws (lines, markers, limits, labels with units), and that
nothing touches pyplot. Small meshes (Hermite-Simpson 30 intervals) keep it fast."""

import io
import math

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ascent_opt import HermiteSimpson, load_problem, simulate, solve
from ascent_opt.compare import LECTURE_DRAG_LOSS, loss_sweep, method_text
from ascent_opt.plotting import (
    axis_label,
    dashboard,
    plot_drag_loss_vs_thrust_to_weight,
    plot_flight_path_angle_history,
    plot_losses,
    plot_problem,
    plot_velocity_history,
    signals,
)

DASHBOARD_TITLES = ["Trajectory", "Speed", "Flight-path angle γ (solid) and pitch θ = γ + α "
                    "(dashed)", "Angle of attack", "Dynamic pressure", "Load factor", "Mass",
                    "Throttle"]


@pytest.fixture(scope="module")
def two_stage():
    problem = load_problem("two_stage")
    return problem, simulate(problem)


@pytest.fixture(scope="module")
def ascent200():
    """ascent200 solved with free steering and as a gravity turn (HS 30 intervals)."""
    problem = load_problem("ascent200")
    free = solve(problem, HermiteSimpson(30), "free")
    turn = solve(problem, HermiteSimpson(30), "gravity_turn")
    assert free.success and turn.success
    return problem, free, turn


@pytest.fixture(autouse=True)
def no_pyplot(monkeypatch):
    """Every test: plt.show() must not be called and no pyplot figure may be left open."""
    def refuse(*args, **kwargs):
        raise AssertionError("plt.show() called")

    monkeypatch.setattr(plt, "show", refuse)
    before = plt.get_fignums()
    yield
    assert plt.get_fignums() == before


def png_bytes(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60)
    return buf.getvalue()


def marker_lines(ax):
    return [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_linestyle() == "None"]


def vertical_lines(ax):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2
            and ln.get_xdata()[0] == ln.get_xdata()[1] and ln.get_linestyle() == ":"]


def horizontal_limit(ax, value):
    return [ln for ln in ax.get_lines() if len(ln.get_ydata()) == 2
            and np.allclose(ln.get_ydata(), value) and ln.get_linestyle() == "--"]


def test_signal_labels_carry_display_units():
    assert axis_label("dynamic_pressure") == "Dynamic pressure q [kPa]"
    assert axis_label("gamma") == "Flight-path angle [deg]"
    assert axis_label("altitude") == "Altitude [km]"
    assert axis_label("range") == "Downrange distance [km]"
    assert axis_label("load_factor") == "Total load factor [g0]"
    assert axis_label("alpha") == "Angle of attack [deg]"  # the output, not the control
    assert axis_label("time") == "Time [s]"
    assert axis_label("throttle") == "Throttle"  # dimensionless: no "[-]"
    assert axis_label("m", values=np.array([1e5])) == "Mass [t]"
    assert axis_label("m", values=np.array([100.0])) == "Mass [kg]"
    table = signals("flat")
    assert table["V"].unit == "m/s" and table["drag_loss"].unit == "m/s"
    assert {"speed", "radius"} <= set(signals("round"))


def test_display_units_are_the_surface_units():
    """Plots use the one units rule of every surface: deg for rad, g0 for load factors,
    and for reading km and kPa; a nondimensional problem's axes say so."""
    from ascent_opt.models.signals import surface_unit
    from ascent_opt.plotting import display_unit

    for name, unit in (("gamma", "rad"), ("load_factor", "-"), ("altitude", "m"),
                       ("dynamic_pressure", "Pa"), ("q_alpha", "Pa rad"), ("V", "m/s")):
        assert display_unit(name, unit) == surface_unit(name, unit, display=True)
    assert display_unit("q_alpha", "Pa rad") == ("kPa deg", pytest.approx(180 / math.pi / 1e3))
    assert axis_label("altitude", nondimensional=True) == "Altitude (nondimensional)"
    assert axis_label("gamma", nondimensional=True) == "Flight-path angle [deg]"
    assert axis_label("load_factor", nondimensional=True) == "Total load factor [g0]"


def test_dashboard_of_a_nondimensional_problem():
    problem = load_problem("goddard_cops")
    traj = simulate(problem)
    for fig in (dashboard(traj, problem=problem),
                dashboard(solve(problem, HermiteSimpson(20)))):
        labels = [a.get_ylabel() for a in fig.axes] + [a.get_xlabel() for a in fig.axes]
        assert "Altitude (nondimensional)" in labels and "Time (nondimensional)" in labels
        assert not any("[km]" in t or "[m/s]" in t or "[kPa]" in t for t in labels), labels
    path = fig.axes[0]  # altitude against downrange distance
    assert path.get_ylabel() == "Altitude (nondimensional)"
    h = path.get_lines()[0].get_ydata()
    assert np.nanmax(h) == pytest.approx(0.01283, rel=2e-2)  # plain numbers, not / 1000


def test_dashboard_of_a_trajectory(two_stage):
    problem, traj = two_stage
    fig = dashboard(traj, labels=["simulated"], limits=problem.limits, title="two_stage")
    assert isinstance(fig, Figure)
    axes = fig.axes
    assert len(axes) == 8
    assert [a.get_title() for a in axes] == DASHBOARD_TITLES
    by_title = dict(zip(DASHBOARD_TITLES, axes, strict=True))
    path = by_title["Trajectory"]
    assert path.get_xlabel() == "Downrange distance [km]" and path.get_ylabel() == "Altitude [km]"
    x, y = path.get_lines()[0].get_data()
    np.testing.assert_allclose(y, traj["altitude"] / 1e3)  # plotted in km
    assert x[-1] == pytest.approx(traj["range"][-1] / 1e3)
    assert by_title["Speed"].get_ylabel() == "Speed [m/s]"
    assert by_title["Dynamic pressure"].get_ylabel() == "Dynamic pressure q [kPa]"
    assert by_title["Angle of attack"].get_ylabel() == "Angle of attack [deg]"
    assert by_title["Mass"].get_ylabel() == "Mass [t]"
    assert by_title["Mass"].get_xlabel() == "Time [s]"
    q = by_title["Dynamic pressure"].get_lines()[0].get_ydata()
    assert q.max() == pytest.approx(traj.summary()["max_q"] / 1e3)
    # limits: q_max 60 kPa, n_max 7 g0, labelled in place
    assert len(horizontal_limit(by_title["Dynamic pressure"], 60.0)) == 1
    n_ax = by_title["Load factor"]  # no axial limit: the total only
    assert len(horizontal_limit(n_ax, 7.0)) == 1
    texts = [t.get_text() for a in axes for t in a.texts]
    assert "q_max = 60 kPa" in texts and "n_max = 7 g0" in texts
    # the limits fit inside the axes
    assert n_ax.get_ylim()[1] > 7.0 and by_title["Dynamic pressure"].get_ylim()[1] > 60.0
    # phase boundaries: pitch-over, burn-out/staging (and the ignition after the coast)
    marks = sorted({round(ln.get_xdata()[0], 6) for ln in vertical_lines(by_title["Mass"])})
    t_po, t_stage = traj.event_time("pitchover"), traj.event_time("staging")
    coast = problem.vehicle.stages[0].coast_after
    assert marks == pytest.approx([t_po, t_stage, t_stage + coast])
    labels = [t.get_text().strip() for t in by_title["Speed"].texts]
    assert labels == ["pitch-over", "burn-out / staging / ignition"]
    assert not marker_lines(by_title["Speed"])  # a Trajectory has no collocation nodes
    assert fig.get_suptitle() == "two_stage"
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["simulated", "events / phase starts"]
    assert len(png_bytes(fig)) > 20_000


def test_dashboard_of_solutions_shows_nodes_over_the_reflight(ascent200, two_stage):
    problem, free, turn = ascent200
    _, traj = two_stage
    fig = dashboard(free, turn, losses=True)
    assert len(fig.axes) == 9  # eight panels and the loss bars
    speed = fig.axes[1]
    lines = [ln for ln in speed.get_lines() if ln.get_linestyle() == "-"]
    markers = marker_lines(speed)
    assert len(lines) == 2 and len(markers) == 2  # a re-flown line and nodes per solution
    np.testing.assert_allclose(lines[0].get_xdata(), free.resimulation.time)
    n_nodes = sum(len(ph.point_time) for ph in free.phases)
    assert len(markers[0].get_xdata()) == n_nodes
    # the markers are the collocation values: speed at the points
    np.testing.assert_allclose(markers[0].get_ydata(),
                               np.concatenate([ph.outputs["air_speed"] for ph in free.phases]))
    q_ax = fig.axes[4]
    assert len(horizontal_limit(q_ax, 40.0)) == 1  # from the solutions' problem
    n_ax = fig.axes[5]
    assert n_ax.get_title() == "Load factor (solid: total, dashed: axial)"
    assert len(horizontal_limit(n_ax, 5.0)) == 1  # axial limit
    assert max(marker_lines(q_ax)[0].get_ydata()) == pytest.approx(40.0, rel=1e-4)  # active
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend[:2] == [f"free ({method_text(free.method)})",
                          f"gravity turn ({method_text(turn.method)})"]
    assert "collocation points" in legend and "re-flown by CVODES" in legend
    assert fig.get_suptitle() == "ascent200"
    bars = fig.axes[8]
    assert bars.get_title() == "Velocity-loss budget" and len(bars.containers) == 2
    # a trajectory overlaid on the solutions, with explicit labels
    fig = dashboard(free, turn, traj, labels=["a", "b", "c"])
    assert [t.get_text() for t in fig.legends[0].get_texts()][:3] == ["a", "b", "c"]
    assert len(png_bytes(fig)) > 20_000


def test_dashboard_bad_input(two_stage):
    _, traj = two_stage
    with pytest.raises(ValueError, match="at least one"):
        dashboard()
    with pytest.raises(TypeError, match="cannot plot str"):
        dashboard("two_stage")
    with pytest.raises(ValueError, match="2 labels for 1 items"):
        dashboard(traj, labels=["a", "b"])


def test_plot_losses_bars_are_the_budgets(ascent200, two_stage):
    _, free, turn = ascent200
    _, traj = two_stage
    ax = plot_losses(free, turn, traj.losses, labels=["free", "turn", "sim"])
    assert isinstance(ax, Axes)
    assert len(ax.containers) == 3
    for container, b in zip(ax.containers, (free.losses, turn.losses, traj.losses), strict=True):
        heights = [p.get_height() for p in container.patches]
        np.testing.assert_allclose(heights, [b.gravity, b.drag, b.steering, b.total_loss])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["Gravity", "Drag", "Steering",
                                                            "Total"]
    assert ax.get_ylabel() == "Velocity loss [m/s]"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[0] == f"free (ideal ΔV {free.losses.ideal:.0f} m/s)"
    # the bars carry their values
    values = [t.get_text() for t in ax.texts]
    assert f"{free.losses.total_loss:.0f}" in values
    # drawn on a given Axes
    fig = Figure()
    mine = fig.add_subplot()
    assert plot_losses(traj, ax=mine) is mine


def test_velocity_and_flight_path_angle_histories(two_stage):
    problem, traj = two_stage
    ax = plot_velocity_history(traj, labels=["two_stage"], ideal=True)
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(solid) == 1 and len(dashed) == 1
    np.testing.assert_allclose(solid[0].get_ydata(), traj["V"])
    np.testing.assert_allclose(dashed[0].get_ydata(), traj["V"][0] + traj["ideal_dv"])
    assert ax.get_xlabel() == "Time [s]" and ax.get_ylabel() == "Speed [m/s]"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["two_stage",
                                                                   "two_stage: rocket alone"]
    ax = plot_flight_path_angle_history(traj, traj, labels=["one", "two"])
    lines = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    assert len(lines) == 2
    assert max(lines[0].get_ydata()) == pytest.approx(90.0)  # degrees, not radians
    assert ax.get_ylabel() == "Flight-path angle [deg]"
    assert ax.get_title() == "Flight-path angle"


def test_drag_loss_vs_thrust_to_weight_reproduces_the_lecture():
    """Stengel MAE 342 drag-loss table (336 / 474 / 581 m/s at T/W 2 / 3 / 4): the plotted
    drag-loss line is the simulated vertical launch, within 2 % of the table."""
    ax = plot_drag_loss_vs_thrust_to_weight([2.0, 3.0, 4.0])
    drag = ax.get_lines()[0]
    np.testing.assert_allclose(drag.get_xdata(), [2.0, 3.0, 4.0])
    np.testing.assert_allclose(drag.get_ydata(), [333.128, 471.113, 576.994], rtol=1e-5)
    np.testing.assert_allclose(drag.get_ydata(), list(LECTURE_DRAG_LOSS.values()), rtol=0.02)
    gravity = ax.get_lines()[1]
    assert np.all(np.diff(gravity.get_ydata()) < 0)
    reference = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(reference) == 1
    np.testing.assert_allclose(reference[0].get_ydata(), [336.0, 474.0, 581.0])
    assert ax.get_xlabel() == "Thrust-to-weight ratio T/W [-]"
    assert ax.get_ylabel() == "Velocity loss [m/s]"
    # several drag parameters from a precomputed sweep: one drag and one gravity line each
    sweep = loss_sweep([2.0, 3.0], [1e-4, 2e-4])
    ax = plot_drag_loss_vs_thrust_to_weight(sweep, gravity=False, reference=False)
    assert len(ax.get_lines()) == 2
    np.testing.assert_allclose(ax.get_lines()[1].get_ydata(), sweep.drag[1])


def test_plot_problem_shows_the_model_inputs():
    problem = load_problem("two_stage")
    fig = plot_problem(problem)
    assert [a.get_title() for a in fig.axes] == [
        "Drag coefficient (as the model evaluates it)", "Full-throttle thrust",
        "Atmosphere (us76)", "Speed of sound"]
    thrust = fig.axes[1].get_lines()[0]
    stage = problem.vehicle.stages[0]
    assert thrust.get_ydata()[0] == pytest.approx(stage.thrust_sl / 1e3, rel=1e-3)
    assert thrust.get_ydata()[-1] == pytest.approx(stage.thrust_vac / 1e3, rel=1e-3)
    assert fig.axes[2].get_yscale() == "log"
    assert fig.axes[1].get_ylabel() == "Thrust [kN]"


def test_no_pyplot_backend_state_is_touched(two_stage):
    """The module never imports pyplot: a dashboard does not switch or create pyplot figures."""
    backend = matplotlib.get_backend()
    _, traj = two_stage
    dashboard(traj)
    assert matplotlib.get_backend() == backend
    assert math.isfinite(traj.losses.total_loss)


@pytest.mark.parametrize("name", ["a $x^2$ rocket", "costs $5", "back\\slash $"])
def test_dollars_in_names_are_shown_as_written(name):
    """A problem name with ``$`` is not parsed as mathtext (an unmatched one used to make
    savefig raise)."""
    problem = load_problem("lecture_drag_tw2").replace(name=name)
    fig = dashboard(simulate(problem), labels=[name], title=name)
    assert len(png_bytes(fig)) > 10_000
    assert fig.get_suptitle().replace("\\$", "$") == name
