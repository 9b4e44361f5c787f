"""Trade studies and dispersions: one problem, many cases, a table of results.

::

    from ascent_opt import HermiteSimpson, load_problem
    from ascent_opt.study import Normal, study

    result = study(load_problem("ascent200"),
                   vary={"limits.max_dynamic_pressure": [30e3, 40e3, 50e3],
                         "vehicle.stages[0].thrust_vac": [1.8e6, 1.9e6, 2.0e6]},
                   method=HermiteSimpson(40), workers=2, store="q_tw.csv")
    result.rows            # one dict per case, in case order
    result.to_pandas()     # the same as a DataFrame

A varied input is named by its path in the problem file (:func:`get_path`,
:func:`set_path`): ``"limits.max_dynamic_pressure"``, ``"vehicle.stages[0].isp_vac"``.
Each case is a copy of the problem made by :func:`dataclasses.replace`, so it is validated
again like any problem.

Designs: ``"grid"``, the cartesian product of value lists; ``"lhs"``, a Latin hypercube of
``n`` cases over distributions (:class:`Uniform`, :class:`Normal`,
:class:`TruncatedNormal`; each dimension's ``n`` equal-probability strata each hit once,
normals by their inverse CDF); ``"montecarlo"``, ``n`` independent draws. Case ``k``'s draw
depends only on ``seed`` and ``k`` (and, for a Latin hypercube, ``n``), so a study run
serially, in parallel or resumed gives the same table.

Each case is plain data in (the case's pickled Problem) and plain data out (a flat dict of
numbers and strings, SI units: kg, s, m, m/s, Pa; load factors in g0; losses ``loss_<term>``
in m/s), see :data:`SOLVE_OUTPUTS` and :data:`SIMULATE_OUTPUTS`. ``task`` may also be any
picklable top-level callable ``task(problem) -> dict``.

Execution: ``workers=1`` without a ``timeout`` runs the cases in this process; otherwise
each of ``workers`` worker processes (never threads: IPOPT is not thread-safe) runs one
case at a time, fed through a pipe. On Linux, from a process that runs no other Python
thread (a script, a terminal session; not a Jupyter kernel, which runs several), the
workers are forked: they start in milliseconds with this process's imported modules and
built CasADi Functions, and a script needs no ``__main__`` guard; elsewhere they are
spawned, importing the package afresh (about 0.6 s each), and a ``task`` must be
importable. Faults are data: a case that raises is recorded
failed with the exception's text; a case past ``timeout`` seconds is recorded failed
("timed out after X s") and its worker is terminated and replaced; a worker that dies
mid-case (a crash in native code, ``os._exit``) is recorded failed with its exit code and
replaced. The other cases are unaffected.

Workers end with the study's process however it ends (``kill -9`` included:
:func:`ascent_opt.forking.die_with_parent`).

Store and resume: with ``store="results.csv"`` each finished case is appended to the CSV
file as it finishes (one header line, one row per case: a case run again replaces its row,
the file rewritten atomically); running the same study again with the same store runs only
the cases not in it and returns the full table. One study writes a store at a time (it
holds the lock file ``results.csv.lock`` while it runs); :func:`read_table` may read the
store while it is written.
"""

import csv
import dataclasses
import glob
import hashlib
import io
import itertools
import math
import multiprocessing
import os
import re
import secrets
import signal
import stat
import sys
import time
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from statistics import NormalDist

import numpy as np

from .forking import die_with_parent, fork_context, may_start_processes
from .validation import ProblemError, flag, read_toml, show

DESIGNS = ("grid", "lhs", "montecarlo")
#: The most cases one study runs (its rows are kept in memory).
MAX_CASES = 1_000_000
TASKS = ("solve", "simulate")

#: Outputs of a ``task="solve"`` case (SI units; losses in m/s; load factors in g0).
SOLVE_OUTPUTS = (
    "outcome", "success", "status", "iterations", "objective", "final_mass", "final_time",
    "final_speed", "final_altitude", "loss_ideal", "loss_gravity", "loss_drag",
    "loss_steering", "loss_rotation", "loss_total", "max_q", "max_load_factor",
    "solve_seconds",
)
#: Outputs of a ``task="simulate"`` case (SI units; losses in m/s; load factors in g0).
SIMULATE_OUTPUTS = (
    "success", "message", "final_mass", "final_time", "final_speed", "final_altitude",
    "loss_ideal", "loss_gravity", "loss_drag", "loss_steering", "loss_rotation",
    "loss_total", "max_q", "max_load_factor",
)
#: Columns that are timings, different from run to run (left out when comparing tables).
TIMING_COLUMNS = ("solve_seconds", "seconds")


# ---------------------------------------------------------------- paths into a problem

_TOKEN = re.compile(r"([A-Za-z_]\w*)((?:\[\d+\])*)")


def _parse_path(path):
    """``"vehicle.stages[0].isp_vac"`` -> ``["vehicle", "stages", 0, "isp_vac"]``."""
    if not isinstance(path, str) or not path:
        raise ProblemError(f"path {show(path)}: give a dotted field path such as "
                           "'limits.max_dynamic_pressure' or 'vehicle.stages[0].isp_vac'")
    steps = []
    for part in path.split("."):
        m = _TOKEN.fullmatch(part)
        if m is None:
            raise ProblemError(f"path {path!r}: {part!r} is not a field name with optional "
                               "[index] (e.g. 'stages[0]')")
        steps.append(m.group(1))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return steps


def _where(steps):
    out = ""
    for s in steps:
        out += f"[{s}]" if isinstance(s, int) else (f".{s}" if out else s)
    return out or "the top level"


def _step(obj, step, steps_done, path):
    """The child ``step`` of ``obj`` (a dataclass field or a tuple element)."""
    here = _where(steps_done)
    if isinstance(step, int):
        if not isinstance(obj, tuple):
            raise ProblemError(f"path {path!r}: {here} is not a list, it cannot be indexed")
        if step >= len(obj):
            raise ProblemError(f"path {path!r}: index {step} out of range, {here} has "
                               f"{len(obj)} entries (0 to {len(obj) - 1})")
        return obj[step]
    if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
        raise ProblemError(f"path {path!r}: {here} = {show(obj)} has no fields")
    names = [f.name for f in dataclasses.fields(obj)]
    if step not in names:
        raise ProblemError(f"path {path!r}: unknown field {step!r} in {here}; allowed "
                           f"fields: {', '.join(names)}")
    return getattr(obj, step)


def get_path(problem, path):
    """The value of the problem input at ``path`` (``"vehicle.stages[0].thrust_vac"``)."""
    steps = _parse_path(path)
    obj = problem
    for k, step in enumerate(steps):
        obj = _step(obj, step, steps[:k], path)
    return obj


def set_path(problem, path, value):
    """A copy of ``problem`` with the input at ``path`` set to ``value``, every changed
    dataclass rebuilt by :func:`dataclasses.replace` and so validated again. A bad value
    raises ProblemError naming the path and the value; an unknown path one naming the path
    and the fields allowed at that level."""
    steps = _parse_path(path)

    def rebuilt(obj, k):
        if k == len(steps):
            return value
        step = steps[k]
        child = rebuilt(_step(obj, step, steps[:k], path), k + 1)
        if isinstance(step, int):
            return obj[:step] + (child,) + obj[step + 1:]
        return dataclasses.replace(obj, **{step: child})

    try:
        return rebuilt(problem, 0)
    except ProblemError as e:
        if str(e).startswith(f"path {path!r}") or str(e).startswith(f"{path} = "):
            raise
        raise ProblemError(f"{path} = {show(value)}: {e}") from None
    except (TypeError, ValueError) as e:
        raise ProblemError(f"{path} = {show(value)}: {e}") from None


# ---------------------------------------------------------------- distributions


