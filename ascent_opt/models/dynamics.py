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
* ``cartesian``: the same flat-earth vertical plane in Cartesian states
  (x, y, vx, vy, m), thrust at the angle theta from the horizontal::

      vx' = (T cos(theta) + A_x) / m,   vy' = (T sin(theta) + A_y) / m - g
      x' = vx,   y' = vy,   m' = -eta T_vac / (Isp g0)

  with A the aerodynamic force (drag against, lift normal to the air-relative
  velocity). Nothing divides by the speed, so a flight may start at rest with any
  thrust direction: no vertical rise is needed.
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
import numpy as np

from ..earth import Earth
from . import aero, gravity, propulsion
from .atmosphere import Atmosphere
from .signals import Signal, names, table
from .smooth import inv_speed, safe_norm

SPEED_EPS = 1e-3  # m/s, regularization of 1/V and of speed norms

PARAMETERS = table(
    ("thrust_vac", "N", "vacuum thrust at full throttle"),
    ("mass_flow", "kg/s", "propellant mass flow at full throttle"),
    ("exit_area", "m^2", "nozzle exit area"),
    ("reference_area", "m^2", "aerodynamic reference area"),
    ("lift_curve_slope", "1/rad", "normal-force slope C_N_alpha"),
    ("drag_factor", "-", "multiplier of the model's C_D(Mach): a constant C_D itself"),
)

