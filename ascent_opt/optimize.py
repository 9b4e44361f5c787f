"""Optimal ascent by direct collocation of the model Functions, solved by IPOPT.

The problem (:class:`~ascent_opt.problem.Problem`) says *what*; a transcription
(:class:`~ascent_opt.transcription.HermiteSimpson` or
:class:`~ascent_opt.transcription.Radau`) says *how*. The phases follow the
flight: an optional vertical rise ending at the pitch-over speed V_po (a
static parameter), the pitch-over kick delta (static parameter, gravity-turn
mode), one burn per stage (the last one ending on the target), coasts between
stages. Within a phase the decision variables are the states at the nodes (a
vertical phase holds gamma, and range when flying straight up, as constants), the
throttle (when the stage can throttle) and, in free steering, the thrust angle.

Every quantity IPOPT sees is scaled to order one here, from physical
references and the simulated initial guess; the user never sees a scale.
"""

import contextlib
import math
import os
import re
import signal
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from . import points, reflight
from . import simulate as sim
from .dynamics import LOSS_RATES
from .earth import launch_azimuth
from .pathlimits import active
from .phases import PhasePlan, plan_phases
from .problem import STEERING, Problem, parse_objective
from .refine import refine_until_verified, solution_trajectory
from .signals import names
from .solution import PhaseResult, Solution, SolveError
from .targets import final_conditions
from .transcription import HermiteSimpson, Radau, Transcription, Trapezoidal
from .validation import ProblemError
from .verify import Verdict, failed, verify

#: IPOPT defaults. The adaptive barrier update takes 17-33 iterations on the bundled
#: problems where the monotone one takes 21-108, depending on the initial guess.
DEFAULT_IPOPT = {"tol": 1e-8, "max_iter": 3000, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}


# ---------------------------------------------------------------- NLP assembly


class _Vars:
    """Decision variables (MX), scaled: physical = scale * z (internal)."""

    def __init__(self):
        self.z, self.lb, self.ub, self.x0, self.s = [], [], [], [], []

    def add(self, shape, lb, ub, x0, scale):
        """New variables of ``shape``; bounds, guess and scale broadcast to it."""
        n = int(np.prod(shape))
        z = ca.MX.sym(f"z{len(self.z)}", *shape)
        scale = _fit(scale, shape)
        for arr, val in ((self.lb, lb), (self.ub, ub), (self.x0, x0)):
            arr.append((_fit(val, shape) / scale).ravel(order="F"))
        self.z.append(ca.vec(z))
        self.s.append(scale.ravel(order="F"))
        return ca.DM(scale) * z if n > 1 else float(scale.ravel()[0]) * z

    def vector(self):
        return (ca.vertcat(*self.z), np.concatenate(self.lb), np.concatenate(self.ub),
                np.concatenate(self.x0))


def _fit(value, shape):
    """``value`` broadcast to ``shape`` (numpy rules: per-row values come as a column)."""
    return np.broadcast_to(np.asarray(value, dtype=float), shape)


class _Cons:
    """Constraints with bounds and a name per block, for diagnosis (internal)."""

    def __init__(self):
        self.g, self.lb, self.ub, self.blocks = [], [], [], []
        self.n = 0

    def add(self, name, expr, lb, ub, scale=1.0, times=None, unit=""):
        expr = ca.vec(expr)
        n = expr.numel()
        self.g.append(expr)
        self.lb.append(np.broadcast_to(np.asarray(lb, float), (n,)).copy())
        self.ub.append(np.broadcast_to(np.asarray(ub, float), (n,)).copy())
        self.blocks.append((name, slice(self.n, self.n + n), scale, times, unit))
        self.n += n


@dataclass
class _Built:
    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    x0: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    cons: _Cons
    extract: ca.Function
    extract_names: list
    obj_scale: float
    obj_sign: float
    defect_blocks: list  # (phase index, slice into g, state scale, collocated state rows)
    weights: list  # per phase: quadrature weights of the points over tau in [0, 1]
    slacks: list = field(default_factory=list)  # elastic builds only


def _guess(problem, plan, steering, traj=None):
    """A trajectory cut into the phases of ``plan``: ``(traj, [(t, indices)], t_pitchover)``.

    By default the trajectory is the problem's gravity turn, simulated.
    """
    if traj is None:
        traj = _guess_flight(problem, plan, steering)
    return _cut(traj, plan)


def _guess_flight(problem, plan, steering):
    g = problem.guidance
    program = "vertical" if steering == "vertical" else "gravity_turn"
    speed = g.pitchover_speed
    if not any(p.ends_at_pitchover for p in plan):
        speed = problem.initial.speed  # no rise phase: turn at once
    lo, hi = problem.pitchover_speed_bounds
    if any(p.ends_at_pitchover for p in plan):
        speed = min(max(speed, lo, problem.initial.speed + 1e-3), hi)
    if not sim.model_for(problem).gravity_turn:  # the NLP has no rise: the guess has one
        speed = g.pitchover_speed
    if problem.target.inclination is not None:  # fly the guess toward the target plane
        az = launch_azimuth(problem.site.latitude, problem.target.inclination)
        problem = problem.replace(site=replace(problem.site, azimuth=az))
    return sim.simulate(problem, replace(g, program=program, pitchover_speed=speed))


