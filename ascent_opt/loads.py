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

A wind case is flown with output at most every 0.1 s, and its peaks (:data:`PEAKS`) are
located between the samples, to 1 ms, by flying it again on sub-grids around the largest
samples (:func:`_locate`): a 300 m gust is not stepped over, nor the jet stream's peak
cut. A stage that flies in the air (q above AIRBORNE of max q) without airframe data
leaves the flight unanalysed there: the verdict is then ``NOT analysed``
(:func:`unanalysed_stages`), never flyable.
"""

import functools
import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from .models import aero
from .models.dynamics import model_class
from .models.moments import moment_function, trim_angle
from .models.winds import DesignWind, MeasuredWind, design_cases
from .simulation.simulate import simulate
from .simulation.trajectory import Trajectory
from .simulation.windcases import fly_attitude_program, refly
from .stability import AttitudeLoop, Instant, verdict
from .tvc import TVCBudget
from .validation import ProblemError

#: Fraction of the flight's max q above which its alpha counts as a load (``alpha_in_air``).
AIRBORNE = 0.1

#: The series whose peaks a wind case locates between its samples (:func:`_locate`).
PEAKS = ("q_alpha", "alpha_in_air", "normal_load_factor", "dynamic_pressure", "trim")

#: Time (s) to which a wind case's peaks are located: the spacing of the last sub-grid.
PEAK_TIME_TOL = 1e-3

#: Local maxima of the samples within this fraction of the largest are located too (up to
#: :data:`PEAK_CANDIDATES` of them), so that two peaks of nearly one height are both tried.
PEAK_MARGIN = 0.1
PEAK_CANDIDATES = 3

#: The series of a :class:`CaseLoads` (SI, angles in rad), NaN outside stages with
#: airframe data.
SERIES = ("time", "altitude", "mach", "dynamic_pressure", "alpha", "alpha_in_air", "q_alpha",
          "trim", "normal_load_factor", "static_margin", "M_alpha", "M_alpha_dot", "M_delta",
          "inertia", "thrust", "air_speed")


@dataclass(frozen=True)
class CaseLoads:
    """The loads of one flight (the nominal or a wind case) along its time.

    ``located`` holds the peaks of a wind case found between its samples
    (:data:`PEAKS`: ``{key: (time, |value|, point)}``, ``point`` every series there);
    :meth:`peak` and :meth:`at_peak` read them, else the largest sample. The nominal's
    peaks are its samples' (the flight given, not one flown here)."""

    name: str
    flight: Trajectory
    series: dict
    wind: object = None  # DesignWind, MeasuredWind or None (the nominal)
    located: dict = field(default_factory=dict)

    def __getitem__(self, key):
        return self.series[key]

    def to_pandas(self):
        """The loads series indexed by time (SI, radians; NaN outside stages with airframe
        data), needs pandas."""
        import pandas as pd

        data = {k: np.asarray(v) for k, v in self.series.items() if k != "time"}
        return pd.DataFrame(data, index=pd.Index(self.series["time"], name="time"))

    def peak(self, key):
        """``(time, value)`` of the largest |series| (NaN-free part): located between the
        samples for a wind case (:data:`PEAKS`), else the largest sample."""
        if key in self.located:
            return self.located[key][:2]
        k = _largest(self.series[key])
        if k is None:
            return math.nan, math.nan
        return float(self.series["time"][k]), float(abs(self.series[key][k]))

    def at_peak(self, key):
        """Every series (and ``phase``) where ``|series[key]|`` peaks (:meth:`peak`), as
        floats; None where it has no finite value."""
        if key in self.located:
            return self.located[key][2]
        k = _largest(self.series[key])
        return None if k is None else _point(self.series, self.flight.phase, k)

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
        """Whether the engine could trim the aerodynamic moment at every instant (the
        samples and, for a wind case, where its trim peak was located)."""
        return bool(np.all(np.isfinite(self.series["trim"][self.with_airframe]))
                    and (math.isfinite(self.peak("trim")[1]) or not self.with_airframe.any()))

    def summary(self):
        """Headline numbers: q alpha in Pa deg, angles in deg (plain floats)."""
        t, qa = self.peak("q_alpha")
        at = self.at_peak("q_alpha") or _point(self.series, self.flight.phase, 0)
        t_trim, trim = self.peak("trim")
        return {"name": self.name, "success": bool(self.flight.success),
                "max_q_alpha": math.degrees(qa), "max_q_alpha_time": t,
                "max_q_alpha_altitude": at["altitude"],
                "max_q_alpha_mach": at["mach"],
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
    unanalysed: tuple = ()  # (stage, name, lowest m, highest m) of each stage flown in
    #                         the air without airframe data (:func:`unanalysed_stages`)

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
        """Every case trimmable, the attitude loop stable, the budget's total within the
        gimbal range (one given: a finite :attr:`max_gimbal_angle`), and every stage that
        flies in the air analysed (it has airframe data: :attr:`unanalysed` is empty)."""
        return (self._not_flyable() is None and not self.unanalysed
                and math.isfinite(self.max_gimbal_angle))

    @property
    def outcome(self):
        """``flyable``, ``not flyable`` (the analysed flight cannot be flown) or ``not
        analysed`` (a stage flies in the air without airframe data, or no gimbal range is
        given to hold the budget against)."""
        if self.flyable:
            return "flyable"
        return "not flyable" if self._not_flyable() is not None else "not analysed"

    def _not_flyable(self):
        """The verdict when the analysed flight cannot be flown, else None."""
        untrimmed = [c.name for c in self.cases + self.steady_cases if not c.trimmable]
        if untrimmed:
            return f"NOT flyable: the engine cannot trim the {untrimmed[0]}"
        if not self.loop_stable:
            return (f"NOT flyable: the attitude loop {self.loop.law('.3g')} is unstable (pole "
                    f"{max(np.real(self.poles)):+.3f} 1/s)")
        if self.budget.total > self.max_gimbal_angle:
            return (f"NOT flyable: budget {self.budget.total:.2f} deg exceeds the "
                    f"{self.max_gimbal_angle:g} deg gimbal{self._calm}")
        return None

    @property
    def _calm(self):
        return "" if self.cases else " (calm air alone: no wind cases)"

    def _not_analysed(self):
        """The verdict naming the stages flown in the air without airframe data."""
        n = len(self.problem.vehicle.stages)
        where = "; ".join(f"stage {name!r} ({k + 1} of {n}) flies in the air (q above "
                          f"{100 * AIRBORNE:g} % of max q) from {lo / 1e3:.1f} to {hi / 1e3:.1f} km"
                          for k, name, lo, hi in self.unanalysed)
        return (f"NOT analysed: {where} without airframe data; give it a "
                f"[vehicle.stages.airframe] table (the budget, {self.budget.total:.2f} deg, "
                "covers only the stages with airframe data)")

    @property
    def verdict(self):
        """One line: can the gimbal fly the winds (or was the flight not analysed)?"""
        reason = self._not_flyable()
        if reason is not None:
            return reason
        if self.unanalysed:
            return self._not_analysed()
        total = self.budget.total
        if not math.isfinite(self.max_gimbal_angle):
            return (f"NOT analysed: budget {total:.2f} deg, no gimbal range given to hold it "
                    "against; set the airframe's gimbal_range (or limits.max_gimbal_angle)"
                    f"{self._calm}")
        return (f"flyable: budget {total:.2f} deg within the {self.max_gimbal_angle:g} deg "
                f"gimbal{self._calm}")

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
            "outcome": self.outcome,
            "reasons": [] if self.flyable else [self.verdict],
            "not_analysed": [{"stage": k, "name": name, "min_altitude": lo,
                              "max_altitude": hi} for k, name, lo, hi in self.unanalysed],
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
    worst = max(cases, key=lambda c: c.peak("q_alpha")[1], default=nom)
    at_worst = _worst_instant(worst)
    gust = _gust_response(problem, loop, cases)
    budget = _budget(problem, nom, steady_set, gust, winds)
    return LoadsReport(problem, nom, cases, steady, stab, loop, loop.poles(at_max_q),
                       loop.poles(at_worst), worst.name, gust, budget,
                       min([problem.limits.max_gimbal_angle]
                           + [s.airframe.gimbal_range for s in problem.vehicle.stages
                              if s.airframe is not None]),
                       unanalysed_stages(problem, (nom,) + cases + steady))


def unanalysed_stages(problem, flights):
    """The stages without airframe data that fly in the air: ``((stage, name, lowest m,
    highest m), ...)``, stage 0-based, over the samples of ``flights`` (CaseLoads).

    A stage flies in the air where one of its phases has q (the total dynamic pressure,
    cross wind included) above AIRBORNE (10 %) of that flight's max q: the threshold above
    which alpha counts as a load (``alpha_in_air``). Its loads there are unknown, so no
    verdict can call the vehicle flyable (:attr:`LoadsReport.verdict`: ``NOT analysed``).
    Above it the air is thin: two_stage's second stage, from 64 km, meets at most 1.5 % of
    max q."""
    found = {}
    for c in flights:
        q = np.asarray(c["dynamic_pressure"])
        air = q > AIRBORNE * np.max(q)
        for i, stage in enumerate(c.flight.phase_stages):
            h = np.asarray(c["altitude"])[(c.flight.phase == i) & air]
            if problem.vehicle.stages[stage].airframe is None and h.size:
                lo, hi = found.get(stage, (math.inf, -math.inf))
                found[stage] = (min(lo, float(np.min(h))), max(hi, float(np.max(h))))
    return tuple((k, problem.vehicle.stages[k].name, lo, hi) for k, (lo, hi)
                 in sorted(found.items()))


def _case(problem, nominal, wind):
    """The loads of ``nominal``'s attitude program flown through ``wind``, its peaks located
    between the samples."""
    atmosphere = replace(problem.atmosphere, wind=wind.rows(problem.site.azimuth))
    flight = fly_attitude_program(problem, nominal, atmosphere)
    case = _loads(problem, wind.name, flight, atmosphere, wind)
    return replace(case, located=_locate(problem, nominal, case, atmosphere))


@functools.cache
def _cross_function():
    """(alpha, air speed, cross wind) -> (total alpha, total air speed), a CasADi Function."""
    a, v, w = ca.SX.sym("a"), ca.SX.sym("v"), ca.SX.sym("w")
    return ca.Function("cross", [a, v, w], list(aero.with_cross_wind(a, v, w)))


def _loads(problem, name, flight, atmosphere, wind):
    """The loads series of one flight."""
    q_max = float(np.max(flight["dynamic_pressure"]))
    out = _series(problem, flight.time, flight.series, flight.phase, flight.phase_stages,
                  atmosphere, q_max)
    return CaseLoads(name, flight, out, wind)


def _series(problem, time, flown, phase, phase_stages, atmosphere, q_max):
    """The loads series (:data:`SERIES`) of samples at ``time`` (s) of a flight's series
    ``flown`` (by name, SI) in phases ``phase`` flown by stages ``phase_stages``;
    ``alpha_in_air`` where q exceeds AIRBORNE of ``q_max`` (Pa, the flight's)."""
    h = np.asarray(flown["altitude"])
    alpha, speed = np.asarray(flown["angle_of_attack"]), np.asarray(flown["air_speed"])
    q = np.asarray(flown["dynamic_pressure"])
    if model_class(problem.model).planar and atmosphere.wind:
        cross = np.asarray(atmosphere.wind_along_across(h, problem.site.azimuth)[1])
        a_t, v_t = (np.asarray(o).ravel() for o in _cross_function()(alpha, speed, cross))
        q = q * (v_t / np.maximum(speed, 1e-9)) ** 2
        alpha, speed = a_t, v_t
    thrust, m = np.asarray(flown["thrust"]), np.asarray(flown["m"])
    out = {k: np.full(len(h), np.nan) for k in SERIES}
    out.update(time=np.asarray(time), altitude=h, mach=np.asarray(flown["mach"]),
               dynamic_pressure=q, alpha=alpha, q_alpha=q * alpha, thrust=thrust,
               air_speed=speed)
    # alpha where the air loads the vehicle (on the pad a surface wind meets it at 90 deg)
    out["alpha_in_air"] = np.where(q > AIRBORNE * q_max, alpha, 0.0)
    for i, stage in enumerate(phase_stages):
        f = moment_function(problem, stage)
        idx = np.flatnonzero(phase == i)
        if f is None or not idx.size:
            continue
        res = f(q[idx], out["mach"][idx], alpha[idx], speed[idx], thrust[idx], m[idx])
        r = {n: np.asarray(v).ravel() for n, v in zip(f.name_out(), res, strict=True)}
        for key in ("static_margin", "M_alpha", "M_alpha_dot", "M_delta", "inertia"):
            out[key][idx] = r[key]
        out["trim"][idx] = trim_angle(r["trim_ratio"])
        out["normal_load_factor"][idx] = np.abs(r["normal_force"]) / (m[idx] * problem.earth.g0)
    return out


def _largest(values):
    """Index of the largest |value| (NaN left out), None when none is finite."""
    v = np.abs(np.asarray(values, dtype=float))
    return int(np.nanargmax(v)) if np.any(np.isfinite(v)) else None


def _point(series, phase, k):
    """Every series at sample ``k`` as floats, and its ``phase`` (an int, or the phase of
    each sample)."""
    return {**{key: float(v[k]) for key, v in series.items()},
            "phase": int(phase if np.ndim(phase) == 0 else phase[k])}


def _candidates(values, phase):
    """Samples to locate a peak of |values| around: local maxima within a phase, within
    PEAK_MARGIN of the largest, the largest first (at most PEAK_CANDIDATES)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = np.where(np.isfinite(v), v, -np.inf)
    same_before = np.r_[False, phase[1:] == phase[:-1]]
    same_after = np.r_[phase[:-1] == phase[1:], False]
    before = np.where(same_before, np.r_[-np.inf, v[:-1]], -np.inf)
    after = np.where(same_after, np.r_[v[1:], -np.inf], -np.inf)
    top = np.max(v)
    local = np.flatnonzero((v >= before) & (v >= after) & (v >= (1.0 - PEAK_MARGIN) * top)
                           & np.isfinite(v))
    return local[np.argsort(-v[local], kind="stable")][:PEAK_CANDIDATES]


def _locate(problem, nominal, case, atmosphere):
    """The peaks (:data:`PEAKS`) of a wind case located between its samples:
    ``{key: (time, |value|, point)}``.

    Around each candidate sample (:func:`_candidates`) the flight is flown again from the
    sample before it to the sample after it (within the phase) on a sub-grid of N_GRID
    points (:func:`_sub_grids`), then around that sub-grid's largest value again, until the
    sub-grid's spacing is at most PEAK_TIME_TOL (:func:`_refine`). The peak is the largest
    value found, samples included (a located peak is never below the sampled one).
    """
    s, phase = case.series, np.asarray(case.flight.phase)
    fly = _sub_grids(problem, nominal, case, atmosphere)
    located = {}
    for key in PEAKS:
        k0 = _largest(s[key])
        if k0 is None:
            continue
        best = (float(s["time"][k0]), float(abs(s[key][k0])), _point(s, phase, k0))
        for k in _candidates(s[key], phase):
            best = max(best, _refine(case, key, k, fly), key=lambda peak: peak[1])
            if math.isinf(best[1]):
                break
        located[key] = best
    return located


def _sub_grids(problem, nominal, case, atmosphere):
    """``fly(k, start, duration) -> (time, series, loads)``: the wind case flown again from
    its sample ``k`` (or ``start``, see :func:`ascent_opt.simulation.windcases.refly`) for
    ``duration`` s on N_GRID points, by the same model, law and integrator, and its loads
    evaluated by the same moment Functions (each sub-grid flown once)."""
    flight = case.flight
    phase, time = np.asarray(flight.phase), np.asarray(flight.time)
    q_max = float(np.max(flight["dynamic_pressure"]))  # the flight's, for alpha_in_air
    flown = {}

    def fly(k, start, duration):
        key = (int(phase[k]), float(time[k] if start is None else start[0]), duration)
        if key not in flown:
            ts, series = refly(problem, nominal, flight, atmosphere, k, duration, start)
            stage = flight.phase_stages[int(phase[k])]
            loads = _series(problem, ts, series, np.zeros(len(ts), dtype=int), (stage,),
                            atmosphere, q_max)
            flown[key] = (ts, series, loads)
        return flown[key]

    return fly


def _refine(case, key, k, fly):
    """``(time, |value|, point)`` of the largest |series ``key``| on sub-grids around
    sample ``k`` of ``case``, each around the last one's largest value, down to a spacing
    of PEAK_TIME_TOL; an engine that cannot trim somewhere on a sub-grid makes the trim
    peak inf."""
    phase, time = np.asarray(case.flight.phase), np.asarray(case.series["time"])
    lo = k - 1 if k > 0 and phase[k - 1] == phase[k] else k
    hi = k + 1 if k + 1 < len(time) and phase[k + 1] == phase[k] else k
    start, duration = None, float(time[hi] - time[lo])
    best = (math.nan, -math.inf, None)
    while duration > 0:
        ts, series, loads = fly(lo, start, duration)
        v = np.abs(loads[key])
        if key == "trim" and np.any(np.isnan(v) & np.isfinite(loads["M_alpha"])):
            return float(ts[0]), math.inf, _point(loads, phase[k], 0)
        j = _largest(v)
        if j is None:
            break
        if v[j] > best[1]:
            best = (float(ts[j]), float(v[j]), _point(loads, phase[k], j))
        if ts[1] - ts[0] <= PEAK_TIME_TOL:
            break
        a, b = max(j - 1, 0), min(j + 1, len(ts) - 1)
        start, duration = (float(ts[a]), series, a), float(ts[b] - ts[a])
    return best


def _instant(case, k):
    return _instant_at(_point(case.series, case.flight.phase, k))


def _instant_at(point):
    return Instant(point["time"], point["M_alpha"], point["M_alpha_dot"], point["M_delta"],
                   point["inertia"])


def _worst_instant(case):
    """The coefficients where ``case`` meets its largest q alpha under thrust of a stage
    with airframe data: its located peak, else its largest such sample."""
    at = case.at_peak("q_alpha")
    if at is not None and at["M_delta"] < 0:  # NaN (no airframe data) compares False
        return _instant_at(at)
    return _instant(case, int(np.nanargmax(np.where(case.steered, np.abs(case["q_alpha"]),
                                                    np.nan))))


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
    _, trim = case.peak("trim")
    at = case.at_peak("trim") if math.isfinite(trim) else None
    if at is None:  # untrimmable: the first sample with airframe data
        at = _point(case.series, case.flight.phase, int(np.argmax(case.with_airframe)))
    stage = case.flight.phase_stages[at["phase"]]
    af = problem.vehicle.stages[stage].airframe
    ratio = math.sin(trim) if math.isfinite(trim) and case.trimmable else 1.0
    shortfall = min(ratio / max(1.0 - af.thrust_dispersion, 1e-9), 1.0)
    arm = -at["M_delta"] / at["thrust"]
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