def _number(where, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ProblemError(f"{where} = {show(value)}: must be a number")
    x = float(value)
    if not math.isfinite(x):
        raise ProblemError(f"{where} = {show(value)}: must be a finite number")
    return x


@dataclass(frozen=True)
class Uniform:
    """Uniform on ``[lo, hi]``."""

    lo: float
    hi: float

    def __post_init__(self):
        lo, hi = _number("Uniform.lo", self.lo), _number("Uniform.hi", self.hi)
        if not hi > lo:
            raise ProblemError(f"Uniform(lo={lo:g}, hi={hi:g}): hi must exceed lo")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    def ppf(self, u):
        """The value at cumulative probability ``u`` in [0, 1)."""
        return self.lo + u * (self.hi - self.lo)


@dataclass(frozen=True)
class Normal:
    """Normal of ``mean`` and standard deviation ``sd`` (> 0)."""

    mean: float
    sd: float

    def __post_init__(self):
        object.__setattr__(self, "mean", _number("Normal.mean", self.mean))
        sd = _number("Normal.sd", self.sd)
        if not sd > 0:
            raise ProblemError(f"Normal.sd = {sd:g}: must be positive")
        object.__setattr__(self, "sd", sd)

    def ppf(self, u):
        """The value at cumulative probability ``u`` in [0, 1)."""
        return NormalDist(self.mean, self.sd).inv_cdf(_open(u))


@dataclass(frozen=True)
class TruncatedNormal:
    """Normal of ``mean`` and ``sd`` restricted to ``[lo, hi]``."""

    mean: float
    sd: float
    lo: float
    hi: float

    def __post_init__(self):
        for name in ("mean", "sd", "lo", "hi"):
            object.__setattr__(self, name, _number(f"TruncatedNormal.{name}",
                                                   getattr(self, name)))
        if not self.sd > 0:
            raise ProblemError(f"TruncatedNormal.sd = {self.sd:g}: must be positive")
        if not self.hi > self.lo:
            raise ProblemError(f"TruncatedNormal(lo={self.lo:g}, hi={self.hi:g}): hi must "
                               "exceed lo")
        d = NormalDist(self.mean, self.sd)
        if d.cdf(self.hi) - d.cdf(self.lo) < 1e-12:
            raise ProblemError(f"TruncatedNormal(mean={self.mean:g}, sd={self.sd:g}, "
                               f"lo={self.lo:g}, hi={self.hi:g}): [lo, hi] holds no "
                               "probability; put the mean nearer the interval")

    def ppf(self, u):
        """The value at cumulative probability ``u`` in [0, 1)."""
        d = NormalDist(self.mean, self.sd)
        a, b = d.cdf(self.lo), d.cdf(self.hi)
        x = d.inv_cdf(_open(a + u * (b - a)))
        return min(max(x, self.lo), self.hi)


DISTRIBUTIONS = (Uniform, Normal, TruncatedNormal)


def _check_vary(problem, vary, task, cases):
    """The varied paths name fields of ``problem``, each input once, none a limit of a
    simulate study (limits do not act on a flight), and their values are valid
    (:func:`_check_values`)."""
    named = {}
    for path in vary:
        get_path(problem, path)
        same = named.setdefault(_where(_parse_path(path)), path)
        if same != path:
            raise ProblemError(f"vary: {path!r} and {same!r} name the same input; give it once")
        if task == "simulate" and _parse_path(path)[0] == "limits":
            raise ProblemError(f"vary[{path!r}]: limits do not act on a simulated flight "
                               "(it flies its guidance open loop); vary them in a solve study")
    _check_values(problem, vary, cases)


def _check_values(problem, vary, cases):
    """Every listed value, and every distribution's median, valid in the problem: alone,
    or else in the first case of the design that has it (inputs that are valid only
    together, such as a tilted start and a speed); the error of the value alone otherwise.
    A drawn value that is invalid makes its case an invalid row."""
    for path, spec in vary.items():
        dist = isinstance(spec, DISTRIBUTIONS)
        for v in (spec.ppf(0.5),) if dist else _values(path, spec):
            try:
                set_path(problem, path, v)
                continue
            except ProblemError as e:
                alone = e
            first = next((c for c in cases if dist or c[path] == v), None)
            try:
                if first is not None:
                    case_problem(problem, {**first, path: v})
                    continue
            except ProblemError:
                pass
            if not dist:
                raise alone
            raise ProblemError(f"vary[{path!r}] = {spec!r}: its median {v:g} is invalid: "
                               f"{alone}") from None


def case_problem(problem, inputs):
    """``problem`` with the case's ``inputs`` (``{path: value}``) set; ProblemError if the
    case is not a valid problem."""
    for path, value in inputs.items():
        problem = set_path(problem, path, value)
    return problem


def _open(u):
    """``u`` moved into the open interval (0, 1) of an inverse CDF."""
    return min(max(u, 1e-15), 1.0 - 1e-15)


class _Choice:
    """A value list drawn from with equal probabilities (a list in an lhs/montecarlo study)."""

    def __init__(self, values):
        self.values = values

    def ppf(self, u):
        """The value at cumulative probability ``u`` in [0, 1)."""
        return self.values[min(int(u * len(self.values)), len(self.values) - 1)]


def _values(path, spec):
    """A grid's value list (a tuple) of ``vary[path]``."""
    if isinstance(spec, DISTRIBUTIONS):
        raise ProblemError(f"vary[{path!r}] = {spec!r}: a grid needs a list of values; "
                           "distributions are for design = 'lhs' or 'montecarlo'")
    if isinstance(spec, (str, bytes, dict)) or not hasattr(spec, "__iter__"):
        raise ProblemError(f"vary[{path!r}] = {show(spec)}: give a list of values or a "
                           "distribution (Uniform, Normal, TruncatedNormal)")
    values = tuple(v.item() if isinstance(v, np.generic) else v for v in spec)
    if not values:
        raise ProblemError(f"vary[{path!r}] = []: give at least one value")
    return values


def _rng(seed, *keys):
    return np.random.default_rng([int(seed), *keys])


def design_cases(vary, design="grid", n=None, seed=0):
    """The inputs of every case: a list of ``{path: value}`` dicts in case order."""
    if not isinstance(vary, dict) or not vary:
        raise ProblemError(f"vary = {show(vary)}: give a dict {{path: values or "
                           "distribution}} of at least one input")
    if design not in DESIGNS:
        raise ProblemError(f"design = {show(design)}: must be one of {', '.join(DESIGNS)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ProblemError(f"seed = {show(seed)}: must be a non-negative integer")
    paths = list(vary)
    if design == "grid":
        if n is not None:
            raise ProblemError(f"n = {show(n)}: a grid has one case per combination of values; "
                               "leave n out")
        if seed != 0:
            raise ProblemError(f"seed = {show(seed)}: a grid draws nothing; leave seed out")
        grids = [_values(p, vary[p]) for p in paths]
        size = math.prod(len(g) for g in grids)
        if size > MAX_CASES:
            raise ProblemError(f"vary: a grid of {' x '.join(str(len(g)) for g in grids)} = "
                               f"{size:,} cases; at most {MAX_CASES:,} cases in one study: "
                               "vary fewer inputs or fewer values")
        return [dict(zip(paths, combo, strict=True)) for combo in itertools.product(*grids)]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ProblemError(f"n = {show(n)}: design {design!r} needs the number of cases, a "
                           "positive integer")
    if n > MAX_CASES:
        raise ProblemError(f"n = {n}: at most {MAX_CASES:,} cases in one study; split it "
                           "(each case's draw depends only on the seed and its index)")
    dists = [vary[p] if isinstance(vary[p], DISTRIBUTIONS) else _Choice(_values(p, vary[p]))
             for p in paths]
    d = len(paths)
    if design == "lhs":  # one permutation of the n strata per dimension
        perms = _rng(seed, 1).permuted(np.tile(np.arange(n), (d, 1)), axis=1)
    cases = []
    for k in range(int(n)):
        u = _rng(seed, 2, k).random(d)
        if design == "lhs":
            u = (perms[:, k] + u) / n
        cases.append({p: float(dist.ppf(float(x))) if not isinstance(dist, _Choice)
                      else dist.ppf(float(x)) for p, dist, x in zip(paths, dists, u, strict=True)})
    return cases


# ---------------------------------------------------------------- the tasks


def solve_outputs(solution):
    """The flat output dict of a solved case (:data:`SOLVE_OUTPUTS`)."""
    s = solution.summary()
    out = {k: s[k] for k in ("outcome", "success", "status", "iterations", "objective",
                             "final_mass", "final_time", "final_speed", "final_altitude")}
    out.update(_losses(s["losses"]))
    out.update(max_q=s["max_q"], max_load_factor=s["max_load_factor"],
               solve_seconds=s["solve_seconds"])
    return out


def simulate_outputs(trajectory):
    """The flat output dict of a simulated case (:data:`SIMULATE_OUTPUTS`)."""
    s = trajectory.summary()
    out = {k: s[k] for k in ("success", "message", "final_mass", "final_time", "final_speed",
                             "final_altitude")}
    out.update(_losses(s["losses"]))
    out.update(max_q=s["max_q"], max_load_factor=s["max_load_factor"])
    return out


def _losses(d):
    from .simulation.losses import LOSS_TERMS

    out = {f"loss_{k}": float(d[k]) for k in LOSS_TERMS}
    out["loss_total"] = float(d["total_loss"])
    return out


def sensitivity_column(path):
    """The column of d objective / d input in a study's table."""
    return f"d_objective/d_{path}"


def sensitivity_error_column(path):
    """The column of the discretization error estimate of d objective / d input
    (:func:`ascent_opt.sensitivity.sensitivity_errors`)."""
    return f"d_objective_error/d_{path}"


#: Per process, the frozen solver caches of the studies run in it, by (anchor, method).
_CACHES = {}
_MAX_CACHES = 4


def _solver_cache(anchor, method):
    """This process's SolverCache of a study: the structures of ``anchor`` (the study's
    problem) solved once, then frozen, so that each case's answer depends on the case
    and the anchor only, not on which cases this process ran before (the same table
    serially, on local workers and on a cluster)."""
    import pickle

    from .nlp.optimize import solve
    from .nlp.reuse import SolverCache

    key = pickle.dumps((anchor, method))
    cache = _CACHES.pop(key, None)
    if cache is None:
        cache = SolverCache()
        solve(anchor, method, reuse=cache)
        cache.freeze()
    _CACHES[key] = cache  # the most recent last
    while len(_CACHES) > _MAX_CACHES:
        _CACHES.pop(next(iter(_CACHES)))
    return cache


def _run_case(task, method, problem):
    """Run one case; ``(outputs, error text or "", seconds)`` - never raises. ``task`` is
    ``"solve"``, ``"simulate"``, ``("solve", paths)`` (with the sensitivities to the inputs
    at ``paths``; ``("solve", paths, anchor)``: solved on the frozen solver cache of the
    study's problem ``anchor``, :func:`_solver_cache`) or a callable."""
    t = time.perf_counter()
    try:
        if task == "solve" or (isinstance(task, tuple) and task[0] == "solve"):
            from .nlp.optimize import solve

            anchor = task[2] if isinstance(task, tuple) and len(task) > 2 else None
            cache = _solver_cache(anchor, method) if anchor is not None else None
            solution = solve(problem, method, reuse=cache)
            out = solve_outputs(solution)
            if isinstance(task, tuple) and task[1]:
                from .sensitivity import sensitivities, sensitivity_errors

                rates = (sensitivities(solution, task[1]) if solution.converged
                         else dict.fromkeys(task[1], None))
                errors = (sensitivity_errors(solution, rates) if solution.converged
                          else dict.fromkeys(task[1], None))
                out.update({sensitivity_column(k): v for k, v in rates.items()})
                out.update({sensitivity_error_column(k): v for k, v in errors.items()})
        elif task == "simulate":
            from .simulation.simulate import simulate

            out = simulate_outputs(simulate(problem))
        else:
            out = task(problem)
            if not isinstance(out, dict):
                raise TypeError(f"task returned {show(out)}, not a dict of outputs")
            out = {str(k): v.item() if isinstance(v, np.generic) else v
                   for k, v in out.items()}
        return out, "", time.perf_counter() - t
    except Exception as e:
        return {}, f"{type(e).__name__}: {' '.join(str(e).split())}", time.perf_counter() - t


def _worker_main(conn, parent_pid):
    """A worker process: run the cases sent through ``conn`` until told to stop; it ends
    with its parent (pid ``parent_pid``) however that ends (:func:`die_with_parent`)."""
    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a forked parent's handler: ends it
    import ascent_opt  # noqa: F401  (imported before 'ready': a case's clock is its own)

    conn.send("ready")
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        k, task, method, problem = msg
        reply = _run_case(task, method, problem)
        try:
            conn.send((k, *reply))
        except Exception as e:  # outputs that do not pickle
            conn.send((k, {}, f"outputs cannot be sent back: {e}", reply[2]))


class _Worker:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, os.getpid()),
                                daemon=True)
        self.proc.start()
        child.close()
        self.ready = False
        self.case = None
        self.started = None

    def send(self, k, task, method, problem):
        self.case, self.started = k, time.perf_counter()
        self.conn.send((k, task, method, problem))

    def stop(self, kill=False):
        if not kill:
            try:
                self.conn.send(None)
            except OSError:
                pass
            self.proc.join(2.0)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(2.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def _pool_context():
    """How workers start: forked where that is safe (:func:`ascent_opt.forking.fork_context`),
    else spawned."""
    return fork_context() or multiprocessing.get_context("spawn")


def _run_pool(jobs, task, method, workers, timeout, done):
    """Run ``jobs`` (``[(k, problem)]``) on ``workers`` processes; call
    ``done(k, outputs, error, seconds)`` as each finishes (faults included)."""
    ctx = _pool_context()
    queue = deque(jobs)
    pool = [_Worker(ctx) for _ in range(min(workers, len(queue)))]
    try:
        while queue or any(w.case is not None for w in pool):
            for w in pool:
                if w.ready and w.case is None and queue:
                    k, problem = queue.popleft()
                    w.send(k, task, method, problem)
            now = time.perf_counter()
            deadlines = [w.started + timeout - now for w in pool
                         if timeout is not None and w.case is not None]
            ready = wait([w.conn for w in pool] + [w.proc.sentinel for w in pool],
                         max(0.0, min(deadlines)) if deadlines else None)
            keep = []
            for w in pool:
                if _serve(w, ready, timeout, done):
                    keep.append(w)
                else:  # died or timed out: replaced while cases wait
                    w.stop(kill=True)
                    if queue:
                        keep.append(_Worker(ctx))
            pool = keep
    finally:
        for w in pool:
            w.stop(kill=w.case is not None)


def _serve(w, ready, timeout, done):
    """Take what worker ``w`` has sent; False if it must be replaced (died, timed out)."""
    if w.conn in ready or w.proc.sentinel in ready:
        try:
            msg = w.conn.recv() if w.conn.poll() else None
        except (EOFError, OSError):
            msg = None
        if msg == "ready":
            w.ready = True
            return True
        if msg is not None:
            w.case = None
            done(*msg)
            return True
        if w.proc.sentinel in ready or not w.proc.is_alive():
            w.proc.join(1.0)
            if w.case is None and not w.ready:
                raise RuntimeError(
                    f"a study worker process failed to start (exit code {w.proc.exitcode}); "
                    "a script that runs a study with workers > 1 or a timeout must start it "
                    "under 'if __name__ == \"__main__\":' (spawned workers import the script)")
            if w.case is not None:
                done(w.case, {}, f"worker process died (exit code {w.proc.exitcode}) "
                     "during the case", time.perf_counter() - w.started)
                w.case = None
            return False
    if timeout is not None and w.case is not None and time.perf_counter() - w.started >= timeout:
        done(w.case, {}, f"timed out after {timeout:g} s", time.perf_counter() - w.started)
        w.case = None
        return False
    return True


#: Name of the Dask queue on which a case reports that it started (for its time limit).
_STARTS = "ascent-opt-case-starts"


def _dask_case(task, method, problem, key, timed):
    """One case on a Dask worker: reports its start (when timed), then :func:`_run_case`."""
    if timed:
        from distributed import Queue, get_worker

        Queue(_STARTS).put((key, get_worker().address, time.time()))
    return _run_case(task, method, problem)


#: Address schemes of a Dask scheduler that are a host and a port.
_HOST_PORT_SCHEMES = ("tcp", "tls", "ws", "wss")


def _check_scheduler(scheduler, security, connect_timeout):
    """The Dask arguments of a study, checked before anything runs: ``scheduler`` a
    ``Client`` or an address of a known scheme with a host and a port, ``security`` a
    ``distributed.Security`` (given only with an address), a ``tls://`` address with TLS
    settings (``security`` or Dask's configuration), ``connect_timeout`` positive seconds.
    Returns ``connect_timeout`` as a float."""
    connect_timeout = _number("connect_timeout", connect_timeout)
    if not connect_timeout > 0:
        raise ProblemError(f"connect_timeout = {connect_timeout:g} s: must be positive")
    if scheduler is None:
        if security is not None:
            raise ProblemError("security given without a scheduler: it is the TLS setting "
                               "of the connection to a Dask scheduler")
        return connect_timeout
    try:
        from distributed import Client, Security
        from distributed.comm.addressing import get_address_host_port, parse_address
        from distributed.comm.registry import get_backend
    except ImportError:
        raise ProblemError("scheduler given but dask.distributed is not installed: "
                           "pip install 'ascent-opt[dask]'") from None
    if security is not None and not isinstance(security, Security):
        raise ProblemError(f"security = {show(security)}: give a distributed.Security "
                           "(tls_ca_file=, tls_client_cert=, tls_client_key=) or None")
    if isinstance(scheduler, Client):
        if security is not None:
            raise ProblemError("security given with a Client: the Client was made with its "
                               "own security; give the scheduler's address instead")
        return connect_timeout
    if not isinstance(scheduler, str) or not scheduler:
        raise ProblemError(f"scheduler = {show(scheduler)}: give a Dask scheduler address "
                           "('tcp://host:8786', 'tls://host:8786') or a distributed.Client")
    try:
        scheme, _ = parse_address(scheduler)
        get_backend(scheme)
        if scheme in _HOST_PORT_SCHEMES:
            get_address_host_port(scheduler)
    except ValueError as e:
        raise ProblemError(f"scheduler = {scheduler!r}: {e}; give a Dask scheduler address "
                           "such as 'tcp://host:8786'") from None
    try:
        tls = (security or Security()).get_connection_args("client")["ssl_context"]
    except (OSError, ValueError) as e:  # ssl.SSLError is an OSError
        raise ProblemError(f"security: its TLS certificates cannot be loaded ({e}); give "
                           "the cluster's CA file and this client's certificate and key "
                           "(PEM)") from None
    if security is not None and security.require_encryption and scheme not in ("tls", "wss"):
        raise ProblemError(f"scheduler = {scheduler!r}: security requires encryption; give "
                           "the scheduler's tls:// address")
    if scheme in ("tls", "wss") and tls is None:
        raise ProblemError(f"scheduler = {scheduler!r}: a {scheme}:// address needs TLS "
                           "certificates: give security = distributed.Security(tls_ca_file=, "
                           "tls_client_cert=, tls_client_key=) (command line: --tls-ca-file, "
                           "--tls-cert, --tls-key) or set them in Dask's configuration")
    return connect_timeout


def _dask_client(scheduler, security, connect_timeout):
    """``(client, own)``: ``scheduler`` itself if it is a Client, else a new Client
    connected to that address (``own``: to be closed by the study); ProblemError naming
    the address if no connection is made within ``connect_timeout`` seconds or the TLS
    handshake fails."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        _probe_scheduler(scheduler, security, connect_timeout)
        client = Client(scheduler, timeout=connect_timeout, security=security,
                        set_as_default=False)
    except (OSError, TimeoutError) as e:
        raise ProblemError(
            f"scheduler = {scheduler!r}: cannot connect ({' '.join(str(e).split())}); check "
            "the address, that the scheduler runs and is reachable within connect_timeout = "
            f"{connect_timeout:g} s (--connect-timeout), and the TLS settings") from None
    except Exception as e:  # a server that answers but not in Dask's protocol
        raise ProblemError(
            f"scheduler = {scheduler!r}: the server there is not a Dask scheduler (its reply "
            f"is no Dask handshake: {type(e).__name__}); check the address and port (the "
            "scheduler's, 8786 by default, not its dashboard's)") from None
    return client, True


def _probe_scheduler(address, security, connect_timeout):
    """Connect to ``address`` and hang up, in a thread of its own (this one may run an
    event loop: a notebook): the errors of a scheduler that is unreachable or that is no
    scheduler, raised before a Client exists (a Client that failed to start prints a
    traceback when it is collected)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from distributed import Security
    from distributed.comm import connect

    args = (security or Security()).get_connection_args("client")

    async def probe():
        comm = await connect(address, timeout=connect_timeout, **args)
        await comm.close()

    with ThreadPoolExecutor(1, thread_name_prefix="ascent-opt-probe") as pool:
        pool.submit(asyncio.run, probe()).result()


def _run_dask(jobs, task, method, scheduler, timeout, done, security=None,
              connect_timeout=5.0):
    """Run ``jobs`` on a Dask cluster (``scheduler``: an address or a Client; ``security``
    the connection's TLS settings), calling ``done`` as each finishes; the same cases and
    outputs as the local pool.

    A case past ``timeout`` (from its start on a worker) is failed, and its worker
    restarted (the only way to stop a solve that hangs); the cases that worker held are
    run again elsewhere by Dask."""
    from distributed import Queue

    client, own = _dask_client(scheduler, security, connect_timeout)
    try:
        t0, tag = time.perf_counter(), f"{os.getpid()}-{time.time_ns()}"
        timed = timeout is not None
        pending = {}
        for k, case in jobs:
            key = f"ascent-case-{tag}-{k}"
            pending[client.submit(_dask_case, task, method, case, key, timed, pure=False,
                                  key=key)] = k
        starts, running = (Queue(_STARTS, client=client) if timed else None), {}
        while pending:
            for future in [f for f in pending if f.done()]:
                k = pending.pop(future)
                try:
                    done(k, *future.result())
                except Exception as e:  # KilledWorker, a cancelled or lost task
                    done(k, {}, f"{type(e).__name__}: {' '.join(str(e).split())}",
                         time.perf_counter() - t0)
            if timed:
                while starts.qsize():
                    key, address, t = starts.get()
                    running[key] = (address, t)
                now = time.time()
                for future in list(pending):
                    address, t = running.get(future.key, (None, now))
                    if now - t >= timeout:
                        k = pending.pop(future)
                        future.cancel()
                        done(k, {}, f"timed out after {timeout:g} s", now - t)
                        client.restart_workers([address])
            time.sleep(0.02)
    finally:
        if own:
            client.close()


# ---------------------------------------------------------------- the store


def _cell(v):
    """A CSV cell: floats by repr (read back bit for bit), None as empty."""
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def _parse_cell(text):
    """A CSV cell read back: bool, int, float, None (empty) or the string."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    if re.fullmatch(r"[+-]?\d+", text):
        return int(text)
    if re.fullmatch(r"[+-]?(\d+\.\d*(e[+-]?\d+)?|\d+e[+-]?\d+|inf|nan)", text):
        return float(text)
    return text


def read_table(path):
    """The rows of a study CSV file (as :meth:`StudyResult.to_csv` and ``store`` write
    them), cells typed back (floats bit for bit), one per case: a last row cut off while
    being written is left out, and of two rows of one case (a store written by an older
    version's ``retry_failed``, which appended) the later is kept, in the earlier's place.
    Safe while a study writes the file: rows are appended whole and rewrites replace the
    file atomically."""
    header, rows, _ = _read_csv(path)
    return _one_per_case(rows)[0] if header and "case" in header else rows


def _one_per_case(rows):
    """``(rows, collapsed)``: the last row of each case, in the place of its first;
    ``collapsed`` if a case had more than one."""
    by_case = {}
    for row in rows:
        by_case[row.get("case")] = row
    return list(by_case.values()), len(by_case) < len(rows)


def _read_csv(path):
    """``(header or None, rows, cut)`` of a study CSV file: ``cut`` if its last line was
    cut off while being written (left out); ProblemError for a row of another length or a
    file that is not UTF-8 CSV text."""
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
    except UnicodeDecodeError as e:
        raise ProblemError(f"{str(path)!r} is not a UTF-8 text file (byte "
                           f"0x{e.object[e.start]:02x} at offset {e.start}), so not a study "
                           "table; use another file") from None
    cut = bool(text) and not text.endswith("\n")
    if cut:
        text = text[: text.rfind("\n") + 1]
    try:
        lines = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as e:
        raise ProblemError(f"{str(path)!r} is not a CSV table ({e}); use another "
                           "file") from None
    if not lines:
        return None, [], cut
    header, rows = lines[0], []
    for i, cells in enumerate(lines[1:], start=2):
        if len(cells) != len(header):
            raise ProblemError(f"{str(path)!r}, line {i}: {len(cells)} cells under a header "
                               f"of {len(header)}; use another file")
        rows.append({k: _parse_cell(v) for k, v in zip(header, cells, strict=True)})
    return header, rows, cut


def _csv_text(rows, columns, header=True):
    """CSV text of ``rows`` under ``columns`` (with the header line if ``header``)."""
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, columns, lineterminator="\n")
    if header:
        writer.writeheader()
    writer.writerows({k: _cell(r.get(k)) for k in columns} for r in rows)
    return buf.getvalue()


def _write_table(path, rows, columns):
    """Write the table atomically: to a temporary file of a name unique to this call in
    the same folder, flushed to disk, then moved over ``path`` (``os.replace``), so a
    reader sees the old file or the new one, never a part, and two writers never share a
    temporary file. The file keeps its permissions."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(6)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with open(fd, "w", newline="", encoding="utf-8") as f:
            f.write(_csv_text(rows, columns))
            f.flush()
            os.fsync(f.fileno())
        if path.exists():
            os.chmod(tmp, stat.S_IMODE(path.stat().st_mode))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _remove_stale_temporaries(path):
    """Remove the temporary files of :func:`_write_table` beside ``path`` left by a process
    that no longer runs (a study killed by ``kill -9`` while rewriting its store): named
    ``.NAME.PID.HEX.tmp``, each is removed only if process PID has ended."""
    path = Path(path)
    pattern = re.compile(rf"\.{re.escape(path.name)}\.(\d+)\.[0-9a-f]+\.tmp")
    for tmp in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        m = pattern.fullmatch(tmp.name)
        if m is not None and not _process_runs(int(m.group(1))):
            tmp.unlink(missing_ok=True)


def _process_runs(pid):
    """Whether process ``pid`` exists (one of another user counts as running; on Windows,
    where ``os.kill`` would end the process, every process counts as running)."""
    if os.name == "nt":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        pass
    return True


#: Open lock files of the stores this process holds, closed in a forked child (a worker
#: holds no store's lock, so it never outlives the study that took it).
_HELD_LOCKS = set()


def _close_held_locks():
    for fd in list(_HELD_LOCKS):
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD_LOCKS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_held_locks)


class _StoreLock:
    """The exclusive lock of one study's run on a store: ``STORE.lock`` beside it, locked
    with ``fcntl.flock`` (non-blocking; released by the system if the process dies, even
    by ``kill -9``) and removed on release; on a system without ``fcntl``, the lock file
    itself, created exclusively (a file left by a killed study must be removed by hand).
    The lock file holds the holder's process id, for the error of a second study."""

    def __init__(self, store):
        self.store = store
        self.path = store.with_name(store.name + ".lock")
        self.fd = None

    def acquire(self):
        """Take the lock; ProblemError naming the store if another study holds it."""
        try:
            import fcntl
        except ImportError:
            fcntl = None
        while self.fd is None:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | (0 if fcntl else os.O_EXCL),
                             0o666)
            except FileExistsError:
                raise self._held(stale_hint=True) from None
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    os.close(fd)
                    raise self._held() from None
                except OSError as e:  # a file system without locks (some network ones)
                    os.close(fd)
                    raise ProblemError(f"store {str(self.store)!r}: its lock file "
                                       f"{str(self.path)!r} cannot be locked ({e.strerror}); "
                                       "put the store on a local disk") from None
                try:  # the file may have been removed by its last holder meanwhile
                    same = os.path.samestat(os.fstat(fd), os.stat(self.path))
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
            self.fd = fd
        _HELD_LOCKS.add(self.fd)
        os.ftruncate(self.fd, 0)
        os.write(self.fd, f"{os.getpid()}\n".encode())

    def _held(self, stale_hint=False):
        """The error of a store whose lock another study holds."""
        try:
            pid = self.path.read_text().strip()
        except OSError:
            pid = ""
        who = f" (process {pid})" if pid.isdigit() else ""
        stale = ("; if that study no longer runs (killed), remove the lock file"
                 if stale_hint else "")
        return ProblemError(
            f"store {str(self.store)!r} is being written by another study{who}, which holds "
            f"its lock {str(self.path)!r}; wait for it to finish or give another store "
            f"(one study writes a store at a time; read_table may read it meanwhile){stale}")

    def release(self):
        """Give the lock up (the lock file removed first, while still held)."""
        if self.fd is None:
            return
        self.path.unlink(missing_ok=True)
        try:
            import fcntl

            fcntl.flock(self.fd, fcntl.LOCK_UN)  # also for a copy a child process kept
        except ImportError:
            pass
        _HELD_LOCKS.discard(self.fd)
        os.close(self.fd)
        self.fd = None


