"""The NLP of an optimal ascent: decision variables, constraints and objective, assembled
from the model Functions and a transcription (no solve; :mod:`ascent_opt.nlp.optimize`
solves it).

The phases follow the flight: an optional vertical rise (to the pitch-over speed V_po,
a static parameter, or clearing the tower), the pitch-over kick delta (static
parameter, gravity-turn mode), one burn per stage (the last one ending on the target),
coasts between stages. Within a phase the decision variables are the states at the
nodes (a vertical phase holds what the model says it holds, as constants), the throttle
(when the stage can throttle) and the model's steering controls where it steers.

Every quantity IPOPT sees is scaled to order one here, from physical references and the
simulated initial guess; the user never sees a scale. The NLP is MX: the model at all
points of a phase is one elementwise operation per instruction of the point function
(:func:`ascent_opt.nlp.points.columnwise`), as in a hand-vectorized transcription, so
derivatives are cheap to build and to evaluate.
"""

import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..earth import launch_azimuth
from ..models import binding
from ..models.dynamics import LOSS_RATES
from ..models.signals import names
from ..models.targets import final_conditions
from ..pathlimits import active, by_field
from ..phases import PhasePlan, plan_phases
from ..problem import Problem, parse_objective
from ..simulation import simulate as sim
from . import points
from .transcription import HermiteSimpson, Radau

# ---------------------------------------------------------------- variables and constraints


class Vars:
    """Decision variables (MX), scaled: physical = scale * z."""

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


@dataclass(frozen=True)
class Block:
    """A named block of constraint rows, for diagnosis: ``rows`` of g, the physical
    ``scale`` and ``unit`` of one unit of violation, the times of path rows (MX)."""

    name: str
    rows: slice
    scale: float = 1.0
    times: object = None
    unit: str = ""


class Constraints:
    """Constraints with bounds, in named blocks."""

    def __init__(self):
        self.g, self.lb, self.ub, self.blocks = [], [], [], []
        self.n = 0

    def add(self, name, expr, lb, ub, scale=1.0, times=None, unit=""):
        expr = ca.vec(expr)
        n = expr.numel()
        self.g.append(expr)
        self.lb.append(np.broadcast_to(np.asarray(lb, float), (n,)).copy())
        self.ub.append(np.broadcast_to(np.asarray(ub, float), (n,)).copy())
        self.blocks.append(Block(name, slice(self.n, self.n + n), scale, times, unit))
        self.n += n
        return self.blocks[-1]


@dataclass(frozen=True)
class Slack:
    """The slack of one elastic limit or target: its largest excess (``value(z)``)."""

    block: Block
    expr: object
    weight: float
    value: ca.Function


# ---------------------------------------------------------------- the assembled NLP


@dataclass
class PhaseNLP:
    """One phase of the NLP: its plan, states (``X``, held states filled in), controls,
    duration and start (numbers or MX), discretization, the state rows that are decision
    variables (``free``) and its dynamics block."""

    plan: PhasePlan
    X: object
    U: object
    T: object
    t0: object
    disc: object
    free: list
    points_x: object  # the states at the points, held states filled in
    dynamics: Block = None


@dataclass(frozen=True)
class PhaseValues:
    """A solved phase's numbers (SI): node states and controls, duration, start, and the
    states and controls at the points."""

    X: np.ndarray
    U: np.ndarray
    T: float
    t0: float
    points_x: np.ndarray
    points_u: np.ndarray


@dataclass(frozen=True)
class Values:
    """The numbers of an NLP point ``z``: objective, static parameters, phases."""

    objective: float
    pitchover_speed: float
    pitchover_angle: float  # rad
    linear_tangent: tuple
    phases: tuple