COMMON_OUTPUTS = table(
    ("altitude", "m", "altitude"),
    ("air_speed", "m/s", "air-relative speed"),
    ("flight_path_angle", "rad", "flight-path angle"),
    ("pitch", "rad", "thrust-axis angle above the local horizontal"),
    ("alpha", "rad", "angle of attack"),
    ("angle_of_attack", "rad", "angle between thrust axis and air flow"),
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
    """A point-mass model: signal tables, the one CasADi Function ``f``, and the behaviour
    every consumer needs (the model protocol), so that the simulator, the transcriptions,
    the re-flight, the verdict and the results never ask which model it is.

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
    earth: Earth = Earth()

    #: The series of a flown Trajectory that is the speed of the speed budget.
    speed_series = "V"
    #: The steering law that holds the thrust vertical during a vertical rise.
    rise_law = "along"
    #: Whether the optimizer can fly a gravity turn (pitch-over and kick) on this model.
    gravity_turn = True
    #: Whether an instantaneous kick changes the speed (then counted as steering loss).
    kick_costs_speed = False
    #: Whether the altitude is no state, so the NLP needs it as a path constraint (>= 0).
    ground_constraint = False
    #: Whether coasts carry thrust-direction variables (the direction is a state of mind
    #: the optimizer keeps continuous across them).
    steers_in_coast = False
    #: Whether smooth phases favour high-order collocation (the default transcription).
    high_order = False
    #: Whether the steering control is the thrust angle from the horizontal, so the
    #: linear tangent law tan(theta) = a + b t can set it.
    linear_tangent = False
    #: Whether the equations divide by the speed (then steering cannot start from rest).
    singular_at_rest = False
    #: The steering law that flies an attitude program (see :meth:`attitude_controls`).
    attitude_law = "controls"
    #: Whether the flight is in a vertical plane: alpha is signed, the pitch is gamma + alpha.
    planar = True
    #: Whether the model flies about a round planet from a launch site: orbit targets,
    #: the start at the site's altitude, no flat-earth velocity components.
    orbital = False

    def index(self, name):
        """Position of a state in ``x``."""
        return names(self.states).index(name)

    def control_index(self, name):
        """Position of a control in ``u``."""
        return names(self.controls).index(name)

    @property
    def nx(self):
        """Number of states."""
        return len(self.states)

    @property
    def nu(self):
        """Number of controls."""
        return len(self.controls)

    def stage_parameters(self, stage, g0, vertical=False):
        """Parameter vector ``p`` of a :class:`~ascent_opt.vehicle.Stage` (SI; ``g0`` the
        standard gravity of its Isp, m/s^2, not the body's gravity); a constant
        drag coefficient is the ``drag_factor`` (the model then has C_D = 1, so stages and
        problems that differ only in it share one model), a table's factor is 1."""
        return np.array([stage.thrust_vac, stage.mass_flow_at(g0), stage.exit_area,
                         stage.reference_area, stage.lift_curve_slope,
                         drag_factor(stage.drag_coefficient)])

    def attitude_controls(self, U, series):
        """Control rows (one column per sample) of a flown phase as the attitude program
        that :attr:`attitude_law` flies; ``series`` holds the phase's states by name.
        Here the controls already are the attitude (thrust direction or angle)."""
        return np.array(U, dtype=float)

    # -- the model protocol: every model implements these (see FlatModel, RoundModel,
    #    CartesianModel)

    def speed_altitude(self, x):
        """Speed (m/s) and altitude (m) of a state, as expressions or floats."""
        raise NotImplementedError(f"{type(self).__name__}.speed_altitude")

    def flight_path_angle_deg(self, x):
        """Flight-path angle of a numeric state (deg)."""
        raise NotImplementedError(f"{type(self).__name__}.flight_path_angle_deg")

    def initial_state(self, problem):
        """State at t = 0 (SI) from the problem's start (pad or ``initial``)."""
        raise NotImplementedError(f"{type(self).__name__}.initial_state")

    def state_scale(self, problem):
        """Reference magnitude of each state (SI), from physics."""
        raise NotImplementedError(f"{type(self).__name__}.state_scale")

    def budget_start(self, problem):
        """``(initial Earth-relative speed, rotation)`` of the speed budget, m/s."""
        raise NotImplementedError(f"{type(self).__name__}.budget_start")

    def pitch_over(self, problem, x, angle_deg):
        """State after the pitch-over kick of ``angle_deg`` from vertical."""
        raise NotImplementedError(f"{type(self).__name__}.pitch_over")

    def starts_at_rest(self, problem):
        """Whether the flight starts at rest on the ground (then it must lift off)."""
        raise NotImplementedError(f"{type(self).__name__}.starts_at_rest")

    def vertical_state(self, x):
        """``(state with the velocity up, controls with the thrust up)`` at ``x``."""
        raise NotImplementedError(f"{type(self).__name__}.vertical_state")

    def up_component(self, xdot, x):
        """The vertical (up) component of the acceleration in ``xdot`` (m/s^2)."""
        raise NotImplementedError(f"{type(self).__name__}.up_component")

    def held_states(self, problem, phase, x_init):
        """States a phase holds at their initial values, ``{index: value}``."""
        raise NotImplementedError(f"{type(self).__name__}.held_states")

    def state_bounds(self, problem, phase):
        """Simple bounds ``(lower, upper)`` of the states in a phase (SI)."""
        raise NotImplementedError(f"{type(self).__name__}.state_bounds")

    def unit_controls(self, us):
        """Controls at the points as the model takes them (directions normalized)."""
        raise NotImplementedError(f"{type(self).__name__}.unit_controls")

    def steering_controls(self, add, problem, phase, n, guess):
        """The steering rows of a phase's control matrix (``add(shape, lb, ub, x0, scale)``
        makes decision variables)."""
        raise NotImplementedError(f"{type(self).__name__}.steering_controls")

    def flies_attitude(self, phase):
        """Whether a solved phase is re-flown holding its pitch attitude
        (:meth:`attitude_controls`) rather than its controls."""
        raise NotImplementedError(f"{type(self).__name__}.flies_attitude")

    def final_quantities(self, x):
        """Target quantities of a numeric final state (SI, angles in deg)."""
        raise NotImplementedError(f"{type(self).__name__}.final_quantities")

    def target_conditions(self, problem, x, scale):
        """The problem's targets as NLP conditions ``(name, expr, lo, hi, ref, unit)``."""
        raise NotImplementedError(f"{type(self).__name__}.target_conditions")

    def nlp_scale(self, problem, guess):
        """State scales of the NLP from the guess (a Trajectory), floored by physics."""
        raise NotImplementedError(f"{type(self).__name__}.nlp_scale")

    def air_speed(self, x):
        """Air-relative speed of a numeric state in calm air (m/s)."""
        raise NotImplementedError(f"{type(self).__name__}.air_speed")

    def steering_law(self, kind, t, x, w, table):
        """Controls ``u(t, x)`` of a steering law (SX): ``along``, ``vertical``,
        ``pitch_rate``, ``pitch_table``, ``controls``, ``attitude``; w[0] is the throttle."""
        raise NotImplementedError(f"{type(self).__name__}.steering_law")


@dataclass(frozen=True)
class FlatModel(Model):
    """The flat-earth vertical-plane model, states (V, gamma, h, range, m)."""

    attitude_law = "attitude"  # the pitch theta, alpha = theta - gamma

    singular_at_rest = True

    def speed_altitude(self, x):
        """Speed (m/s) and altitude (m) of a state, as expressions or floats."""
        return x[0], x[2]

    def flight_path_angle_deg(self, x):
        """Flight-path angle of a numeric state (deg)."""
        return math.degrees(x[1])

    def stage_parameters(self, stage, g0, vertical=False):
        return np.append(super().stage_parameters(stage, g0), 1.0 if vertical else 0.0)

    def initial_state(self, problem):
        """State at t = 0 (SI): the problem's ``initial`` section at lift-off mass."""
        ini = problem.initial
        return np.array([ini.speed, math.radians(ini.flight_path_angle), ini.altitude,
                         ini.range, problem.vehicle.liftoff_mass])

    def state_scale(self, problem):
        """Reference magnitudes (SI): circular speed, 1 rad, R/10, lift-off mass."""
        r = self.earth.radius
        v = math.sqrt(self.earth.mu / r)
        return np.array([v, 1.0, 0.1 * r, 0.1 * r, problem.vehicle.liftoff_mass])

    def budget_start(self, problem):
        """``(initial speed, rotation)`` of the speed budget (no rotation), m/s."""
        return float(problem.initial.speed), 0.0

    def pitch_over(self, problem, x, angle_deg):
        """State after the kick: the flight-path angle ``angle_deg`` from vertical (a rise
        held tilted lower than that, on a tower, keeps its angle: a kick never pitches up)."""
        x = np.array(x, dtype=float)
        x[1] = min(x[1], math.radians(90.0 - angle_deg))
        return x

    def starts_at_rest(self, problem):
        """Whether the flight starts at rest on the ground (then it must lift off)."""
        return problem.initial.speed == 0 and problem.initial.altitude <= 0

    def vertical_state(self, x):
        """``(state pointing the velocity up, controls with the thrust up)`` at ``x``."""
        x = np.array(x, dtype=float)
        x[1] = math.pi / 2
        return x, np.zeros(self.nu)

    def up_component(self, xdot, x):
        """The vertical (up) component of the acceleration in ``xdot`` (m/s^2)."""
        return float(xdot[0])

    def held_states(self, problem, phase, x_init):
        """States a vertical phase holds at their initial values, ``{index: value}``:
        the flight-path angle (and, flying straight up, the range)."""
        if not phase.vertical:
            return {}
        ig, ir = self.index("gamma"), self.index("range")
        held = {ig: float(x_init[ig])}
        if problem.initial.flight_path_angle == 90.0:
            held[ir] = float(x_init[ir])
        return held

    def state_bounds(self, problem, phase):
        """Simple bounds of the states in a phase (SI)."""
        lbx, ubx = _mass_bounds(self, problem, phase)
        lbx[0] = 0.0
        lbx[1], ubx[1] = -math.pi / 2, math.pi / 2
        lbx[2] = min(0.0, problem.initial.altitude)
        return lbx, ubx

    def unit_controls(self, us):
        """Controls at the points as the model takes them (here: as they are)."""
        return us

    def steering_controls(self, add, problem, phase, n, guess):
        """The steering rows of a phase's control matrix (``add(shape, lb, ub, x0, scale)``
        makes decision variables): the thrust angle alpha where it steers, else 0."""
        if not phase.steer:
            return ca.DM.zeros(1, n), []
        amax = math.radians(problem.limits.max_angle_of_attack)
        return add((1, n), -amax, amax, 0.0, 1.0), []

    def flies_attitude(self, phase):
        """A solved phase is re-flown holding the pitch attitude theta = gamma + alpha of
        its nodes (holding alpha would follow gamma's unstable near-vertical dynamics)."""
        return phase.steer

    def final_quantities(self, x):
        """Target quantities of a numeric final state (SI, angles in deg)."""
        return {"altitude": float(x[2]), "speed": float(x[0]),
                "flight_path_angle": math.degrees(float(x[1])),
                "vx": float(x[0] * math.cos(x[1])), "vy": float(x[0] * math.sin(x[1]))}

    def target_conditions(self, problem, x, scale):
        """The problem's targets as NLP conditions ``(name, expr, lo, hi, ref, unit)``."""
        from .targets import flat_conditions

        return flat_conditions(problem, self, x, scale)

    def nlp_scale(self, problem, guess):
        """State scales of the NLP: the guess's magnitudes (a Trajectory), floored by
        physics and raised to the targets the guess may fall short of."""
        phys = self.state_scale(problem)
        x_all = np.vstack([guess[s.name] for s in self.states])
        scale = np.maximum(np.max(np.abs(x_all), axis=1), 1e-2 * phys)
        scale[self.index("gamma")] = 1.0
        for name, value in (("h", problem.target.altitude), ("V", problem.target.speed)):
            if value is not None:
                scale[self.index(name)] = max(scale[self.index(name)], np.max(np.abs(value)))
        return scale

    def air_speed(self, x):
        """Air-relative speed of a numeric state in calm air (m/s)."""
        return float(x[0])

    def attitude_controls(self, U, series):
        """The thrust angle alpha from the velocity replaced by the pitch gamma + alpha."""
        return self.to_attitude(U, series["gamma"])

    def to_attitude(self, U, gamma):
        """Control rows with the thrust angle alpha replaced by the pitch gamma + alpha."""
        U = np.array(U, dtype=float)
        U[1] += gamma
        return U

    def steering_law(self, kind, t, x, w, table):
        """Controls u(t, x) of a steering law (SX): ``along`` and ``vertical`` thrust along
        the velocity (alpha = 0); ``pitch_rate``: pitch theta = w1 - w2 (t - w3);
        ``pitch_table``: theta interpolated from ``table`` rows (t s, theta deg);
        ``controls`` / ``attitude``: see :func:`node_controls`. w[0] is the throttle."""
        if kind in ("controls", "attitude"):
            u = node_controls(self, t, w, table)
            return u if kind == "controls" else ca.vertcat(u[0], u[1] - x[1])
        gam = x[1]
        if kind in ("along", "vertical"):
            alpha = 0
        elif kind == "pitch_rate":
            alpha = w[1] - w[2] * (t - w[3]) - gam
        else:
            times, pitch = zip(*table, strict=True)
            theta = ca.interpolant("pitch", "linear", [list(times)], list(np.radians(pitch)))
            alpha = theta(t) - gam
        return ca.vertcat(w[0], alpha)


@dataclass(frozen=True)
class RoundModel(Model):
    """The round, rotating Earth in inertial axes, states (r, v, m)."""

    azimuth: float = 90.0  # deg from North: the plane of pitch programs

    planar = False
    orbital = True
    speed_series = "speed"
    rise_law = "vertical"
    gravity_turn = False
    kick_costs_speed = True
    ground_constraint = True
    steers_in_coast = True
    high_order = True

    def target_conditions(self, problem, x, scale):
        """The problem's state and orbit targets as NLP conditions."""
        from .targets import round_conditions

        return round_conditions(problem, self, x, scale)

    def nlp_scale(self, problem, guess):
        """Canonical state scales: Earth radius, circular speed, lift-off mass."""
        return self.state_scale(problem)

    def speed_altitude(self, x):
        """Inertial speed (m/s) and altitude (m) of a state, as expressions."""
        return ca.sqrt(ca.sumsqr(x[3:6])), ca.sqrt(ca.sumsqr(x[0:3])) - self.earth.radius

    def flight_path_angle_deg(self, x):
        """Air-relative flight-path angle of a numeric state (deg; 90 at rest)."""
        v_rel = np.asarray(self.air_velocity(x)).ravel()
        r = np.asarray(x[0:3], float)
        up = r / np.linalg.norm(r)
        v_up = float(v_rel @ up)
        v_h = float(np.linalg.norm(v_rel - v_up * up))
        return 90.0 if np.hypot(v_up, v_h) < 1e-2 else math.degrees(math.atan2(v_up, v_h))

    def initial_state(self, problem):
        """At rest on the pad (rotating with the Earth), at lift-off mass."""
        from ..earth import pad_state

        r, v = pad_state(problem.site, self.earth)
        return np.concatenate([r, v, [problem.vehicle.liftoff_mass]])

    def state_scale(self, problem):
        """Canonical scales: Earth radius, circular speed, lift-off mass."""
        r = self.earth.radius
        v = math.sqrt(self.earth.mu / r)
        return np.array([r, r, r, v, v, v, problem.vehicle.liftoff_mass])

    def budget_start(self, problem):
        """``(initial Earth-relative speed, rotation)``: the inertial speed the pad already
        has, Omega (R + h) cos L, is the rotation term, m/s."""
        x0 = self.initial_state(problem)
        v0_rel = float(np.linalg.norm(np.asarray(self.air_velocity(x0))))
        return v0_rel, float(np.linalg.norm(x0[3:6])) - v0_rel

    def pitch_over(self, problem, x, angle_deg):
        """State after the kick: the air-relative velocity tilted ``angle_deg`` from
        vertical toward the launch azimuth, its magnitude kept."""
        from ..earth import local_frame

        x = np.array(x, dtype=float)
        gam = math.radians(90.0 - angle_deg)
        v_rel = np.asarray(self.air_velocity(x)).ravel()
        lat = math.degrees(math.asin(x[2] / np.linalg.norm(x[:3])))
        lon = math.degrees(math.atan2(x[1], x[0]))
        up, east, north = local_frame(lat, lon)
        az = math.radians(problem.site.azimuth)
        heading = math.sin(az) * east + math.cos(az) * north
        v_new = np.linalg.norm(v_rel) * (math.sin(gam) * up + math.cos(gam) * heading)
        x[3:6] = x[3:6] + v_new - v_rel
        return x

    def starts_at_rest(self, problem):
        return True

    def vertical_state(self, x):
        x = np.array(x, dtype=float)
        u = np.zeros(self.nu)
        u[1:4] = x[:3] / np.linalg.norm(x[:3])
        return x, u

    def up_component(self, xdot, x):
        up = np.asarray(x[:3], float) / np.linalg.norm(x[:3])
        return float(np.dot(xdot[3:6], up))

    def held_states(self, problem, phase, x_init):
        return {}

    def state_bounds(self, problem, phase):
        return _mass_bounds(self, problem, phase)

    def unit_controls(self, us):
        """Controls at the points with the thrust direction renormalized (Hermite-Simpson
        midpoints average two unit vectors); the norm is ``sqrt(|u|^2 + eps^2)``, so a
        zero iterate stays finite."""
        norm = ca.sqrt(ca.sum1(us[1:4, :] ** 2) + DIRECTION_EPS**2)
        return ca.vertcat(us[0, :], us[1:4, :] / ca.repmat(norm, 3, 1))

    def steering_controls(self, add, problem, phase, n, guess):
        """The thrust direction at every control node, a unit vector (its norm is
        constrained); started from the guess's direction."""
        d0 = np.vstack([guess[c] for c in ("ux", "uy", "uz")])
        d0 = d0 / np.maximum(np.linalg.norm(d0, axis=0), 1e-12)
        direction = add((3, n), -1.0, 1.0, d0, 1.0)
        norm = ("thrust direction norm", ca.sum1(direction ** 2) - 1) if phase.steer else None
        return direction, [norm] if norm else []

    def flies_attitude(self, phase):
        return False

    def air_speed(self, x):
        return float(np.linalg.norm(np.asarray(self.air_velocity(x)).ravel()))

    def steering_law(self, kind, t, x, w, table):
        """Controls u(t, x) of a steering law (SX): ``vertical`` thrust along the local
        vertical, ``along`` the air-relative velocity, ``pitch_rate`` / ``pitch_table``
        the pitch theta from the local horizontal in the plane of ``azimuth`` (as on the
        flat models); ``controls``: see
        :func:`node_controls`, the direction renormalized (interpolated unit vectors are
        shorter than 1). w[0] is the throttle."""
        if kind == "controls":
            u = node_controls(self, t, w, table)
            return ca.vertcat(u[0], u[1:4] / safe_norm(u[1:4], 1e-12))
        if kind == "vertical":
            direction = x[0:3] / safe_norm(x[0:3], 1.0)
        elif kind == "along":
            v_rel = self.air_velocity(x)
            direction = v_rel / safe_norm(v_rel, SPEED_EPS)
        else:  # a pitch program in the vertical plane of the launch azimuth
            if kind == "pitch_rate":
                theta = w[1] - w[2] * (t - w[3])
            else:
                times, pitch = zip(*table, strict=True)
                theta = ca.interpolant("pitch", "linear", [list(times)],
                                       list(np.radians(pitch)))(t)
            up = x[0:3] / safe_norm(x[0:3], 1.0)
            east = ca.vertcat(-x[1], x[0], 0) / ca.sqrt(x[0] ** 2 + x[1] ** 2 + 1.0)
            north = ca.cross(up, east)
            az = math.radians(self.azimuth)
            heading = math.sin(az) * east + math.cos(az) * north
            direction = ca.sin(theta) * up + ca.cos(theta) * heading
        return ca.vertcat(w[0], direction)

    def final_quantities(self, x):
        """Target quantities of a numeric final state (SI, angles in deg): altitude,
        inertial speed and flight-path angle, and the orbit."""
        from . import orbit

        r, v = np.asarray(x[0:3], float), np.asarray(x[3:6], float)
        mu, R = self.earth.mu, self.earth.radius
        speed = float(np.linalg.norm(v))
        el = orbit.elements_from_state(r, v, mu)
        a, e = el["a"], el["e"]
        return {
            "altitude": float(np.linalg.norm(r)) - R, "speed": speed,
            "flight_path_angle": math.degrees(math.asin(np.dot(r, v) / (np.linalg.norm(r)
                                                                        * speed))),
            "inclination": math.degrees(el["i"]),
            "perigee_altitude": a * (1 - e) - R, "apogee_altitude": a * (1 + e) - R,
            "semi_major_axis": a, "eccentricity": e,
            "raan": math.degrees(el["raan"]), "argument_of_perigee": math.degrees(el["argp"]),
        }


@dataclass(frozen=True)
class CartesianModel(Model):
    """The flat-earth vertical plane in Cartesian states (x, y, vx, vy, m): non-singular at
    rest, so free steering may start from the pad in any direction.

    The protocol reads the states and controls by role (``altitude_state``,
    ``velocity_states``, ``downrange_state``, ``steering_control``), so a model of the
    same family with other names (:class:`ascent_opt.models.usermodel.UserModel`) is this
    class with other roles."""

    speed_series = "speed"
    rise_law = "vertical"
    gravity_turn = False
    linear_tangent = True
    altitude_state = "y"
    velocity_states = ("vx", "vy")
    downrange_state = "x"
    steering_control = "theta"

    def _roles(self):
        """Positions of the altitude and the two velocity components in ``x``."""
        vx, vy = self.velocity_states
        return self.index(self.altitude_state), self.index(vx), self.index(vy)

    def speed_altitude(self, x):
        """Speed (m/s, regularized: finite derivatives at rest) and altitude (m)."""
        ih, ivx, ivy = self._roles()
        return (x[ivx] ** 2 + x[ivy] ** 2 + SPEED_EPS**2) ** 0.5, x[ih]

    def flight_path_angle_deg(self, x):
        """Flight-path angle of a numeric state (deg; 90 at rest)."""
        v_air = np.asarray(self.air_velocity(x)).ravel()
        return 90.0 if np.hypot(*v_air) < 1e-2 else math.degrees(math.atan2(v_air[1],
                                                                               v_air[0]))

    def initial_state(self, problem):
        """The problem's ``initial`` section: speed and flight-path angle to the velocity
        components, the range downrange, the lift-off mass; other states 0."""
        ini = problem.initial
        gam = math.radians(ini.flight_path_angle)
        x = np.zeros(self.nx)
        ih, ivx, ivy = self._roles()
        x[ih], x[ivx], x[ivy] = ini.altitude, ini.speed * math.cos(gam), ini.speed * math.sin(gam)
        if self.downrange_state is not None:
            x[self.index(self.downrange_state)] = ini.range
        x[self.index("m")] = problem.vehicle.liftoff_mass
        return x

    def state_scale(self, problem):
        """Reference magnitudes (SI) by unit: R/10 for lengths, the circular speed for
        speeds, the lift-off mass for masses, 1 otherwise."""
        r = self.earth.radius
        by_unit = {"m": 0.1 * r, "m/s": math.sqrt(self.earth.mu / r),
                   "kg": problem.vehicle.liftoff_mass}
        return np.array([by_unit.get(s.unit, 1.0) for s in self.states])

    def budget_start(self, problem):
        return float(problem.initial.speed), 0.0

    def pitch_over(self, problem, x, angle_deg):
        """State after the kick: the velocity turned ``angle_deg`` from vertical."""
        x = np.array(x, dtype=float)
        _, ivx, ivy = self._roles()
        speed, gam = math.hypot(x[ivx], x[ivy]), math.radians(90.0 - angle_deg)
        x[ivx], x[ivy] = speed * math.cos(gam), speed * math.sin(gam)
        return x

    def starts_at_rest(self, problem):
        return problem.initial.speed == 0 and problem.initial.altitude <= 0

    def vertical_state(self, x):
        u = np.zeros(self.nu)
        u[self.control_index(self.steering_control)] = math.pi / 2
        return np.array(x, dtype=float), u

    def up_component(self, xdot, x):
        return float(xdot[self._roles()[2]])

    def held_states(self, problem, phase, x_init):
        return {}

    def state_bounds(self, problem, phase):
        lbx, ubx = _mass_bounds(self, problem, phase)
        lbx[self._roles()[0]] = min(0.0, problem.initial.altitude)
        return lbx, ubx

    def unit_controls(self, us):
        return us

    def steering_controls(self, add, problem, phase, n, guess):
        """The thrust angle theta from the horizontal at every node where it steers,
        in [-180, 180] deg, started from the guess; straight up in a vertical phase; else
        horizontal."""
        if phase.vertical:
            return ca.DM.ones(1, n) * (math.pi / 2), []
        if not phase.steer:
            return ca.DM.zeros(1, n), []
        theta0 = np.asarray(guess[self.steering_control])
        return add((1, n), -math.pi, math.pi, theta0, 1.0), []

    def flies_attitude(self, phase):
        return False

    def air_speed(self, x):
        return float(np.hypot(*np.asarray(self.air_velocity(x)).ravel()))

    def steering_law(self, kind, t, x, w, table):
        """Controls u(t, x) of a steering law (SX): ``vertical`` theta = 90 deg, ``along``
        thrust along the air-relative velocity, ``pitch_rate`` theta = w1 - w2 (t - w3),
        ``pitch_table`` theta from ``table`` rows (t s, theta deg), ``linear_tangent``
        tan(theta) = w1 + w2 t, ``controls`` / ``attitude`` node values
        (:func:`node_controls`). w[0] is the throttle."""
        return thrust_angle_law(self, kind, t, x, w, table)

    def final_quantities(self, x):
        """Target quantities of a numeric final state (SI, angles in deg)."""
        ih, ivx, ivy = self._roles()
        vx, vy = float(x[ivx]), float(x[ivy])
        return {"altitude": float(x[ih]), "speed": math.hypot(vx, vy), "vx": vx, "vy": vy,
                "flight_path_angle": math.degrees(math.atan2(vy, vx))}

    def target_conditions(self, problem, x, scale):
        from .targets import cartesian_conditions

        return cartesian_conditions(problem, self, x, scale)

    def nlp_scale(self, problem, guess):
        """The guess's magnitudes, floored by physics and raised to the targets."""
        phys = self.state_scale(problem)
        x_all = np.vstack([guess[s.name] for s in self.states])
        scale = np.maximum(np.max(np.abs(x_all), axis=1), 1e-2 * phys)
        ih, ivx, ivy = self._roles()
        tg = problem.target
        for i, values in ((ih, (tg.altitude,)), (ivx, (tg.vx, tg.speed)),
                          (ivy, (tg.vy, tg.speed))):
            for value in values:
                if value is not None:
                    scale[i] = max(scale[i], np.max(np.abs(value)))
        return scale

#: Regularization of the thrust-direction norm (finite, smooth derivatives at 0).
DIRECTION_EPS = 1e-6


def thrust_angle_law(model, kind, t, x, w, table):
    """Controls ``(throttle, theta)`` of a steering law for a model whose steering control
    is the thrust angle theta from the horizontal (see :meth:`CartesianModel.steering_law`)."""
    if kind in ("controls", "attitude"):
        return node_controls(model, t, w, table)
    if kind == "vertical":
        theta = math.pi / 2
    elif kind == "along":
        v_air = model.air_velocity(x)
        theta = ca.atan2(v_air[1], v_air[0] + SPEED_EPS)
    elif kind == "pitch_rate":
        theta = w[1] - w[2] * (t - w[3])
    elif kind == "linear_tangent":
        theta = ca.atan(w[1] + w[2] * t)
    else:
        times, pitch = zip(*table, strict=True)
        theta = ca.interpolant("pitch", "linear", [list(times)], list(np.radians(pitch)))(t)
    return ca.vertcat(w[0], theta)


def node_controls(model, t, w, table):
    """Every control interpolated linearly in a phase's normalized time
    tau = (t - w0) / w1 through the node values w[2:] on the grid ``table`` (SX)."""
    interp = ca.interpolant("u_nodes", "linear", [list(table)], model.nu)
    return interp((t - w[0]) / w[1], w[2:])


def _mass_bounds(model, problem, phase):
    """State bounds with only the mass bounded: the phase's minimum and ignition masses."""
    lbx, ubx = np.full(model.nx, -np.inf), np.full(model.nx, np.inf)
    im = model.index("m")
    lbx[im] = phase.min_mass
    ubx[im] = problem.vehicle.mass_at_ignition(phase.stage)
    return lbx, ubx


def _drag_aero(atmosphere, cd_model, h, air_speed, p):
    rho = atmosphere.density(h)
    q = aero.dynamic_pressure(rho, air_speed)
    mach = aero.mach_number(air_speed, atmosphere.speed_of_sound(h))
    drag = aero.drag_force(q, p["drag_factor"] * cd_model(mach), p["reference_area"])
    return rho, q, mach, drag


def _named_params(p):
    return {s.name: p[i] for i, s in enumerate(PARAMETERS)}


@lru_cache(maxsize=32)
def flat_model(earth=None, atmosphere=None, drag_coefficient=0.0, gravity_model="constant",
               azimuth=90.0):
    """Flat-earth vertical-plane model (see module docstring).

    ``gravity_model`` is ``"constant"`` (g = the body's surface_gravity) or ``"inverse_square"``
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
        w_h = atmosphere.wind_along_across(h, azimuth)[0]  # along +range, m/s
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
        g = earth.surface_gravity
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
        "pitch": gam + alpha,
        "alpha": alpha,
        "angle_of_attack": alpha + ca.atan2(s, c),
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
    return _make(FlatModel, earth, states, controls, params, t, x, u, p, xdot, out)


@lru_cache(maxsize=32)
def cartesian_model(earth=None, atmosphere=None, drag_coefficient=0.0,
                    gravity_model="constant", azimuth=90.0):
    """Flat-earth vertical plane in Cartesian states (see module docstring); gravity and
    wind as for :func:`flat_model`."""
    earth, atmosphere = earth or Earth(), atmosphere or Atmosphere()
    states = table(
        ("x", "m", "downrange distance"),
        ("y", "m", "altitude"),
        ("vx", "m/s", "horizontal velocity"),
        ("vy", "m/s", "vertical velocity"),
        ("m", "kg", "mass"),
    )
    controls = table(("throttle", "-", "throttle"),
                     ("theta", "rad", "thrust angle from the horizontal"))
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", len(states))
    u = ca.SX.sym("u", len(controls))
    p = ca.SX.sym("p", len(PARAMETERS))
    _, h, vx, vy, m = ca.vertsplit(x)
    eta, theta = u[0], u[1]
    pn = _named_params(p)
    cd_model = aero.drag_coefficient_model(drag_coefficient)
    w_h = 0.0
    if atmosphere.wind:
        w_h = atmosphere.wind_along_across(h, azimuth)[0]
    ax_air, ay_air = vx - w_h, vy
    V_air = ca.sqrt(ax_air**2 + ay_air**2 + SPEED_EPS**2)
    ex, ey = ax_air / V_air, ay_air / V_air  # unit air velocity (0 at rest)
    rho, q, mach, D = _drag_aero(atmosphere, cd_model, h, V_air, pn)
    dx, dy = ca.cos(theta), ca.sin(theta)
    sin_a, cos_a = ex * dy - ey * dx, ex * dx + ey * dy  # angle of attack to the air flow
    L = aero.normal_force(q, pn["lift_curve_slope"], pn["reference_area"], sin_a)
    T = propulsion.thrust(eta, pn["thrust_vac"], pn["exit_area"], atmosphere.pressure(h))
    if gravity_model == "constant":
        g = earth.surface_gravity
    else:
        g = gravity.inverse_square_magnitude(earth.radius + h, earth.mu)
    Ax, Ay = -D * ex - L * ey, -D * ey + L * ex  # drag against, lift normal to the air flow
    Fx, Fy = T * dx + Ax, T * dy + Ay
    xdot = ca.vertcat(vx, vy, Fx / m, Fy / m - g, -eta * pn["mass_flow"])
    V = ca.sqrt(vx**2 + vy**2 + SPEED_EPS**2)
    evx, evy = vx / V, vy / V  # unit velocity (0 at rest): the speed budget's direction
    w = m * earth.g0
    alpha = ca.atan2(sin_a, cos_a + 1e-12)
    out = {
        "altitude": h,
        "air_speed": V_air,
        "flight_path_angle": ca.atan2(vy, vx + 1e-12),
        "pitch": theta,
        "alpha": alpha,
        "angle_of_attack": alpha,
        "density": rho,
        "dynamic_pressure": q,
        "mach": mach,
        "drag": D,
        "lift": L,
        "thrust": T,
        "load_factor_axial": (Fx * dx + Fy * dy) / w,
        "load_factor": ca.sqrt(Fx**2 + Fy**2 + (1e-9 * w) ** 2) / w,
        "q_alpha": q * alpha,
        "ideal_rate": T / m,
        "gravity_loss_rate": g * evy,
        "drag_loss_rate": -(Ax * evx + Ay * evy) / m,
        "steering_loss_rate": T * (1 - (dx * evx + dy * evy)) / m,
        "speed": V,
    }
    extra = table(("speed", "m/s", "speed"))
    air_velocity = ca.Function("air_velocity", [x], [ca.vertcat(ax_air, ay_air)], ["x"],
                               ["v_air"])
    return _make(CartesianModel, earth, states, controls, PARAMETERS, t, x, u, p, xdot, out,
                 extra, air_velocity)


@lru_cache(maxsize=32)
def round_model(earth=None, atmosphere=None, drag_coefficient=0.0, azimuth=90.0):
    """Round, rotating Earth, inertial axes (see module docstring); pitch programs turn
    in the vertical plane of the launch ``azimuth`` (deg from North).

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
    u_up = ca.dot(u_dir, up)  # thrust direction up
    w = m * earth.g0
    out = {
        "altitude": h,
        "air_speed": v_air,
        "flight_path_angle": ca.atan2(v_up, v_horizontal),
        "pitch": ca.atan2(u_up, safe_norm(u_dir - u_up * up, 1e-12)),
        "alpha": ca.atan2(sin_a, cos_a),
        "angle_of_attack": ca.atan2(sin_a, cos_a),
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
    return _make(RoundModel, earth, states, controls, params, t, x, u, p, xdot, out, extra,
                 air_velocity, azimuth=float(azimuth))


def drag_factor(drag_coefficient):
    """The ``drag_factor`` parameter of a stage's drag coefficient: the number itself, or 1
    for a (Mach, C_D) table (which the model is then built with)."""
    return float(drag_coefficient) if np.isscalar(drag_coefficient) else 1.0


def model_drag_coefficient(drag_coefficient):
    """What a model is built with for a stage's drag coefficient: the table, or 1 for a
    constant (which then arrives as the parameter ``drag_factor``)."""
    return 1.0 if np.isscalar(drag_coefficient) else drag_coefficient


def _wind_azimuth(problem):
    return problem.site.azimuth if problem.atmosphere.wind else 90.0


#: The models by the name a problem gives them (``Problem.model``): each builds its model
#: from the problem and a stage's drag coefficient. A new model is one entry here.
MODELS = {
    "flat": lambda problem, cd: flat_model(problem.earth, problem.atmosphere,
                                           model_drag_coefficient(cd), problem.flat_gravity,
                                           _wind_azimuth(problem)),
    "cartesian": lambda problem, cd: cartesian_model(problem.earth, problem.atmosphere,
                                                     model_drag_coefficient(cd),
                                                     problem.flat_gravity,
                                                     _wind_azimuth(problem)),
    "round": lambda problem, cd: round_model(
        problem.earth, problem.atmosphere, model_drag_coefficient(cd),
        problem.site.azimuth if problem.guidance.program in ("pitch_rate", "pitch_table")
        else 90.0),
}
DEFAULTS = {"flat": flat_model, "cartesian": cartesian_model, "round": round_model}


def register_model(name: str, builder, default=None) -> None:
    """Add the model ``name`` to the registry (:data:`MODELS`), so ``Problem(model=name)``
    validates and every consumer (simulator, NLP, re-flight, verdict, results, plots) flies
    it; a name registered earlier is replaced, the bundled ``flat``, ``cartesian`` and
    ``round`` are not.

    ``builder(problem, drag_coefficient) -> Model`` builds the model of a problem with one
    stage's drag coefficient, as the entries of :data:`MODELS` do (a builder that builds one
    of the bundled model functions passes them :func:`model_drag_coefficient`, since a
    constant C_D also arrives as the parameter ``drag_factor``); it is called for every
    stage and many times per solve, so it should cache its models (the simulator caches its
    integrators by model). ``default() -> Model`` is the model with the default Earth and
    atmosphere, whose signal tables (names, units, labels) the results and plots read
    (:func:`default_model`); without it they raise an error saying so.
    ``ascent_opt.models.usermodel.define_model`` registers the models users write.
    """
    from ..validation import ProblemError, show

    if not isinstance(name, str) or not name.strip():
        raise ProblemError(f"model name = {show(name)}: must be a non-empty string")
    if name in ("flat", "cartesian", "round"):
        raise ProblemError(f"model name = {name!r} is a bundled model; choose another name")
    if not callable(builder):
        raise ProblemError(f"builder = {show(builder)}: must be callable as "
                           "builder(problem, drag_coefficient) -> Model")
    if default is not None and not callable(default):
        raise ProblemError(f"default = {show(default)}: must be callable as default() -> Model")
    if default is None:
        def default():
            raise ValueError(f"model {name!r} was registered without a default model, so it "
                             "has no signal tables for results and plots; register it with "
                             "register_model(name, builder, default=...)")
    MODELS[name] = builder
    DEFAULTS[name] = default


def model_class(kind):
    """The Model class of the model called ``kind`` (its protocol's class attributes:
    ``orbital``, ``planar``, ...); a registered model without a default counts as a
    plain :class:`Model`."""
    try:
        return type(default_model(kind))
    except (KeyError, ValueError):
        return Model


def default_model(kind):
    """The model called ``kind`` with default Earth and atmosphere (for its signal tables)."""
    return DEFAULTS[kind]()


def _make(cls, earth, states, controls, params, t, x, u, p, xdot, out, extra=(),
          air_velocity=None, **fields):
    kind = {FlatModel: "flat", CartesianModel: "cartesian", RoundModel: "round"}[cls]
    outputs = COMMON_OUTPUTS + tuple(extra)
    # shared subexpressions (density, pressure and speed of sound all evaluate the
    # atmosphere at the same h) computed once: fewer operations for every caller,
    # and cheaper derivatives for the optimizer
    exprs = ca.cse([xdot] + [ca.SX(out[s.name]) for s in outputs])
    f = ca.Function(f"{kind}_eom", [t, x, u, p], exprs, ["t", "x", "u", "p"],
                    ["xdot"] + list(names(outputs)))
    return cls(kind, states, controls, params, outputs, f, air_velocity, earth, **fields)
