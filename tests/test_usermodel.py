"""User-written models (:mod:`ascent_opt.models.usermodel`): the bundled Cartesian plane written
from scratch by a user, with a quadratic drag law of its own, flies, solves, closes its
loss budget, exports and plots exactly as the bundled model does; a Mars ascent with its
own air and gravity is solved and verified; a bad definition names the field."""

import inspect
import json

import casadi as ca
import numpy as np
import pytest

from ascent_opt import (
    Atmosphere,
    Earth,
    Guidance,
    HermiteSimpson,
    InitialState,
    Problem,
    ProblemError,
    Stage,
    Target,
    Vehicle,
    define_model,
    load_problem,
    load_result,
    save_result,
    simulate,
    solve,
)
from ascent_opt.models import dynamics

STATES = {"x": "m", "y": "m", "vx": "m/s", "vy": "m/s", "m": "kg"}
CONTROLS = {"throttle": "-", "theta": "rad"}


def my_plane():
    """What a user writes: the flat-earth vertical plane, thrust at theta from the
    horizontal, drag D = rho V^2 S C_D / 2 against the velocity with a constant C_D."""
    cd = 0.3  # ascent200's constant drag coefficient

    def equations(s, c, p, env):
        v = ca.sqrt(s["vx"] ** 2 + s["vy"] ** 2 + 1e-6)  # m/s, finite at rest
        drag = 0.5 * env.density * v**2 * p["reference_area"] * cd
        thrust = c["throttle"] * p["thrust_vac"]
        return {"xdot": {"x": s["vx"], "y": s["vy"],
                         "vx": (thrust * ca.cos(c["theta"]) - drag * s["vx"] / v) / s["m"],
                         "vy": (thrust * ca.sin(c["theta"]) - drag * s["vy"] / v) / s["m"]
                         - env.gravity,
                         "m": -c["throttle"] * p["mass_flow"]},
                "thrust": thrust, "drag": drag}

    return define_model("my_plane", states=STATES, controls=CONTROLS, equations=equations,
                        altitude="y", velocity=("vx", "vy"), steering="theta",
                        downrange="x")


@pytest.fixture(scope="module", autouse=True)
def registry():
    """The models this module defines are registered for it only."""
    saved = dict(dynamics.MODELS), dict(dynamics.DEFAULTS)
    yield my_plane()
    for table, before in zip((dynamics.MODELS, dynamics.DEFAULTS), saved, strict=True):
        table.clear()
        table.update(before)


@pytest.fixture(scope="module")
def ascent200():
    return load_problem("ascent200")


def test_the_user_code_is_under_40_lines():
    assert len(inspect.getsource(my_plane).splitlines()) < 40  # 19


@pytest.mark.parametrize("air", ["exponential", "none"])
def test_simulate_burns_out_where_the_cartesian_model_does(ascent200, air):
    """Measured: every burn-out state within 8e-13 relative (5219.16 m/s achieved, drag
    loss 81.678 m/s with air; exactly 0 q and drag loss in vacuum)."""
    problem = ascent200.replace(atmosphere=Atmosphere(model=air))
    cart, mine = simulate(problem.replace(model="cartesian")), simulate(
        problem.replace(model="my_plane"))
    assert cart.success and mine.success, mine.message
    assert mine.time[-1] == pytest.approx(cart.time[-1], rel=1e-9)
    for name in STATES:
        assert mine[name][-1] == pytest.approx(cart[name][-1], rel=1e-6), name
    for name in ("speed", "dynamic_pressure", "load_factor_axial", "mach", "alpha"):
        assert np.max(np.abs(mine[name] - cart[name])) <= 1e-6 * np.max(np.abs(cart[name]))
    for loss in ("ideal", "gravity", "drag", "steering"):
        assert getattr(mine.losses, loss) == pytest.approx(getattr(cart.losses, loss),
                                                           rel=1e-6, abs=1e-6)
    assert abs(mine.losses.closure_error) < 1e-2  # m/s (the speed regularized at rest)
    if air == "none":
        assert np.max(mine["dynamic_pressure"]) == 0.0 and abs(mine.losses.drag) < 1e-6