def _cut(traj, plan):
    t_po = traj.event_time("pitchover")
    burnouts = [e.time for e in traj.events if e.name == "burnout"]
    out, t = [], 0.0
    for ph in plan:
        if ph.ends_at_pitchover:
            t1 = t_po if t_po is not None else 1.0
        elif ph.ends_at:
            t1 = _first_time(traj, *ph.ends_at)
        elif ph.coast:
            t1 = t + ph.duration
        else:
            t1 = burnouts[ph.stage] if ph.stage < len(burnouts) else traj.time[-1]
        t1 = max(t1, t + 1e-3 * max(traj.time[-1], 1e-9))
        out.append(_window(traj, t, t1))
        t = t1
    return traj, out, t_po


def _first_time(traj, kind, value):
    """First time the flown ``traj`` reaches a speed or an altitude (its end if never)."""
    series = traj[traj_speed(traj)] if kind == "speed" else traj["altitude"]
    k = np.flatnonzero(np.asarray(series) >= value)
    return float(traj.time[k[0]]) if k.size else float(traj.time[-1])


def traj_speed(traj):
    """The name of a Trajectory's speed series."""
    return "speed" if "speed" in traj.series else "V"


def _window(traj, t0, t1):
    """Times and state arrays of ``traj`` restricted to [t0, t1] (a guess for one phase)."""
    ts = traj.time
    lo = np.searchsorted(ts, t0, side="right") - 1  # after a jump (kick) at t0
    lo = max(lo, 0)
    hi = min(np.searchsorted(ts, t1, side="right"), len(ts))
    idx = np.arange(lo, max(hi, lo + 1))
    if len(idx) < 2:
        idx = np.array([max(len(ts) - 2, 0), len(ts) - 1])
    return ts[idx], idx


def _linear_tangent_parameters(V, plan, traj):
    """Decision variables ``(a, b)`` of the linear tangent law tan(theta) = a + b t (b in
    1/s), started from a straight-line fit of tan(theta) over the guess's burns (theta
    held below 89 deg, where the tangent is steep)."""
    burn = np.isin(traj.phase, [i for i, n in enumerate(traj.phase_names) if "rise" not in n])
    t = traj.time[burn] if burn.any() else traj.time
    theta = np.clip(traj["theta"][burn] if burn.any() else traj["theta"], -1.55, 1.55)
    b0, a0 = np.polyfit(t, np.tan(theta), 1) if len(t) > 1 else (0.0, np.tan(theta[0]))
    t_ref = max(float(traj.time[-1]), 1e-9)
    a = V.add((1,), -1e4, 1e4, a0, max(abs(a0), 1.0))
    b = V.add((1,), -1e4 / t_ref, 1e4 / t_ref, b0, max(abs(a0), 1.0) / t_ref)
    return a, b


def _controls(V, problem, model, ph, t_nodes, t_guess, u_guess):
    """Control matrix of a phase and its conditions ``[(name, expr)]``: decision variables
    where free, constants otherwise; the steering rows are the model's."""
    n = len(t_nodes)
    lo, hi = ph.throttle
    eta0 = np.clip(np.interp(t_nodes, t_guess, u_guess["throttle"]), lo, hi)
    eta = V.add((1, n), lo, hi, eta0, 1.0) if hi > lo else ca.DM.ones(1, n) * lo
    guess = {k: np.interp(t_nodes, t_guess, v) for k, v in u_guess.items()}
    steering, conditions = model.steering_controls(V.add, problem, ph, n, guess)
    return ca.vertcat(eta, steering), conditions


def default_method(problem):
    """Radau, 8 segments of degree 4 per phase, where the model's smooth phases favour
    high order (the round Earth); else Hermite-Simpson on 100 intervals."""
    return Radau(8, 4) if sim.model_for(problem).high_order else HermiteSimpson(100)


def per_phase(method, n):
    """One transcription per phase from one (shared) or a sequence of ``n``."""
    if isinstance(method, (list, tuple)):
        if len(method) != n:
            raise ValueError(f"{len(method)} transcriptions given for {n} phases")
        return tuple(method)
    return (method,) * n


