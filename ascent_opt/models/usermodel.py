"""Models users write: the equations as CasADi expressions of named states, controls and
parameters; every other part of a model derived from the roles the user names.

::

    import casadi as ca
    from ascent_opt import define_model, load_problem, simulate, solve

    def equations(s, c, p, env):          # dicts of CasADi symbols by name, and env
        v = ca.sqrt(s["vx"] ** 2 + s["vy"] ** 2 + 1e-6)      # regularized at rest
        drag = 0.5 * env.density * v**2 * p["reference_area"] * 0.3
        thrust = c["throttle"] * p["thrust_vac"]
        return {"xdot": {"x": s["vx"], "y": s["vy"],
                         "vx": (thrust * ca.cos(c["theta"]) - drag * s["vx"] / v) / s["m"],
                         "vy": (thrust * ca.sin(c["theta"]) - drag * s["vy"] / v) / s["m"]
                               - env.gravity,
                         "m": -c["throttle"] * p["mass_flow"]},
                "thrust": thrust, "drag": drag}

    define_model("my_plane", states={"x": "m", "y": "m", "vx": "m/s", "vy": "m/s", "m": "kg"},
                 controls={"throttle": "-", "theta": "rad"}, equations=equations,
                 altitude="y", velocity=("vx", "vy"), steering="theta", downrange="x")
    flight = simulate(load_problem("ascent200").replace(model="my_plane"))

The family supported is the one of the bundled ``cartesian`` model: a point mass in a flat
vertical plane with named position, velocity and mass states, the throttle and the thrust
angle from the horizontal as controls, thrust along that angle. Within it the equations
are the user's: their own drag and lift laws, gravity, atmosphere, planet, extra states
(an integrated heat load, say). The model then flies everything a bundled one does: the
simulator, free-steering and linear-tangent solves, the re-flight and its verdict, the
closed loss budget, results files and plots (gravity turns fly in the simulator; as on the
``cartesian`` model the optimizer steers freely). Not supported: a thrust that does not
point along the steering angle, more or other controls, 3-D or round-planet states
(write a :class:`~ascent_opt.models.dynamics.Model` subclass and
:func:`~ascent_opt.models.dynamics.register_model` it for those).

Every output the equations do not give is derived from the roles (SI, the forms of
:func:`ascent_opt.models.dynamics.cartesian_model`): with the velocity (v_x, v_y), the air
velocity v_a = (v_x - w, v_y) (w the wind along downrange), the thrust direction
d = (cos theta, sin theta) and the gravity g (down)::

    V_a = sqrt(|v_a|^2 + eps^2),  q = rho V_a^2 / 2,  M = V_a / a(h)
    F = m (xdot[v_x], xdot[v_y] + g)            the sensed force (thrust + aerodynamic)
    A = F - T d                                 the aerodynamic force
    n_axial = F.d / (m g0),  n = |F| / (m g0),  drag = -A.e_a,  lift = A x e_a
    ideal = T / m,  gravity loss = g e_v.y,  drag loss = -A.e_v / m,
    steering loss = T (1 - d.e_v) / m,  e_v = v / sqrt(|v|^2 + eps^2)

with eps = 1e-3 m/s (finite at rest). The loss rates sum to dV/dt whatever aerodynamic law
the equations use, so the budget closes provided ``thrust`` and ``gravity`` are the thrust
and gravity the equations fly: give them as outputs when they are not ``env.thrust``
(T = eta (T_vac - A_e p(h))) and ``env.gravity`` (the problem's ``flat_gravity``: the
body's surface_gravity or
mu / (R + h)^2).
"""

import numbers
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..earth import Earth
from ..validation import ProblemError, show
from . import aero, dynamics, gravity, propulsion
from .atmosphere import Atmosphere
from .dynamics import (
    COMMON_OUTPUTS,
    PARAMETERS,
    SPEED_EPS,
    CartesianModel,
    model_drag_coefficient,
)
from .signals import Signal, names, table

#: The names results, the verdict and plots read: the mass state and the throttle control.
MASS, THROTTLE = "m", "throttle"
#: Outputs every user model adds to the common ones (``gravity`` may be given).
DERIVED = table(("speed", "m/s", "speed"), ("gravity", "m/s^2", "gravity (down)"))
#: The output of the downrange role, when there is one (plots draw altitude against it).
RANGE = Signal("range", "m", "downrange distance")