@dataclass
class NLP:
    """An assembled NLP: CasADi's ``nlp`` dict (x, f, g), bounds and initial point, the
    constraint blocks and slacks (for diagnosis), the phases, the state scales and the
    objective's scale and sign (J = sign * quantity / scale)."""

    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    x0: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    constraints: Constraints
    phases: list
    scale: np.ndarray
    obj_scale: float
    obj_sign: float
    extract: ca.Function
    slacks: list = field(default_factory=list)  # elastic builds only
    guess: tuple = ()  # (trajectory, cuts, pitch-over time): what scaled and started it
    parameters: tuple = ()  # parametric builds: what each block of nlp["p"] is (see below)
    p0: np.ndarray = None  # parametric builds: nlp["p"] of the problem it was built from
    var_scale: np.ndarray = None  # per variable: physical = var_scale * z

    def values(self, z, p=None):
        """The :class:`Values` at the NLP point ``z`` (parametric builds: with the
        parameter values ``p``, default those it was built with)."""
        args = [np.asarray(z).ravel()]
        if self.parameters:
            args.append(self.p0 if p is None else np.asarray(p, dtype=float).ravel())
        out = [np.asarray(v) for v in self.extract(*args)]
        head, rest = out[:4], out[4:]
        phases = tuple(PhaseValues(X, U, float(T.ravel()[0]), float(t0.ravel()[0]), px, pu)
                       for X, U, T, t0, px, pu in zip(*[iter(rest)] * 6, strict=True))
        return Values(float(head[0].ravel()[0]), float(head[1].ravel()[0]),
                      float(head[2].ravel()[0]), tuple(float(v) for v in head[3].ravel()),
                      phases)


# ---------------------------------------------------------------- the initial guess


def guess(problem, plan, steering, traj=None):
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
    if not binding.model_for(problem).gravity_turn:  # the NLP has no rise: the guess has one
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
    series = traj["speed" if "speed" in traj.series else "V"] if kind == "speed" \
        else traj["altitude"]
    k = np.flatnonzero(np.asarray(series) >= value)
    return float(traj.time[k[0]]) if k.size else float(traj.time[-1])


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


# ---------------------------------------------------------------- assembly


def default_method(problem):
    """Radau, 8 segments of degree 4 per phase, where the model's smooth phases favour
    high order (the round Earth); else Hermite-Simpson on 100 intervals."""
    return Radau(8, 4) if binding.model_for(problem).high_order else HermiteSimpson(100)


def per_phase(method, n):
    """One transcription per phase from one (shared) or a sequence of ``n``."""
    if isinstance(method, (list, tuple)):
        if len(method) != n:
            raise ValueError(f"{len(method)} transcriptions given for {n} phases")
        return tuple(method)
    return (method,) * n


def build(problem: Problem, method, steering=None, guess=None, elastic=False, objective=None,
          targets=None, scale=None, parametric=False):
    """Assemble the NLP (no solve): ``(NLP, plan, guess trajectory)``.

    ``elastic=True`` gives every path limit and target a non-negative slack and
    minimizes the slacks instead: the least violation of an infeasible problem, read back
    as named physical violations. ``objective`` is a callable of the final quantities (see
    :func:`ascent_opt.nlp.optimize.solve`) replacing ``problem.objective``; ``targets`` a
    callable of the same quantities giving ``{name: (expression, lower, upper)}``.
    ``scale`` (the state scales of an earlier build, with its ``guess``) makes the NLP
    variables mean the same as that build's, so its point can be evaluated in this one.

    ``parametric=True`` makes the numbers that vary between problems of one structure NLP
    parameters (``nlp["p"]``) instead of constants: each phase's stage parameter vector
    (thrust, mass flow, exit area, reference area, lift-curve slope), each fixed phase
    duration and the value of each path limit in force. ``NLP.parameters`` says what
    each block is and :func:`parameter_values` gives them for another problem of the same
    structure, so one NLP (and one solver) serves all of them.
    """
    return _Assembly(problem, method, steering, guess, elastic, objective, targets,
                     scale, parametric).run()


def parameter_values(problem, steering, parameters):
    """``nlp["p"]`` of a parametric build (its ``NLP.parameters``) for ``problem``: the
    numbers of a problem of the build's structure, in the build's order."""
    plan = plan_phases(problem, steering or problem.steering)
    out = []
    for kind, key in parameters:
        if kind == "stage":
            ph = plan[key]
            out.append(np.asarray(binding.stage_parameters(problem, ph.stage, ph.vertical),
                                  dtype=float).ravel())
        elif kind == "duration":
            out.append(np.array([float(plan[key].duration)]))
        else:  # a path limit's value
            out.append(np.array([by_field(key).value(problem.limits)]))
    return np.concatenate(out) if out else np.zeros(0)


