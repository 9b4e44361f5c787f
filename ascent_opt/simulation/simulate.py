"""Forward simulation of an ascent from the model Functions in :mod:`ascent_opt.models.dynamics`.

A flight is a sequence of segments (vertical rise, pitch-over, gravity turn,
coast) integrated by CVODES in normalized time, each ending at its duration or
at the first event (pitch-over speed, target altitude, ground impact). Events
are found on the output grid, then located to 1e-10 of the grid spacing by an
Illinois (safeguarded secant) iteration on the step from the last grid point.

The lift-off singularity of gamma' = -g cos(gamma)/V is avoided by design: the
vertical rise holds gamma at 90 deg (model parameter ``vertical = 1``) until
the pitch-over speed, and the model's 1/V is regularized so it is finite anyway.

A flight that does not end as planned (ground impact, no lift-off, stop altitude not
reached, integrator failure, time that does not advance) is returned with
``success = False`` and the reason in ``message``; see :func:`simulate`. Ctrl-C during an
integration stops CVODES at once and raises KeyboardInterrupt (it is no failed flight).
"""

import math
import re
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from ..interrupt import interruptible
from ..models import dynamics
from ..models.binding import (
    budget_start,
    initial_state,
    model_for,
    pitch_over,
    stage_parameters,
    state_scale,
)
from ..models.signals import names
from ..problem import Guidance, Problem, require_problem
from .losses import LOSS_SERIES, LossBudget
from .trajectory import Event, Trajectory

N_GRID = 201  # output points per segment
CONTROL_SAMPLES = 4  # samples per control-node interval when re-flying optimal controls
TOL = 1e-9  # CVODES relative and absolute tolerance (states scaled to order one)
MASS_RISE_TOL = 1e-6  # a mass rise between samples above this fraction of m0: impossible


# ---------------------------------------------------------------- steering laws

#: Number of law parameters w (w[0] is the throttle, except for "controls").
LAW_SIZES = {"along": 1, "vertical": 1, "pitch_rate": 4, "pitch_table": 1}


def _law_size(model, kind, table):
    if kind in ("controls", "attitude"):
        return 2 + model.nu * len(table)
    return LAW_SIZES[kind]


@dataclass(frozen=True)
class _Integrators:
    grid: ca.Function  # normalized time [0, 1], output at N_GRID points
    step: ca.Function  # normalized time [0, 1], end point only
    evaluate: ca.Function  # (t, x, w, p) -> (u, every model output stacked)
    output_names: tuple


@lru_cache(maxsize=64)
def integrators(model, kind, table=()):
    """CVODES integrators of ``x' = f(t, x, law(t, x, w), p)`` plus the loss quadratures.

    Parameters of the integrators: ``[t0, dt, scale (nx), p, w]``; the state is
    ``z = x / scale`` and time ``t = t0 + tau dt`` with tau in [0, 1]. Adams
    steps with functional iteration: the flight is not stiff, so no Jacobian is needed.
    """
    nx, npar, nw = model.nx, len(model.parameters), _law_size(model, kind, table)
    tau, t0, dt = ca.SX.sym("tau"), ca.SX.sym("t0"), ca.SX.sym("dt")
    z, s = ca.SX.sym("z", nx), ca.SX.sym("s", nx)
    p, w = ca.SX.sym("p", npar), ca.SX.sym("w", nw)
    t, x = t0 + tau * dt, s * z
    res = model.f(t=t, x=x, u=model.steering_law(kind, t, x, w, table), p=p)
    dae = {
        "t": tau,
        "x": z,
        "p": ca.vertcat(t0, dt, s, p, w),
        "ode": dt * res["xdot"] / s,
        "quad": dt * ca.vertcat(*[res[n] for n in dynamics.LOSS_RATES]),
    }
    grid, step = grid_and_step(dae)
    ts, xs = ca.SX.sym("t"), ca.SX.sym("x", nx)
    u = model.steering_law(kind, ts, xs, w, table)
    out = model.f(t=ts, x=xs, u=u, p=p)
    out_names = tuple(n for n in model.f.name_out() if n != "xdot")
    stacked = ca.vertcat(*[out[n] for n in out_names])
    evaluate = ca.Function("evaluate", [ts, xs, w, p], [u, stacked])
    return _Integrators(grid, step, evaluate, out_names)


