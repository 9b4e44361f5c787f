"""The problem statement: vehicle, Earth, site, guidance, limits, target, objective.

Plain frozen dataclasses (picklable, hashable), validated on construction; a
problem can be written in Python or as a TOML file (:func:`load_problem`).
"""

import math
import os
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
from importlib import resources
from pathlib import Path

from .airframe import Airframe
from .earth import BODY_ATMOSPHERES, Body, Earth, LaunchSite
from .models import dynamics
from .models.atmosphere import SEA_LEVEL_PRESSURE, Atmosphere
from .validation import (
    ProblemError,
    angle_or_inf,
    finite,
    in_range,
    non_negative,
    one_of,
    plain_numbers,
    positive,
    positive_or_inf,
    read_toml,
    show,
    table_rows,
    text,
)
from .vehicle import Stage, Vehicle

#: The bundled problem files: package data, installed with the package (also from a wheel).
PROBLEMS_DIR = Path(str(resources.files("ascent_opt").joinpath("problems")))

MODELS = tuple(dynamics.MODELS)  # the bundled model names: "flat", "cartesian", "round"
PROGRAMS = ("gravity_turn", "pitch_rate", "pitch_table", "vertical")
STEERING = ("gravity_turn", "free", "vertical", "linear_tangent")
QUANTITIES = ("final_mass", "final_speed", "final_altitude", "final_time", "total_loss")


@dataclass(frozen=True)
class Guidance:
    """How the simulator steers; also the optimizer's initial guess.

    Parameters
    ----------
    program : str
        ``gravity_turn``: vertical rise to ``pitchover_speed``, a kick of
        ``pitchover_angle`` from vertical, then thrust along the velocity: on the
        ``flat`` model the velocity over the ground (alpha = 0; in wind the angle of
        attack is then the air flow's angle to it), on the ``cartesian`` and
        ``round`` models the air-relative velocity (zero angle of attack).
        ``pitch_rate``: after the rise the pitch attitude falls at ``pitch_rate``
        for ``pitch_duration``, then a gravity turn.
        ``pitch_table``: pitch attitude from ``pitch_table`` rows (time s,
        pitch deg) after the rise, then a gravity turn. ``vertical``: no turn.
    pitchover_speed : float
        Speed at which the vertical rise ends (m/s).
    pitchover_angle : float
        Kick angle delta from vertical (deg).
    throttle : float
        Throttle setting held during the simulation.
    """

    program: str = "gravity_turn"
    pitchover_speed: float = 50.0
    pitchover_angle: float = 2.0
    pitch_rate: float = 0.5
    pitch_duration: float = 10.0
    pitch_table: tuple = ()
    throttle: float = 1.0

    def __post_init__(self):
        one_of("guidance.program", self.program, PROGRAMS)
        non_negative("guidance.pitchover_speed", self.pitchover_speed, "m/s")
        in_range("guidance.pitchover_angle", self.pitchover_angle, 0.0, 90.0, "deg")
        finite("guidance.pitch_rate", self.pitch_rate, "deg/s")
        non_negative("guidance.pitch_duration", self.pitch_duration, "s")
        in_range("guidance.throttle", self.throttle, 0.0, 1.0)
        plain_numbers(self, ("pitchover_speed", "pitchover_angle", "pitch_rate",
                             "pitch_duration", "throttle"))
        rows = table_rows("guidance.pitch_table", self.pitch_table, 2, "[time s, pitch deg]")
        if self.program == "pitch_table" and len(rows) < 2:
            raise ProblemError(
                f"guidance.pitch_table = {show(self.pitch_table)}: give at least 2 "
                "[time s, pitch deg] rows"
            )
        for t, pitch in rows:
            if t < 0:
                raise ProblemError(
                    f"guidance.pitch_table time = {t:g} s: must be zero or positive (seconds "
                    "after lift-off)")
            if not -90.0 <= pitch <= 90.0:
                raise ProblemError(
                    f"guidance.pitch_table pitch = {pitch:g} deg at {t:g} s: must lie in "
                    "[-90, 90] deg (90 = vertical, 0 = horizontal)")
        times = [r[0] for r in rows]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ProblemError(f"guidance.pitch_table times {times} must increase strictly")
        object.__setattr__(self, "pitch_table", rows)