def test_free_steering_optimum_is_the_cartesian_one(ascent200):
    """ascent200's free-steering optimum on HermiteSimpson(60): 5101.876 m/s on both models
    (measured equal to all printed digits), verified, its re-flown budget closed."""
    cart = solve(ascent200.replace(model="cartesian"), HermiteSimpson(60))
    mine = solve(ascent200.replace(model="my_plane"), HermiteSimpson(60))
    assert mine.outcome == "verified", mine.verdict.text()
    assert mine.objective == pytest.approx(cart.objective, rel=1e-4)
    assert mine.final_time == pytest.approx(cart.final_time, rel=1e-4)
    assert mine.final["y"] == pytest.approx(200e3, rel=1e-9)
    assert abs(mine.resimulation.losses.closure_error) < 1e-2


def test_linear_tangent_steering_on_the_user_model():
    """The bundled vacuum_linear_tangent (minimum time, tan theta = a + b t) flown on the
    user model: the same minimum time as on the Cartesian model."""
    problem = load_problem("vacuum_linear_tangent")
    cart, mine = solve(problem), solve(problem.replace(model="my_plane"))
    assert mine.outcome == "verified", mine.verdict.text()
    assert mine.objective == pytest.approx(cart.objective, rel=1e-6)


def test_results_export_and_dashboard(ascent200, tmp_path):
    from ascent_opt.plotting import dashboard

    sol = solve(ascent200.replace(model="my_plane"), HermiteSimpson(40))
    for suffix in ("json", "csv"):
        path = tmp_path / f"my_plane.{suffix}"
        save_result(sol, path)
        back = load_result(path)
        assert back.model == "my_plane"
        assert back["vx"][-1] == pytest.approx(sol.resimulation["vx"][-1], rel=1e-9)
        assert back["range"][-1] == pytest.approx(sol.resimulation["x"][-1], rel=1e-9)
    doc = json.loads((tmp_path / "my_plane.json").read_text())
    assert doc["outcome"] == sol.outcome and doc["units"]["theta"] == "deg"
    fig = dashboard(sol, losses=True)
    path_axes = fig.axes[0]
    assert path_axes.get_xlabel() == "Downrange distance [km]"
    assert len(path_axes.get_lines()) == 2  # the re-flight and the collocation points


R_MARS, MU_MARS, G0_MARS = 3.3895e6, 4.2828e13, 3.71


def mars_plane_equations(s, c, p, env):
    """A Mars ascent vehicle's plane: CO2 air of 11.1 km scale height, Mach from a 240 m/s
    speed of sound, inverse-square gravity; density, gravity and Mach given as outputs,
    so q, the load factors and the loss rates are Mars's."""
    h, vx, vy, m = s["h"], s["vx"], s["vy"], s["m"]
    rho = 0.020 * ca.exp(-h / 11.1e3)  # kg/m^3
    v = ca.sqrt(vx**2 + vy**2 + 1e-6)
    drag = 0.5 * rho * v**2 * p["reference_area"] * 0.5  # C_D = 0.5
    g = MU_MARS / (R_MARS + h) ** 2
    thrust = c["throttle"] * p["thrust_vac"]
    return {"xdot": {"x": vx, "h": vy,
                     "vx": (thrust * ca.cos(c["theta"]) - drag * vx / v) / m,
                     "vy": (thrust * ca.sin(c["theta"]) - drag * vy / v) / m - g,
                     "m": -c["throttle"] * p["mass_flow"]},
            "density": rho, "gravity": g, "thrust": thrust, "drag": drag, "mach": v / 240.0}