#: CVODES settings of every flight. A failing integration raises a RuntimeError naming
#: the CVODES flag; without the last two options it first prints every CVODES warning and
#: every Inf/NaN right-hand side (142 710 stderr lines for a vehicle with no thrust).
CVODES_OPTIONS = {"abstol": TOL, "reltol": TOL, "max_num_steps": 200000,
                  "linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional",
                  "quad_err_con": True, "disable_internal_warnings": True,
                  "show_eval_warnings": False}


def grid_and_step(dae):
    """The two CVODES integrators of ``dae`` (normalized time tau in [0, 1]) that fly a
    segment: ``grid``, output at N_GRID points, and ``step``, the end point only."""
    return (ca.integrator("grid", "cvodes", dae, 0.0, np.linspace(0, 1, N_GRID), CVODES_OPTIONS),
            ca.integrator("step", "cvodes", dae, 0.0, 1.0, CVODES_OPTIONS))


# ---------------------------------------------------------------- flying


class SimulationError(RuntimeError):
    """A flight that cannot go on; ``event`` names why (``integrator_failure``, ...).

    The message is one line, e.g. ``integrator failed in phase coast at t = 412.0 s:
    CV_TOO_MUCH_WORK``. :func:`fly_controls` raises it; :func:`simulate` never does: it
    returns the flight so far as an unsuccessful :class:`Trajectory` with this message.
    """

    def __init__(self, message, event="integrator_failure"):
        super().__init__(message)
        self.event = event

    @property
    def message(self):
        """The failure in one line (what happened, when)."""
        return str(self)


def _cvodes_flag(error):
    """The CVODES return flag (``CV_TOO_MUCH_WORK``, ...) named in a CasADi error."""
    found = re.findall(r"\b(CV_[A-Z_]+)\b", str(error))
    return found[-1] if found else str(error).strip().splitlines()[-1]


@dataclass(frozen=True)
class _Stop:
    """A terminal or segment-ending condition: ``direction * (output - level)`` crosses 0 upward."""

    name: str
    output: str
    level: float
    direction: int = 1