@dataclass(frozen=True)
class Limits:
    """Path limits; ``inf`` means no limit. The optimizer enforces them at its points,
    and every re-flight is checked against all of them between nodes (within
    ``verification.path_limit``); :mod:`ascent_opt.pathlimits` lists them.

    Parameters
    ----------
    max_dynamic_pressure : float
        q = rho V^2 / 2 of the air-relative speed (Pa).
    max_load_factor : float
        Total sensed (non-gravitational) acceleration over g0.
    max_axial_load_factor : float
        Sensed acceleration along the body axis over g0.
    max_q_alpha : float
        |q alpha| (Pa deg, the industry's load indicator), alpha the angle of attack.
    max_angle_of_attack : float
        |alpha| (deg): on the flat model the bound of the optimizer's steering control;
        on the round Earth checked on the re-flight (where there is airflow).
    max_gimbal_angle : float
        |trim gimbal angle| (deg, at most 90): the gimbal angle that balances the
        aerodynamic moment of the stages' ``airframe`` data (:mod:`ascent_opt.models.moments`),
        constrained where the optimizer steers, checked on the re-flight; and a bound on the
        thrust-vector budget of the loads analysis (with each airframe's ``gimbal_range``).
    """

    max_dynamic_pressure: float = math.inf  # Pa
    max_load_factor: float = math.inf  # total sensed acceleration / g0
    max_axial_load_factor: float = math.inf  # along the body axis / g0
    max_q_alpha: float = math.inf  # Pa deg
    max_angle_of_attack: float = 90.0  # deg
    max_gimbal_angle: float = math.inf  # deg, |trim gimbal angle|

    def __post_init__(self):
        for name, unit in (("max_dynamic_pressure", "Pa"), ("max_load_factor", ""),
                           ("max_axial_load_factor", ""), ("max_q_alpha", "Pa deg")):
            value = positive_or_inf(f"limits.{name}", getattr(self, name), unit)
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "max_gimbal_angle",
                           angle_or_inf("limits.max_gimbal_angle", self.max_gimbal_angle))
        in_range("limits.max_angle_of_attack", self.max_angle_of_attack, 0.0, 180.0, "deg")
        plain_numbers(self, ("max_angle_of_attack",))


@dataclass(frozen=True)
class Verification:
    """How closely the independent re-flight of an optimum must meet the problem for the
    solve to count as verified (see :mod:`ascent_opt.nlp.verify`).

    Parameters
    ----------
    path_limit : float
        Relative excess allowed over any path limit between nodes (0.01: 1 %).
    target : float
        Relative miss allowed on any target and on the objective (1e-3: 0.1 % of the
        target value; of a reference magnitude where the target is near zero).
    angle : float
        Absolute miss allowed on angle targets (deg).
    max_refinements : int
        Mesh refinements a default solve may make to reach a verified solution.
    """

    path_limit: float = 0.01
    target: float = 1e-3
    angle: float = 0.1
    max_refinements: int = 6

    def __post_init__(self):
        for name, unit in (("path_limit", ""), ("target", ""), ("angle", "deg")):
            object.__setattr__(self, name, positive(f"verification.{name}",
                                                    getattr(self, name), unit))
        n = self.max_refinements
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 20:
            raise ProblemError(f"verification.max_refinements = {show(n)}: must be an integer "
                               "in [0, 20]")


