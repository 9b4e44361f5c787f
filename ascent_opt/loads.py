"""Wind loads, stability and the thrust-vector budget of a trajectory: can the vehicle be
flown through the design winds with the gimbal it has? (Stengel, Princeton MAE 342, second
half: jet-stream profiles, normal force and pitching moment, attitude stability, typical
thrust-vector angle requirements.)

:func:`wind_loads` flies the nominal's attitude program open loop through each wind case
(:mod:`ascent_opt.simulation.windcases`), and along every flight reports q alpha (Pa deg,
the industry's load indicator), alpha, the normal load factor and the trim gimbal angle
from the stages' airframe data (:mod:`ascent_opt.models.moments`). The thrust-vector budget
(:class:`ascent_opt.tvc.TVCBudget`) follows the lecture's method:

1. steady winds: the largest trim angle through the design winds without their gusts;
2. gusts: the largest gimbal angle of the attitude loop's response to the design gust
   (coefficients frozen where the worst case meets it; :mod:`ascent_opt.stability`);
3. thrust misalignment: the airframe's 3-sigma misalignment, trimmed one for one;
4. thrust and weights: the trim change of a 3-sigma thrust shortfall at the worst steady
   point, plus the trim of the 3-sigma lateral cg offset, asin(e / l);
5. pitch program: asin(I_yy theta'' / (T l)), the largest along the nominal (apart);

total = item 1 + rss(items 2, 3, 4). The planar (flat) models fly in the vertical plane of
the launch azimuth: a cross wind does not move them, but it does add sideslip, so their
q alpha and trim use the total angle (:func:`ascent_opt.models.aero.with_cross_wind`).
"""

import functools
import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .models import aero
from .models.dynamics import model_class
from .models.moments import moment_function, trim_angle
from .models.winds import DesignWind, MeasuredWind, design_cases
from .simulation.simulate import simulate
from .simulation.trajectory import Trajectory
from .simulation.windcases import fly_attitude_program
from .stability import AttitudeLoop, Instant, verdict
from .tvc import TVCBudget
from .validation import ProblemError

#: Fraction of the flight's max q above which its alpha counts as a load (``alpha_in_air``).
AIRBORNE = 0.1

#: The series of a :class:`CaseLoads` (SI, angles in rad), NaN outside stages with
#: airframe data.
SERIES = ("time", "altitude", "mach", "dynamic_pressure", "alpha", "alpha_in_air", "q_alpha",
          "trim", "normal_load_factor", "static_margin", "M_alpha", "M_alpha_dot", "M_delta",
          "inertia", "thrust", "air_speed")


@dataclass(frozen=True)
class CaseLoads:
    """The loads of one flight (the nominal or a wind case) along its time."""

    name: str
    flight: Trajectory
    series: dict
    wind: object = None  # DesignWind, MeasuredWind or None (the nominal)

    def __getitem__(self, key):
        return self.series[key]

    def to_pandas(self):
        """The loads series indexed by time (SI, radians; NaN outside stages with airframe
        data), needs pandas."""
        import pandas as pd

        data = {k: np.asarray(v) for k, v in self.series.items() if k != "time"}
        return pd.DataFrame(data, index=pd.Index(self.series["time"], name="time"))

    def peak(self, key):
        """``(time, value)`` of the largest |series| (NaN-free part)."""
        v = np.abs(np.asarray(self.series[key]))
        if not np.any(np.isfinite(v)):
            return math.nan, math.nan
        k = int(np.nanargmax(v))
        return float(self.series["time"][k]), float(v[k])

    @property
    def with_airframe(self):
        """Where the flight has airframe data (a stage with moments: finite M_alpha)."""
        return np.isfinite(self.series["M_alpha"])

    @property
    def steered(self):
        """Where it also has a control moment (the engine burns: M_delta < 0)."""
        return self.with_airframe & (np.asarray(self.series["M_delta"]) < 0)

    @property
    def trimmable(self):
        """Whether the engine could trim the aerodynamic moment at every instant."""
        return bool(np.all(np.isfinite(self.series["trim"][self.with_airframe])))

    def summary(self):
        """Headline numbers: q alpha in Pa deg, angles in deg (plain floats)."""
        t, qa = self.peak("q_alpha")
        k = int(np.nanargmax(np.abs(self.series["q_alpha"]))) if math.isfinite(qa) else 0
        t_trim, trim = self.peak("trim")
        return {"name": self.name, "success": bool(self.flight.success),
                "max_q_alpha": math.degrees(qa), "max_q_alpha_time": t,
                "max_q_alpha_altitude": float(self.series["altitude"][k]),
                "max_q_alpha_mach": float(self.series["mach"][k]),
                "max_alpha": math.degrees(self.peak("alpha_in_air")[1]),
                "max_normal_load_factor": self.peak("normal_load_factor")[1],
                "max_q": self.peak("dynamic_pressure")[1],
                "max_trim": math.degrees(trim) if self.trimmable else math.inf,
                "max_trim_time": t_trim, "trimmable": self.trimmable}