def build(problem: Problem, method, steering=None, guess=None, elastic=False, objective=None):
    """Assemble the NLP (no solve). Returns the internal build and its plan.

    ``elastic=True`` gives every path limit and target a non-negative slack and
    minimizes the slacks instead: the least violation of an infeasible problem,
    read back by :func:`_diagnose` as named physical violations. ``objective`` is a
    callable of the final quantities (see :func:`solve`) replacing ``problem.objective``.
    The NLP is MX: the model at all points of a phase is one elementwise operation per
    instruction of the point function (:func:`ascent_opt.points.columnwise`), as in a
    hand-vectorized transcription, so derivatives are cheap to build and to evaluate.
    """
    steering = steering or problem.steering
    plan = plan_phases(problem, steering)
    methods = per_phase(method, len(plan))
    model = sim.model_for(problem, 0)
    nx = model.nx
    state_names = names(model.states)
    im = model.index("m")
    lim = problem.limits
    V, C = _Vars(), _Cons()
    needed = points.nlp_outputs(problem, plan, objective)
    slacks = []  # (name, slack expr, scale, times, unit, weight, block) of elastic constraints

    def limit(name, expr, lb, ub, scale=1.0, times=None, unit=""):
        """A path limit or target: hard, or elastic with one slack (its largest excess).

        Elastic targets cost 100 times more than path limits, so a least-violation
        solution reports the limit that cannot hold rather than a missed target.
        """
        if not elastic:
            C.add(name, expr, lb, ub, scale, times, unit)
            return
        expr = ca.vec(expr)
        s_up = V.add((1,), 0.0, np.inf, 0.0, 1.0) if np.isfinite(ub) else 0
        s_lo = V.add((1,), 0.0, np.inf, 0.0, 1.0) if np.isfinite(lb) and lb == ub else 0
        C.add(name, expr - s_up + s_lo, lb, ub, scale, times, unit)
        weight = 1.0 if times is not None else 100.0
        slacks.append((name, s_up + s_lo, scale, times, unit, weight, len(C.blocks) - 1))

    traj, guesses, t_po = guess if guess is not None else _guess(problem, plan, steering)
    phys = sim.state_scale(problem)
    scale = model.nlp_scale(problem, traj)
    t_total_guess = max(traj.time[-1], 1e-9)

    # static parameters (flat model): pitch-over speed and kick
    v_po = delta = None
    if any(p.ends_at_pitchover for p in plan):
        iV = model.index("V")
        lo, hi = problem.pitchover_speed_bounds
        lo = max(lo, problem.initial.speed + 1e-3)
        v0 = traj.sample("V", t_po) if t_po is not None else lo
        v_po = V.add((1,), lo, max(hi, lo), min(max(v0, lo), hi), scale[iV])
    if any(p.kick_after for p in plan):
        lo, hi = (math.radians(a) for a in problem.pitchover_angle_bounds)
        d0 = math.radians(problem.guidance.pitchover_angle)
        delta = V.add((1,), lo, hi, min(max(d0, lo), hi), 1.0)

    tangent = _linear_tangent_parameters(V, plan, traj) if any(p.law for p in plan) else None
    x_init = sim.initial_state(problem)
    t_start = 0.0
    prev_end, prev_free = None, []
    results_meta = []
    embedded = []  # per phase: the states at the points, held states filled in
    quad_terms = {k: 0 for k in LOSS_RATES}  # loss integrals, when the objective needs them
    defect_blocks = []
    dur_total = 0
    for i, ph in enumerate(plan):
        tr_t, idx = guesses[i]
        mdl = sim.model_for(problem, ph.stage)
        p = sim.stage_parameters(problem, ph.stage, ph.vertical)
        t_ref = max(tr_t[-1] - tr_t[0], 1e-3 * t_total_guess)
        if ph.duration is not None:
            T = ph.duration
        else:
            T = V.add((1,), 1e-4 * t_ref, problem.max_time, t_ref, t_ref)
        method = methods[i]
        tau_x, tau_u = method.state_tau, method.control_tau
        t_guess = tr_t[0] + tau_x * (tr_t[-1] - tr_t[0])
        xg = np.vstack([np.interp(t_guess, tr_t, traj[n][idx]) for n in state_names])
        lbx, ubx = model.state_bounds(problem, ph)
        held = model.held_states(problem, ph, x_init)
        free = [j for j in range(nx) if j not in held]
        X_free = V.add((len(free), len(tau_x)), lbx[free, None], ubx[free, None],
                       np.clip(xg[free], lbx[free, None], ubx[free, None]), scale[free, None])
        X = points.embed(X_free, free, held, nx)
        U, conditions = _controls(V, problem, model, ph, tr_t[0] + tau_u * (tr_t[-1] - tr_t[0]),
                                  tr_t, {n: traj[n][idx] for n in names(model.controls)})
        if ph.law == "linear_tangent":  # tan(theta) = a + b t at the control nodes
            a, b = tangent
            U = ca.vertcat(U[0, :], ca.atan(a + b * (t_start + ca.DM(tau_u).T * T)))
        for name, expr in conditions:
            C.add(f"{name} ({ph.name})", expr, 0.0, 0.0)
        t0_phase = t_start

        point = points.point_function(mdl, tuple(p), needed, tuple(sorted(held.items())))

        def evaluate(xs, us, _fn=point):
            res = points.columnwise(_fn, [xs, model.unit_controls(us)])
            return dict(zip(_fn.name_out(), res, strict=True))

        disc = method.discretize(X_free, U, T, evaluate)
        C.add(f"dynamics ({ph.name})", disc.defects / ca.DM(scale[free]), 0.0, 0.0)
        defect_blocks.append((i, C.blocks[-1][1], scale, free))
        t_pts = t0_phase + disc.points_tau * T
        for pl in active(lim):
            if ph.coast or not pl.nlp_row or (pl.steered_only and not ph.steer):
                continue
            value = pl.value(lim)
            limit(pl.label, disc.rates[pl.output] / value, -1.0 if pl.two_sided else -np.inf,
                  1.0, scale=value / pl.per_unit, times=t_pts, unit=pl.unit)
        if model.ground_constraint:
            C.add("altitude below the surface", disc.rates["altitude"] / phys[0], 0.0, np.inf,
                  scale=phys[0], times=t_pts, unit="m")
        if set(LOSS_RATES) <= set(needed):
            for k in quad_terms:
                quad_terms[k] = quad_terms[k] + T * ca.mtimes(disc.rates[k], ca.DM(disc.weights))
        # linkage
        x_first, x_last = X[:, 0], X[:, -1]
        if prev_end is None:
            C.add("initial state", (X_free[:, 0] - x_init[free]) / scale[free], 0.0, 0.0)
        else:
            prev_ph, prev_x = plan[i - 1], prev_end
            jump = ca.DM.zeros(nx)
            jump[im] = -prev_ph.drop_after
            link = x_first - prev_x - jump
            if prev_ph.kick_after:
                ig = model.index("gamma")
                link[ig] = x_first[ig] - (prev_x[ig] - delta)
            rows = [j for j in range(nx) if j in free or j in prev_free]  # not held on both
            C.add(f"continuity into {ph.name}", link[rows] / scale[rows], 0.0, 0.0)
        if ph.ends_at_pitchover:
            iV = model.index("V")
            C.add("pitch-over speed", (x_last[iV] - v_po) / scale[iV], 0.0, 0.0)
        if ph.ends_at:  # the tower cleared: a speed or an altitude reached
            kind, value = ph.ends_at
            reached = model.speed_altitude(x_last)[0 if kind == "speed" else 1]
            C.add(f"tower clearance ({kind})", (reached - value) / max(abs(value), 1.0), 0.0,
                  0.0)
        if ph.end_mass is not None:
            C.add(f"burn-out mass ({ph.name})", (x_last[im] - ph.end_mass) / scale[im], 0.0, 0.0)
        prev_end, prev_free = x_last, free
        results_meta.append((ph, X, U, T, disc, t0_phase))
        embedded.append(points.embed(disc.points_x, free, held, nx))
        t_start = t_start + T
        dur_total = dur_total + T

    limit("total time exceeds max_time", dur_total / problem.max_time, 0.0, 1.0,
          scale=problem.max_time, unit="s")
    x_end = prev_end
    conditions = final_conditions(problem, model, x_end, scale)
    for field_name, expr, ref, unit in (("final_time", dur_total, t_total_guess, "s"),
                                        ("final_mass", x_end[im], scale[im], "kg")):
        value = getattr(problem.target, field_name)
        if value is not None:
            lo, hi = (value, value) if np.isscalar(value) else value
            conditions.append((f"{field_name.replace('_', ' ')} misses target.{field_name}",
                               expr, lo, hi, ref, unit))
    for name, expr, lo, hi, ref, unit in conditions:
        limit(name, expr / ref, lo / ref, hi / ref, scale=ref, unit=unit)
    end_speed, end_altitude = model.speed_altitude(x_end)

    losses = quad_terms["gravity_loss_rate"] + quad_terms["drag_loss_rate"] + \
        quad_terms["steering_loss_rate"]
    final = {n: x_end[model.index(n)] for n in state_names}
    final.update(final_time=dur_total, total_loss=losses, ideal=quad_terms["ideal_rate"],
                 gravity_loss=quad_terms["gravity_loss_rate"],
                 drag_loss=quad_terms["drag_loss_rate"],
                 steering_loss=quad_terms["steering_loss_rate"])
    if objective is None:
        sense, qty = parse_objective(problem.objective)
        v_ref = math.sqrt(problem.earth.mu / problem.earth.radius)  # circular speed
        quantity, qscale = {
            "final_mass": (x_end[im], problem.vehicle.liftoff_mass),
            "final_speed": (end_speed, v_ref),
            "final_altitude": (end_altitude, 0.1 * problem.earth.radius),
            "final_time": (dur_total, t_total_guess),
            "total_loss": (losses, v_ref),
        }[qty]
        sign = -1.0 if sense == "maximize" else 1.0
    else:  # a user expression to minimize, scaled by its magnitude at the guess
        quantity, sign = objective(final), 1.0
        z_all, _, _, x0_all = V.vector()
        at_guess = float(ca.Function("j0", [z_all], [quantity])(x0_all))
        qscale = max(abs(at_guess), 1e-9)
    J = sign * quantity / qscale
    if elastic:
        J = 1e-4 * J + sum(sl[5] * sl[1] for sl in slacks)

    z, lbx, ubx, x0 = V.vector()
    slacks = [sl + (ca.Function("slack", [z], [sl[1]]),) for sl in slacks]
    extract_items = {"objective": quantity, "v_po": v_po if v_po is not None else 0,
                     "delta": delta if delta is not None else 0,
                     "tangent": ca.vertcat(*tangent) if tangent is not None else ca.DM.zeros(2)}
    for i, (_ph, X, U, T, disc, t0) in enumerate(results_meta):
        extract_items[f"X{i}"] = X
        extract_items[f"U{i}"] = U
        extract_items[f"T{i}"] = T
        extract_items[f"t0{i}"] = t0
        extract_items[f"PX{i}"] = embedded[i]
        extract_items[f"PU{i}"] = disc.points_u
    keys = list(extract_items)
    extract = ca.Function("extract", [z], [ca.DM(v) if isinstance(v, (int, float)) else v
                                           for v in extract_items.values()], ["z"], keys)
    g = ca.vertcat(*C.g)
    built = _Built({"x": z, "f": J, "g": g}, lbx, ubx, x0, np.concatenate(C.lb),
                   np.concatenate(C.ub), C, extract, keys, qscale, sign, defect_blocks,
                   [m[4].weights for m in results_meta], slacks)
    return built, plan, traj