@dataclass(frozen=True)
class InitialState:
    """State at t = 0 for the flat-earth models (the round model starts on the pad), and
    the tower the vehicle must clear before the optimizer steers.

    Parameters
    ----------
    tower_speed, tower_height : float
        Free or linear-tangent steering starts with a vertical rise (thrust straight up)
        until this speed (m/s) or this height above the start (m); 0 (default): none,
        the optimizer steers from the first instant. Give at most one. The ``flat``
        model divides by the speed, so its free steering from rest needs one.
    """

    speed: float = 0.0  # m/s
    flight_path_angle: float = 90.0  # deg
    altitude: float = 0.0  # m
    range: float = 0.0  # m
    tower_speed: float = 0.0  # m/s
    tower_height: float = 0.0  # m

    def __post_init__(self):
        non_negative("initial.speed", self.speed, "m/s")
        in_range("initial.flight_path_angle", self.flight_path_angle, -90.0, 90.0, "deg")
        non_negative("initial.altitude", self.altitude, "m")
        finite("initial.range", self.range, "m")
        non_negative("initial.tower_speed", self.tower_speed, "m/s")
        non_negative("initial.tower_height", self.tower_height, "m")
        plain_numbers(self, ("speed", "flight_path_angle", "altitude", "range", "tower_speed",
                             "tower_height"))
        if self.tower_speed > 0 and self.tower_height > 0:
            raise ProblemError(f"initial: tower_speed = {self.tower_speed:g} m/s and "
                               f"tower_height = {self.tower_height:g} m: give one of them")
        if 0 < self.tower_speed <= self.speed:
            raise ProblemError(f"initial.tower_speed = {self.tower_speed:g} m/s: must exceed "
                               f"the initial speed {self.speed:g} m/s")

    @property
    def tower(self):
        """``("speed", m/s)`` or ``("altitude", m above the start)`` of the tower, or None."""
        if self.tower_speed > 0:
            return ("speed", float(self.tower_speed))
        if self.tower_height > 0:
            return ("altitude", float(self.altitude + self.tower_height))
        return None


@dataclass(frozen=True)
class Target:
    """Final conditions; ``None`` leaves a quantity free.

    ``altitude``, ``speed`` (inertial on the round Earth) and ``flight_path_angle``
    take a number (fixed) or ``[lower, upper]``; so do the velocity components ``vx``
    (horizontal, downrange) and ``vy`` (vertical) on the flat models, the ``final_time``
    (s; bounds on the flight's duration) and the ``final_mass`` (kg; e.g. an exact
    payload plus the propellant left). Orbit targets (round
    model): the
    ``inclination``; ``perigee_altitude`` with ``apogee_altitude``; or
    ``semi_major_axis`` with ``eccentricity``, and optionally ``raan`` and
    ``argument_of_perigee`` (then the orbit is fixed, true anomaly free).
    """

    altitude: float | tuple | None = None  # m
    speed: float | tuple | None = None  # m/s
    flight_path_angle: float | tuple | None = None  # deg
    vx: float | tuple | None = None  # m/s, flat models
    vy: float | tuple | None = None  # m/s, flat models
    final_time: float | tuple | None = None  # s
    final_mass: float | tuple | None = None  # kg
    inclination: float | None = None  # deg
    perigee_altitude: float | None = None  # m
    apogee_altitude: float | None = None  # m
    semi_major_axis: float | None = None  # m
    eccentricity: float | None = None
    raan: float | None = None  # deg
    argument_of_perigee: float | None = None  # deg

    @property
    def orbit(self):
        """True if any orbit (not just state) condition is set."""
        return any(getattr(self, n) is not None for n in ORBIT_FIELDS)

    def __post_init__(self):
        self._check_orbit()
        for name, check, unit in (("altitude", non_negative, "m"), ("speed", non_negative, "m/s"),
                                  ("flight_path_angle", _angle, "deg"), ("vx", finite, "m/s"),
                                  ("vy", finite, "m/s"), ("final_time", positive, "s"),
                                  ("final_mass", positive, "kg")):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, (list, tuple)):
                if len(value) != 2:
                    raise ProblemError(f"target.{name} = {show(value)}: give a number or "
                                       f"[lower, upper] in {unit}")
                lo, hi = (check(f"target.{name}", v, unit) for v in value)
                if lo > hi:
                    raise ProblemError(f"target.{name} = {[lo, hi]!r}: lower bound exceeds "
                                       "upper bound")
                object.__setattr__(self, name, (lo, hi))
            else:
                check(f"target.{name}", value, unit)
        plain_numbers(self, ("altitude", "speed", "flight_path_angle", *ORBIT_FIELDS))

    def _check_orbit(self):
        if self.inclination is not None:
            in_range("target.inclination", self.inclination, 0.0, 180.0, "deg")
        for name in ("raan", "argument_of_perigee"):
            if getattr(self, name) is not None:
                in_range(f"target.{name}", getattr(self, name), -360.0, 360.0, "deg")
        if (self.perigee_altitude is None) != (self.apogee_altitude is None):
            raise ProblemError("target: give perigee_altitude and apogee_altitude together")
        if self.perigee_altitude is not None:
            rp = finite("target.perigee_altitude", self.perigee_altitude, "m")
            ra = finite("target.apogee_altitude", self.apogee_altitude, "m")
            if rp < 0:
                raise ProblemError(f"target.perigee_altitude = {rp:g} m: the perigee is below "
                                   "the surface; raise it above 0 m")
            if ra < rp:
                raise ProblemError(f"target.apogee_altitude = {ra:g} m is below "
                                   f"perigee_altitude = {rp:g} m; swap them")
        if (self.semi_major_axis is None) != (self.eccentricity is None):
            raise ProblemError("target: give semi_major_axis and eccentricity together")
        if self.semi_major_axis is not None:
            positive("target.semi_major_axis", self.semi_major_axis, "m")
            e = finite("target.eccentricity", self.eccentricity)
            if not 0 <= e < 1:
                raise ProblemError(f"target.eccentricity = {e:g}: must lie in [0, 1) "
                                   "(a closed orbit)")
            if self.perigee_altitude is not None:
                raise ProblemError("target: give perigee/apogee altitudes or semi_major_axis/"
                                   "eccentricity, not both")
        angles = (self.raan is not None, self.argument_of_perigee is not None)
        if any(angles) and (self.semi_major_axis is None or self.inclination is None
                            or not all(angles)):
            raise ProblemError("target: raan and argument_of_perigee need each other, "
                               "semi_major_axis, eccentricity and inclination")