@dataclass(frozen=True)
class LoadsReport:
    """What :func:`wind_loads` found: the nominal and each case, the stability verdict,
    the attitude loop, the budget and whether the gimbal can fly it."""

    problem: object
    nominal: CaseLoads
    cases: tuple
    steady_cases: tuple
    stability: object  # StabilityVerdict
    loop: AttitudeLoop
    poles_max_q: np.ndarray
    poles_worst: np.ndarray
    worst_case: str
    gust: dict  # time, attitude error, gimbal angle of the gust response (rad)
    budget: TVCBudget
    max_gimbal_angle: float  # deg: the smallest airframe gimbal_range and
    #                          limits.max_gimbal_angle (inf: none given)

    @property
    def poles(self):
        """The attitude loop's closed-loop poles at max q and in the worst case (1/s)."""
        return np.concatenate([np.atleast_1d(self.poles_max_q), np.atleast_1d(self.poles_worst)])

    @property
    def loop_stable(self):
        """The attitude loop's poles in the left half-plane and its gust response finite."""
        return bool(np.all(np.real(self.poles) < 0) and np.all(np.isfinite(self.gust["delta"])))

    @property
    def flyable(self):
        """Every case trimmable, the attitude loop stable and the budget's total within the
        gimbal range."""
        return (all(c.trimmable for c in self.cases + self.steady_cases) and self.loop_stable
                and self.budget.total <= self.max_gimbal_angle)

    @property
    def verdict(self):
        """One line: can the gimbal fly the winds?"""
        total = self.budget.total
        untrimmed = [c.name for c in self.cases + self.steady_cases if not c.trimmable]
        if untrimmed:
            return f"NOT flyable: the engine cannot trim the {untrimmed[0]}"
        if not self.loop_stable:
            return (f"NOT flyable: the attitude loop {self.loop.law('.3g')} is unstable (pole "
                    f"{max(np.real(self.poles)):+.3f} 1/s)")
        calm = "" if self.cases else " (calm air alone: no wind cases)"
        if not math.isfinite(self.max_gimbal_angle):
            return (f"budget {total:.2f} deg (no gimbal range given: set the airframe's "
                    f"gimbal_range){calm}")
        gimbal = f"the {self.max_gimbal_angle:g} deg gimbal"
        if self.flyable:
            return f"flyable: budget {total:.2f} deg within {gimbal}{calm}"
        return f"NOT flyable: budget {total:.2f} deg exceeds {gimbal}{calm}"

    def table(self):
        """The report as text: cases, stability, attitude loop, budget, verdict."""
        flights = (self.nominal,) + self.cases + self.steady_cases
        w = max([38] + [len(c.name) for c in flights])  # every case's whole name
        head = (f"{'case':<{w}} {'q alpha':>9} {'t':>6} {'h':>6} {'Mach':>5} {'alpha':>6} "
                f"{'n_N':>5} {'trim':>6}")
        unit = (f"{'':<{w}} {'kPa deg':>9} {'s':>6} {'km':>6} {'':>5} {'deg':>6} {'g0':>5} "
                f"{'deg':>6}")
        lines = [head, unit]
        for c in flights:
            d = c.summary()
            lines.append(f"{d['name']:<{w}} {d['max_q_alpha'] / 1e3:9.1f} "
                         f"{d['max_q_alpha_time']:6.1f} {d['max_q_alpha_altitude'] / 1e3:6.2f} "
                         f"{d['max_q_alpha_mach']:5.2f} {d['max_alpha']:6.2f} "
                         f"{d['max_normal_load_factor']:5.2f} {d['max_trim']:6.2f}")
        st = self.stability
        lines += ["", f"stability: {st.static}, {st.dynamic}; static margin down to "
                  f"{st.min_static_margin:.2f} calibers at t = {st.min_static_margin_time:.1f} s"]
        if st.worst.divergence_rate > 0:
            lines.append(f"  open-loop divergence up to {st.worst.divergence_rate:.3f} 1/s at "
                         f"t = {st.worst.time:.1f} s: an alpha error doubles in "
                         f"{st.worst.time_to_double:.2f} s")
        poles = ", ".join(f"{z.real:.3f}{z.imag:+.3f}j" for z in self.poles_max_q)
        worst = ", ".join(f"{z.real:.3f}{z.imag:+.3f}j" for z in self.poles_worst)
        lines += [f"attitude loop {self.loop.law()}: poles {poles} at max q; {worst} in the "
                  f"{self.worst_case}"]
        if self.gust.get("unmet"):
            lines.append(f"  {self.gust['unmet']}")
        if self.gust["case"]:
            lines.append(f"  gust response ({self.gust['case']}): gimbal peak "
                         f"{math.degrees(np.max(np.abs(self.gust['delta']))):.3f} deg, attitude "
                         f"error peak {math.degrees(np.max(np.abs(self.gust['error']))):.3f} deg")
        lines += ["", "thrust-vector budget (deg; total = steady + rss of the random items)"]
        lines += [f"  {item:<32} {value:6.2f}" for item, value in self.budget.rows()]
        lines += ["", self.verdict]
        return "\n".join(lines)

    def to_pandas(self):
        """One row per flight (the nominal, the cases, the steady cases): its
        :meth:`CaseLoads.summary` (Pa deg, deg, s), needs pandas."""
        import pandas as pd

        rows = [c.summary() for c in (self.nominal,) + self.cases + self.steady_cases]
        return pd.DataFrame(rows).set_index("name")

    def summary(self):
        """A plain dict for JSON (Pa deg, deg, s)."""
        stab = self.stability.as_dict()
        return {
            "problem": self.problem.name,
            "success": self.flyable,
            "verdict": self.verdict,
            "flyable": self.flyable,
            "max_gimbal_angle": self.max_gimbal_angle,
            "nominal": self.nominal.summary(),
            "cases": [c.summary() for c in self.cases],
            "steady_cases": [c.summary() for c in self.steady_cases],
            "worst_case": self.worst_case,
            "stability": stab,
            "attitude_loop": {"Kp": self.loop.Kp, "Kd": self.loop.Kd,
                              "poles_max_q": _complex(self.poles_max_q),
                              "poles_worst_case": _complex(self.poles_worst),
                              "gust_peak_gimbal": math.degrees(float(
                                  np.max(np.abs(self.gust["delta"])))),
                              "gust_peak_attitude_error": math.degrees(float(
                                  np.max(np.abs(self.gust["error"])))),
                              "gust_unmet": self.gust.get("unmet")},
            "budget": {item: value for item, value in self.budget.rows()},
        }