def solve(problem: Problem, method=None, steering=None, *, objective=None, ipopt=None,
          warm_start=None, continuation="auto", refine=True, mesh_tolerance=None,
          max_refinements=None, raise_on_failure=False, resimulate=True, log_file=None,
          progress=None):
    """Solve the optimal ascent of ``problem`` and verify it by an independent re-flight.

    Parameters
    ----------
    method : Trapezoidal, HermiteSimpson or Radau, or one per phase
        Transcription (default :func:`default_method`): the first mesh.
    steering : str
        Override ``problem.steering``: ``gravity_turn``, ``free`` or ``vertical``.
    objective : callable
        ``objective(q) -> expression to minimize``, q a dict of CasADi expressions
        of the final states by name (``V``, ``gamma``, ``h``, ``range``, ``m``),
        ``final_time`` and the loss integrals (``ideal``, ``gravity_loss``,
        ``drag_loss``, ``steering_loss``, ``total_loss``), SI units. Replaces
        ``problem.objective``; ``Solution.objective`` is then its value.
    ipopt : dict
        IPOPT options merged over the defaults (tol 1e-8); names are checked.
    warm_start : Solution
        An earlier solution (any steering mode), re-flown, is the initial guess.
    continuation : str
        Free steering on the flat model only. ``"always"``: first solve the cheap
        optimal gravity turn (pitch-over and throttle), then continue from it into free
        steering; ``"auto"`` (default): solve directly and continue only if that fails;
        ``"never"``. A continuation never replaces a failure by an error.
    refine : bool
        ``True`` (default): while the solution is converged but not verified (its
        re-flight misses a path limit, a target or the objective), split the mesh
        intervals where the error estimate is largest or where the re-flight exceeds a
        limit, and solve again from the last solution; at most ``max_refinements``
        passes (default ``problem.verification.max_refinements``). A refinement that no
        longer reduces the misses stops as *stalled*. ``refinement`` and
        ``mesh_history`` say how it went.
    mesh_tolerance : float
        Also refine until every interval's error estimate (the relative miss of an
        explicit integration across it, :func:`ascent_opt.refine.interval_errors`)
        is below this.
    resimulate : bool
        Re-fly the optimum with CVODES and verify it (default). ``False`` leaves the
        outcome ``unverified``, which is not a success.
    raise_on_failure : bool
        Raise :class:`SolveError` unless the solution is verified.
    log_file : str
        Write IPOPT's log to this file (nothing is printed on stdout).
    progress : bool or callable
        ``True`` prints each IPOPT iteration (objective, infeasibility) on stderr; a
        callable receives ``(iteration, objective, infeasibility)``.

    Returns
    -------
    Solution
        ``success`` only if verified; ``verdict`` names every miss or IPOPT's failure.
    """
    if not isinstance(problem, Problem):
        raise ProblemError(f"problem = {problem!r}: give a Problem (see load_problem)")
    method = _checked_method(method or default_method(problem))
    steering = _checked_steering(problem, steering)
    ipopt = _checked_ipopt(ipopt)
    if continuation not in ("auto", "always", "never"):
        raise ProblemError(f"continuation = {continuation!r}: must be one of 'auto', "
                           "'always', 'never'")
    if mesh_tolerance is not None and not (isinstance(mesh_tolerance, (int, float))
                                           and mesh_tolerance > 0):
        raise ProblemError(f"mesh_tolerance = {mesh_tolerance!r}: must be a positive number")
    budget = problem.verification.max_refinements if max_refinements is None else max_refinements
    kw = {"ipopt": ipopt, "log_file": log_file, "objective": objective, "progress": progress}
    can_continue = (steering == "free" and warm_start is None
                    and sim.model_for(problem).gravity_turn)
    if can_continue and continuation == "always":
        warm_start = solve(problem, method, "gravity_turn", continuation="never", refine=False,
                           **kw)
        if not warm_start.converged:
            warm_start = None
    sol = _solve_once(problem, method, steering, warm_start, resimulate, **kw)
    if not sol.converged and can_continue and continuation == "auto":
        again = solve(problem, method, steering, continuation="always", refine=False,
                      resimulate=resimulate, **kw)
        if again.converged:
            sol = again
    if sol.converged and resimulate and (refine or mesh_tolerance is not None):
        sol = refine_until_verified(sol, mesh_tolerance,
                                    budget if refine else max_refinements or 6, _resolve(kw))
    if raise_on_failure and not sol.success:
        raise SolveError(sol)
    return sol