ORBIT_FIELDS = ("inclination", "perigee_altitude", "apogee_altitude", "semi_major_axis",
                "eccentricity", "raan", "argument_of_perigee")


def _angle(name, value, unit):
    return in_range(name, value, -90.0, 90.0, unit)


@dataclass(frozen=True)
class Problem:
    """An ascent problem: what to fly and what to achieve (SI units, angles in deg).

    Parameters
    ----------
    vehicle : Vehicle
    model : str
        ``flat`` (vertical plane, flat earth, states V, gamma, h, range, m),
        ``cartesian`` (the same plane in states x, y, vx, vy, m: non-singular at rest,
        so free steering starts from the pad with no vertical rise) or ``round``
        (rotating Earth, 3-D).
    flat_gravity : str
        Flat model only: ``constant`` (g0) or ``inverse_square`` (mu / (R + h)^2).
    stop_altitude : float or None
        The simulation ends when this altitude is reached (m).
    steering : str
        What the optimizer may choose: ``gravity_turn`` (pitch-over and
        throttle), ``free`` (full steering), ``vertical``, or ``linear_tangent``
        (Cartesian model: tan(theta) = a + b t over the burns, a and b optimized; the
        classic upper-stage law, optimal in vacuum over a flat earth).
    objective : str
        ``"maximize <q>"`` or ``"minimize <q>"``, q in final_mass, final_speed,
        final_altitude, final_time, total_loss.
    """

    vehicle: Vehicle
    name: str = "problem"
    description: str = ""
    model: str = "flat"
    flat_gravity: str = "constant"
    earth: Earth = field(default_factory=Earth)
    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    site: LaunchSite = field(default_factory=LaunchSite)
    initial: InitialState = field(default_factory=InitialState)
    guidance: Guidance = field(default_factory=Guidance)
    limits: Limits = field(default_factory=Limits)
    target: Target = field(default_factory=Target)
    verification: Verification = field(default_factory=Verification)
    steering: str = "gravity_turn"
    objective: str = "maximize final_mass"
    stop_altitude: float | None = None
    max_time: float = 3000.0
    pitchover_speed_bounds: tuple = (20.0, 300.0)  # m/s; 20 m/s clears the tower
    pitchover_angle_bounds: tuple = (0.0, 45.0)

    def __post_init__(self):
        for name, cls in {"vehicle": Vehicle, **_SECTIONS}.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                what = cls.__name__ + (" (the Earth or another body)" if cls is Body else "")
                raise ProblemError(
                    f"{name} = {show(value)}: must be an instance of {what}; build it with "
                    f"{cls.__name__}(...) (a [{name}] table in a problem file)")
        for name in ("name", "description", "model", "flat_gravity", "steering", "objective"):
            text(name, getattr(self, name))
        one_of("model", self.model, tuple(dynamics.MODELS))  # registered now, users' too
        one_of("flat_gravity", self.flat_gravity, ("constant", "inverse_square"))
        one_of("steering", self.steering, STEERING)
        parse_objective(self.objective)
        positive("max_time", self.max_time, "s")
        object.__setattr__(self, "pitchover_speed_bounds", _bounds(
            "pitchover_speed_bounds", self.pitchover_speed_bounds, 0.0, math.inf, "m/s"))
        object.__setattr__(self, "pitchover_angle_bounds", _bounds(
            "pitchover_angle_bounds", self.pitchover_angle_bounds, 0.0, 90.0, "deg"))
        self._check_start()
        plain_numbers(self, ("stop_altitude", "max_time"))
        self._check_target()
        self._check_body()
        tw = self.liftoff_thrust_to_weight
        if tw <= 1.0:
            raise ProblemError(
                f"vehicle lift-off thrust-to-weight = {tw:.3f} (stage "
                f"'{self.vehicle.stages[0].name}' surface thrust over lift-off weight on "
                f"{self.earth.name} at g = {self.earth.surface_gravity:.4g} m/s^2): must "
                "exceed 1 to leave the pad; raise the thrust or lower the masses"
            )
        self._check_throttle(tw)
        if (math.isfinite(self.limits.max_gimbal_angle)
                and all(s.airframe is None for s in self.vehicle.stages)):
            raise ProblemError(
                f"limits.max_gimbal_angle = {self.limits.max_gimbal_angle:g} deg needs airframe "
                "data to compute the trim gimbal angle: give the stages that fly in the air a "
                "[vehicle.stages.airframe] table, or remove the limit")
        from .reachable import check_reachable

        check_reachable(self)  # limits and targets no flight can meet

    @property
    def body(self) -> Body:
        """The body flown from (the ``earth`` field: a [body] or [earth] table)."""
        return self.earth

    @property
    def liftoff_thrust_to_weight(self):
        """Full-throttle lift-off thrust-to-weight on the body: the first stage's thrust at the
        surface (the Earth: its sea-level thrust; another body: at the pressure of its
        atmosphere at h = 0) over the lift-off mass times the body's surface gravity."""
        pressure = (SEA_LEVEL_PRESSURE if self.earth.name == "earth"
                    else float(self.atmosphere.pressure(0.0)))
        return self.vehicle.thrust_to_weight(self.earth.surface_gravity, pressure)

    def _check_body(self):
        """The atmosphere is one the body has: no Earth air on the Moon or Mars."""
        body, model = self.earth.name, self.atmosphere.model
        allowed = _BODY_AIR.get(body)
        if allowed is not None and model not in allowed:
            hint = ("" if body == "earth" else f" ({self.earth.atmosphere_model!r} is the default "
                    f"when [body] names {body!r} and [atmosphere] gives no model)")
            raise ProblemError(
                f"atmosphere.model = {model!r} is not an atmosphere of body {body!r}: give "
                + " or ".join(repr(m) for m in allowed) + hint)

    def _check_start(self):
        """The stop altitude lies above the start (the flat model's initial altitude, the pad);
        a flight from rest on a model that divides by the speed starts vertical or on a
        tower."""
        ini = self.initial
        if (dynamics.model_class(self.model).singular_at_rest and ini.speed == 0
                and ini.flight_path_angle < 90.0 and ini.tower is None):
            raise ProblemError(
                f"initial.flight_path_angle = {ini.flight_path_angle:g} deg with initial.speed "
                f"= 0 m/s: on the {self.model!r} model (gamma' = ... / V) a flight from rest "
                "starts vertical, 90 deg (it rises, then pitches over by the guidance's "
                "kick), or tilted on a tower (initial.tower_speed or tower_height); give "
                "90 deg, a tower, or a speed to start a tilted flight")
        start, where = ((self.site.altitude, "site.altitude") if self._orbital
                        else (self.initial.altitude, "initial.altitude"))
        if self.stop_altitude is not None:
            stop = finite("stop_altitude", self.stop_altitude, "m")
            if stop <= start:
                raise ProblemError(
                    f"stop_altitude = {stop:g} m is not above the start altitude {start:g} m "
                    f"({where}): the flight would end at once; raise stop_altitude above "
                    f"{start:g} m or leave it out")

    def _check_throttle(self, tw):
        """The guidance throttle lifts the vehicle off and no stage is throttled below its floor.

        ``tw`` is the full-throttle lift-off thrust-to-weight (> 1). A stage's floor counts when
        it is below 1 (``min_throttle = 1``, the default, means not throttleable by the
        optimizer; the simulator then still scales its thrust by the guidance throttle)."""
        throttle = self.guidance.throttle
        if throttle * tw <= 1.0:
            need = (math.floor(1000.0 / tw) + 1) / 1000.0  # smallest 3-decimal setting that lifts
            raise ProblemError(
                f"guidance.throttle = {throttle:g}: lift-off thrust-to-weight at this throttle is "
                f"{throttle * tw:.3f}, the vehicle cannot leave the pad; raise guidance.throttle "
                f"to {need:g} or more (above 1 / {tw:.4g})")
        for stage in self.vehicle.stages:
            if stage.min_throttle < 1.0 and throttle < stage.min_throttle:
                raise ProblemError(
                    f"guidance.throttle = {throttle:g} is below stage {show(stage.name)}"
                    f".min_throttle = {stage.min_throttle:g}: the engine cannot throttle that "
                    f"deep; raise guidance.throttle to {stage.min_throttle:g} or more, or lower "
                    "min_throttle")

    def _check_target(self):
        tg = self.target
        if tg.orbit and not self._orbital:
            raise ProblemError("target: orbit conditions need model = 'round'")
        if (tg.vx is not None or tg.vy is not None) and self._orbital:
            raise ProblemError("target: vx and vy are the flat models' velocity components; "
                               "on the round Earth give speed and flight_path_angle")
        if tg.semi_major_axis is not None:
            rp = tg.semi_major_axis * (1 - tg.eccentricity)
            if rp < self.earth.radius:
                raise ProblemError(
                    f"target: semi_major_axis = {tg.semi_major_axis:g} m with eccentricity = "
                    f"{tg.eccentricity:g} puts the perigee {rp - self.earth.radius:.4g} m below "
                    "the surface; raise the semi-major axis or lower the eccentricity")
        if tg.inclination is not None and self._orbital:
            _check_inclination(tg.inclination, self.site.latitude)

    @property
    def _orbital(self):
        """Whether the problem's model flies about a round planet from a launch site."""
        return dynamics.model_class(self.model).orbital

    def replace(self, **changes):
        """A copy with fields changed (validated again)."""
        return replace(self, **changes)