class _Assembly:
    """The NLP under construction, one named step per part of the problem."""

    def __init__(self, problem, method, steering, first_guess, elastic, objective, targets,
                 scale=None, parametric=False):
        self.problem, self.elastic, self.objective_fn = problem, elastic, objective
        self.parametric, self.params = parametric, []  # params: (MX, (kind, key), value)
        self.stage_p = {}  # phase index -> its stage parameters (numbers or MX)
        self.targets_fn = targets
        self.steering = steering or problem.steering
        self.plan = plan_phases(problem, self.steering)
        self.methods = per_phase(method, len(self.plan))
        self.model = binding.model_for(problem, 0)
        self.V, self.C, self.slacks = Vars(), Constraints(), []
        self.needed = points.nlp_outputs(problem, self.plan, objective or targets)
        self.traj, self.guesses, self.t_po = (first_guess if first_guess is not None
                                              else guess(problem, self.plan, self.steering))
        self.scale = (self.model.nlp_scale(problem, self.traj) if scale is None
                      else np.asarray(scale, dtype=float))
        self.t_total_guess = max(self.traj.time[-1], 1e-9)
        self.x_init = binding.initial_state(problem)

    def run(self):
        self.static_parameters()
        phases, t_start = [], 0.0
        for i, ph in enumerate(self.plan):
            phase = self.phase(i, ph, t_start)
            self.path_limits(phase)
            self.link(phase, phases[-1] if phases else None)
            self.end_of_phase(phase)
            phases.append(phase)
            t_start = t_start + phase.T
        duration = t_start
        x_end = phases[-1].X[:, -1]
        self.limit("total time exceeds max_time", duration / self.problem.max_time, 0.0, 1.0,
                   scale=self.problem.max_time, unit="s")
        self.targets(x_end, duration)
        finals = self.finals(phases, x_end, duration)
        self.user_targets(finals)
        quantity, qscale, sign = self.objective(finals, x_end, duration)
        return self.finish(phases, quantity, qscale, sign), self.plan, self.traj

    # -- parts

    def parameter(self, kind, key, value):
        """A number of the problem: itself, or (parametric builds) an NLP parameter."""
        if not self.parametric:
            return value
        value = np.asarray(value, dtype=float).ravel()
        sym = ca.MX.sym(f"{kind}_{key}", value.size)
        self.params.append((sym, (kind, key), value))
        return sym

    def limit(self, name, expr, lb, ub, scale=1.0, times=None, unit=""):
        """A path limit or target: hard, or elastic with one slack (its largest excess).

        Elastic targets cost 100 times more than path limits, so a least-violation
        solution reports the limit that cannot hold rather than a missed target.
        """
        if not self.elastic:
            self.C.add(name, expr, lb, ub, scale, times, unit)
            return
        V = self.V
        s_up = V.add((1,), 0.0, np.inf, 0.0, 1.0) if np.isfinite(ub) else 0
        s_lo = V.add((1,), 0.0, np.inf, 0.0, 1.0) if np.isfinite(lb) and lb == ub else 0
        block = self.C.add(name, ca.vec(expr) - s_up + s_lo, lb, ub, scale, times, unit)
        self.slacks.append((block, s_up + s_lo, 1.0 if times is not None else 100.0))

    def static_parameters(self):
        """Pitch-over speed and kick (gravity turns), linear-tangent coefficients."""
        problem, model, plan, V, traj = self.problem, self.model, self.plan, self.V, self.traj
        self.v_po = self.delta = self.tangent = None
        if any(p.ends_at_pitchover for p in plan):
            iV = model.index("V")
            lo, hi = problem.pitchover_speed_bounds
            lo = max(lo, problem.initial.speed + 1e-3)
            v0 = traj.sample("V", self.t_po) if self.t_po is not None else lo
            self.v_po = V.add((1,), lo, max(hi, lo), min(max(v0, lo), hi), self.scale[iV])
        if any(p.kick_after for p in plan):
            lo, hi = (math.radians(a) for a in problem.pitchover_angle_bounds)
            d0 = math.radians(problem.guidance.pitchover_angle)
            self.delta = V.add((1,), lo, hi, min(max(d0, lo), hi), 1.0)
        if any(p.law for p in plan):
            self.tangent = _linear_tangent_parameters(V, traj, model.steering_control)

    def phase(self, i, ph, t_start):
        """States, controls, duration and dynamics defects of phase ``i``."""
        problem, model, V, C, traj = self.problem, self.model, self.V, self.C, self.traj
        tr_t, idx = self.guesses[i]
        t_ref = max(tr_t[-1] - tr_t[0], 1e-3 * self.t_total_guess)
        T = (self.parameter("duration", i, ph.duration) if ph.duration is not None
             else V.add((1,), 1e-4 * t_ref, problem.max_time, t_ref, t_ref))
        method = self.methods[i]
        tau_x, tau_u = method.state_tau, method.control_tau
        t_guess = tr_t[0] + tau_x * (tr_t[-1] - tr_t[0])
        xg = np.vstack([np.interp(t_guess, tr_t, traj[n][idx]) for n in names(model.states)])
        lbx, ubx = model.state_bounds(problem, ph)
        held = model.held_states(problem, ph, self.x_init)
        free = [j for j in range(model.nx) if j not in held]
        scale = self.scale
        X_free = V.add((len(free), len(tau_x)), lbx[free, None], ubx[free, None],
                       np.clip(xg[free], lbx[free, None], ubx[free, None]), scale[free, None])
        X = points.embed(X_free, free, held, model.nx)
        U, conditions = _controls(V, problem, model, ph, tr_t[0] + tau_u * (tr_t[-1] - tr_t[0]),
                                  tr_t, {n: traj[n][idx] for n in names(model.controls)})
        if ph.law == "linear_tangent":  # tan(theta) = a + b t at the control nodes
            a, b = self.tangent
            rows = [U[j, :] for j in range(model.nu)]
            rows[model.control_index(model.steering_control)] = ca.atan(
                a + b * (t_start + ca.DM(tau_u).T * T))
            U = ca.vertcat(*rows)
        for name, expr in conditions:
            C.add(f"{name} ({ph.name})", expr, 0.0, 0.0)
        stage = binding.model_for(problem, ph.stage)
        p = binding.stage_parameters(problem, ph.stage, ph.vertical)
        held_key = tuple(sorted(held.items()))
        if self.parametric:
            p = self.stage_p[i] = self.parameter("stage", i, p)
            point = points.parametric_point_function(stage, self.needed, held_key)
            extra = [p]
        else:
            self.stage_p[i] = p
            point = points.point_function(stage, tuple(p), self.needed, held_key)
            extra = []

        def evaluate(xs, us):
            res = points.columnwise(point, [xs, model.unit_controls(us), *extra])
            return dict(zip(point.name_out(), res, strict=True))

        disc = method.discretize(X_free, U, T, evaluate)
        dyn = C.add(f"dynamics ({ph.name})", disc.defects / ca.DM(scale[free]), 0.0, 0.0)
        return PhaseNLP(ph, X, U, T, t_start, disc, free,
                        points.embed(disc.points_x, free, held, model.nx), dyn)

    def path_limits(self, phase):
        """The path limits in force at the phase's points (and the ground, where the
        altitude is no state)."""
        ph, disc, lim = phase.plan, phase.disc, self.problem.limits
        t_pts = phase.t0 + disc.points_tau * phase.T
        for pl in active(lim):
            if ph.coast or not pl.nlp_row or (pl.steered_only and not ph.steer):
                continue
            value = pl.value(lim)
            self.limit(pl.label, disc.rates[pl.output] / self.parameter("limit", pl.field, value),
                       -1.0 if pl.two_sided else -np.inf, 1.0, scale=value / pl.per_unit,
                       times=t_pts, unit=pl.unit)
        if self.model.ground_constraint:
            R = self.problem.earth.radius
            self.C.add("altitude below the surface", disc.rates["altitude"] / R, 0.0, np.inf,
                       scale=R, times=t_pts, unit="m")

    def link(self, phase, previous):
        """The initial state, or continuity from the previous phase (its mass drop and
        pitch-over kick applied)."""
        model, scale, free = self.model, self.scale, phase.free
        if previous is None:
            self.C.add("initial state", (phase.X[free, 0] - self.x_init[free]) / scale[free],
                       0.0, 0.0)
            return
        prev_x, prev_ph = previous.X[:, -1], previous.plan
        jump = ca.DM.zeros(model.nx)
        jump[model.index("m")] = -prev_ph.drop_after
        link = phase.X[:, 0] - prev_x - jump
        if prev_ph.kick_after:
            ig = model.index("gamma")
            link[ig] = phase.X[ig, 0] - (prev_x[ig] - self.delta)
        rows = [j for j in range(model.nx) if j in free or j in previous.free]
        self.C.add(f"continuity into {phase.plan.name}", link[rows] / scale[rows], 0.0, 0.0)

    def end_of_phase(self, phase):
        """Where the phase ends: the pitch-over speed, the tower cleared, burn-out mass."""
        model, scale, ph, x_last = self.model, self.scale, phase.plan, phase.X[:, -1]
        if ph.ends_at_pitchover:
            iV = model.index("V")
            self.C.add("pitch-over speed", (x_last[iV] - self.v_po) / scale[iV], 0.0, 0.0,
                       scale=float(scale[iV]), unit="m/s")
        if ph.ends_at:
            kind, value = ph.ends_at
            reached = model.speed_altitude(x_last)[0 if kind == "speed" else 1]
            self.C.add(f"tower clearance ({kind})", (reached - value) / max(abs(value), 1.0),
                       0.0, 0.0, scale=max(abs(value), 1.0),
                       unit="m/s" if kind == "speed" else "m")
        if ph.end_mass is not None:
            im = model.index("m")
            self.C.add(f"burn-out mass ({ph.name})", (x_last[im] - ph.end_mass) / scale[im],
                       0.0, 0.0)

    def targets(self, x_end, duration):
        """The model's target conditions, and the final time and mass targets."""
        problem, model, scale = self.problem, self.model, self.scale
        im = model.index("m")
        conditions = final_conditions(problem, model, x_end, scale)
        for field_name, expr, ref, unit in (("final_time", duration, self.t_total_guess, "s"),
                                            ("final_mass", x_end[im], scale[im], "kg")):
            value = getattr(problem.target, field_name)
            if value is not None:
                lo, hi = (value, value) if np.isscalar(value) else value
                conditions.append((f"{field_name.replace('_', ' ')} misses target."
                                   f"{field_name}", expr, lo, hi, ref, unit))
        for name, expr, lo, hi, ref, unit in conditions:
            self.limit(name, expr / ref, lo / ref, hi / ref, scale=ref, unit=unit)

    def finals(self, phases, x_end, duration):
        """The final quantities by name, as expressions: every state and model output at
        the end (with the last controls), ``final_time`` and the loss integrals (``ideal``,
        ``gravity_loss``, ``drag_loss``, ``steering_loss``, ``total_loss``; 0 unless an
        objective or target callable asks for them)."""
        problem, model = self.problem, self.model
        loss = {k: 0 for k in LOSS_RATES}
        if set(LOSS_RATES) <= set(self.needed):
            for phase in phases:
                for k in loss:
                    loss[k] = loss[k] + phase.T * ca.mtimes(phase.disc.rates[k],
                                                            ca.DM(phase.disc.weights))
        final = {}
        if self.objective_fn is not None or self.targets_fn is not None:
            last = phases[-1].plan
            p = self.stage_p[len(phases) - 1]
            out = binding.model_for(problem, last.stage).f(
                t=duration, x=x_end, u=model.unit_controls(phases[-1].U[:, -1]),
                p=p if isinstance(p, ca.MX) else ca.DM(p))
            final.update({k: v for k, v in out.items() if k != "xdot"})
        final.update({s.name: x_end[model.index(s.name)] for s in model.states})
        total = loss["gravity_loss_rate"] + loss["drag_loss_rate"] + loss["steering_loss_rate"]
        final.update(final_time=duration, total_loss=total, ideal=loss["ideal_rate"],
                     gravity_loss=loss["gravity_loss_rate"], drag_loss=loss["drag_loss_rate"],
                     steering_loss=loss["steering_loss_rate"])
        return final

    def user_targets(self, finals):
        """The targets of the ``targets`` callable, each scaled by its bounds (or 1)."""
        if self.targets_fn is None:
            return
        for name, (expr, lo, hi) in check_targets(self.targets_fn(finals)).items():
            ref = max(abs(lo) if np.isfinite(lo) else 0.0, abs(hi) if np.isfinite(hi) else 0.0,
                      1.0)
            self.limit(f"{name} misses its target", expr / ref, lo / ref, hi / ref, scale=ref)

    def objective(self, final, x_end, duration):
        """``(quantity, scale, sign)``: the problem's objective or the user's callable."""
        problem, model = self.problem, self.model
        if self.objective_fn is not None:  # a user expression, scaled by its guess value
            quantity = self.objective_fn(final)
            z_all, _, _, x0_all = self.V.vector()
            if self.parametric:
                syms, values = self.parameter_vector()
                at_guess = float(ca.Function("j0", [z_all, syms], [quantity])(x0_all, values))
            else:
                at_guess = float(ca.Function("j0", [z_all], [quantity])(x0_all))
            return quantity, max(abs(at_guess), 1e-9), 1.0
        sense, qty = parse_objective(problem.objective)
        speed, altitude = model.speed_altitude(x_end)
        v_ref = math.sqrt(problem.earth.mu / problem.earth.radius)  # circular speed
        quantity, qscale = {
            "final_mass": (x_end[model.index("m")], problem.vehicle.liftoff_mass),
            "final_speed": (speed, v_ref),
            "final_altitude": (altitude, 0.1 * problem.earth.radius),
            "final_time": (duration, self.t_total_guess),
            "total_loss": (final["total_loss"], v_ref),
        }[qty]
        return quantity, qscale, -1.0 if sense == "maximize" else 1.0

    def finish(self, phases, quantity, qscale, sign):
        """The NLP dict, the slacks' read-back and the extraction of the numbers."""
        J = sign * quantity / qscale
        if self.elastic:
            J = 1e-4 * J + sum(weight * expr for _, expr, weight in self.slacks)
        z, lbx, ubx, x0 = self.V.vector()
        slacks = [Slack(block, expr, weight, ca.Function("slack", [z], [expr]))
                  for block, expr, weight in self.slacks]
        zero = ca.DM.zeros(1)
        outs = [quantity, self.v_po if self.v_po is not None else zero,
                self.delta if self.delta is not None else zero,
                ca.vertcat(*self.tangent) if self.tangent is not None else ca.DM.zeros(2)]
        for phase in phases:
            outs += [phase.X, phase.U, phase.T, phase.t0, phase.points_x, phase.disc.points_u]
        outs = [ca.DM(v) if isinstance(v, (int, float)) else v for v in outs]
        C = self.C
        nlp = {"x": z, "f": J, "g": ca.vertcat(*C.g)}
        if self.parametric:
            syms, p0 = self.parameter_vector()
            nlp["p"] = syms
            extract = ca.Function("extract", [z, syms], outs)
        else:
            extract, p0 = ca.Function("extract", [z], outs), None
        return NLP(nlp, lbx, ubx, x0, np.concatenate(C.lb), np.concatenate(C.ub), C, phases,
                   self.scale, qscale, sign, extract, slacks, (self.traj, self.guesses, self.t_po),
                   tuple(spec for _, spec, _ in self.params), p0, np.concatenate(self.V.s))

    def parameter_vector(self):
        """``(MX column of the parameters, their values)`` (empty unless parametric)."""
        if not self.params:
            return ca.MX(0, 1), np.zeros(0)
        return (ca.vertcat(*(s for s, _, _ in self.params)),
                np.concatenate([v for _, _, v in self.params]))


