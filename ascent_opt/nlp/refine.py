"""Mesh refinement toward a verified solution.

A solve whose re-flight misses is solved again on a finer mesh: the intervals split are
those whose error estimate (:func:`interval_errors`: CVODES across the interval from the
collocated state at its start, flown with the solution's own control interpolant, as the
re-flight flies it) is largest, and those where the re-flight exceeds a path limit. A solve
whose re-flight meets everything is solved once more on a mesh twice as fine
(:func:`with_discretization_estimate`): the change of the objective is its discretization
error estimate, which must be within the objective tolerance; where it is not, that finer
solve is the next pass. The refinement stops when the solution is verified, when its budget
of passes is spent, or when a pass no longer reduces either the error estimate or the worst
miss (stalled).
"""

import math
from dataclasses import replace

import numpy as np

from ..models import binding
from ..models.signals import names
from ..pathlimits import active
from ..simulation import reflight
from ..simulation import simulate as sim
from ..simulation.reflight import control_law
from ..simulation.trajectory import Event, Trajectory
from .verify import (
    DISCRETIZATION,
    Verdict,
    discretization_check,
    estimated,
    verify,
    with_discretization,
)

#: One of two refinement passes must cut the worst miss (relative to its allowance) below
#: this factor times the best before them, or the refinement has stalled.
STALL_FACTOR = 0.9
#: Intervals whose error estimate is within this factor of the largest are split when the
#: re-flight misses a target or the objective.
SPLIT_FRACTION = 0.2


def refine_until_verified(sol, tol, budget, solve_on):
    """Split mesh intervals and solve again (``solve_on(sol, methods)``) until ``sol`` is
    verified (its objective's discretization error estimate included and, with ``tol``,
    every interval's error estimate below it), the budget of passes is spent or the
    refinement stalls. Returns the verified solution, or else the pass whose re-flight
    missed least, the reason the refinement stopped in ``refinement`` and among the
    verdict's reasons; ``mesh_history`` lists every pass as ``(nodes, largest error
    estimate, worst miss / allowance)``."""
    history, best = [], None
    for k in range(budget + 1):
        if sol.resimulation is None:  # the re-flight failed: nothing to refine from
            return sol
        if k == 0 and sol.success and tol is None:
            sol = with_discretization_estimate(sol, solve_on)
            if sol.success:
                return sol  # verified on the first mesh: nothing to refine
        try:
            errors = interval_errors(sol)
        except sim.SimulationError as e:
            return _stopped(best or sol, f"mesh refinement stopped: {e}", history, tol)
        worst_err = max(float(e.max()) for e in errors)
        sol = replace(sol, mesh_errors=tuple(float(e.max()) for e in errors))
        if sol.success and (tol is None or worst_err <= tol):
            sol = with_discretization_estimate(sol, solve_on)
        history.append((_nodes(sol.method), worst_err, sol.verdict.worst()))
        if sol.success and (tol is None or worst_err <= tol):
            return replace(sol, mesh_history=tuple(history),
                           refinement=f"verified after {k} refinements" if k else "")
        if best is None or _rank(sol, tol) <= _rank(best, tol):
            best = sol
        if k == budget:
            why = f"mesh refinement budget spent ({budget} passes, {history[-1][0]} nodes)"
            return _stopped(best, why, history, tol)
        why = _stall(history, tol is not None and sol.success)
        if why:
            return _stopped(best, why, history, tol)
        nxt = _next_pass(sol, errors, tol, solve_on)
        if not nxt.converged:
            why = (f"mesh refinement stopped: the solve on {_nodes(nxt.method)} nodes failed "
                   f"({nxt.status})")
            return _stopped(best, why, history, tol)
        sol = nxt
    return sol


def finer_mesh(methods):
    """Each phase's transcription with every interval split in two."""
    return tuple(m.refined(np.arange(m.count)) for m in methods)


