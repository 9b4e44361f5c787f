"""Optimal ascent by direct collocation of the model Functions, solved by IPOPT.

The problem (:class:`~ascent_opt.problem.Problem`) says *what*; a transcription
(:class:`~ascent_opt.nlp.transcription.HermiteSimpson` or
:class:`~ascent_opt.nlp.transcription.Radau`) says *how*. :mod:`ascent_opt.nlp.assembly` assembles
the NLP; this module solves it (IPOPT, its options checked, Ctrl-C honoured), reads the
solution back (states, controls, loss budget, LGR costates), names what is violated when
it fails (an elastic re-solve), and has the solution re-flown and verified
(:mod:`ascent_opt.simulation.reflight`, :mod:`ascent_opt.nlp.verify`), refining the mesh until it is
(:mod:`ascent_opt.nlp.refine`).
"""

import contextlib
import logging
import math
import os
import re
import sys
import tempfile
import time
from dataclasses import replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ..interrupt import in_thread, interruptible
from ..models import binding
from ..models.dynamics import LOSS_RATES
from ..models.signals import names
from ..pathlimits import active
from ..phases import PhasePlan, plan_phases
from ..problem import STEERING, Problem, require_problem
from ..validation import ProblemError, flag
from . import points
from .assembly import build, default_method, per_phase
from .assembly import guess as cut_guess
from .refine import (
    refine_until_verified,
    solution_trajectory,
    with_discretization_estimate,
    with_resimulation,
)
from .solution import PhaseResult, Solution, SolveError
from .transcription import HermiteSimpson, Radau, Transcription, Trapezoidal
from .verify import Verdict, failed

#: IPOPT defaults. The adaptive barrier update takes 17-33 iterations on the bundled
#: problems where the monotone one takes 21-108, depending on the initial guess.
DEFAULT_IPOPT = {"tol": 1e-8, "max_iter": 3000, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}


