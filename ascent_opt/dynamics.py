"""The equations of motion, written once as named CasADi Functions.

Two point-mass models, both ``f(t, x, u, p) -> (xdot, outputs...)``:

* ``flat``: Stengel's flat-earth vertical-plane equations (MAE 342, "Simplified
  launch trajectory equations of motion"), states (V, gamma, h, range, m)::

      V'     = (T cos(alpha) - D) / m - g sin(gamma)
      gamma' = ((T sin(alpha) + L) / m - g cos(gamma)) / V
      h'     = V sin(gamma),   range' = V cos(gamma),   m' = -eta T_vac / (Isp g0)

  ``1/V`` is regularized as ``V / (V^2 + eps^2)`` (eps = 1e-3 m/s) so the
  right-hand side is finite at lift-off; a vertical rise sets the parameter
  ``vertical = 1``, which holds gamma (gamma' = 0) until pitch-over.
* ``round``: point mass about a round, rotating Earth in Earth-centred inertial
  axes, states (r, v, m), thrust direction a unit vector in inertial axes;
  the atmosphere rotates with the Earth, inverse-square gravity (+ optional J2).

The simulator, the optimizer, loss accounting and plots all call these
Functions; no other module writes the physics.
"""

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca

from . import aero, gravity, propulsion
from .atmosphere import Atmosphere
from .earth import Earth
from .signals import Signal, names, table
from .smooth import inv_speed, safe_norm

SPEED_EPS = 1e-3  # m/s, regularization of 1/V and of speed norms

PARAMETERS = table(
    ("thrust_vac", "N", "vacuum thrust at full throttle"),
    ("mass_flow", "kg/s", "propellant mass flow at full throttle"),
    ("exit_area", "m^2", "nozzle exit area"),
    ("reference_area", "m^2", "aerodynamic reference area"),
    ("lift_curve_slope", "1/rad", "normal-force slope C_N_alpha"),
)

COMMON_OUTPUTS = table(
    ("altitude", "m", "altitude"),
    ("air_speed", "m/s", "air-relative speed"),
    ("flight_path_angle", "rad", "flight-path angle"),
    ("alpha", "rad", "angle of attack"),
    ("density", "kg/m^3", "air density"),
    ("dynamic_pressure", "Pa", "dynamic pressure q"),
    ("mach", "-", "Mach number"),
    ("drag", "N", "drag"),
    ("lift", "N", "lift"),
    ("thrust", "N", "thrust"),
    ("load_factor_axial", "-", "axial load factor"),
    ("load_factor", "-", "total load factor"),
    ("q_alpha", "Pa rad", "q alpha"),
    ("ideal_rate", "m/s^2", "thrust acceleration T/m"),
    ("gravity_loss_rate", "m/s^2", "gravity loss rate"),
    ("drag_loss_rate", "m/s^2", "drag loss rate"),
    ("steering_loss_rate", "m/s^2", "steering loss rate"),
)

LOSS_RATES = ("ideal_rate", "gravity_loss_rate", "drag_loss_rate", "steering_loss_rate")


@dataclass(frozen=True)
class Model:
    """A point-mass model: signal tables and the one CasADi Function ``f``.

    ``f(t, x, u, p)`` returns ``xdot`` followed by every output in ``outputs``,
    all named, so ``model.f(t=t, x=x, u=u, p=p)["dynamic_pressure"]`` works.
    """

    kind: str
    states: tuple[Signal, ...]
    controls: tuple[Signal, ...]
    parameters: tuple[Signal, ...]
    outputs: tuple[Signal, ...]
    f: ca.Function
    air_velocity: ca.Function | None = None  # round model: x -> air-relative velocity (m/s)

    def index(self, name):
        """Position of a state in ``x``."""
        return names(self.states).index(name)

    @property
    def nx(self):
        return len(self.states)

    @property
    def nu(self):
        return len(self.controls)


def _drag_aero(atmosphere, cd_model, h, air_speed, p):
    rho = atmosphere.density(h)
    q = aero.dynamic_pressure(rho, air_speed)
    mach = aero.mach_number(air_speed, atmosphere.speed_of_sound(h))
    drag = aero.drag_force(q, cd_model(mach), p["reference_area"])
    return rho, q, mach, drag


def _named_params(p):
    return {s.name: p[i] for i, s in enumerate(PARAMETERS)}