def _complex(z):
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(z)]


def require_airframe(problem):
    """Raise ProblemError unless a stage of ``problem`` has airframe data (loads need it)."""
    if not any(s.airframe is not None for s in problem.vehicle.stages):
        raise ProblemError(f"problem {problem.name!r} has no airframe data: give the stages "
                           "that fly in the air a [vehicle.stages.airframe] table "
                           "(reference_length, center_of_pressure, cg_full, cg_empty, "
                           "inertia_full, inertia_empty)")


def wind_loads(problem, nominal: Trajectory | None = None, winds=None,
               loop: AttitudeLoop | None = None) -> "LoadsReport":
    """Fly ``nominal``'s attitude program through each wind of ``winds`` and judge it.

    Parameters
    ----------
    problem : Problem
        With airframe data (``[vehicle.stages.airframe]``) for the stages that fly in air.
    nominal : Trajectory, optional
        The flight whose attitude program is flown: an optimum's re-flight
        (``solution.resimulation``) or a simulation; default: ``simulate(problem)``.
    winds : sequence of DesignWind or MeasuredWind, optional
        The wind cases; default :func:`ascent_opt.models.winds.design_cases` (head, tail
        and both cross winds of the default design profile).
    loop : AttitudeLoop, optional
        PD gains of the attitude loop; default: placed at the nominal's max q
        (:meth:`AttitudeLoop.placed`).
    """
    require_airframe(problem)
    if nominal is not None and not isinstance(nominal, Trajectory):
        raise ProblemError(f"nominal = {type(nominal).__name__}: give a Trajectory "
                           "(simulate(problem), or a solution's resimulation)")
    if loop is not None and not isinstance(loop, AttitudeLoop):
        raise ProblemError(f"loop = {loop!r}: give an AttitudeLoop(Kp, Kd) or None")
    nominal = simulate(problem) if nominal is None else nominal
    if not nominal.success:
        raise ValueError(f"the nominal flight failed ({nominal.message}): fly a trajectory "
                         "that succeeds first")
    if any(k >= len(problem.vehicle.stages) for k in nominal.phase_stages):
        raise ProblemError(f"nominal flies stages {sorted(set(nominal.phase_stages))}; problem "
                           f"{problem.name!r} has {len(problem.vehicle.stages)}: fly the "
                           "nominal of this problem")
    if isinstance(winds, (DesignWind, MeasuredWind)):
        raise ProblemError(f"winds = {winds!r}: give a sequence of winds, [wind] for one")
    winds = tuple(design_cases() if winds is None else winds)
    if not all(isinstance(w, (DesignWind, MeasuredWind)) for w in winds):
        raise ProblemError(f"winds = {winds!r}: give a sequence of DesignWind or MeasuredWind "
                           "(default: design_cases(); empty: the nominal in calm air alone)")
    names = [w.name for w in winds]
    twice = next((n for n in names if names.count(n) > 1), None)
    if twice is not None:
        raise ProblemError(f"winds: two cases are named {twice!r}; name each case once (the "
                           "report names the worst case by it)")
    nom = _loads(problem, "nominal", nominal, problem.atmosphere, None)
    cases = tuple(_case(problem, nominal, w) for w in winds)
    steady = tuple(_case(problem, nominal, w.steady()) for w in winds
                   if isinstance(w, DesignWind) and w.gust_amplitude > 0)
    steady_set = steady + tuple(c for c in cases if not isinstance(c.wind, DesignWind)
                                or c.wind.gust_amplitude == 0)
    s = nom.series
    stab = verdict(s["time"], s["dynamic_pressure"], s["static_margin"], s["M_alpha"],
                   s["M_alpha_dot"], s["M_delta"], s["inertia"])
    powered = nom.steered
    if not powered.any():
        raise ProblemError(f"problem {problem.name!r}: no powered flight of a stage with "
                           "airframe data: the attitude loop has nothing to steer with")
    at_max_q = _instant(nom, int(np.nanargmax(np.where(powered, s["dynamic_pressure"],
                                                       np.nan))))
    loop = AttitudeLoop.placed(at_max_q) if loop is None else loop
    worst = max(cases, key=lambda c: np.nanmax(np.abs(c["q_alpha"])), default=nom)
    at_worst = _instant(worst, int(np.nanargmax(np.where(
        worst.steered, np.abs(worst["q_alpha"]), np.nan))))
    gust = _gust_response(problem, loop, cases)
    budget = _budget(problem, nom, steady_set, gust, winds)
    return LoadsReport(problem, nom, cases, steady, stab, loop, loop.poles(at_max_q),
                       loop.poles(at_worst), worst.name, gust, budget,
                       min([problem.limits.max_gimbal_angle]
                           + [s.airframe.gimbal_range for s in problem.vehicle.stages
                              if s.airframe is not None]))