def with_discretization_estimate(sol, solve_on):
    """``sol`` with the objective's discretization error estimate in its verdict (once):
    the solve on a mesh twice as fine (:func:`finer_mesh`, ``solve_on(sol, methods)``,
    started from ``sol``), kept as ``sol.finer``. Only for a solve whose re-flight meets
    every other check (the others are inaccurate already)."""
    if not sol.success or estimated(sol.verdict):
        return sol
    finer = solve_on(sol, finer_mesh(sol.method), resimulate=False)
    check = discretization_check(sol, finer, sol.problem.verification.target)
    return replace(sol, verdict=with_discretization(sol.verdict, check),
                   finer=replace(finer, finer=None) if finer.converged else None)


def _next_pass(sol, errors, tol, solve_on):
    """The next refinement pass: the finer solve of the discretization estimate where that
    estimate missed (solved already), else a solve with the intervals of
    :func:`_intervals_to_split` split."""
    missed = any(c.name == DISCRETIZATION and not c.ok for c in sol.verdict.checks)
    if missed and sol.finer is not None:
        return with_resimulation(replace(sol.finer, verdict=None))
    methods = tuple(m.refined(s) if len(s) else m for m, s in
                    zip(sol.method, _intervals_to_split(sol, errors, tol), strict=True))
    return solve_on(sol, methods)


def _nodes(methods):
    return sum(len(m.state_tau) for m in methods)


def _stall(history, estimate_only):
    """Why the refinement has stalled ("" if it has not): two passes in a row have not cut
    the worst miss (or, with ``estimate_only``, the largest error estimate) below
    STALL_FACTOR times the best before them."""
    if len(history) < 3:
        return ""
    k, what = (1, "the error estimate") if estimate_only else (2, "the re-flight's worst miss")
    before = min(h[k] for h in history[:-2])
    last = min(history[-1][k], history[-2][k])
    if last <= STALL_FACTOR * before:
        return ""
    n, e = history[-1][0], history[-1][1]
    return (f"mesh refinement stalled at {n} nodes: {what} no longer falls "
            f"({before:.3g} -> {history[-1][k]:.3g}{'' if estimate_only else ' of its allowance'}"
            f"; error estimate {e:.2g})")


def _rank(sol, tol):
    """Which pass a refinement that ends unmet returns, the least first: a verified one
    before any other; among them, with a mesh tolerance, the smallest error estimate, else
    the smallest miss of its re-flight."""
    return (not sol.success, max(sol.mesh_errors) if tol is not None else sol.verdict.worst())


def _stopped(sol, why, history, tol=None):
    """``sol`` with the reason its refinement ended, added to an unverified verdict; with
    a mesh tolerance that ``sol`` does not meet, a verified one becomes inaccurate (the
    accuracy asked for is not reached). ``why`` names the pass returned where it is not
    the last."""
    err = max(sol.mesh_errors, default=math.nan)
    if history and _nodes(sol.method) != history[-1][0]:
        why += (f"; the pass returned is the one on {_nodes(sol.method)} nodes "
                f"(error estimate {err:.2g})")
    verdict = sol.verdict
    if verdict is not None and sol.success and tol is not None and not err <= tol:
        verdict = replace(verdict, outcome="inaccurate", reasons=verdict.reasons + (
            f"mesh error estimate {err:.2g} is above mesh_tolerance {tol:g}",))
    if verdict is not None and not verdict.success:
        verdict = replace(verdict, reasons=verdict.reasons + (why,))
    return replace(sol, refinement=why, verdict=verdict, mesh_history=tuple(history))