def _resolve(kw):
    """``solve_on(sol, methods) -> Solution``: a solve on a new mesh from ``sol``."""
    def solve_on(sol, methods):
        guess = _guess(sol.problem, sol.plan, sol.steering, solution_trajectory(sol))
        return _solve_once(sol.problem, methods, sol.steering, None, True, guess=guess, **kw)
    return solve_on


def _checked_method(method):
    """A transcription, or a sequence of them (one per phase)."""
    items = method if isinstance(method, (list, tuple)) else (method,)
    for m in items:
        if not isinstance(m, Transcription):
            raise ProblemError(f"method = {m!r}: give a transcription, e.g. HermiteSimpson(100), "
                               "Trapezoidal(400) or Radau(8, 4)")
    return method


def _checked_steering(problem, steering):
    if steering is None:
        return problem.steering
    if steering not in STEERING:
        raise ProblemError(f"steering = {steering!r}: must be one of "
                           + ", ".join(map(repr, STEERING)))
    return steering


def _checked_ipopt(options):
    """IPOPT options as given; an unknown name or a value IPOPT refuses is a ProblemError
    naming the option (IPOPT itself would print its manual page on stdout)."""
    if options is None:
        return None
    if not isinstance(options, dict):
        raise ProblemError(f"ipopt = {options!r}: give a dict of IPOPT options")
    for name, value in options.items():
        problem = _ipopt_option_problem(str(name), value if isinstance(value, (int, float, str))
                                        else repr(value))
        if problem:
            raise ProblemError(f"ipopt option {name} = {value!r}: {problem}")
    return options