def test_mars_ascent_simulates_and_solves():
    """3 t lifted at T/W 2.5 (Mars weight), c = 3000 m/s (Isp in units of this g0), to
    100 km level flight; measured: the gravity turn burns out at 357 km, 4489 m/s, budget
    closed to 1e-7 m/s; free steering 4985.07 m/s at 370.2 s, verified."""
    define_model("mars_plane", states={"x": "m", "h": "m", "vx": "m/s", "vy": "m/s",
                                       "m": "kg"},
                 controls=CONTROLS, equations=mars_plane_equations, altitude="h",
                 velocity=("vx", "vy"), steering="theta", downrange="x")
    stage = Stage(dry_mass=500.0, propellant_mass=2500.0, thrust_vac=2.5 * 3000.0 * G0_MARS,
                  isp_vac=3000.0 / G0_MARS, reference_area=1.0, min_throttle=0.3, name="mav")
    problem = Problem(
        vehicle=Vehicle(stages=(stage,)), name="mars_ascent", model="mars_plane",
        earth=Earth(radius=R_MARS, mu=MU_MARS, g0=G0_MARS, rotation_rate=7.088e-5),
        atmosphere=Atmosphere(scale_height=11.1e3, sea_level_density=0.020),
        initial=InitialState(speed=10.0, flight_path_angle=90.0),
        guidance=Guidance(pitchover_speed=60.0, pitchover_angle=5.0),
        target=Target(altitude=100e3, flight_path_angle=0.0), steering="free",
        objective="maximize final_speed")
    flight = simulate(problem)
    assert flight.success, flight.message
    assert abs(flight.losses.closure_error) < 1e-2
    h = flight["h"]
    assert np.allclose(flight["gravity"], MU_MARS / (R_MARS + h) ** 2, rtol=1e-12)
    assert np.allclose(flight["dynamic_pressure"],
                       0.5 * 0.020 * np.exp(-h / 11.1e3) * flight["air_speed"] ** 2,
                       rtol=1e-12)
    sol = solve(problem)
    assert sol.outcome == "verified", sol.verdict.text()
    assert sol.objective == pytest.approx(4985.07, abs=1.0)
    assert abs(sol.resimulation.losses.closure_error) < 1e-2


def test_extra_states_and_outputs(registry):
    """A heat-load state Q' = q V / 1000 (W/m^2 up to a constant) and its rate as a declared
    output: integrated by CVODES alongside the flight, it matches the quadrature of the
    output series (trapezoidal on the 201-point grids, to 1e-3)."""

    def equations(s, c, p, env):
        base = registry.equations(s, c, p, env)  # my_plane's
        rate = env.dynamic_pressure * env.air_speed / 1000.0
        base["xdot"]["heat"] = rate
        return {**base, "heat_rate": rate}

    define_model("heated_plane", states={**STATES, "heat": ("J/m^2", "heat load")},
                 controls=CONTROLS, equations=equations, altitude="y",
                 velocity=("vx", "vy"), steering="theta", outputs={"heat_rate": "W/m^2"})
    flight = simulate(load_problem("ascent200").replace(model="heated_plane"))
    assert flight.success, flight.message
    assert flight["heat"][0] == 0.0 and flight["heat"][-1] > 0.0
    quadrature = np.sum(np.diff(flight.time) * 0.5 * (flight["heat_rate"][1:]
                                                      + flight["heat_rate"][:-1]))
    assert flight["heat"][-1] == pytest.approx(quadrature, rel=1e-3)
    assert "range" not in flight.series  # no downrange role, no range series


def test_problem_accepts_registered_names_only(ascent200):
    assert ascent200.replace(model="my_plane").model == "my_plane"
    with pytest.raises(ProblemError, match=r"model = 'nope': must be one of 'flat', "
                                           r"'cartesian', 'round', .*'my_plane'"):
        ascent200.replace(model="nope")
    with pytest.raises(ProblemError, match="'cartesian' is a bundled model"):
        dynamics.register_model("cartesian", dynamics.MODELS["my_plane"])
    with pytest.raises(ValueError, match="registered without a default model"):
        dynamics.register_model("no_tables", dynamics.MODELS["my_plane"])
        dynamics.default_model("no_tables")