@dataclass
class Flight:
    """What has been flown so far: segments are flown onto it (:meth:`segment`), and
    :func:`trajectory_of` makes the Trajectory (also used by
    :mod:`ascent_opt.simulation.reflight`)."""

    problem: Problem
    t: float
    x: np.ndarray
    loss: np.ndarray = field(default_factory=lambda: np.zeros(len(LOSS_SERIES)))
    chunks: list = field(default_factory=list)
    events: list = field(default_factory=list)
    phase_names: list = field(default_factory=list)
    phase_stages: list = field(default_factory=list)

    def segment(self, name, stage, kind, w, duration, vertical=False, stops=(), table=(),
                horizon=None, failure=None):
        """Fly one segment; return the name of the stop that ended it, or None.

        ``horizon`` (s) integrates in pieces of at most that length, so a stop expected
        early (the pitch-over speed) does not cost an integration over the whole burn.
        A failing integration or a negative ``duration`` (and a given ``failure``) keeps
        what was flown (at least the current state, as one sample), adds the failure's
        event and raises it as a :class:`SimulationError`.
        """
        problem = self.problem
        model = model_for(problem, stage)
        integ = integrators(model, kind, table)
        p = stage_parameters(problem, stage, vertical)
        scale = state_scale(problem)
        w = np.atleast_1d(np.asarray(w, dtype=float))
        iout = {n: i for i, n in enumerate(integ.output_names)}

        nu = len(model.controls)

        def answer(request):
            what, *args = request
            if what == "evaluate":  # the controls, then every output
                u, out = integ.evaluate(np.atleast_2d(args[0]), args[1], w, p)
                return np.vstack([np.asarray(u), np.asarray(out)])
            t0, x0, dt = args
            fn = integ.grid if what == "grid" else integ.step
            try:
                with interruptible():  # Ctrl-C: KeyboardInterrupt, not a failed integration
                    sol = fn(x0=x0 / scale, p=np.concatenate([[t0, dt], scale, p, w]))
            except RuntimeError as e:
                raise SimulationError(
                    f"integrator failed in phase {name} at t = {t0:.1f} s: {_cvodes_flag(e)}"
                ) from None
            return np.asarray(sol["xf"]) * scale[:, None], np.asarray(sol["qf"])

        flown = []
        if failure is None and duration < 0:
            failure = SimulationError(
                f"time does not advance: phase {name} would last {duration:.1f} s from "
                f"t = {self.t:.1f} s", "time_not_advancing")
        hit = None
        if failure is None:
            steps = segment_steps(self.t, self.x, duration, stops,
                                  [nu + iout[s.output] for s in stops], horizon, flown)
            try:
                request = next(steps)
                while True:
                    request = steps.send(answer(request))
            except StopIteration as done:
                hit = done.value
            except SimulationError as e:
                failure = e
        t, x, loss = segment_end(flown, self.t, self.x)
        pieces = [(ts, xs, ev[:nu], ev[nu:], losses) for ts, xs, ev, losses in flown]
        if not pieces:  # nothing flown: the state where the flight stops, as one sample
            ev = answer(("evaluate", [t], x[:, None]))
            pieces.append((np.array([t]), x[:, None], ev[:nu], ev[nu:], loss[:, None]))
        ts, xs, us, out, qs = (np.concatenate(a, axis=-1) for a in zip(*pieces, strict=True))
        series = {n: out[i] for i, n in enumerate(integ.output_names)}
        series.update({n: xs[i] for i, n in enumerate(names(model.states))})
        series.update({n: us[i] for i, n in enumerate(names(model.controls))})
        series.update({n: self.loss[i] + qs[i] for i, n in enumerate(LOSS_SERIES)})
        self.phase_names.append(name)
        self.phase_stages.append(int(stage))
        self.chunks.append((ts, series))
        self.t, self.x, self.loss = t, x, self.loss + loss
        if failure is not None:
            self.events.append(Event(failure.event, self.t))
            raise failure
        if hit is not None:
            self.events.append(Event(hit.name, self.t))
        return hit.name if hit is not None else None


def segment_steps(t, x, duration, stops=(), stop_rows=(), horizon=None, flown=None):
    """One segment's integration from time ``t`` (s) and state ``x`` (SI), as a generator
    of requests (:meth:`Flight.segment` answers them at once, the batch simulator gathers
    those of many flights):

    * ``("grid", t0, x0, dt)`` and ``("step", t0, x0, dt)``: integrate from ``t0`` for
      ``dt`` on the output grid or to the end only; answered by ``(xs, qs)``, the states
      (SI) and loss integrals there;
    * ``("evaluate", ts, xs)``: the outputs at those samples, answered by a 2-D array whose
      rows ``stop_rows`` are the outputs the ``stops`` watch.

    The segment lasts ``duration`` s, in pieces of at most ``horizon`` s, unless a stop is
    crossed first (found on the grid, located by :func:`locate_steps`). Each flown piece is
    appended to ``flown`` as it is flown, ``(ts, xs, outputs, losses)`` (losses from the
    segment's start; a piece starts where the last one ended), so a caller whose
    integration fails keeps what was flown; returns the stop that ended the segment, or
    None.
    """
    flown = [] if flown is None else flown

    def stop_values(out):
        return np.array([s.direction * (out[r] - s.level)
                         for s, r in zip(stops, stop_rows, strict=True)]).T

    hit, t_end = None, t + duration
    loss = np.zeros(len(LOSS_SERIES))
    while hit is None:
        dur = t_end - t if horizon is None else min(horizon, t_end - t)
        xs, qs = yield ("grid", t, x, dur)
        ts = t + np.linspace(0.0, 1.0, N_GRID) * dur
        out = yield ("evaluate", ts, xs)
        if stops and dur > 0:
            g = stop_values(out)
            crossed = np.argwhere((g[:-1] <= 0) & (g[1:] > 0))
            if g[0].max() > 0 and not flown:  # already past a stop: it happens at once
                hit = stops[int(np.argmax(g[0]))]
                ts, xs, qs, out = ts[:1], xs[:, :1], qs[:, :1], out[:, :1]
            elif crossed.size:
                k = int(crossed[:, 0].min())
                j = int(crossed[crossed[:, 0] == k][0, 1])
                hit = stops[j]
                locate = locate_steps(ts, g[:, j], k)
                try:
                    dt = next(locate)
                    while True:
                        xe, qe = yield ("step", ts[k], xs[:, k], dt)
                        oe = yield ("evaluate", [ts[k] + dt], xe)
                        dt = locate.send((stop_values(oe)[0, j], xe, qe))
                except StopIteration as done:
                    dt_hit, x_hit, q_hit = done.value
                ts = np.append(ts[: k + 1], ts[k] + dt_hit)
                xs = np.column_stack([xs[:, : k + 1], x_hit])
                qs = np.column_stack([qs[:, : k + 1], qs[:, k : k + 1] + q_hit])
                out_hit = yield ("evaluate", ts[-1:], xs[:, -1:])
                out = np.column_stack([out[:, : k + 1], out_hit])
        first = 1 if flown else 0  # a piece starts where the last one ended
        flown.append((ts[first:], xs[:, first:], out[:, first:], loss[:, None] + qs[:, first:]))
        t, x, loss = float(ts[-1]), xs[:, -1].copy(), loss + qs[:, -1]
        if t >= t_end - 1e-12 * max(1.0, abs(t_end)):
            break
    return hit