@dataclass(frozen=True)
class Environment:
    """What the equations may use besides the states, controls and parameters: the planet
    and the atmosphere, and the package's models at the current state and controls as
    CasADi expressions (SI). Each is used only if the equations use it."""

    earth: Earth
    atmosphere: Atmosphere
    t: ca.SX  #: time (s)
    altitude: ca.SX  #: the altitude state (m)
    air_velocity: tuple  #: (downrange, up) velocity relative to the air (m/s)
    air_speed: ca.SX  #: sqrt(|air_velocity|^2 + eps^2) (m/s)
    density: ca.SX  #: atmosphere.density(altitude) (kg/m^3)
    pressure: ca.SX  #: atmosphere.pressure(altitude) (Pa)
    speed_of_sound: ca.SX  #: atmosphere.speed_of_sound(altitude) (m/s)
    dynamic_pressure: ca.SX  #: density air_speed^2 / 2 (Pa)
    mach: ca.SX  #: air_speed / speed_of_sound
    drag_coefficient: ca.SX  #: the stage's C_D at this Mach number
    thrust: ca.SX  #: throttle (thrust_vac - exit_area pressure) (N)
    #: the body's surface_gravity, or mu / (R + h)^2 with flat_gravity = "inverse_square" (m/s^2)
    gravity: ca.SX
    thrust_direction: tuple  #: (cos theta, sin theta)
    sin_alpha: ca.SX  #: sine of the angle of attack, thrust direction to air velocity


@dataclass(frozen=True)
class ModelDefinition:
    """A user model as :func:`define_model` made it: signal tables, roles and equations.

    Called as ``definition(problem, drag_coefficient)`` it is the registry's builder
    (:data:`ascent_opt.models.dynamics.MODELS`); :meth:`model` is the model of a problem."""

    name: str
    states: tuple  # Signals, in the order given with the mass last
    controls: tuple  # Signals: the throttle, then the steering angle
    outputs: tuple  # Signals of the user's own extra outputs
    equations: object
    altitude: str
    velocity: tuple
    steering: str
    downrange: str | None
    initial: tuple  # (name, value) of the states that are no role, at t = 0

    def __call__(self, problem, drag_coefficient):
        azimuth = problem.site.azimuth if problem.atmosphere.wind else 90.0
        return _build(self, problem.earth, problem.atmosphere,
                      model_drag_coefficient(drag_coefficient), problem.flat_gravity, azimuth)

    def model(self, problem=None, stage=0):
        """The :class:`UserModel` of ``problem`` with the drag coefficient of ``stage``, or
        with the default Earth and atmosphere and C_D = 0 when ``problem`` is None."""
        if problem is None:
            return _build(self, Earth(), Atmosphere(), 0.0, "constant", 90.0)
        return self(problem, problem.vehicle.stages[stage].drag_coefficient)