def solve(problem: Problem, method: Transcription | tuple | None = None,
          steering: str | None = None, *,
          objective=None, targets=None, ipopt: dict | None = None,
          warm_start: Solution | None = None, continuation: str = "auto", refine: bool = True,
          mesh_tolerance: float | None = None, max_refinements: int | None = None,
          raise_on_failure: bool = False, resimulate: bool = True, log_file=None,
          progress=None, reuse=None) -> Solution:
    """Solve the optimal ascent of ``problem`` and verify it by an independent re-flight.

    Parameters
    ----------
    method : Trapezoidal, HermiteSimpson or Radau, or one per phase
        Transcription (default :func:`default_method`): the first mesh.
    steering : str
        Override ``problem.steering``: ``gravity_turn``, ``free`` or ``vertical``.
    objective : callable
        ``objective(q) -> expression to minimize``, q a dict of CasADi expressions
        of the final states by name (``V``, ``gamma``, ``h``, ``range``, ``m``), every
        model output at the end (``dynamic_pressure``, ``flight_path_angle``, ...),
        ``final_time`` and the loss integrals (``ideal``, ``gravity_loss``,
        ``drag_loss``, ``steering_loss``, ``total_loss``), SI units. Replaces
        ``problem.objective``; ``Solution.objective`` is then its value.
    targets : callable
        ``targets(q) -> {name: (expression, lower, upper)}`` with q as for ``objective``:
        final conditions of your own (``lower == upper`` for an equality, +-inf for one
        side), held by the NLP and checked on the re-flight like the problem's targets
        (0.1 % of the larger bound, at least 1e-3 in the expression's unit).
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
        A solve whose re-flight meets every check is solved once more, from its solution,
        on a mesh twice as fine (every interval split in two): the objective's change is
        its discretization error estimate (the verdict's ``objective discretization``
        check, kept as ``Solution.finer``), which must be within the objective tolerance
        for the solve to be verified; ``refine=False`` keeps the given mesh all the same.
        ``True`` (default): while the solution is converged but not verified (its
        re-flight misses a path limit, a target or the objective, or the discretization
        estimate is too large: the finer solve is then the next pass), split the mesh
        intervals where the error estimate is largest or where the re-flight exceeds a
        limit, and solve again from the last solution; at most ``max_refinements``
        passes (default ``problem.verification.max_refinements``). A refinement that no
        longer reduces the misses stops as *stalled*. ``refinement`` and
        ``mesh_history`` say how it went.
    mesh_tolerance : float
        Also refine until every interval's error estimate (the relative miss of an
        explicit integration across it, :func:`ascent_opt.nlp.refine.interval_errors`)
        is below this.
    resimulate : bool
        Re-fly the optimum with CVODES and verify it (default). ``False`` leaves the
        outcome ``unverified``, which is not a success.
    raise_on_failure : bool
        Raise :class:`SolveError` unless the solution is verified.
    log_file : str
        Append IPOPT's log of every solve this makes (continuation, refinement passes) to
        this file (nothing is printed on stdout).
    progress : bool or callable
        ``True`` logs each IPOPT iteration (objective, infeasibility) at INFO on the logger
        ``ascent_opt.progress`` (to stderr unless logging is configured otherwise); a
        callable receives ``(iteration, objective, infeasibility)``.
    reuse : SolverCache or bool
        Solve on the cache's NLP and IPOPT solver of this problem's structure (built on
        first use; :mod:`ascent_opt.nlp.reuse`), starting from its nearest finished case:
        for many problems that differ in thrust, Isp, C_D, limits. ``True``: a fresh
        cache (reused by the refinement passes only). The reading of the solution, the
        re-flight, the verdict and the refinement are those of ``problem``. Unless
        ``ipopt`` sets ``tol``, a shared solve converges to the cache's ``tol`` (1e-10):
        it starts elsewhere and scales its variables by another case's guess, so at the
        default 1e-8 two solves of one NLP agree to about 5e-8 in the objective; at 1e-10
        the shared answer is within 1e-9 of the NLP's optimum, a rebuilt one within 1e-8.
        Not with ``log_file`` or ``progress`` (those solves are built afresh), nor for a
        solve that does not converge (solved again afresh, so its diagnosis is a rebuilt
        solve's).

    Returns
    -------
    Solution
        ``success`` only if verified; ``verdict`` names every miss or IPOPT's failure.
    """
    require_problem(problem)
    method = _checked_method(method or default_method(problem))
    steering = _checked_steering(problem, steering)
    ipopt = _checked_ipopt(ipopt)
    if continuation not in ("auto", "always", "never"):
        raise ProblemError(f"continuation = {continuation!r}: must be one of 'auto', "
                           "'always', 'never'")
    if mesh_tolerance is not None and not (isinstance(mesh_tolerance, (int, float))
                                           and mesh_tolerance > 0):
        raise ProblemError(f"mesh_tolerance = {mesh_tolerance!r}: must be a positive number")
    flag("refine", refine)
    flag("resimulate", resimulate)
    if max_refinements is not None and (isinstance(max_refinements, bool) or not isinstance(
            max_refinements, int) or max_refinements < 0):
        raise ProblemError(f"max_refinements = {max_refinements!r}: must be a whole number, "
                           "0 or more")
    budget = problem.verification.max_refinements if max_refinements is None else max_refinements
    kw = {"ipopt": ipopt, "log_file": log_file, "objective": objective, "targets": targets,
          "progress": progress, "reuse": _checked_reuse(reuse)}
    can_continue = (steering == "free" and warm_start is None
                    and binding.model_for(problem).gravity_turn)
    if can_continue and continuation == "always":  # a start only: not verified further
        warm_start = _solve_once(problem, method, "gravity_turn", None, True, **kw)
        if not warm_start.converged:
            warm_start = None
    cache = kw["reuse"]
    first = method  # with a cache: start on the mesh the structure's cases verified on
    if cache is not None and warm_start is None and refine and mesh_tolerance is None:
        first = cache.mesh_for(problem, method, steering) or method
    retry = can_continue and continuation == "auto"  # a failure is diagnosed only if final
    sol = _solve_once(problem, first, steering, warm_start, resimulate, diagnose=not retry,
                      **kw)
    if not sol.converged and retry:
        again = solve(problem, method, steering, continuation="always", refine=False,
                      resimulate=resimulate, **kw)
        sol = again if again.converged else _diagnosed(
            sol, {**DEFAULT_IPOPT, **(kw["ipopt"] or {})}, kw["targets"])
    if sol.converged and resimulate and (refine or mesh_tolerance is not None):
        sol = refine_until_verified(sol, mesh_tolerance,
                                    budget if refine else max_refinements or 6, _resolve(kw))
    elif sol.converged and resimulate:  # on this mesh alone: its discretization estimated
        sol = with_discretization_estimate(sol, _resolve(kw))
    if cache is not None and first is method and sol.success and sol.method != (method,) * len(
            sol.method):
        cache.remember_mesh(problem, method, steering, sol.method)
    if raise_on_failure and not sol.success:
        raise SolveError(sol)
    return sol