@lru_cache(maxsize=256)
def _ipopt_option_problem(name, value):
    """Why IPOPT refuses ``name = value`` ("" if it accepts it), from a probe solver."""
    x = ca.SX.sym("x")
    with _captured_stdout() as captured:
        try:
            ca.nlpsol("probe", "ipopt", {"x": x, "f": x**2}, {
                "print_time": False, "ipopt": {"print_level": 0, "sb": "yes", name: value}})
            return ""
        except RuntimeError as e:
            message = str(e)
    text = captured["text"]
    if "No such IPOPT option" in message:
        return "not an IPOPT option"
    if "type mismatch" in message:
        return "wrong type for this option"
    valid = re.findall(r"^\t(\S+) \(", text, flags=re.M)
    bounds = re.findall(r"^(.*<=? \(.*\) <=?.*)$", text, flags=re.M)
    if valid:
        return "not a valid setting; valid: " + ", ".join(valid)
    if bounds:
        return f"out of range ({bounds[0].strip()}, default in parentheses)"
    return "IPOPT refuses this value"


@contextlib.contextmanager
def _captured_stdout():
    """Capture what is printed in the block, by Python (CasADi routes IPOPT's messages to
    ``sys.stdout``) and on file descriptor 1; the yielded dict holds it under ``"text"``."""
    import io

    sys.stdout.flush()
    saved, captured, py = os.dup(1), {"text": ""}, io.StringIO()
    with tempfile.TemporaryFile(mode="w+") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            with contextlib.redirect_stdout(py):
                yield captured
        finally:
            _flush_c_stdout()
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            captured["text"] = py.getvalue() + tmp.read()


def _flush_c_stdout():
    """Flush C's stdio buffer (IPOPT prints through it)."""
    import ctypes

    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to flush (not on POSIX)
        pass