def check_targets(found):
    """``{name: (expression, lower, upper)}`` from a targets callable's result, bounds as
    floats (``lower == upper`` for an equality; +-inf for one side)."""
    from ..validation import ProblemError

    if not isinstance(found, dict):
        raise ProblemError(f"targets(q) returned {type(found).__name__}: give a dict "
                           "{name: (expression, lower, upper)}")
    out = {}
    for name, spec in found.items():
        try:
            expr, lo, hi = spec
            lo, hi = float(lo), float(hi)
        except (TypeError, ValueError):
            raise ProblemError(f"targets: {name!r} = {spec!r}: give (expression, lower, "
                               "upper) with numbers for the bounds") from None
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise ProblemError(f"targets: {name!r} bounds [{lo:g}, {hi:g}]: lower must not "
                               "exceed upper")
        out[str(name)] = (expr, lo, hi)
    return out


def _linear_tangent_parameters(V, traj, steering):
    """Decision variables ``(a, b)`` of the linear tangent law tan(theta) = a + b t (b in
    1/s), started from a straight-line fit of tan(theta) over the guess's burns (theta
    held below 89 deg, where the tangent is steep)."""
    burn = np.isin(traj.phase, [i for i, n in enumerate(traj.phase_names) if "rise" not in n])
    t = traj.time[burn] if burn.any() else traj.time
    theta = np.clip(traj[steering][burn] if burn.any() else traj[steering], -1.55, 1.55)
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
    u_nodes = {k: np.interp(t_nodes, t_guess, v) for k, v in u_guess.items()}
    steering, conditions = model.steering_controls(V.add, problem, ph, n, u_nodes)
    return ca.vertcat(eta, steering), conditions