def segment_end(flown, t, x):
    """``(t, x, loss)`` where the pieces ``flown`` (of :func:`segment_steps`) end: the
    segment's start ``t``, ``x`` and no loss when nothing was flown."""
    if not flown:
        return t, x, np.zeros(len(LOSS_SERIES))
    ts, xs, _, losses = flown[-1]
    return float(ts[-1]), xs[:, -1].copy(), losses[:, -1].copy()


def locate_steps(ts, g, k, max_iter=30):
    """Time after ``ts[k]`` where g crosses zero upward in (ts[k], ts[k+1]], as a generator:
    it yields each step ``dt`` it needs evaluated and is sent back ``(g, x, q)`` there (an
    integration from ``ts[k]``, asked for by :func:`segment_steps`); it returns
    ``(dt, x, q)`` at the crossing.

    Starts from the cubic through the grid values around the crossing, then an
    Illinois (safeguarded secant) iteration; stops when |g| < 1e-11 of its change over the
    grid step.
    """
    h = ts[k + 1] - ts[k]
    lo, hi = max(k - 1, 0), min(k + 3, len(ts))
    a, ga, b, gb = 0.0, g[k], h, g[k + 1]
    xb = qb = None
    tol = 1e-11 * (gb - ga)
    if hi - lo >= 4:
        poly = np.polynomial.Polynomial.fit(ts[lo:hi] - ts[k], g[lo:hi], 3)
        roots = [r.real for r in poly.roots() if abs(r.imag) < 1e-12 and 0 < r.real <= h]
        c = min(roots) if roots else None
    else:
        c = None
    side = 0
    for _ in range(max_iter):
        if c is None or not a < c <= b:
            c = b - gb * (b - a) / (gb - ga) if gb != ga else 0.5 * (a + b)
            if not a < c < b:
                c = 0.5 * (a + b)
        gc, xc, qc = yield c
        if gc >= 0:
            b, gb, xb, qb = c, gc, xc, qc
            ga = ga * 0.5 if side == 1 else ga
            side = 1
        else:
            a, ga = c, gc
            gb = gb * 0.5 if side == -1 else gb
            side = -1
        if abs(gc) <= tol or b - a < 1e-12 * h:
            if gc < 0:  # land on the far side of the crossing
                continue
            break
        c = None
    if xb is None:
        gb, xb, qb = yield b
    return b, xb[:, -1], qb[:, -1:]