def _intervals_to_split(sol, errors, tol):
    """Per phase, the mesh intervals to split: where the error estimate exceeds ``tol``,
    where the re-flight exceeds a path limit, and, when the re-flight misses a target or
    the objective, where the error estimate is within SPLIT_FRACTION of the largest."""
    worst = max(float(e.max()) for e in errors)
    misses_end = any(not c.ok and not c.name.startswith("max_") for c in sol.verdict.checks)
    split = []
    for e in errors:
        marks = set()
        if tol is not None:
            marks |= set(np.flatnonzero(e > tol).tolist())
        if misses_end:
            marks |= set(np.flatnonzero(e >= SPLIT_FRACTION * worst).tolist())
        split.append(marks)
    flight, allowed = sol.resimulation, sol.problem.verification.path_limit
    for pl in active(sol.problem.limits):
        over = pl.excess(flight, sol.problem.limits) > 0.5 * allowed
        for i, (res, method) in enumerate(zip(sol.phases, sol.method, strict=True)):
            t = flight.time[over & (flight.phase == i)]
            if t.size:
                T = max(float(res.time[-1] - res.time[0]), 1e-300)
                tau = np.clip((t - res.time[0]) / T, 0.0, 1.0 - 1e-12)
                split[i] |= set(np.searchsorted(method.breaks, tau, side="right") - 1)
    if not any(split):  # nothing pointed anywhere: split the worst interval of each phase
        split = [{int(np.argmax(e))} for e in errors]
    return [np.array(sorted(s), dtype=int) for s in split]


def solution_trajectory(sol):
    """The collocated solution as a Trajectory (states, controls, speed and altitude at
    the state nodes), to start the next mesh from."""
    times, phase, series, events = [], [], {}, []
    for i, (ph, res) in enumerate(zip(sol.plan, sol.phases, strict=True)):
        times.append(res.time)
        phase.append(np.full(len(res.time), i))
        for n, v in res.states.items():
            series.setdefault(n, []).append(v)
        for n, v in res.controls.items():
            series.setdefault(n, []).append(np.interp(res.time, res.control_time, v))
        for n in ("speed", "altitude"):  # where a phase ends on them (a tower), by name
            if n in res.outputs and n not in res.states:
                series.setdefault(n, []).append(np.interp(res.time, res.point_time,
                                                          res.outputs[n]))
        if ph.ends_at_pitchover:
            events.append(Event("pitchover", float(res.time[-1])))
        if not ph.coast and not ph.ends_at_pitchover:
            events.append(Event("burnout", float(res.time[-1])))
    series = {n: np.concatenate(v) for n, v in series.items()}
    return Trajectory(sol.problem.model, np.concatenate(times), series, np.concatenate(phase),
                      tuple(p.name for p in sol.plan), tuple(events), sol.losses)


def interval_errors(solution):
    """Per phase, the largest state error of each mesh interval: the collocated state at
    the interval's end against CVODES started from the collocated state at its start and
    flown with the solution's controls. Each state's error is relative to how much that
    state changes over the phase (not to its size: an altitude error is measured against
    the altitude gained, not the Earth radius)."""
    problem = solution.problem
    scale = binding.state_scale(problem)
    out = []
    for ph, res, method in zip(solution.plan, solution.phases, solution.method, strict=True):
        model = binding.model_for(problem, ph.stage)
        X = np.vstack([res.states[n] for n in names(model.states)])
        t0, T = float(res.time[0]), float(res.time[-1] - res.time[0])
        kind, tau, w = control_law(problem, ph, res, method, t0)
        integ = sim.integrators(model, kind, tau)
        p = binding.stage_parameters(problem, ph.stage, ph.vertical)
        ref = np.maximum(np.ptp(X, axis=1), 1e-6 * scale)
        ends = np.searchsorted(method.state_tau, method.breaks)
        errs = []
        for j in range(method.count):
            xa, xb = X[:, ends[j]], X[:, ends[j + 1]]
            step = integ.step(x0=xa / scale, p=np.concatenate(
                [[t0 + method.breaks[j] * T, method.widths[j] * T], scale, p, w]))
            x_int = np.asarray(step["xf"]).ravel() * scale
            errs.append(float(np.max(np.abs(x_int - xb) / ref)))
        out.append(np.array(errs))
    return tuple(out)


def with_resimulation(sol):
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