class _Store:
    """Rows written to a CSV file as they finish, each with the study's key (its task,
    method, sensitivities, varied paths and a digest of its problem: :func:`study_key`) in
    the ``study`` column; one row per case: a new case's row is appended, a case run again
    (``retry_failed``) has its row replaced by rewriting the file atomically, as when a
    row brings a new column (the header widened). The store is locked (:class:`_StoreLock`)
    from opening to :meth:`close`: one study writes it at a time. Nothing is written
    before :meth:`kept` has accepted the file's rows."""

    def __init__(self, path, columns, key):
        self.path = Path(path)
        self.columns = [*columns, "study"]
        self.key = key
        self.rows, self.header, self.dirty = {}, None, False
        self.lock = _StoreLock(self.path)
        self.lock.acquire()
        try:
            _remove_stale_temporaries(self.path)
            self._read()
        except BaseException:
            self.close()
            raise

    def _read(self):
        if not self.path.exists():
            return
        self.header, rows, self.dirty = _read_csv(self.path)  # dirty: a row cut off
        if self.header is None:
            return
        if "case" not in self.header:
            raise ProblemError(f"store {str(self.path)!r}: not a study table (its header has "
                               "no 'case' column); use another store file")
        if "study" not in self.header:
            raise ProblemError(f"store {str(self.path)!r}: its rows carry no study key (a "
                               "table written by StudyResult.to_csv, or by a version before "
                               "study keys), so they cannot be matched to this study; use "
                               "another store file")
        rows, twice = _one_per_case(rows)  # twice: appended by an older retry_failed
        self.rows = {row.get("case"): row for row in rows}
        self.dirty = self.dirty or twice

    def close(self):
        """Release the store's lock."""
        self.lock.release()

    def kept(self, cases, inputs):
        """``{case: row}`` of the file's rows, checked to be this study's cases; then the
        file is ready for appending (its header widened to this study's columns)."""
        kept = {}
        for row in self.rows.values():
            k = row.get("case")
            if not isinstance(k, int) or not 0 <= k < len(cases):
                raise ProblemError(f"store {str(self.path)!r}: row case = {show(k)} is not a "
                                   f"case of this study (0 to {len(cases) - 1}); use another "
                                   "store file")
            if row.get("study") != self.key:
                raise ProblemError(f"store {str(self.path)!r}: case {k} is another study's "
                                   f"({_key_difference(row.get('study'), self.key)}); use "
                                   "another store file")
            for path in inputs:
                if row.get(path) != cases[k][path]:
                    raise ProblemError(
                        f"store {str(self.path)!r}: case {k} has {path} = "
                        f"{show(row.get(path))}, this study {show(cases[k][path])}: another "
                        "study's results; use another store file")
            if row.get("error") is None:
                row["error"] = ""
            kept[k] = {c: v for c, v in row.items() if c != "study"}
        if self.header:
            self.columns = self.header + [c for c in self.columns if c not in self.header]
        if self.header != self.columns or self.dirty:
            self._rewrite()
        return kept

    def append(self, row):
        """Store case ``row["case"]``'s row: appended, or in place of its earlier row."""
        row = {**row, "study": self.key}
        again = row["case"] in self.rows
        self.rows[row["case"]] = row
        new = [k for k in row if k not in self.columns]
        self.columns += new
        if new or again:
            self._rewrite()
            return
        with open(self.path, "a", newline="", encoding="utf-8") as f:
            f.write(_csv_text([row], self.columns, header=False))  # one write: a whole row

    def _rewrite(self):
        _write_table(self.path, list(self.rows.values()), self.columns)