def simulate(problem: Problem, guidance: Guidance | None = None) -> Trajectory:
    """Fly ``problem`` open loop with its guidance program (or ``guidance``).

    Each stage burns at the guidance throttle to depletion, drops its dry mass and
    coasts for ``coast_after``; stage 1 starts with the vertical rise and pitch
    program. The flight stops early at ``problem.stop_altitude`` or ground impact.

    Returns
    -------
    Trajectory
        Always a trajectory, never an exception for a flight that goes wrong: ``success``
        is True only for a flight that ends as planned, at burn-out of the last stage
        (message ``burn-out``) or, when ``problem.stop_altitude`` is set, on reaching it
        (``reached stop altitude``). Otherwise ``success`` is False, the trajectory holds
        what was flown (at least the initial state) and the last of ``events`` names
        what happened, as does ``message``:

        - ``ground_impact``: "ground impact at t = 146.2 s";
        - ``no_liftoff``, detected at t = 0 before integrating, for a vehicle at rest on
          the ground whose thrust at the guidance throttle is below its weight:
          "cannot leave the pad: thrust-to-weight 0.95 < 1 at guidance throttle 0.8";
        - ``burnout`` with ``stop_altitude`` set and not reached: "burn-out at
          t = 168.8 s at h = 189.1 km, below stop_altitude = 250.0 km";
        - ``integrator_failure``: "integrator failed in phase vertical_rise at
          t = 12.0 s: CV_TOO_MUCH_WORK", t being where the failing integration started
          (the end of what was flown); CVODES's own warnings are silenced;
        - ``time_not_advancing``: no phase has a positive duration, or one would be
          negative (the flight stops before it rather than run time backwards);
        - ``time_reversal``, ``mass_rise``: the flight is impossible (a guard).
    """
    require_problem(problem)
    if guidance is not None:  # the flight is the problem's with this guidance, throughout
        problem = problem.replace(guidance=guidance)
    g = problem.guidance
    fl = Flight(problem, 0.0, initial_state(problem))
    stops = terminal_stops(problem)
    pad = ("vertical" if g.program == "vertical" else model_for(problem).rise_law, g.throttle)
    try:
        tw = liftoff_thrust_to_weight(problem, g.throttle)
        if tw is not None and not tw >= 1.0:
            fl.segment("pad", 0, *pad, 0.0, True, failure=SimulationError(
                f"cannot leave the pad: thrust-to-weight {tw:.3g} < 1 at guidance throttle "
                f"{g.throttle:g}", "no_liftoff"))
        ended = fly_each(fl, fly_stages(fl, g, stops))
        if not fl.chunks:
            fl.segment("pad", 0, *pad, 0.0, True, failure=SimulationError(
                "time does not advance: no phase has a positive duration",
                "time_not_advancing"))
    except SimulationError as failure:
        return trajectory_of(fl, False, failure.message, check=False)
    return trajectory_of(fl, *outcome(problem, ended, fl.t, fl.chunks[-1][1]["altitude"][-1]))


def terminal_stops(problem):
    """The stops that end a flight: the stop altitude (when set), then ground impact."""
    stops = (_Stop("ground_impact", "altitude", 0.0, -1),)
    if problem.stop_altitude is not None:
        stops = (_Stop("stop_altitude", "altitude", problem.stop_altitude, 1),) + stops
    return stops


def segment(*args, **kwargs):
    """A request to fly one segment (the arguments of :meth:`Flight.segment`), which the
    stage logic yields and is sent back the name of the stop that ended it, or None."""
    return args, kwargs


def fly_each(fl, steps):
    """Run the stage logic ``steps`` (a generator of :func:`segment` requests), flying
    each request at once on ``fl``; its return value."""
    try:
        args, kwargs = next(steps)
        while True:
            args, kwargs = steps.send(fl.segment(*args, **kwargs))
    except StopIteration as done:
        return done.value