#: Atmosphere models each preset body may fly in (a custom body: any).
_BODY_AIR = {"earth": ("exponential", "us76", "none", "isothermal"), "moon": ("none",),
             "mars": ("mars", "isothermal", "none")}


def _bounds(name, pair, lo, hi, unit):
    """``(lower, upper)`` as floats from a list or tuple of 2 numbers in [lo, hi]."""
    values = (tuple(pair) if isinstance(pair, (list, tuple))
              else tuple(pair.tolist()) if getattr(pair, "ndim", None) == 1 else None)
    if values is None or len(values) != 2:
        raise ProblemError(f"{name} = {show(pair)}: give [lower, upper] in {unit}")
    a, b = (in_range(name, v, lo, hi, unit) for v in values)
    if a > b:
        raise ProblemError(f"{name} = {[a, b]!r}: lower bound exceeds upper bound; swap them")
    return a, b


def _check_inclination(inclination, latitude):
    """A direct ascent (no dogleg) from latitude L reaches the inclinations L <= i <= 180 - L
    (deg): a prograde orbit at least as inclined as the site's latitude, a retrograde one
    whose mirror 180 - i is."""
    lat = abs(latitude)
    reach = (f"not reachable by a direct ascent (no dogleg), which from latitude {lat:g} deg "
             f"reaches {lat:g} <= i <= {180.0 - lat:g} deg")
    if inclination < lat - 1e-9:
        raise ProblemError(
            f"target.inclination = {inclination:g} deg is below the site latitude {lat:g} deg: "
            f"{reach}; raise the inclination or launch nearer the equator")
    if 180.0 - inclination < lat - 1e-9:
        raise ProblemError(
            f"target.inclination = {inclination:g} deg (retrograde): its mirror 180 - i = "
            f"{180.0 - inclination:g} deg is below the site latitude {lat:g} deg: {reach}; "
            f"lower the inclination to {180.0 - lat:g} deg or less, or launch nearer the "
            "equator")