def _case(problem, nominal, wind):
    atmosphere = replace(problem.atmosphere, wind=wind.rows(problem.site.azimuth))
    flight = fly_attitude_program(problem, nominal, atmosphere)
    return _loads(problem, wind.name, flight, atmosphere, wind)


@functools.cache
def _cross_function():
    """(alpha, air speed, cross wind) -> (total alpha, total air speed), a CasADi Function."""
    a, v, w = ca.SX.sym("a"), ca.SX.sym("v"), ca.SX.sym("w")
    return ca.Function("cross", [a, v, w], list(aero.with_cross_wind(a, v, w)))


def _loads(problem, name, flight, atmosphere, wind):
    """The loads series of one flight."""
    h = np.asarray(flight["altitude"])
    alpha, speed = np.asarray(flight["angle_of_attack"]), np.asarray(flight["air_speed"])
    q = np.asarray(flight["dynamic_pressure"])
    if model_class(problem.model).planar and atmosphere.wind:
        cross = np.asarray(atmosphere.wind_along_across(h, problem.site.azimuth)[1])
        a_t, v_t = (np.asarray(o).ravel() for o in _cross_function()(alpha, speed, cross))
        q = q * (v_t / np.maximum(speed, 1e-9)) ** 2
        alpha, speed = a_t, v_t
    thrust, m = np.asarray(flight["thrust"]), np.asarray(flight["m"])
    out = {k: np.full(len(h), np.nan) for k in SERIES}
    out.update(time=np.asarray(flight.time), altitude=h, mach=np.asarray(flight["mach"]),
               dynamic_pressure=q, alpha=alpha, q_alpha=q * alpha, thrust=thrust,
               air_speed=speed)
    # alpha where the air loads the vehicle (on the pad a surface wind meets it at 90 deg)
    out["alpha_in_air"] = np.where(q > AIRBORNE * np.max(q), alpha, 0.0)
    for i, stage in enumerate(flight.phase_stages):
        f = moment_function(problem, stage)
        idx = np.flatnonzero(flight.phase == i)
        if f is None or not idx.size:
            continue
        res = f(q[idx], out["mach"][idx], alpha[idx], speed[idx], thrust[idx], m[idx])
        r = {n: np.asarray(v).ravel() for n, v in zip(f.name_out(), res, strict=True)}
        for key in ("static_margin", "M_alpha", "M_alpha_dot", "M_delta", "inertia"):
            out[key][idx] = r[key]
        out["trim"][idx] = trim_angle(r["trim_ratio"])
        out["normal_load_factor"][idx] = np.abs(r["normal_force"]) / (m[idx] * problem.earth.g0)
    return CaseLoads(name, flight, out, wind)