def _resolve(kw):
    """``solve_on(sol, methods, resimulate=True) -> Solution``: a solve on a new mesh from
    ``sol`` (re-flown and verified unless ``resimulate=False``)."""
    def solve_on(sol, methods, resimulate=True):
        guess = cut_guess(sol.problem, sol.plan, sol.steering, solution_trajectory(sol))
        return _solve_once(sol.problem, methods, sol.steering, None, resimulate, guess=guess,
                           **kw)
    return solve_on


def _checked_reuse(reuse):
    """The SolverCache to solve on (None: none)."""
    from .reuse import SolverCache

    if reuse is None or reuse is False:
        return None
    if reuse is True:
        return SolverCache()
    if not isinstance(reuse, SolverCache):
        raise ProblemError(f"reuse = {reuse!r}: give True or a SolverCache "
                           "(ascent_opt.nlp.reuse)")
    return reuse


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
        _progress_logger().info(f"ipopt iter {iteration:4d}  objective {objective:+.8e}  "
                                f"infeasibility {infeasibility:.2e}")


#: The logger of ``progress=True`` (IPOPT's iterations, at INFO).
PROGRESS_LOGGER = "ascent_opt.progress"


class _Stderr(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is when it writes (not when it was made)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _progress_logger():
    """The progress logger. Without a handler of its own it gets one that writes the lines
    to stderr (and stops passing them up, so they are not shown twice); give it your own
    handler to send them elsewhere."""
    log = logging.getLogger(PROGRESS_LOGGER)
    if not log.handlers:
        handler = _Stderr()
        handler.setFormatter(logging.Formatter("%(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False
    return log


def _solve_once(problem, method, steering, warm_start, resimulate, ipopt=None, log_file=None,
                objective=None, targets=None, guess=None, progress=None, reuse=None,
                diagnose=True):
    t0 = time.perf_counter()
    if warm_start is not None:
        guess = _guess_from_solution(problem, warm_start, steering)
    opts = dict(DEFAULT_IPOPT)
    if log_file:
        opts.update({"output_file": str(log_file), "file_print_level": 5,
                     "file_append": "yes"})  # every pass: continuation, refinement
    opts.update(ipopt or {})
    if reuse is not None and warm_start is None and not log_file and not progress:
        shared_opts = opts if "tol" in (ipopt or {}) else {**opts, "tol": reuse.tol}
        shared = reuse.solve(problem, method, steering, shared_opts, objective, targets, guess)
        if shared is not None:  # else: solved afresh below, failures included
            return _finished(problem, method, steering, shared.built, shared.result,
                             shared.stats, opts, shared.build_seconds, shared.solve_seconds,
                             objective, targets, resimulate, p=shared.p,
                             parametric=shared.parametric)  # planned for this case's numbers
    built, plan, traj = build(problem, method, steering, guess, objective=objective,
                              targets=targets)
    nlp_opts = {"ipopt": opts, "print_time": False, "error_on_fail": False}
    monitor = None
    if progress:
        monitor = _Progress(built, progress)
        nlp_opts["iteration_callback"] = monitor
    solver = in_thread(ca.nlpsol, "ascent", "ipopt", built.nlp, nlp_opts)  # Ctrl-C: at once
    build_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    with interruptible():
        res = solver(x0=built.x0, lbx=built.lbx, ubx=built.ubx, lbg=built.lbg, ubg=built.ubg)
    solve_s = time.perf_counter() - t1
    return _finished(problem, method, steering, built, res, solver.stats(), opts, build_s,
                     solve_s, objective, targets, resimulate, plan=plan, diagnose=diagnose)


def _finished(problem, method, steering, built, res, stats, opts, build_s, solve_s, objective,
              targets, resimulate, plan=None, p=None, parametric=None, diagnose=True):
    """The Solution of an IPOPT result on ``built`` (its parameters ``p`` if parametric,
    read from a problem by ``parametric``), diagnosed if it failed (``diagnose=False``:
    later, by :func:`_diagnosed`, if no retry succeeds), re-flown and verified if asked."""
    if plan is None:
        plan = plan_phases(problem, steering)
    status = stats.get("return_status", "unknown")
    converged = bool(stats.get("success", False)) and status in (
        "Solve_Succeeded", "Solved_To_Acceptable_Level")
    sol = _solution(problem, method, steering, plan, built, res, status, converged,
                    iteration_count(stats, opts["max_iter"]), build_s, solve_s, p)
    if parametric is not None:  # the parameter multipliers: sensitivities without assembly
        sol.raw.update(lam_p=np.asarray(res["lam_p"]).ravel(), parametric=parametric)
    sol = replace(sol, objective_function=objective, targets_function=targets)
    if not converged:
        return _diagnosed(sol, opts, targets) if diagnose else replace(
            sol, verdict=failed(status, sol.diagnosis))
    if not resimulate:
        return replace(sol, verdict=Verdict("unverified", ("not re-flown (resimulate=False)",)))
    return with_resimulation(sol)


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
              solve_s, p=None):
    from ..simulation.losses import LossBudget

    z = np.asarray(res["x"]).ravel()
    values = built.values(z, p)
    model = binding.model_for(problem, 0)
    state_names = names(model.states)
    control_names = names(model.controls)
    lam = np.asarray(res["lam_g"]).ravel()
    phases = []
    q = dict.fromkeys(LOSS_RATES, 0.0)  # loss integrals over the phases, m/s
    methods = per_phase(method, len(plan))
    for ph, method, val, nlp_phase in zip(plan, methods, values.phases, built.phases,
                                          strict=True):
        T, t0, X, U = val.T, val.t0, val.X, val.U
        t_pts = t0 + method.points_tau * T
        rates = points.point_outputs(problem, ph, val.points_x, val.points_u)
        outputs = {k: v for k, v in rates.items() if k != "xdot"}
        for k in LOSS_RATES:
            q[k] += T * float(outputs[k] @ nlp_phase.disc.weights)
        costates = ham = None
        w = method.costate_weights()
        if w is not None:
            free, scale = nlp_phase.free, built.scale
            nu = lam[nlp_phase.dynamics.rows].reshape(len(free), -1, order="F")
            # lambda_i = nu_i / (scale w_i) in objective units; J was divided by obj_scale
            lam_phys = np.full((model.nx, nu.shape[1]), np.nan)  # held states: none
            lam_phys[free] = (-nu / (scale[free, None] * w[None, :]) * built.obj_scale
                              * built.obj_sign)
            costates = {n: lam_phys[j] for j, n in enumerate(state_names)}
            ham = np.sum(lam_phys[free] * rates["xdot"][free], axis=0)
        phases.append(PhaseResult(
            ph.name, t0 + method.state_tau * T, {n: X[j] for j, n in enumerate(state_names)},
            t0 + method.control_tau * T, {n: U[j] for j, n in enumerate(control_names)}, t_pts,
            {n: val.points_x[j] for j, n in enumerate(state_names)}, outputs, costates, ham))
    v0_rel, rotation = binding.budget_start(problem)
    x_end = np.array([phases[-1].states[n][-1] for n in state_names])
    v_end = float(model.speed_altitude(ca.DM(x_end))[0])
    losses = LossBudget(q["ideal_rate"], q["gravity_loss_rate"], q["drag_loss_rate"],
                        q["steering_loss_rate"], rotation, v_end - v0_rel)
    has_rise = any(p.ends_at_pitchover for p in plan)
    kick = any(p.kick_after for p in plan)
    diagnosis = () if converged else _diagnose(built, np.asarray(res["g"]).ravel(), z)
    return Solution(
        problem, methods, steering, converged, status, iters, values.objective,
        build_s, solve_s, tuple(phases), plan,
        values.pitchover_speed if has_rise else None,
        math.degrees(values.pitchover_angle) if kick else None,
        losses, diagnosis, raw={"z": z, "lam_g": lam, "lam_x": np.asarray(res["lam_x"]).ravel(),
                                "guess": built.guess, "scale": built.scale,
                                "obj_scale": built.obj_scale, "obj_sign": built.obj_sign},
        shadow_prices=shadow_prices(problem, built, np.asarray(res["g"]).ravel(), lam)
        if converged and not built.slacks else {},
        linear_tangent=values.linear_tangent if any(p.law for p in plan) else None)


def shadow_prices(problem, built, g, lam):
    """d(optimal objective) / d(limit) of every path limit in force (objective unit per
    unit of the Limits field: m/s per Pa of q_max, kg per g0 of n_max), 0 where inactive.

    A limit's rows are r = output / value <= 1 (>= -1 two-sided); by the envelope theorem
    dJ/dvalue = sum of lam_i dr_i/dvalue = -sum lam_i r_i / value over its rows, J the
    scaled objective sign * quantity / scale, from IPOPT's constraint multipliers."""
    out = {}
    for pl in active(problem.limits):
        rows = [b.rows for b in built.constraints.blocks if b.name == pl.label]
        if not rows:
            continue
        value = pl.value(problem.limits)
        dJ = -sum(float(lam[r] @ g[r]) for r in rows) / value
        out[pl.field] = built.obj_sign * built.obj_scale * dJ * pl.value_rate(problem.limits)
    return out


def _diagnose(built, g, z):
    """Named constraints most violated at the last iterate, largest first."""
    out = []
    times = {}
    for block in built.constraints.blocks:
        sl, name = block.rows, block.name
        gv = g[sl]
        viol = np.maximum(gv - built.ubg[sl], built.lbg[sl] - gv)
        if viol.size == 0 or np.max(viol) <= 1e-6:
            continue
        k = np.flatnonzero(viol > 1e-6)
        if block.times is not None:
            if name not in times:
                times[name] = np.asarray(ca.Function("t", [built.nlp["x"]],
                                                     [block.times])(z)).ravel()
            tt = times[name]
            where = f" between t = {tt[k[0]]:.1f} s and {tt[k[-1]]:.1f} s"
        else:
            where = ""
        amount = np.max(viol) * block.scale
        out.append((amount / max(block.scale, 1e-300),
                    f"{name} by {_amount(amount, block.unit)}{where}"))
    out.sort(key=lambda a: -a[0])
    return tuple(msg for _, msg in out[:5])


def _diagnosed(sol, opts, targets):
    """A failed solve with the limits and targets that cannot hold (the least-violation
    re-solve, :func:`_elastic_diagnosis`) in its diagnosis and verdict."""
    found = _elastic_diagnosis(sol.problem, sol.method, sol.steering, opts, targets)
    if found:
        sol = replace(sol, diagnosis=found)
    return replace(sol, verdict=failed(sol.status, sol.diagnosis))


def _amount(value, unit):
    """A constraint violation as text with its unit: radians in degrees, a residual
    without a physical unit marked as scaled."""
    if unit == "rad":
        return f"{math.degrees(value):.3g} deg"
    return f"{value:.3g} {unit}" if unit else f"{value:.3g} (scaled)"


def _elastic_diagnosis(problem, method, steering, opts, targets=None):
    """Least-violation re-solve: the path limits and targets that cannot hold, by how much
    and when, e.g. ``q exceeds max_dynamic_pressure by 18 kPa between t = 55 s and 80 s``.
    Empty if the elastic problem does not converge either."""
    built, _, _ = build(problem, method, steering, elastic=True, targets=targets)
    opts = {**opts, "max_iter": min(int(opts.get("max_iter", 500)), 500)}
    solver = in_thread(ca.nlpsol, "elastic", "ipopt", built.nlp,
                       {"ipopt": opts, "print_time": False, "error_on_fail": False})
    with interruptible():
        res = solver(x0=built.x0, lbx=built.lbx, ubx=built.ubx, lbg=built.lbg, ubg=built.ubg)
    if not solver.stats().get("success", False):
        return ()
    z = np.asarray(res["x"]).ravel()
    found = []  # an elastic row holds value - slack <= bound: at the relaxed limit, g = bound
    g = np.asarray(res["g"]).ravel()
    for slack in built.slacks:
        block = slack.block
        excess = float(np.asarray(slack.value(z)).ravel()[0])
        if excess <= 1e-5:
            continue
        where = ""
        if block.times is not None:  # the span where the relaxed limit is reached
            rows = block.rows
            k = np.flatnonzero(g[rows] >= built.ubg[rows] - 1e-4)
            tt = np.asarray(ca.Function("t", [built.nlp["x"]], [block.times])(z)).ravel()
            if k.size:
                where = f" between t = {tt[k[0]]:.1f} s and {tt[k[-1]]:.1f} s"
        found.append((excess, f"{block.name} by {_amount(excess * block.scale, block.unit)}"
                      f"{where}"))
    found.sort(key=lambda a: -a[0])
    return tuple(msg for _, msg in found)


def _guess_from_solution(problem, sol, steering):
    """A guess from an earlier solution: its re-flown trajectory cut into our phases."""
    if sol.resimulation is None:
        raise ValueError("warm_start needs a solution solved with resimulate=True")
    return cut_guess(problem, plan_phases(problem, steering), steering, sol.resimulation)


__all__ = ["HermiteSimpson", "Radau", "Trapezoidal", "solve", "Solution", "SolveError",
           "PhaseResult", "PhasePlan", "plan_phases", "default_method", "per_phase", "build"]