def parse_objective(text):
    """``("maximize" | "minimize", quantity)`` from an objective string."""
    parts = str(text).split()
    if len(parts) != 2 or parts[0] not in ("maximize", "minimize") or parts[1] not in QUANTITIES:
        raise ProblemError(
            f"objective = {show(text)}: write 'maximize <q>' or 'minimize <q>' with q one of "
            + ", ".join(QUANTITIES)
        )
    return parts[0], parts[1]


# ---------------------------------------------------------------- TOML loading

_SECTIONS = {
    "earth": Earth,
    "atmosphere": Atmosphere,
    "site": LaunchSite,
    "initial": InitialState,
    "guidance": Guidance,
    "limits": Limits,
    "target": Target,
    "verification": Verification,
}


def bundled_problems() -> list[str]:
    """Names of the problems shipped in ``problems/``."""
    return sorted(p.stem for p in PROBLEMS_DIR.glob("*.toml"))


def resolve_bundled(name_or_path, folder, what):
    """Path of a TOML file given its path or the name of one bundled in ``folder`` (``what``:
    "problem", "study", named in the errors)."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise ProblemError(f"{what} file {str(p)!r} does not exist")
        return p
    bundled = Path(folder) / f"{name_or_path}.toml"
    if bundled.exists():
        return bundled
    names = sorted(q.stem for q in Path(folder).glob("*.toml"))
    raise ProblemError(f"{what} {str(name_or_path)!r} is neither a file nor a bundled {what}; "
                       f"bundled: {', '.join(names) or '(none)'}")


def resolve_problem_path(name_or_path):
    """Path of a problem file given a path or the name of a bundled problem."""
    return resolve_bundled(name_or_path, PROBLEMS_DIR, "problem")


def require_problem(value) -> Problem:
    """``value`` if it is a Problem, else a ProblemError saying how to get one (a name or
    a path given where a Problem belongs)."""
    if not isinstance(value, Problem):
        raise ProblemError(f"problem = {show(value)}: give a Problem (load_problem(name or "
                           "path) reads one)")
    return value


def load_problem(name_or_path: str | os.PathLike) -> Problem:
    """Load and validate a problem from a TOML file or a bundled problem name.

    Files larger than 1 MiB (``validation.MAX_FILE_SIZE``) and anything but a regular file
    (directories, devices, FIFOs) are refused with a ProblemError, as are malformed or too
    deeply nested TOML (:func:`~ascent_opt.validation.read_toml`; study and wind-case files
    are read the same way).
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ProblemError(f"problem = {show(name_or_path)}: give the path of a .toml file or "
                           "the name of a bundled problem")
    try:
        path = resolve_problem_path(name_or_path)
    except ProblemError:
        raise
    except (OSError, TypeError, ValueError) as e:  # e.g. a name too long, a NUL byte
        reason = getattr(e, "strerror", None) or str(e)
        raise ProblemError(f"problem {show(str(name_or_path))}: cannot be opened ({reason}); "
                           "give the path of a .toml file or a bundled problem name") from None
    data = read_toml(path, "problem")
    data.setdefault("name", path.stem)
    return problem_from_dict(data)