def _instant(case, k):
    s = case.series
    return Instant(float(s["time"][k]), float(s["M_alpha"][k]), float(s["M_alpha_dot"][k]),
                   float(s["M_delta"][k]), float(s["inertia"][k]))


def _gust_response(problem, loop, cases):
    """The attitude loop's response to the gust of the case with the largest q alpha where
    it meets its gust (coefficients frozen there)."""
    gusty = [c for c in cases if isinstance(c.wind, DesignWind) and c.wind.gust_amplitude > 0]
    none = {"time": np.zeros(2), "error": np.zeros(2), "delta": np.zeros(2), "case": ""}
    met = [c for c in gusty if _meets_gust(c)]
    if gusty and not met:  # every gust lies where no stage with airframe data flies
        c = gusty[0]
        flown = c["altitude"][c.with_airframe]
        return {**none, "unmet": (
            f"the gusts ({c.wind.gust_start / 1e3:.1f} to "
            f"{(c.wind.gust_start + c.wind.gust_thickness) / 1e3:.1f} km) lie outside the "
            f"altitudes flown with airframe data ({np.min(flown) / 1e3:.1f} to "
            f"{np.max(flown) / 1e3:.1f} km): no gust response")}
    gusty = met
    if not gusty:
        return none

    def at_gust(c):
        mid = c.wind.gust_start + 0.5 * c.wind.gust_thickness
        k = int(np.argmin(np.abs(c["altitude"] - mid) + np.where(c.with_airframe, 0.0,
                                                                  np.inf)))
        return k

    c = max(gusty, key=lambda c: abs(c["q_alpha"][at_gust(c)]))
    k = min(max(at_gust(c), 1), len(c["time"]) - 2)
    t0 = float(c["time"][k])
    t, h = c["time"], c["altitude"]
    climb = max(float((h[k + 1] - h[k - 1]) / (t[k + 1] - t[k - 1] + 1e-9)), 1.0)  # m/s
    span = c.wind.gust_thickness / climb
    time = np.linspace(t0 - span, t0 + span + 10.0, 2001)
    h = np.interp(time, c["time"], c["altitude"])
    v = np.interp(time, c["time"], c["air_speed"])
    gust_alpha = np.arctan2(c.wind.gust_only(h), v)
    try:
        error, delta = loop.gust_response(_instant(c, k), time, gust_alpha)
    except RuntimeError:  # the integration diverged: an unstable loop
        error = delta = np.full_like(time, np.inf)
    return {"time": time, "error": error, "delta": delta, "case": c.name,
            "gust_alpha": gust_alpha}