def _rates(**changes):
    """Equations returning the free-fall rates with ``changes`` to them."""
    def equations(s, c, p, env):
        xdot = {"x": s["vx"], "y": s["vy"], "vx": 0.0, "vy": -env.gravity,
                "m": -c["throttle"] * p["mass_flow"]}
        xdot.update(changes)
        return {"xdot": {k: v for k, v in xdot.items() if v is not None}}
    return equations


@pytest.mark.parametrize(("changes", "message"), [
    ({"altitude": "h"}, r"altitude = 'h': no state of that name; the states are x, y, vx"),
    ({"velocity": ("vx", "w")}, r"velocity\[1\] = 'w': no state of that name"),
    ({"velocity": "vx"}, r"velocity = 'vx': must be the two states"),
    ({"steering": "alpha"}, r"steering = 'alpha': no control of that name"),
    ({"downrange": "y"}, r"each role needs its own state"),
    ({"altitude": "m"}, r"each role needs its own state"),
    ({"equations": _rates(m=None)}, r"xdot has no 'm'; give the rate of every state"),
    ({"equations": _rates(q=1.0)}, r"xdot\['q'\] is no state"),
    ({"equations": _rates(vx="fast")}, r"xdot\['vx'\] = 'fast' \(str\): must be a CasADi SX"),
    ({"equations": _rates(vx=np.ones(2))}, r"xdot\['vx'\] = array.*\(ndarray\): must be"),
    ({"equations": _rates(vx=ca.MX.sym("a"))}, r"xdot\['vx'\] is a CasADi MX expression"),
    ({"equations": _rates(vx=ca.SX.sym("k"))}, r"xdot\['vx'\] depends on symbols that are "
                                               r"not the model's \(k\)"),
    ({"equations": _rates(vx=ca.SX.zeros(2))}, r"xdot\['vx'\] is a 2x1 expression"),
    ({"equations": lambda s, c, p, env: s["z"]}, r"equations read s\['z'\]: there is no "
                                                 r"such state"),
    ({"equations": lambda s, c, p, env: p["cd"]}, r"equations read p\['cd'\]: .*the "
                                                  r"parameters are thrust_vac"),
    ({"equations": lambda s, c, p, env: None}, r"equations returned None: must return a dict"),
    ({"equations": lambda s, c, p, env: {**_rates()(s, c, p, env), "heat": 1.0}},
     r"output 'heat' is not an output of this model"),
    ({"states": {**STATES, "altitude": "m"}}, r"states: 'altitude' is the name of a model "
                                              r"output"),
    ({"states": {k: v for k, v in STATES.items() if k != "m"} | {"mass": "kg"}},
     r"mass = 'm': no state of that name"),
    ({"mass": "mass"}, r"mass = 'mass': the mass state must be called 'm'"),
    ({"controls": {"eta": "-", "theta": "rad"}}, r"throttle = 'throttle': no control"),
    ({"controls": {**CONTROLS, "gimbal": "rad"}}, r"must be exactly the throttle and the "
                                                  r"steering angle"),
    ({"controls": {"throttle": "-", "theta": 3}}, r"controls\['theta'\] = 3: must be a unit"),
    ({"name": "my plane"}, r"name = 'my plane': must be a Python identifier"),
    ({"initial": {"x": 1.0}}, r"initial = \{'x': 1.0\}: no states other than the roles "
                              r"\(altitude, velocity, downrange, mass\) are defined"),
    ({"states": {}}, r"states = \{\}: no states are defined; give at least one"),
    ({"controls": {}}, r"controls = \{\}: no controls are defined"),
])
def test_bad_definitions_name_the_field(changes, message):
    args = {"name": "bad_plane", "states": STATES, "controls": CONTROLS,
            "equations": _rates(), "altitude": "y", "velocity": ("vx", "vy"),
            "steering": "theta", "downrange": "x", **changes}
    with pytest.raises(ProblemError, match=message):
        define_model(args.pop("name"), **args)
    assert "bad_plane" not in dynamics.MODELS  # nothing registered