def problem_from_dict(data):
    """Build a validated Problem from nested dicts (as read from TOML or JSON)."""
    if not isinstance(data, dict):
        raise ProblemError(f"problem = {show(data)}: must be a table (dict) of sections and "
                           "keys, as read from TOML or JSON")
    data = _body_table(dict(data))
    if "vehicle" not in data:
        raise ProblemError("missing section [vehicle]: a problem needs a vehicle with stages")
    kwargs = {}
    for key, value in data.items():
        if key == "vehicle":
            kwargs[key] = _vehicle(value)
        elif key in _SECTIONS:
            kwargs[key] = _build(_SECTIONS[key], value, f"[{key}]")
        else:
            kwargs[key] = value
    _check_keys(Problem, kwargs, "the top level")
    return Problem(**kwargs)


def _body_table(data):
    """``data`` with a ``[body]`` table read as the ``earth`` field (one table under two
    names, never both) and the atmosphere model defaulting to the body's own."""
    if "body" in data:
        if "earth" in data:
            raise ProblemError("[body] and [earth] both given: they are one table, the body "
                               "flown from; keep [body] and remove [earth]")
        data["earth"] = data.pop("body")
    body, air = data.get("earth"), data.get("atmosphere", {})
    name = body.get("name", "earth") if isinstance(body, dict) else "earth"
    if name == "earth" or not isinstance(air, dict) or "model" in air:
        return data
    if name == "custom":
        _build(Body, body, "[body]")  # the body's own errors first
        raise ProblemError("[body] name = 'custom' has no atmosphere of its own: give "
                           "[atmosphere] model ('none' for vacuum, 'isothermal' with its "
                           "sea_level_density, scale_height, isothermal_temperature, "
                           "gas_constant and gamma for air)")
    if name in BODY_ATMOSPHERES:  # other names: Body refuses them
        data["atmosphere"] = {**air, "model": BODY_ATMOSPHERES[name]}
    return data