def study_key(problem, task, method, sensitivities, inputs):
    """What a stored row must have been run with to be kept by a resumed study: its task,
    method, sensitivities, varied paths and a digest of the problem (every number of it)."""
    from .nlp.reuse import structure

    digest = hashlib.sha256(repr(structure(problem, blank=None)).encode()).hexdigest()[:16]
    name = task if isinstance(task, str) else (
        f"{getattr(task, '__module__', '?')}.{getattr(task, '__qualname__', 'task')}")
    return "; ".join([f"task={name}", f"method={method!r}",
                      f"sensitivities={bool(sensitivities)}", "inputs=" + ",".join(inputs),
                      f"problem={digest}"])


def _key_difference(theirs, ours):
    """Which parts of two study keys differ, as text."""
    def parts(key):
        return dict(p.split("=", 1) for p in str(key or "").split("; ") if "=" in p)

    a, b = parts(theirs), parts(ours)
    names = [k for k in b if a.get(k) != b[k]]
    return "; ".join(f"{k} {a.get(k, '(none)')} there, {b[k]} here" for k in names) or \
        f"key {show(theirs)}"


# ---------------------------------------------------------------- the study


@dataclass
class StudyResult:
    """The table of a study: ``rows`` (one dict per case, in case order: ``case``, the
    varied inputs by path, the outputs, ``success``, ``error``, ``seconds``), ``inputs``
    (the varied paths), ``seconds`` (wall time of this run), ``ran`` (cases run by this
    run; the others came from the store)."""

    rows: list
    inputs: tuple
    seconds: float
    ran: int
    task: str = "solve"
    store: str | None = None

    @property
    def success(self):
        """Whether every case succeeded."""
        return all(r.get("success") is True for r in self.rows)

    def summary(self):
        """``cases``, ``succeeded``, ``failed``, ``ran`` (by this run), ``seconds`` and
        ``cases_per_second`` (of the cases this run ran)."""
        ok = sum(r.get("success") is True for r in self.rows)
        return {"cases": len(self.rows), "succeeded": ok, "failed": len(self.rows) - ok,
                "ran": self.ran, "seconds": self.seconds,
                "cases_per_second": self.ran / self.seconds if self.seconds > 0 else math.nan}

    def columns(self):
        """The table's columns, in order: case, inputs, outputs, success, error, seconds."""
        cols = []
        for r in self.rows:
            cols += [k for k in r if k not in cols]
        return cols

    def to_pandas(self):
        """A pandas DataFrame of the rows, indexed by ``case`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=self.columns()).set_index("case")

    def to_csv(self, path):
        """Write the table as CSV (floats by repr, read back exactly by :func:`read_table`)."""
        _write_table(path, self.rows, self.columns())
        return Path(path)

    def to_parquet(self, path):
        """Write the table as Parquet (needs pandas and pyarrow): the columns of
        :meth:`to_pandas`, in case order."""
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ProblemError("to_parquet needs pyarrow: pip install pyarrow") from None
        self.to_pandas().reset_index().to_parquet(path, index=False)
        return Path(path)

    def table(self, columns=None, width=12):
        """A plain-text table of ``columns`` (default: the inputs, a few outputs and the
        sensitivities, headed ``d/d <input>``, when the study has them)."""
        if columns is None:
            main = (["outcome", "objective", "final_time", "max_q", "max_load_factor"]
                    if self.task == "solve" else
                    ["message", "final_speed", "final_altitude", "final_mass", "max_q"])
            have = self.columns()
            rates = [sensitivity_column(p) for p in self.inputs]
            columns = (["case", *self.inputs] + [c for c in main if c in have]
                       + [c for c in rates if c in have]
                       + (["error"] if any(r.get("error") for r in self.rows) else []))

        def fmt(v):
            if v is None:
                return "-"
            if isinstance(v, float):
                return f"{v:.6g}"
            return str(v)

        def name(column):
            path = column.removeprefix(sensitivity_column(""))
            short = path.split(".")[-1]
            return (short if column in self.inputs else
                    f"d/d {short}" if path != column and path in self.inputs else column)

        names = [name(c) for c in columns]
        widths = [max(len(n), 5) for n in names]
        body = [[fmt(r.get(c)) for c in columns] for r in self.rows]
        for row in body:
            widths = [max(w, min(len(v), width * 4)) for w, v in zip(widths, row, strict=True)]
        lines = ["  ".join(n.rjust(w) for n, w in zip(names, widths, strict=True)).rstrip()]
        lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True)).rstrip()
                  for row in body]
        return "\n".join(lines)


class _Progress:
    def __init__(self, total, done, enabled):
        self.total, self.done, self.failed = total, done, 0
        self.ran, self.t0, self.enabled = 0, time.perf_counter(), enabled
        self.show()

    def add(self, ok):
        self.done += 1
        self.ran += 1
        self.failed += not ok
        self.show()

    def show(self, end=""):
        if not self.enabled:
            return
        dt = time.perf_counter() - self.t0
        rate = self.ran / dt if dt > 0 else 0.0
        print(f"\rcases {self.done}/{self.total}, {self.failed} failed, {rate:.2f} cases/s  ",
              end=end, file=sys.stderr, flush=True)

    def close(self):
        self.show("\n")


def study(problem, vary: dict, design: str = "grid", n: int | None = None, seed: int = 0,
          task="solve", method=None, workers: int = 1, timeout: float | None = None,
          store=None, progress: bool = False, sensitivities: bool = False, scheduler=None,
          reuse: bool = True, retry_failed: bool = False, security=None,
          connect_timeout: float = 5.0) -> "StudyResult":
    """Run ``problem`` once per case of a design and return the table (:class:`StudyResult`).

    Parameters
    ----------
    problem : Problem
    vary : dict
        ``{path: values}`` (a list, for any design) or ``{path: distribution}``
        (:class:`Uniform`, :class:`Normal`, :class:`TruncatedNormal`; lhs and montecarlo).
    design : str
        ``grid`` (the cartesian product of the lists, the last path varying fastest),
        ``lhs`` (a Latin hypercube of ``n`` cases) or ``montecarlo`` (``n`` draws).
    seed : int
        Case ``k``'s draw depends only on ``(seed, k)`` (lhs: and ``n``).
    task : str or callable
        ``"solve"`` (``solve(case, method)``, outputs :data:`SOLVE_OUTPUTS`), ``"simulate"``
        (:data:`SIMULATE_OUTPUTS`), or a picklable top-level ``task(problem) -> dict``.
    workers : int
        Worker processes (forked on Linux, else spawned; see the module docstring); 1
        without ``timeout``: in this process.
    timeout : float
        Seconds per case; a case past it is failed and its worker replaced.
    store : path
        CSV file each finished case is written to (one row per case); cases already in it
        are not run again. One study writes a store at a time (it is locked by the file
        ``STORE.lock`` beside it while the study runs; a second study is refused);
        :func:`read_table` may read it meanwhile.
    progress : bool
        One updating line on stderr: cases done/total, failed, rate.
    sensitivities : bool
        ``task="solve"``: also d objective / d input of every varied input at each optimum
        (columns ``d_objective/d_<path>``, :func:`ascent_opt.sensitivity.sensitivities`),
        each with its discretization error estimate (``d_objective_error/d_<path>``,
        :func:`ascent_opt.sensitivity.sensitivity_errors`).
    scheduler : str or distributed.Client
        Run the cases on a Dask cluster instead of local processes: a scheduler address
        (``"tcp://host:8786"``, ``"tls://host:8786"``) or a ``Client``. Workers get plain
        data and build their own CasADi objects; start them with one thread each
        (``--nthreads 1``: IPOPT is never run in two threads of one process). A case that
        raises, outlives ``timeout`` or whose worker dies (Dask's ``KilledWorker``) is
        failed; the others complete. The scheduler and its workers must be trusted: the
        workers unpickle every case sent to them and this process every result (off a
        trusted network, use TLS: ``security``).
    reuse : bool
        ``task="solve"``: the cases share NLPs and IPOPT solvers
        (:mod:`ascent_opt.nlp.reuse`). Each process (this one serially, each worker
        otherwise) first solves ``problem`` itself and keeps the NLP of every mesh it
        solved on, then freezes that cache: a case of the same structure (the varied
        inputs are stage thrust, Isp, areas, C_D, or path limits) is solved on it from
        ``problem``'s optimum and multipliers, any other is built afresh. A case's answer
        then depends only on the case and ``problem``, so serial, pool and cluster runs
        give the same table; it equals the rebuilt solve's to its accuracy (the shared
        solves converge to IPOPT tol 1e-10). About 3x the cases per second of a
        dispersion (``benchmarks/bench_reuse.py``). ``False``: every case built afresh.
    retry_failed : bool
        With ``store``: the stored cases that failed are run again, their new rows
        replacing them in the store (one row per case); by default every stored case is
        kept.
    security : distributed.Security
        With a scheduler address: the connection's TLS settings,
        ``Security(tls_ca_file=..., tls_client_cert=..., tls_client_key=...,
        require_encryption=True)``; default: Dask's configuration.
    connect_timeout : float
        Seconds to wait for the connection to a scheduler address; past it the study
        stops with a ProblemError naming the address.
    """
    from .nlp.transcription import Transcription
    from .problem import require_problem

    require_problem(problem)
    if not (task in TASKS or (callable(task) and not isinstance(task, str))):
        raise ProblemError(f"task = {show(task)}: must be one of {', '.join(TASKS)} or a "
                           "callable task(problem) -> dict")
    if method is not None and not isinstance(method, Transcription):
        raise ProblemError(f"method = {show(method)}: give a transcription (HermiteSimpson(40), "
                           "Radau(8, 4), Trapezoidal(400)) or None")
    if method is not None and task != "solve":
        raise ProblemError(f"method = {method!r}: only a task = 'solve' study has a method")
    if method is not None:
        from .nlp.transcription import check_memory

        check_memory(problem, method, f"method = {method!r}")
    for name, value in (("sensitivities", sensitivities), ("reuse", reuse),
                        ("progress", progress), ("retry_failed", retry_failed)):
        flag(name, value)
    if retry_failed and store is None:
        raise ProblemError("retry_failed = True needs a store (the earlier run's table)")
    connect_timeout = _check_scheduler(scheduler, security, connect_timeout)
    if scheduler is not None and workers != 1:
        raise ProblemError(f"workers = {show(workers)} with a scheduler: the cluster's workers "
                           "run the cases; leave workers at 1")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ProblemError(f"workers = {show(workers)}: must be a positive integer")
    if (workers > 1 or timeout is not None) and scheduler is None and not may_start_processes():
        raise ProblemError(f"workers = {workers}, timeout = {show(timeout)}: this is a daemonic "
                           "process (a study's or a Dask worker), which cannot start worker "
                           "processes; run the study here with workers = 1 and no timeout")
    if timeout is not None:
        timeout = _number("timeout", timeout)
        if not timeout > 0:
            raise ProblemError(f"timeout = {timeout:g} s: must be positive")
    if task == "solve" and method is None:
        from .nlp.optimize import default_method

        method = default_method(problem)
    if store is not None:
        store = _store_path(store)
    cases = design_cases(vary, design, n, seed)
    _check_vary(problem, vary, task, cases)
    inputs = tuple(vary)
    outputs = (SOLVE_OUTPUTS if task == "solve" else SIMULATE_OUTPUTS if task == "simulate"
               else ())
    run = task
    if sensitivities:
        if task != "solve":
            raise ProblemError(f"sensitivities = True needs task = 'solve', not {show(task)}")
        run = ("solve", tuple(vary))
        outputs = outputs + tuple(sensitivity_column(p) for p in vary) + tuple(
            sensitivity_error_column(p) for p in vary)
    if task == "solve" and reuse:
        run = ("solve", run[1] if isinstance(run, tuple) else (), problem)
    columns = list(dict.fromkeys(["case", *inputs, *outputs, "success", "error", "seconds"]))
    sink = None if store is None else _Store(
        store, columns, study_key(problem, task, method, sensitivities, inputs))
    try:  # the store is locked until the study ends, however it ends
        kept = {} if sink is None else sink.kept(cases, inputs)
        if retry_failed:
            kept = {k: row for k, row in kept.items() if row.get("success")}
        rows = dict(kept)
        bar = _Progress(len(cases), len(kept), progress)

        def done(k, out, error, seconds):
            row = {"case": k, **cases[k], **{c: None for c in outputs}, **out}
            row["success"] = bool(out.get("success", True)) if not error else False
            row["error"] = error
            row["seconds"] = float(seconds)
            rows[k] = row
            if sink is not None:
                sink.append(row)
            bar.add(row["success"])

        t0 = time.perf_counter()
        jobs = []
        for k, inp in enumerate(cases):
            if k in kept:
                continue
            try:
                case = case_problem(problem, inp)
            except ProblemError as e:
                done(k, {}, f"invalid case: {e}", 0.0)
                continue
            jobs.append((k, case))
        try:
            if scheduler is not None:
                if jobs:
                    _run_dask(jobs, run, method, scheduler, timeout, done, security,
                              connect_timeout)
            elif workers == 1 and timeout is None:
                for k, case in jobs:
                    done(k, *_run_case(run, method, case))
            elif jobs:
                _run_pool(jobs, run, method, int(workers), timeout, done)
        finally:
            bar.close()
        seconds = time.perf_counter() - t0
        ordered = [rows[k] for k in range(len(cases))]
        return StudyResult(ordered, inputs, seconds, len(cases) - len(kept),
                           task if isinstance(task, str) else getattr(task, "__name__", "task"),
                           None if store is None else str(store))
    finally:
        if sink is not None:
            sink.close()


def _store_path(store):
    """The store's path, checked: a ``.csv`` file name in a folder that exists."""
    path = Path(store)
    if path.suffix.lower() != ".csv":
        raise ProblemError(f"store = {str(path)!r}: the store is a CSV file; give a name "
                           "ending in .csv")
    if path.is_dir():
        raise ProblemError(f"store = {str(path)!r} is a directory; give a .csv file")
    if not path.parent.is_dir():
        raise ProblemError(f"store = {str(path)!r}: the folder {str(path.parent)!r} does not "
                           "exist")
    return path