@lru_cache(maxsize=32)
def flat_model(earth=None, atmosphere=None, drag_coefficient=0.0, gravity_model="constant",
               azimuth=90.0):
    """Flat-earth vertical-plane model (see module docstring).

    ``gravity_model`` is ``"constant"`` (g = g0) or ``"inverse_square"``
    (g = mu / (R + h)^2, with h measured from the surface). Downrange points along
    ``azimuth`` (deg from North); the atmosphere's wind component along it makes the
    air-relative velocity (V cos gamma - w, V sin gamma), which sets q, Mach, drag
    (opposite the air flow) and lift (normal to it).
    """
    earth, atmosphere = earth or Earth(), atmosphere or Atmosphere()
    states = table(
        ("V", "m/s", "speed"),
        ("gamma", "rad", "flight-path angle"),
        ("h", "m", "altitude"),
        ("range", "m", "downrange distance"),
        ("m", "kg", "mass"),
    )
    controls = table(("throttle", "-", "throttle"), ("alpha", "rad", "thrust angle from velocity"))
    params = PARAMETERS + table(("vertical", "-", "1 holds gamma (vertical rise)"))
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", len(states))
    u = ca.SX.sym("u", len(controls))
    p = ca.SX.sym("p", len(params))
    V, gam, h, _, m = ca.vertsplit(x)
    eta, alpha = u[0], u[1]
    pn = _named_params(p)
    vertical = p[len(PARAMETERS)]
    cd_model = aero.drag_coefficient_model(drag_coefficient)

    sin_g, cos_g = ca.sin(gam), ca.cos(gam)
    if atmosphere.wind:
        east, north = atmosphere.wind_east_north(h)
        az = math.radians(azimuth)
        w_h = east * math.sin(az) + north * math.cos(az)  # horizontal wind along +range, m/s
        V_air = ca.sqrt((V * cos_g - w_h) ** 2 + (V * sin_g) ** 2 + SPEED_EPS**2)
        c = (V - w_h * cos_g) / V_air  # cos and sin of (gamma - gamma_air)
        s = -w_h * sin_g / V_air
    else:  # calm air: the air-relative velocity is the velocity
        V_air, c, s = V, 1.0, 0.0
    rho, q, mach, D = _drag_aero(atmosphere, cd_model, h, V_air, pn)
    sin_a, cos_a = ca.sin(alpha), ca.cos(alpha)
    sin_aa = sin_a * c + cos_a * s  # angle of attack to the air flow
    L = aero.normal_force(q, pn["lift_curve_slope"], pn["reference_area"], sin_aa)
    T = propulsion.thrust(eta, pn["thrust_vac"], pn["exit_area"], atmosphere.pressure(h))
    if gravity_model == "constant":
        g = earth.g0
    else:
        g = gravity.inverse_square_magnitude(earth.radius + h, earth.mu)

    aero_along = -D * c + L * s  # aerodynamic force along / normal to the velocity, N
    aero_normal = D * s + L * c
    along = T * cos_a + aero_along
    normal = T * sin_a + aero_normal
    Vdot = along / m - g * sin_g
    gamdot = (1 - vertical) * (normal / m - g * cos_g) * inv_speed(V, SPEED_EPS)
    xdot = ca.vertcat(Vdot, gamdot, V * sin_g, V * cos_g, -eta * pn["mass_flow"])
    w = m * earth.g0
    out = {
        "altitude": h,
        "air_speed": V_air,
        "flight_path_angle": gam,
        "alpha": alpha,
        "density": rho,
        "dynamic_pressure": q,
        "mach": mach,
        "drag": D,
        "lift": L,
        "thrust": T,
        "load_factor_axial": (T + aero_along * cos_a + aero_normal * sin_a) / w,
        "load_factor": ca.sqrt(along**2 + normal**2 + (1e-9 * w) ** 2) / w,
        "q_alpha": q * (alpha + ca.atan2(s, c)),
        "ideal_rate": T / m,
        "gravity_loss_rate": g * sin_g,
        "drag_loss_rate": -aero_along / m,
        "steering_loss_rate": T * (1 - cos_a) / m,
    }
    return _make("flat", states, controls, params, t, x, u, p, xdot, out)