def _meets_gust(case):
    """Whether the case flies through its gust on a stage with airframe data."""
    h = case["altitude"][case.with_airframe]
    lo, hi = case.wind.gust_start, case.wind.gust_start + case.wind.gust_thickness
    return h.size > 0 and np.max(h) >= lo and np.min(h) <= hi


def _pitch_program(nom):
    """Item 5: the largest asin(I theta'' / (T l)) along the nominal (deg); theta'' by
    central differences over 1 s on a 0.1 s grid, phase by phase (kicks excluded)."""
    theta, s, fl = np.asarray(nom.flight["pitch"]), nom.series, nom.flight
    worst = 0.0
    for i in range(len(fl.phase_names)):
        idx = np.flatnonzero(fl.phase == i)
        idx = idx[nom.steered[idx]]
        t = s["time"][idx]
        if len(idx) < 3 or t[-1] - t[0] < 4.0:
            continue
        grid = np.arange(t[0] + 1.0, t[-1] - 1.0, 0.1)
        th = np.interp(grid, t, theta[idx])
        acc = (th[10:] - 2 * th[5:-5] + th[:-10]) / 0.5**2
        control = -np.interp(grid[5:-5], t, s["M_delta"][idx])
        inertia = np.interp(grid[5:-5], t, s["inertia"][idx])
        ratio = np.clip(np.abs(inertia * acc) / control, 0.0, 1.0)
        worst = max(worst, float(np.max(np.degrees(np.arcsin(ratio)))) if ratio.size else 0.0)
    return worst


def _budget(problem, nom, steady, gust, winds):
    """The lecture's five items (deg) from the cases."""
    pool = steady or (nom,)
    case = max(pool, key=lambda c: c.peak("trim")[1] if c.trimmable else math.inf)
    t_worst, trim = case.peak("trim")
    k = int(np.nanargmax(np.abs(case["trim"]))) if math.isfinite(trim) else 0
    stage = case.flight.phase_stages[int(case.flight.phase[k])]
    af = problem.vehicle.stages[stage].airframe
    ratio = math.sin(trim) if math.isfinite(trim) and case.trimmable else 1.0
    shortfall = min(ratio / max(1.0 - af.thrust_dispersion, 1e-9), 1.0)
    arm = -case["M_delta"][k] / case["thrust"][k]
    dispersions = (math.degrees(math.asin(shortfall) - math.asin(min(ratio, 1.0)))
                   + math.degrees(math.asin(min(af.cg_offset / arm, 1.0))))
    percentile = getattr(case.wind, "percentile", None)  # of the case that sets item 1
    return TVCBudget(
        steady_winds=math.degrees(math.asin(min(ratio, 1.0))),  # 90: the engine cannot trim
        gusts=math.degrees(float(np.max(np.abs(gust["delta"])))),
        thrust_misalignment=af.thrust_misalignment,
        thrust_and_weights=dispersions,
        pitch_program=_pitch_program(nom),
        steady_percentile=percentile or 0.0,
    )