# ---------------------------------------------------------------- study files

#: The bundled study files: package data, installed with the package.
STUDIES_DIR = Path(__file__).parent / "studies"
STUDY_KEYS = ("name", "description", "problem", "task", "design", "n", "seed", "method",
              "vary")
_DIST_KEYS = {"uniform": (Uniform, ("lo", "hi")), "normal": (Normal, ("mean", "sd")),
              "truncated_normal": (TruncatedNormal, ("mean", "sd", "lo", "hi"))}
def bundled_studies():
    """Names of the study files shipped in ``studies/``."""
    return sorted(p.stem for p in STUDIES_DIR.glob("*.toml"))


def resolve_study_path(name_or_path):
    """Path of a study file given a path or the name of a bundled study."""
    from .problem import resolve_bundled

    return resolve_bundled(name_or_path, STUDIES_DIR, "study")


def load_study(name_or_path):
    """Read a study file: ``{"problem": Problem, "vary", "design", "n", "seed", "task",
    "method", "name", "description", "source": path}``, the keyword arguments of
    :func:`study` and where they came from. Every error is one ProblemError naming the file
    and the key.

    ::

        problem = "ascent200"        # a bundled problem, or a path relative to this file
        task = "solve"               # or "simulate"
        design = "grid"              # or "lhs", "montecarlo" (with n = ...)
        seed = 0
        method = {kind = "hs", nodes = 40}   # hs, hs-midpoint, lgr, trapezoidal (default:
                                             # the problem's, as solve's)

        [vary]
        "limits.max_dynamic_pressure" = [30000, 40000, 50000]
        "vehicle.stages[0].isp_vac" = {dist = "normal", mean = 300, sd = 3}
    """
    from .problem import bundled_problems, load_problem

    path = resolve_study_path(name_or_path)
    where = f"study file '{path}'"
    data = read_toml(path, "study")

    def bad(key, message):
        return ProblemError(f"{where}, key {key}: {message}")

    unknown = [k for k in data if k not in STUDY_KEYS]
    if unknown:
        raise bad(unknown[0], f"unknown key; allowed keys: {', '.join(STUDY_KEYS)}")
    for key in ("problem", "vary"):
        if key not in data:
            raise ProblemError(f"{where}: missing key {key!r}")
    ref = data["problem"]
    if not isinstance(ref, str) or not ref:
        raise bad("problem", f"{show(ref)}: give a bundled problem name or a .toml path")
    local = path.parent / ref  # a path relative to the study file, never to the cwd
    bundled = ref in bundled_problems() and not local.exists()
    try:
        problem = load_problem(ref if bundled else local)
    except ProblemError as e:
        raise bad("problem", str(e)) from None
    task = data.get("task", "solve")
    if task not in TASKS:
        raise bad("task", f"{show(task)}: must be one of {', '.join(TASKS)}")
    design = data.get("design", "grid")
    if design not in DESIGNS:
        raise bad("design", f"{show(design)}: must be one of {', '.join(DESIGNS)}")
    method = _study_method(data.get("method"), bad, problem) if task == "solve" else None
    if data.get("method") is not None and task != "solve":
        raise bad("method", "only a task = 'solve' study has a method")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise bad(key, f"{show(data[key])}: must be a string")
    if design == "grid" and data.get("seed", 0) != 0:
        raise bad("seed", f"{show(data['seed'])}: a grid draws nothing; leave seed out")
    vary = data["vary"]
    if not isinstance(vary, dict) or not vary:
        raise bad("vary", f"{show(vary)}: give a [vary] table of 'path' = [values] or "
                  "{dist = ...} entries")
    built = {}
    for key, spec in vary.items():
        name = f"vary.{_toml_key(key)}"
        try:
            if isinstance(spec, dict) and "dist" not in spec and "." not in key:
                raise ProblemError(
                    f"{show(spec)} is a table, not a distribution: quote a dotted path, "
                    f'"{key}.{next(iter(spec), "field")}" = [...] (unquoted, TOML splits it '
                    "at the dots)")
            get_path(problem, key)
            built[key] = _distribution(spec) if isinstance(spec, dict) else _values(key, spec)
        except ProblemError as e:
            raise bad(name, str(e)) from None
    try:
        cases = design_cases(built, design, data.get("n"), data.get("seed", 0))
    except ProblemError as e:
        key = ("seed" if str(e).startswith("seed") else "n" if str(e).startswith("n ")
               else "vary")
        raise bad(key, str(e)) from None
    try:
        _check_vary(problem, built, task, cases)
    except ProblemError as e:
        raise bad("vary", str(e)) from None
    return {"problem": problem, "vary": built, "design": design, "n": data.get("n"),
            "seed": data.get("seed", 0), "task": task, "method": method,
            "name": str(data.get("name", path.stem)),
            "description": str(data.get("description", "")), "source": path}