def fly_stages(fl, g, stops):
    """Every stage's burn (and coast after it), as a generator of :func:`segment` requests
    (the simulator flies them one by one, the batch simulator gathers those of many
    flights); returns the stop that ended the flight, or None at burn-out of the last
    stage. ``fl`` has the flight's ``problem``, time ``t``, state ``x`` and ``events``."""
    problem = fl.problem
    nstage = len(problem.vehicle.stages)
    ended = None
    for k, stage in enumerate(problem.vehicle.stages):
        burn = stage.burn_time(problem.earth.g0) / max(g.throttle, 1e-12)
        t_out = fl.t + burn
        if k == 0:
            ended = yield from _first_stage_turn(fl, g, stops, t_out)
        if ended is None and t_out > fl.t:
            ended = yield segment("gravity_turn" if g.program != "vertical" else "vertical",
                                  k, "along" if g.program != "vertical" else "vertical",
                                  g.throttle, t_out - fl.t, vertical=g.program == "vertical",
                                  stops=stops)
        if ended is not None:
            break
        fl.events.append(Event("burnout", fl.t))
        if k < nstage - 1:
            fl.x[-1] -= problem.vehicle.dropped_after(k)
            fl.events.append(Event("staging", fl.t))
            if stage.coast_after > 0:
                ended = yield segment("coast", k + 1, "along", 0.0, stage.coast_after,
                                      vertical=g.program == "vertical", stops=stops)
                if ended is not None:
                    break
    return ended


def outcome(problem, ended, t, altitude):
    """``(success, message)`` of a flight of ``problem`` ended at time ``t`` (s) and
    ``altitude`` (m) by stop ``ended`` (None: burn-out)."""
    stop = problem.stop_altitude
    if ended == "ground_impact":
        return False, f"ground impact at t = {t:.1f} s"
    if ended == "stop_altitude":
        return True, "reached stop altitude"
    if stop is not None:
        return False, (f"burn-out at t = {t:.1f} s at h = {float(altitude) / 1e3:.1f} km, "
                       f"below stop_altitude = {stop / 1e3:.1f} km")
    return True, "burn-out"


def liftoff_thrust_to_weight(problem: Problem, throttle: float) -> float | None:
    """Thrust-to-weight ratio T / (m0 g) at t = 0 at ``throttle``, or None when the flight
    does not start at rest on the ground (flat model: ``initial`` speed or altitude > 0).

    T is the model's thrust at the initial altitude (back-pressure included) and g the
    model's gravity there (flat: the body's surface_gravity or mu / (R + h)^2; round: the
    radial component of the inverse-square (+ J2) gravity). Below 1 the vehicle cannot leave
    the pad.
    """
    model = model_for(problem)
    if not model.starts_at_rest(problem):
        return None
    x, u = model.vertical_state(model.initial_state(problem))
    p = stage_parameters(problem, 0, vertical=True)
    no_aero = p.copy()
    no_aero[names(model.parameters).index("reference_area")] = 0.0
    xdot = np.asarray(model.f(t=0.0, x=x, u=u, p=no_aero)["xdot"]).ravel()  # gravity alone
    g = -model.up_component(xdot, x)
    u[model.control_index("throttle")] = throttle
    thrust = float(model.f(t=0.0, x=x, u=u, p=p)["thrust"])
    return float(thrust / (x[model.index("m")] * g))


def _first_stage_turn(fl, g, stops, t_out):
    """Vertical rise and pitch program of stage 1 (:func:`segment` requests, as
    :func:`fly_stages`); returns a stop name or None."""
    problem = fl.problem
    model = model_for(problem)
    # a flight from the pad rises vertically first, whatever the wind makes of its
    # air-relative flight-path angle there (0 deg in a surface wind); one that starts
    # flying does if it starts vertical
    upright = model.starts_at_rest(problem) or model.flight_path_angle_deg(fl.x) >= 89.999
    if g.program == "vertical" or not upright:
        return None
    kind = model.rise_law
    if g.program == "pitch_table":
        rise_end = min(g.pitch_table[0][0], t_out)
        ended = yield segment("vertical_rise", 0, kind, g.throttle, rise_end, True, stops)
        if ended is None and t_out > fl.t:
            end = min(g.pitch_table[-1][0], t_out)
            ended = yield segment("pitch_program", 0, "pitch_table", g.throttle, end - fl.t,
                                  stops=stops, table=g.pitch_table)
        return ended
    rise = stops + (_Stop("pitchover", "air_speed", g.pitchover_speed, 1),)
    ended = yield segment("vertical_rise", 0, kind, g.throttle, t_out - fl.t, True, rise,
                          horizon=_rise_time_estimate(problem, fl.x, g))
    if ended != "pitchover":
        return ended
    if g.program == "gravity_turn":
        fl.x = pitch_over(problem, fl.x, g.pitchover_angle)
        return None
    w = [g.throttle, math.pi / 2, math.radians(g.pitch_rate), fl.t]
    dur = min(g.pitch_duration, t_out - fl.t)
    return (yield segment("pitch_over", 0, "pitch_rate", w, dur, stops=stops))


def _rise_time_estimate(problem, x, g):
    """Three times the time to reach the pitch-over speed at the lift-off acceleration (s)."""
    s = problem.vehicle.stages[0]
    thrust = s.thrust_vac if s.thrust_sl is None else s.thrust_sl
    acc = g.throttle * thrust / x[-1] - problem.earth.surface_gravity
    speed = model_for(problem).air_speed(x)
    need = max(g.pitchover_speed - speed, 1e-3)
    return 3.0 * need / max(acc, 1e-2 * problem.earth.surface_gravity)


def trajectory_of(fl, success, message, check=True):
    """The Trajectory of what ``fl`` has flown, ``success`` and ``message`` as given unless
    ``check`` finds the flight impossible: time that runs backwards or does not advance,
    or a mass that rises (by more than 1e-6 of the lift-off mass); that is then the
    message, an event, and not a success."""
    ts = np.concatenate([c[0] for c in fl.chunks])
    keys = fl.chunks[0][1].keys()
    series = {k: np.concatenate([c[1][k] for c in fl.chunks]) for k in keys}
    phase = np.concatenate([np.full(len(c[0]), i) for i, c in enumerate(fl.chunks)])
    problem = fl.problem
    speed = series[model_for(problem).speed_series]
    v0_rel, rotation = budget_start(problem)
    loss = fl.loss
    budget = LossBudget(
        ideal=float(loss[0]),
        gravity=float(loss[1]),
        drag=float(loss[2]),
        steering=float(loss[3] + _kick_speed_change(fl, speed)),
        rotation=rotation,
        achieved=float(speed[-1] - v0_rel),
    )
    if check:
        found = _impossible(ts, series["m"])
        if found is not None:
            event, t, message = found
            success = False
            fl.events.append(Event(event, t))
    return Trajectory(problem.model, ts, series, phase, tuple(fl.phase_names), tuple(fl.events),
                      budget, success, message, tuple(fl.phase_stages))


def _impossible(ts, m):
    """``(event, time, message)`` of what makes a flight impossible, or None."""
    back = np.flatnonzero(np.diff(ts) < 0)
    if back.size or ts[-1] < 0:
        k = int(back[0]) if back.size else len(ts) - 1
        return ("time_reversal", float(ts[k]),
                f"impossible flight: time runs backwards at t = {ts[k]:.1f} s "
                f"(final time {ts[-1]:.1f} s)")
    if not ts[-1] > ts[0]:
        return ("time_not_advancing", float(ts[-1]),
                f"time does not advance: no phase has a positive duration (the flight ends at "
                f"t = {ts[-1]:.1f} s)")
    rise = np.flatnonzero(np.diff(m) > MASS_RISE_TOL * m[0])
    if rise.size:
        k = int(rise[0])
        return ("mass_rise", float(ts[k]),
                f"impossible flight: the mass rises at t = {ts[k]:.1f} s "
                f"(by {m[k + 1] - m[k]:.3g} kg)")
    return None


def _kick_speed_change(fl, speed):
    """Inertial speed lost at instantaneous kicks (round model), counted as steering loss."""
    ends = np.cumsum([len(c[0]) for c in fl.chunks])
    jumps = [speed[e - 1] - speed[e] for e in ends[:-1]]
    return float(np.sum(jumps)) if model_for(fl.problem).kick_costs_speed else 0.0