def define_model(name: str, *, states, controls, equations, altitude, velocity, steering,
                 downrange=None, mass=MASS, throttle=THROTTLE, outputs=None,
                 initial=None) -> "ModelDefinition":
    """Define a model from its equations and register it as ``name``, so that
    ``Problem(model=name, ...)`` simulates, solves, re-flies and plots with it.

    Parameters
    ----------
    name : str
        The model's name (a Python identifier), as ``Problem.model`` gives it.
    states, controls : dict
        ``{name: unit}`` or ``{name: (unit, label)}``, SI units. The controls are exactly
        the throttle and the steering angle.
    equations : callable
        ``equations(s, c, p, env) -> {"xdot": {state: expr}, output: expr, ...}``:
        ``s``, ``c`` and ``p`` are dicts of CasADi SX symbols of the states, the controls
        and the stage parameters (thrust_vac N, mass_flow kg/s, exit_area m^2,
        reference_area m^2, lift_curve_slope 1/rad); ``env`` is an :class:`Environment`.
        Every state needs its ``xdot``; outputs are optional (names of
        :data:`ascent_opt.models.dynamics.COMMON_OUTPUTS`, ``gravity`` in m/s^2 down, or those
        declared in ``outputs``), the rest are derived (see the module docstring). Called
        once per planet, atmosphere and drag coefficient; no Python ``if`` on symbols.
    altitude, steering, downrange : str
        The state that is the altitude (m), the control that is the thrust angle from the
        horizontal (rad), the state that is the downrange distance (m; optional).
    velocity : (str, str)
        The states that are the downrange and the upward velocity (m/s).
    mass, throttle : str
        The mass state and the throttle control; they must be called ``"m"`` and
        ``"throttle"`` (results, verdicts and plots read them by these names).
    outputs : dict, optional
        ``{name: unit}`` or ``{name: (unit, label)}`` of further outputs the equations give.
    initial : dict, optional
        ``{state: value}`` at t = 0 of the states that are no role (0 when not given); the
        roles start from the problem's ``initial`` section and lift-off mass.

    Returns
    -------
    ModelDefinition
        Also registered (:func:`ascent_opt.models.dynamics.register_model`); a name defined again
        is replaced (the signal tables of results and plots are read once per name and
        session: give a changed state or output set a new name).

    Raises
    ------
    ProblemError
        Naming the field: a role naming a missing state or control, a name used twice,
        equations missing an ``xdot`` or giving an unknown output, a result that is not a
        scalar CasADi SX expression of the states, controls and parameters.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ProblemError(f"name = {show(name)}: must be a Python identifier, e.g. 'my_plane'")
    if not callable(equations):
        raise ProblemError(f"equations = {show(equations)}: must be callable as "
                           "equations(s, c, p, env) -> {'xdot': {state: expr}, ...}")
    pair = tuple(velocity) if isinstance(velocity, (list, tuple)) else ()
    state_rows = _signals("states", states, labels=_role_labels(
        (altitude, "altitude"), (downrange, "downrange distance"), (mass, "mass"),
        *zip(pair, ("horizontal velocity", "vertical velocity"), strict=False)))
    control_rows = _signals("controls", controls, labels=_role_labels(
        (throttle, "throttle"), (steering, "thrust angle from the horizontal")))
    extra = _signals("outputs", outputs or {}, allow_empty=True)
    state_names = names(state_rows)
    for role, value in (("altitude", altitude), ("downrange", downrange)):
        if value is not None or role == "altitude":
            _one_of(role, value, state_names, "state")
    if not isinstance(velocity, (list, tuple)) or len(velocity) != 2:
        raise ProblemError(f"velocity = {show(velocity)}: must be the two states "
                           "(downrange velocity, upward velocity), e.g. ('vx', 'vy')")
    for k, component in enumerate(velocity):
        _one_of(f"velocity[{k}]", component, state_names, "state")
    roles = [altitude, *velocity] + ([downrange] if downrange is not None else [])
    if len(set(roles + [MASS])) != len(roles) + 1:
        raise ProblemError(f"altitude = {altitude!r}, velocity = {tuple(velocity)!r}, downrange "
                           f"= {downrange!r}, mass = {MASS!r}: each role needs its own state")
    if mass != MASS:
        raise ProblemError(f"mass = {show(mass)}: the mass state must be called {MASS!r} "
                           "(results, verdicts and plots read it by that name); rename it")
    _one_of("mass", mass, state_names, "state")
    if throttle != THROTTLE:
        raise ProblemError(f"throttle = {show(throttle)}: the throttle control must be called "
                           f"{THROTTLE!r} (the optimizer and plots read it by that name); "
                           "rename it")
    _one_of("throttle", throttle, names(control_rows), "control")
    _one_of("steering", steering, names(control_rows), "control")
    if steering == throttle or len(control_rows) != 2:
        raise ProblemError(f"controls = {show(controls)}: must be exactly the throttle and the "
                           "steering angle (thrust angle from the horizontal)")
    taken = {s.name for s in (*COMMON_OUTPUTS, *DERIVED, RANGE, *extra)}
    for what, rows in (("states", state_rows), ("controls", control_rows)):
        clash = sorted(taken.intersection(names(rows)))
        if clash:
            raise ProblemError(f"{what}: {', '.join(map(repr, clash))} is the name of a model "
                               "output; name it otherwise (e.g. 'h' for the altitude)")
    clash = sorted(set(state_names) & set(names(control_rows)))
    if clash:
        raise ProblemError(f"states and controls both name {', '.join(map(repr, clash))}")
    others = [s for s in state_names if s not in (*roles, MASS)]
    given = dict(initial or {})
    if given and not others:
        raise ProblemError(
            f"initial = {show(given)}: no states other than the roles (altitude, velocity, "
            "downrange, mass) are defined, and the roles start from the problem's [initial] "
            "section; leave initial out, or declare the state it sets in states")
    for key in given:
        _one_of("initial", key, others, "state that is no role")
    start = tuple((s, _number(f"initial[{s!r}]", given.get(s, 0.0))) for s in others)
    ordered = tuple(s for s in state_rows if s.name != MASS) + tuple(
        s for s in state_rows if s.name == MASS)
    by_name = {c.name: c for c in control_rows}
    definition = ModelDefinition(
        name, ordered, (by_name[throttle], by_name[steering]), extra, equations, altitude,
        tuple(velocity), steering, downrange, start)
    definition.model()  # the equations checked now, where the user wrote them
    dynamics.register_model(name, definition, default=definition.model)
    return definition


@dataclass(frozen=True)
class UserModel(CartesianModel):
    """A model :func:`define_model` built: the flat vertical plane of the ``cartesian``
    model with the user's state names and equations; the protocol is the Cartesian
    model's, read through the definition's roles."""

    definition: ModelDefinition | None = None

    @property
    def altitude_state(self):
        return self.definition.altitude

    @property
    def velocity_states(self):
        return self.definition.velocity

    @property
    def downrange_state(self):
        return self.definition.downrange

    @property
    def steering_control(self):
        return self.definition.steering

    def initial_state(self, problem):
        """The Cartesian model's start, and the other states' ``initial`` values of the
        definition."""
        x = super().initial_state(problem)
        for name, value in self.definition.initial:
            x[self.index(name)] = value
        return x


# ---------------------------------------------------------------- building the Function


class _Named(dict):
    """The symbols the equations get; a missing name is a ProblemError listing the names."""

    def __init__(self, what, items):
        super().__init__(items)
        self.what = what

    def __missing__(self, key):
        listed = f"the {self.what} are {', '.join(self)}" if self else (
            f"no {self.what} are defined")
        raise ProblemError(f"equations read {self.what[0]}[{key!r}]: there is no such "
                           f"{self.what[:-1]}; {listed}")


@lru_cache(maxsize=64)
def _build(d, earth, atmosphere, drag_coefficient, gravity_model, azimuth):
    """The :class:`UserModel` of definition ``d`` on a planet, in an atmosphere."""
    t = ca.SX.sym("t")
    xs = [ca.SX.sym(s.name) for s in d.states]
    us = [ca.SX.sym(c.name) for c in d.controls]
    ps = [ca.SX.sym(q.name) for q in PARAMETERS]
    x, u, p = ca.vertcat(*xs), ca.vertcat(*us), ca.vertcat(*ps)
    s = _Named("states", zip(names(d.states), xs, strict=True))
    c = _Named("controls", zip(names(d.controls), us, strict=True))
    pn = _Named("parameters", zip(names(PARAMETERS), ps, strict=True))
    h, vx, vy = s[d.altitude], s[d.velocity[0]], s[d.velocity[1]]
    eta, theta = us
    w_h = 0.0
    if atmosphere.wind:
        w_h = atmosphere.wind_along_across(h, azimuth)[0]
    ax_air, ay_air = vx - w_h, vy
    v_air = ca.sqrt(ax_air**2 + ay_air**2 + SPEED_EPS**2)
    ex, ey = ax_air / v_air, ay_air / v_air
    dx, dy = ca.cos(theta), ca.sin(theta)
    rho, pressure = atmosphere.density(h), atmosphere.pressure(h)
    sound = atmosphere.speed_of_sound(h)
    mach = aero.mach_number(v_air, sound)
    if gravity_model == "constant":
        g = earth.surface_gravity + 0 * h
    else:
        g = gravity.inverse_square_magnitude(earth.radius + h, earth.mu)
    env = Environment(
        earth, atmosphere, t, h, (ax_air, ay_air), v_air, rho, pressure, sound,
        aero.dynamic_pressure(rho, v_air), mach,
        pn["drag_factor"] * aero.drag_coefficient_model(drag_coefficient)(mach),
        propulsion.thrust(eta, pn["thrust_vac"], pn["exit_area"], pressure), g, (dx, dy),
        ex * dy - ey * dx)
    given = _checked(d, d.equations(s, c, pn, env), [t, x, u, p])
    xdot = given.pop("xdot")
    out = _derived(d, given, env, s, xdot)
    outputs = COMMON_OUTPUTS + DERIVED + ((RANGE,) if d.downrange else ()) + d.outputs
    exprs = ca.cse([ca.vertcat(*[xdot[n] for n in names(d.states)])]
                   + [ca.SX(out[o.name]) for o in outputs])
    f = ca.Function(f"{d.name}_eom", [t, x, u, p], exprs, ["t", "x", "u", "p"],
                    ["xdot", *names(outputs)])
    air_velocity = ca.Function("air_velocity", [x], [ca.vertcat(ax_air, ay_air)], ["x"],
                               ["v_air"])
    return UserModel(d.name, d.states, d.controls, PARAMETERS, outputs, f, air_velocity,
                     earth, definition=d)


def _derived(d, given, env, s, xdot):
    """Every output: the user's where given, else derived from the roles (module docstring)."""
    o = dict(given)
    m, (vx, vy), (dx, dy) = s[MASS], (s[n] for n in d.velocity), env.thrust_direction
    ex, ey = (a / env.air_speed for a in env.air_velocity)
    o.setdefault("altitude", env.altitude)
    air_speed = o.setdefault("air_speed", env.air_speed)
    rho = o.setdefault("density", env.density)
    q = o.setdefault("dynamic_pressure", aero.dynamic_pressure(rho, air_speed))
    o.setdefault("mach", aero.mach_number(air_speed, env.speed_of_sound))
    thrust = o.setdefault("thrust", env.thrust)
    g = o.setdefault("gravity", env.gravity)
    fx, fy = m * xdot[d.velocity[0]], m * (xdot[d.velocity[1]] + g)  # sensed force, N
    ax, ay = fx - thrust * dx, fy - thrust * dy  # aerodynamic force, N
    o.setdefault("drag", -(ax * ex + ay * ey))
    o.setdefault("lift", ay * ex - ax * ey)
    alpha = o.setdefault("alpha", ca.atan2(env.sin_alpha, ex * dx + ey * dy + 1e-12))
    o.setdefault("angle_of_attack", alpha)
    o.setdefault("q_alpha", q * alpha)
    w = m * env.earth.g0
    o.setdefault("load_factor_axial", (fx * dx + fy * dy) / w)
    o.setdefault("load_factor", ca.sqrt(fx**2 + fy**2 + (1e-9 * w) ** 2) / w)
    speed = ca.sqrt(vx**2 + vy**2 + SPEED_EPS**2)
    evx, evy = vx / speed, vy / speed  # the speed budget's direction (0 at rest)
    o.setdefault("flight_path_angle", ca.atan2(vy, vx + 1e-12))
    o.setdefault("pitch", ca.atan2(dy, dx))
    o.setdefault("ideal_rate", thrust / m)
    o.setdefault("gravity_loss_rate", g * evy)
    o.setdefault("drag_loss_rate", -(ax * evx + ay * evy) / m)
    o.setdefault("steering_loss_rate", thrust * (1 - (dx * evx + dy * evy)) / m)
    o["speed"] = speed
    if d.downrange:
        o["range"] = s[d.downrange]
    return o


def _checked(d, result, inputs):
    """The equations' result as ``{"xdot": {state: SX}, output: SX}``, every entry a scalar
    SX of the inputs, every state's xdot there, no unknown name."""
    if not isinstance(result, dict) or not isinstance(result.get("xdot"), dict):
        raise ProblemError(f"equations returned {show(result)}: must return a dict "
                           "{'xdot': {state: expression}, output: expression, ...}")
    state_names = names(d.states)
    xdot = result["xdot"]
    missing = [n for n in state_names if n not in xdot]
    if missing:
        raise ProblemError(f"equations: xdot has no {', '.join(map(repr, missing))}; give the "
                           f"rate of every state ({', '.join(state_names)})")
    unknown = [k for k in xdot if k not in state_names]
    if unknown:
        raise ProblemError(f"equations: xdot[{unknown[0]!r}] is no state; the states are "
                           f"{', '.join(state_names)}")
    allowed = [o.name for o in (*COMMON_OUTPUTS, *DERIVED, *d.outputs) if o.name != "speed"]
    checked = {"xdot": {n: _expr(f"xdot[{n!r}]", xdot[n], inputs) for n in state_names}}
    for key, value in result.items():
        if key == "xdot":
            continue
        if key not in allowed:
            raise ProblemError(f"equations: output {key!r} is not an output of this model; "
                               f"give one of {', '.join(allowed)} or declare it in "
                               "define_model(outputs={...})")
        checked[key] = _expr(f"output {key!r}", value, inputs)
    missing = [o.name for o in d.outputs if o.name not in checked]
    if missing:
        raise ProblemError(f"equations: the declared output {missing[0]!r} is not returned")
    return checked