def _toml_key(key):
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else f'"{key}"'


def _distribution(spec):
    kind = spec.get("dist")
    if kind not in _DIST_KEYS:
        raise ProblemError(f"{show(spec)}: give dist = one of {', '.join(_DIST_KEYS)}")
    cls, keys = _DIST_KEYS[kind]
    extra = [k for k in spec if k not in (*keys, "dist")]
    missing = [k for k in keys if k not in spec]
    if extra or missing:
        raise ProblemError(f"{show(spec)}: dist = {kind!r} takes {', '.join(keys)}"
                           + (f"; unknown {extra[0]!r}" if extra else f"; missing {missing[0]!r}"))
    return cls(**{k: spec[k] for k in keys})


def _study_method(spec, bad, problem):
    from .nlp.optimize import default_method
    from .nlp.transcription import METHOD_KINDS, check_memory, transcription

    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise bad("method", f"{show(spec)}: give a table {{kind = \"hs\", nodes = 40}}")
    extra = [k for k in spec if k not in ("kind", "nodes", "degree")]
    if extra:
        raise bad(f"method.{extra[0]}", "unknown key; allowed keys: kind, nodes, degree")
    kind = spec.get("kind", default_method(problem).name)  # as the command line's --method
    if kind not in METHOD_KINDS:
        raise bad("method.kind", f"{show(kind)}: must be one of {', '.join(METHOD_KINDS)}")
    if "degree" in spec and kind != "lgr":
        raise bad("method.degree", f"{show(spec['degree'])}: only kind = 'lgr' (Radau "
                  f"segments) has a degree; kind = {kind!r} has none")
    nodes = spec.get("nodes")
    if nodes is not None and (isinstance(nodes, bool) or not isinstance(nodes, int)
                              or nodes < 1):
        raise bad("method.nodes", f"{show(nodes)}: must be a positive integer")
    try:
        method = transcription(kind, nodes, spec.get("degree", 4))
        check_memory(problem, method, f"{show(spec)}")
    except ProblemError as e:
        raise bad("method", str(e)) from None
    return method