@lru_cache(maxsize=32)
def round_model(earth=None, atmosphere=None, drag_coefficient=0.0):
    """Round, rotating Earth, inertial axes (see module docstring).

    Controls: throttle and the thrust direction ``(ux, uy, uz)``, a unit vector
    in Earth-centred inertial axes (the optimizer constrains its norm to 1).
    """
    earth, atmosphere = earth or Earth(), atmosphere or Atmosphere()
    states = table(
        ("rx", "m", "position x"), ("ry", "m", "position y"), ("rz", "m", "position z"),
        ("vx", "m/s", "velocity x"), ("vy", "m/s", "velocity y"), ("vz", "m/s", "velocity z"),
        ("m", "kg", "mass"),
    )
    controls = table(
        ("throttle", "-", "throttle"),
        ("ux", "-", "thrust direction x"), ("uy", "-", "thrust direction y"),
        ("uz", "-", "thrust direction z"),
    )
    params = PARAMETERS
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", len(states))
    u = ca.SX.sym("u", len(controls))
    p = ca.SX.sym("p", len(params))
    r_vec, v_vec, m = x[0:3], x[3:6], x[6]
    eta, u_dir = u[0], u[1:4]
    pn = _named_params(p)
    cd_model = aero.drag_coefficient_model(drag_coefficient)

    r = safe_norm(r_vec, 1.0)
    up = r_vec / r
    h = r - earth.radius
    wind = None
    if atmosphere.wind:  # east/north wind in the local horizontal plane
        east_n, north_n = atmosphere.wind_east_north(safe_norm(r_vec, 1.0) - earth.radius)
        e_hat = ca.vertcat(-r_vec[1], r_vec[0], 0) / ca.sqrt(r_vec[0] ** 2 + r_vec[1] ** 2 + 1.0)
        n_hat = ca.cross(r_vec / safe_norm(r_vec, 1.0), e_hat)
        wind = east_n * e_hat + north_n * n_hat
    v_rel = aero.relative_velocity(r_vec, v_vec, earth.rotation_rate, wind)
    v_air = safe_norm(v_rel, SPEED_EPS)
    e_rel = v_rel / v_air
    rho, q, mach, D = _drag_aero(atmosphere, cd_model, h, v_air, pn)
    cos_a = ca.dot(u_dir, e_rel)
    lift_dir = u_dir - cos_a * e_rel  # |lift_dir| = sin(alpha)
    sin_a = safe_norm(lift_dir, 1e-12)
    lift_vec = aero.normal_force(q, pn["lift_curve_slope"], pn["reference_area"], 1.0) * lift_dir
    T = propulsion.thrust(eta, pn["thrust_vac"], pn["exit_area"], atmosphere.pressure(h))
    g_vec = gravity.inverse_square(r_vec, earth.mu)
    if earth.j2 > 0:
        g_vec = g_vec + gravity.j2_acceleration(r_vec, earth.mu, earth.radius, earth.j2)
    aero_vec = -D * e_rel + lift_vec
    force = T * u_dir + aero_vec
    xdot = ca.vertcat(v_vec, force / m + g_vec, -eta * pn["mass_flow"])

    speed = safe_norm(v_vec, SPEED_EPS)
    e_v = v_vec / speed
    v_up = ca.dot(v_rel, up)
    v_horizontal = safe_norm(v_rel - v_up * up, SPEED_EPS)
    w = m * earth.g0
    out = {
        "altitude": h,
        "air_speed": v_air,
        "flight_path_angle": ca.atan2(v_up, v_horizontal),
        "alpha": ca.atan2(sin_a, cos_a),
        "density": rho,
        "dynamic_pressure": q,
        "mach": mach,
        "drag": D,
        "lift": safe_norm(lift_vec, 1e-9),
        "thrust": T,
        "load_factor_axial": ca.dot(force, u_dir) / w,
        "load_factor": safe_norm(force, 1e-9 * w) / w,
        "q_alpha": q * ca.atan2(sin_a, cos_a),
        "ideal_rate": T / m,
        "gravity_loss_rate": -ca.dot(g_vec, e_v),
        "drag_loss_rate": -ca.dot(aero_vec, e_v) / m,
        "steering_loss_rate": T * (1 - ca.dot(u_dir, e_v)) / m,
        "speed": speed,
        "radius": r,
    }
    extra = table(("speed", "m/s", "inertial speed"), ("radius", "m", "distance from centre"))
    air_velocity = ca.Function("air_velocity", [x], [v_rel], ["x"], ["v_rel"])
    return _make("round", states, controls, params, t, x, u, p, xdot, out, extra, air_velocity)


def _make(kind, states, controls, params, t, x, u, p, xdot, out, extra=(), air_velocity=None):
    outputs = COMMON_OUTPUTS + tuple(extra)
    # shared subexpressions (density, pressure and speed of sound all evaluate the
    # atmosphere at the same h) computed once: fewer operations for every caller,
    # and cheaper derivatives for the optimizer
    exprs = ca.cse([xdot] + [ca.SX(out[s.name]) for s in outputs])
    f = ca.Function(f"{kind}_eom", [t, x, u, p], exprs, ["t", "x", "u", "p"],
                    ["xdot"] + list(names(outputs)))
    return Model(kind, states, controls, params, outputs, f, air_velocity)