def _expr(field, value, inputs):
    """``value`` as a scalar SX of ``inputs`` (a number is a constant)."""
    if isinstance(value, ca.MX):
        raise ProblemError(f"equations: {field} is a CasADi MX expression; build it from the "
                           "SX symbols the equations are given (s, c, p, env)")
    if isinstance(value, (ca.SX, ca.DM)):
        e = ca.SX(value)
    elif isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        e = ca.SX(float(value))
    else:
        raise ProblemError(f"equations: {field} = {show(value)} ({type(value).__name__}): must "
                           "be a CasADi SX expression of the states, controls and parameters, "
                           "or a number")
    if e.shape != (1, 1):
        raise ProblemError(f"equations: {field} is a {e.shape[0]}x{e.shape[1]} expression; "
                           "must be a scalar")
    try:
        ca.Function("check", inputs, [e])
    except RuntimeError:
        free = ", ".join(str(v) for v in ca.symvar(e)
                         if not any(ca.depends_on(i, v) for i in inputs))
        raise ProblemError(f"equations: {field} depends on symbols that are not the model's "
                           f"({free or 'free symbols'}); use only s, c, p and env") from None
    return e


def _signals(what, spec, allow_empty=False, labels=None):
    """Signals from ``{name: unit}`` or ``{name: (unit, label)}``; without a label, the one
    in ``labels`` or the name."""
    labels = labels or {}
    if isinstance(spec, dict) and not (spec or allow_empty):
        raise ProblemError(f"{what} = {{}}: no {what} are defined; give at least one, e.g. "
                           "{'y': 'm', 'vy': ('m/s', 'climb rate')}")
    if not isinstance(spec, dict):
        raise ProblemError(f"{what} = {show(spec)}: must be a dict {{name: unit}} or "
                           "{name: (unit, label)}, e.g. {'y': 'm', 'vy': ('m/s', 'climb rate')}")
    rows = []
    for key, value in spec.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise ProblemError(f"{what}: name {show(key)} must be a Python identifier")
        unit, label = (value, labels.get(key, key)) if isinstance(value, str) else (
            tuple(value) if isinstance(value, (list, tuple)) and len(value) == 2 else (None, None))
        if not isinstance(unit, str) or not isinstance(label, str):
            raise ProblemError(f"{what}[{key!r}] = {show(value)}: must be a unit string or "
                               "(unit, label)")
        rows.append(Signal(key, unit, label))
    return tuple(rows)


def _role_labels(*pairs):
    """``{name: label}`` of the roles named by strings (the others are refused later)."""
    return {name: label for name, label in pairs if isinstance(name, str)}


def _one_of(field, value, allowed, what):
    if not isinstance(value, str) or value not in allowed:
        kind = what.split()[0]
        listed = (f"the {kind}s are {', '.join(allowed)}" if allowed
                  else f"no {kind}s are defined")
        raise ProblemError(f"{field} = {show(value)}: no {what} of that name; {listed}")
    return value


def _number(field, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) \
            or not np.isfinite(value):
        raise ProblemError(f"{field} = {show(value)}: must be a finite number")
    return float(value)