class _Progress(ca.Callback):
    """IPOPT iteration monitor: ``report(iteration, objective, infeasibility)`` each step
    (objective in the problem's units, infeasibility as the largest scaled constraint
    violation), or lines on stderr when ``report`` is True."""

    def __init__(self, built, report):
        ca.Callback.__init__(self)
        self._nx, self._ng = built.nlp["x"].numel(), built.nlp["g"].numel()
        self._lbg, self._ubg = built.lbg, built.ubg
        self._unscale = built.obj_scale * built.obj_sign
        self._report = report if callable(report) else self._print
        self.iteration = 0
        self.construct("progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self._nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self._ng)
        if n == "f":
            return ca.Sparsity.dense(1)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        f = float(arg[ca.nlpsol_out().index("f")]) * self._unscale
        infeasibility = float(np.max(np.maximum(g - self._ubg, self._lbg - g), initial=0.0))
        self._report(self.iteration, f, infeasibility)
        self.iteration += 1
        return [0]

    @staticmethod
    def _print(iteration, objective, infeasibility):
        import sys

        print(f"ipopt iter {iteration:4d}  objective {objective:+.8e}  "
              f"infeasibility {infeasibility:.2e}", file=sys.stderr, flush=True)


def _solve_once(problem, method, steering, warm_start, resimulate, ipopt=None, log_file=None,
                objective=None, guess=None, progress=None):
    t0 = time.perf_counter()
    if warm_start is not None:
        guess = _guess_from_solution(problem, warm_start, steering)
    built, plan, traj = build(problem, method, steering, guess, objective=objective)
    opts = dict(DEFAULT_IPOPT)
    if log_file:
        opts.update({"output_file": str(log_file), "file_print_level": 5})
    opts.update(ipopt or {})
    nlp_opts = {"ipopt": opts, "print_time": False, "error_on_fail": False}
    monitor = None
    if progress:
        monitor = _Progress(built, progress)
        nlp_opts["iteration_callback"] = monitor
    solver = ca.nlpsol("ascent", "ipopt", built.nlp, nlp_opts)
    build_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    with interruptible():
        res = solver(x0=built.x0, lbx=built.lbx, ubx=built.ubx, lbg=built.lbg, ubg=built.ubg)
    solve_s = time.perf_counter() - t1
    stats = solver.stats()
    status = stats.get("return_status", "unknown")
    converged = bool(stats.get("success", False)) and status in (
        "Solve_Succeeded", "Solved_To_Acceptable_Level")
    sol = _solution(problem, method, steering, plan, built, res, status, converged,
                    iteration_count(stats, opts["max_iter"]), build_s, solve_s)
    sol = replace(sol, objective_function=objective)
    if not converged:
        found = _elastic_diagnosis(problem, method, steering, opts)
        if found:
            sol = replace(sol, diagnosis=found)
        return replace(sol, verdict=failed(status, sol.diagnosis))
    if not resimulate:
        return replace(sol, verdict=Verdict("unverified", ("not re-flown (resimulate=False)",)))
    return _with_resimulation(sol)


@contextlib.contextmanager
def interruptible():
    """Ctrl-C during an IPOPT solve stops it at IPOPT's next check and raises
    KeyboardInterrupt once the solver has returned (CasADi alone would turn the interrupt
    into a failed status and carry on); further Ctrl-C meanwhile are ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit = []

    stderr = sys.stderr

    def stop(signum, frame):
        hit.append(signum)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        sys.stderr = open(os.devnull, "w")  # CasADi's warning that it caught the interrupt
        raise KeyboardInterrupt  # CasADi catches it and stops IPOPT

    previous = signal.signal(signal.SIGINT, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if sys.stderr is not stderr:
            sys.stderr.close()
            sys.stderr = stderr
    if hit:
        raise KeyboardInterrupt


#: IPOPT statuses returned before the first iteration: CasADi then leaves ``iter_count``
#: unset (it reads as whatever was in memory).
BEFORE_ITERATING = ("Not_Enough_Degrees_Of_Freedom", "Invalid_Problem_Definition",
                    "Invalid_Option")


def iteration_count(stats, max_iter):
    """IPOPT's iteration count from ``solver.stats()``, 0 if it never iterated."""
    count = int(stats.get("iter_count", 0))
    if stats.get("return_status") in BEFORE_ITERATING or not 0 <= count <= int(max_iter):
        return 0
    return count


def _solution(problem, method, steering, plan, built, res, status, converged, iters, build_s,
              solve_s):
    from .losses import LossBudget

    z = np.asarray(res["x"]).ravel()
    vals = built.extract(z=z)
    val = {k: np.asarray(vals[k]) for k in built.extract_names}
    model = sim.model_for(problem, 0)
    state_names = names(model.states)
    control_names = names(model.controls)
    lam = np.asarray(res["lam_g"]).ravel()
    phases = []
    q = dict.fromkeys(LOSS_RATES, 0.0)  # loss integrals over the phases, m/s
    methods = per_phase(method, len(plan))
    for i, ph in enumerate(plan):
        method = methods[i]
        T = float(val[f"T{i}"].ravel()[0])
        t0 = float(val[f"t0{i}"].ravel()[0])
        X, U = val[f"X{i}"], val[f"U{i}"]
        t_pts = t0 + method.points_tau * T
        rates = points.point_outputs(problem, ph, val[f"PX{i}"], val[f"PU{i}"])
        outputs = {k: v for k, v in rates.items() if k != "xdot"}
        for k in LOSS_RATES:
            q[k] += T * float(outputs[k] @ built.weights[i])
        costates = ham = None
        w = method.costate_weights()
        if w is not None:
            _, sl, scale, free = built.defect_blocks[i]
            nu = lam[sl].reshape(len(free), -1, order="F")
            # lambda_i = nu_i / (scale w_i) in objective units; J was divided by obj_scale
            lam_phys = np.full((model.nx, nu.shape[1]), np.nan)  # held states: none
            lam_phys[free] = (-nu / (scale[free, None] * w[None, :]) * built.obj_scale
                              * built.obj_sign)
            costates = {n: lam_phys[j] for j, n in enumerate(state_names)}
            ham = np.sum(lam_phys[free] * rates["xdot"][free], axis=0)
        phases.append(PhaseResult(
            ph.name, t0 + method.state_tau * T, {n: X[j] for j, n in enumerate(state_names)},
            t0 + method.control_tau * T, {n: U[j] for j, n in enumerate(control_names)}, t_pts,
            {n: val[f"PX{i}"][j] for j, n in enumerate(state_names)}, outputs, costates, ham))
    v0_rel, rotation = sim.budget_start(problem)
    x_end = np.array([phases[-1].states[n][-1] for n in state_names])
    v_end = float(model.speed_altitude(ca.DM(x_end))[0])
    losses = LossBudget(q["ideal_rate"], q["gravity_loss_rate"], q["drag_loss_rate"],
                        q["steering_loss_rate"], rotation, v_end - v0_rel)
    has_rise = any(p.ends_at_pitchover for p in plan)
    kick = any(p.kick_after for p in plan)
    diagnosis = () if converged else _diagnose(built, np.asarray(res["g"]).ravel(), z)
    return Solution(
        problem, methods, steering, converged, status, iters, float(val["objective"].ravel()[0]),
        build_s, solve_s, tuple(phases), plan,
        float(val["v_po"].ravel()[0]) if has_rise else None,
        math.degrees(float(val["delta"].ravel()[0])) if kick else None,
        losses, diagnosis, raw={"z": z, "lam_g": lam},
        linear_tangent=tuple(float(v) for v in val["tangent"].ravel())
        if any(p.law for p in plan) else None)


def _diagnose(built, g, z):
    """Named constraints most violated at the last iterate, largest first."""
    out = []
    times = {}
    for name, sl, scale, t_pts, unit in built.cons.blocks:
        gv = g[sl]
        viol = np.maximum(gv - built.ubg[sl], built.lbg[sl] - gv)
        if viol.size == 0 or np.max(viol) <= 1e-6:
            continue
        k = np.flatnonzero(viol > 1e-6)
        if t_pts is not None:
            if name not in times:
                times[name] = np.asarray(ca.Function("t", [built.nlp["x"]], [t_pts])(z)).ravel()
            tt = times[name]
            where = f" between t = {tt[k[0]]:.1f} s and {tt[k[-1]]:.1f} s"
        else:
            where = ""
        amount = np.max(viol) * scale
        out.append((amount / max(scale, 1e-300),
                    f"{name} by {amount:.3g} {unit}{where}".replace("  ", " ")))
    out.sort(key=lambda a: -a[0])
    return tuple(msg for _, msg in out[:5])


def _elastic_diagnosis(problem, method, steering, opts):
    """Least-violation re-solve: the path limits and targets that cannot hold, by how much
    and when, e.g. ``q exceeds max_dynamic_pressure by 18 kPa between t = 55 s and 80 s``.
    Empty if the elastic problem does not converge either."""
    built, _, _ = build(problem, method, steering, elastic=True)
    opts = {**opts, "max_iter": min(int(opts.get("max_iter", 500)), 500)}
    solver = ca.nlpsol("elastic", "ipopt", built.nlp, {"ipopt": opts, "print_time": False,
                                                         "error_on_fail": False})
    with interruptible():
        res = solver(x0=built.x0, lbx=built.lbx, ubx=built.ubx, lbg=built.lbg, ubg=built.ubg)
    if not solver.stats().get("success", False):
        return ()
    z = np.asarray(res["x"]).ravel()
    found = []  # an elastic row holds value - slack <= bound: at the relaxed limit, g = bound
    g = np.asarray(res["g"]).ravel()
    for name, _expr, scale, t_pts, unit, _w, block, fn in built.slacks:
        excess = float(np.asarray(fn(z)).ravel()[0])
        if excess <= 1e-5:
            continue
        where = ""
        if t_pts is not None:  # the span where the relaxed limit is reached
            rows = built.cons.blocks[block][1]
            k = np.flatnonzero(g[rows] >= built.ubg[rows] - 1e-4)
            tt = np.asarray(ca.Function("t", [built.nlp["x"]], [t_pts])(z)).ravel()
            if k.size:
                where = f" between t = {tt[k[0]]:.1f} s and {tt[k[-1]]:.1f} s"
        found.append((excess, f"{name} by {excess * scale:.3g} {unit}{where}".strip()))
    found.sort(key=lambda a: -a[0])
    return tuple(msg for _, msg in found)


def _guess_from_solution(problem, sol, steering):
    """A guess from an earlier solution: its re-flown trajectory cut into our phases."""
    if sol.resimulation is None:
        raise ValueError("warm_start needs a solution solved with resimulate=True")
    return _guess(problem, plan_phases(problem, steering), steering, sol.resimulation)


def _with_resimulation(sol):
    """Re-fly the optimal controls with CVODES and give the verdict: the terminal miss,
    the worst path-limit excess between nodes, each target and the objective."""
    try:
        traj = reflight.fly_controls(sol)
    except sim.SimulationError as e:  # the controls cannot be flown: not an answer
        return replace(sol, verdict=Verdict("inaccurate", (f"the re-flight failed: {e}",)))
    err = {n: float(traj[n][-1] - v) for n, v in sol.final.items()}
    lim = sol.problem.limits
    worst = max((float(np.max(pl.excess(traj, lim))) for pl in active(lim)),
                default=0.0)
    sol = replace(sol, resimulation=traj, resim_final_error=err,
                  resim_max_path_violation=max(worst, 0.0))
    return replace(sol, verdict=verify(sol, traj))


__all__ = ["HermiteSimpson", "Radau", "Trapezoidal", "solve", "Solution", "SolveError",
           "PhaseResult", "PhasePlan", "plan_phases", "default_method", "per_phase", "build"]