def _vehicle(table):
    table = _as_table(table, "[vehicle]")
    stages = table.get("stages")
    if stages is not None and not isinstance(stages, list):
        raise ProblemError(f"[vehicle].stages = {show(stages)}: must be an array of "
                           "[[vehicle.stages]]")
    if not stages:
        raise ProblemError("[vehicle] has no [[vehicle.stages]]: give at least one stage")
    built = []
    for i, st in enumerate(stages):
        st = dict(_as_table(st, f"[[vehicle.stages]] #{i + 1}"))
        st.setdefault("name", f"stage{i + 1}")
        where = f"[[vehicle.stages]] {show(st['name'])}"
        if isinstance(st.get("airframe"), dict):  # other types: Stage refuses them
            st["airframe"] = _airframe(st["airframe"], st["name"])
        if "wet_mass" in st:
            if "propellant_mass" in st:
                raise ProblemError(f"{where}: give propellant_mass or wet_mass, not both")
            _check_keys(Stage, {**{k: v for k, v in st.items() if k != "wet_mass"},
                                "propellant_mass": None}, where)
            wet = st.pop("wet_mass")
            if "dry_mass" not in st:
                raise ProblemError(f"{where}: missing field 'dry_mass' (kg)")
            built.append(Stage.from_wet_mass(wet, st.pop("dry_mass"), **st))
        else:
            built.append(_build(Stage, st, where))
    rest = {k: v for k, v in table.items() if k != "stages"}
    _check_keys(Vehicle, {**rest, "stages": built}, "[vehicle]")
    return Vehicle(stages=tuple(built), **rest)


def _airframe(table, stage_name):
    """An Airframe from a stage's ``[vehicle.stages.airframe]`` table; messages name the stage."""
    _check_keys(Airframe, table, f"[vehicle.stages.airframe] of stage {show(stage_name)}")
    return Airframe(**table, where=f"stage {show(stage_name)}.airframe")


def _as_table(value, where):
    if not isinstance(value, dict):
        raise ProblemError(f"{where} must be a table, got {show(value)}")
    return value


def _check_keys(cls, table, where):
    allowed = [f.name for f in fields(cls)]
    unknown = [k for k in table if k not in allowed]
    if unknown:
        raise ProblemError(
            f"unknown key {show(unknown[0])} in {where}; allowed keys: {', '.join(allowed)}"
        )
    required = [
        f.name
        for f in fields(cls)
        if f.default is MISSING and f.default_factory is MISSING and f.name not in table
    ]
    if required:
        raise ProblemError(f"missing field {required[0]!r} in {where}")



def _build(cls, table, where):
    table = _as_table(table, where)
    _check_keys(cls, table, where)
    return cls(**table)


def to_dict(obj):
    """Nested plain dict of a problem (or any of its parts), for JSON provenance."""
    if is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, tuple):
        return [to_dict(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj
