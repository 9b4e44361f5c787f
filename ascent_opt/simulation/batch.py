"""Open-loop dispersions: many flights of one structure flown together.

:func:`simulate_batch` flies N problems that differ only in numbers (stage thrust, Isp,
masses, drag coefficient, reference area, pitch-over speed and angle, throttle, ...) with
the same phase logic as :func:`~ascent_opt.simulation.simulate.simulate`, and returns their
headline numbers (:class:`BatchResult`) instead of N trajectories.

How: every flight runs the simulator's own algorithm (vertical rise in pieces to the
pitch-over speed, the event found on the output grid and located by the same Illinois
iteration, the kick, the gravity turn of each stage to burn-out, staging drops, coasts,
ground impact and stop altitude), written as a generator that *asks* for integrations and
output evaluations instead of making them. A driver collects what all flights ask for at the
same point, and calls the CVODES integrator mapped over the flights (``integrator.map``, in
chunks of :data:`CHUNK` flights; the per-flight start time, duration, state scale, stage
parameters and steering parameters as the columns of its parameter matrix) and the model
outputs over every flight's samples. Each column is the same CVODES integration with the
same inputs as in :func:`simulate`, so the results are the same (bit for bit for identical
models; see the drag-coefficient note below) while the Python work per flight and the call
overhead are shared.

Parallel: ``workers`` processes fly a share of the flights each, forked after the first
flight (so they inherit its built and compiled Functions). Not threads: CasADi's thread
map of the integrator runs no faster here (4.28 s against 4.40 s for 1000 flights),
because every right-hand-side call of CasADi's CVODES interface reads the process CPU-time
clock, a system call that threads of one process serialize on.

With ``jit=True`` (the default) the right-hand side, the loss quadratures and the outputs
of models that fly at least ``JIT_MIN_FLIGHTS`` flights are compiled to C by CasADi's JIT
(a C compiler is needed: ``cc``; without one the interpreted Functions are used). The
compiled code evaluates the same floating-point operations, so the numbers are unchanged;
the integrations run about twice as fast.

Models: a flight's model depends on the problem's Earth, atmosphere, gravity and each
stage's C_D(Mach) table (a constant C_D is the model parameter ``drag_factor``, so constant
C_D dispersions share one model already). Flights are batched by model automatically:
flights of different models are integrated in separate mapped calls (one per model), so a
dispersion of tables builds one model and integrator per flight. With ``fold_drag=True`` a
table proportional to another flight's is flown through the parameters instead: the
reference area is scaled by the C_D ratio (and the lift-curve slope by its inverse, so
lift is unchanged), so such a dispersion shares one model and one integrator.
Drag is then (C_D,ref q)(S C_D / C_D,ref) instead of (C_D q) S, equal to rounding; but
CVODES's step-size choices react to a last-bit change, so the results then agree with
:func:`simulate`'s to the integration tolerance (a few 1e-9 relative), not bit for bit.

What must agree between flights (else :class:`~ascent_opt.validation.ProblemError`, naming
the first flight that differs and the field): the model kind, the number of stages, the
guidance program (and its pitch table), whether each stage coasts after burn-out, and
whether a stop altitude is set. A flight that fails (integrator failure, no lift-off, time
that does not advance, an impossible flight) is flown again alone by :func:`simulate`, and
its numbers come from that trajectory (``BatchResult.alone`` marks it).
"""

import os
import tempfile
import warnings
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..forking import die_with_parent, fork_context
from ..interrupt import interruptible
from ..models import dynamics
from ..models.aero import drag_ratio
from ..problem import Problem
from ..validation import ProblemError, show
from .losses import LOSS_SERIES
from .simulate import (
    MASS_RISE_TOL,
    fly_stages,
    grid_and_step,
    integrators,
    liftoff_thrust_to_weight,
    outcome,
    segment_end,
    segment_steps,
    simulate,
    terminal_stops,
)
from .trajectory import Event

#: Outputs evaluated along every flight (and the stop outputs).
SUMMARY_OUTPUTS = ("altitude", "air_speed", "dynamic_pressure", "load_factor")
#: Flights a model must fly in a batch before it is compiled (``jit``).
JIT_MIN_FLIGHTS = 16
#: Models whose reference area enters only drag and lift (C_D folds into it).
_FOLDABLE = ("flat", "cartesian", "round")


@dataclass(frozen=True)
class BatchResult:
    """Headline numbers of N flights, arrays indexed by flight (SI, angles in rad).

    ``final_state`` is N x nx in the order of ``state_names``; ``losses`` is N x 4, the
    loss integrals ``ideal_dv``, ``gravity_loss``, ``drag_loss``, ``steering_loss`` (m/s) at
    the end (the series' last values; the round model's kick loss is not in them).
    ``max_q`` and ``max_load_factor`` are the largest samples of the flight, as
    :meth:`Trajectory.summary` reports them, with their times. ``success``, ``messages`` and
    ``events`` as a :class:`Trajectory` has them; ``alone`` marks flights flown again by
    :func:`simulate` because they failed. ``series`` (with ``series=True``): per flight a
    dict of ``time``, ``phase``, the states, the summary outputs and the loss integrals
    (boundaries appear twice, as in a Trajectory).
    """

    state_names: tuple
    final_state: np.ndarray
    final_time: np.ndarray
    final_mass: np.ndarray
    final_altitude: np.ndarray
    final_speed: np.ndarray
    max_q: np.ndarray
    max_q_time: np.ndarray
    max_load_factor: np.ndarray
    max_load_factor_time: np.ndarray
    losses: np.ndarray
    success: np.ndarray
    messages: tuple
    events: tuple
    alone: np.ndarray
    series: tuple | None = None

    def __len__(self):
        return len(self.final_time)

    def to_pandas(self):
        """One row per flight (its :meth:`summary`, losses as ``loss_<term>``, no events),
        SI units (needs pandas)."""
        import pandas as pd

        rows = []
        for i in range(len(self)):
            d = self.summary(i)
            d.pop("events")
            d.update({f"loss_{k}": v for k, v in d.pop("losses").items()})
            rows.append(d)
        return pd.DataFrame(rows)

    def summary(self, i):
        """Flight ``i``'s numbers as a plain dict (the keys of :meth:`Trajectory.summary`
        that a batch computes)."""
        return {
            "success": bool(self.success[i]),
            "message": self.messages[i],
            "final_time": float(self.final_time[i]),
            "final_mass": float(self.final_mass[i]),
            "final_altitude": float(self.final_altitude[i]),
            "final_speed": float(self.final_speed[i]),
            "max_q": float(self.max_q[i]),
            "max_q_time": float(self.max_q_time[i]),
            "max_load_factor": float(self.max_load_factor[i]),
            "max_load_factor_time": float(self.max_load_factor_time[i]),
            "losses": dict(zip(LOSS_SERIES, map(float, self.losses[i]), strict=True)),
            "events": [{"name": e.name, "time": float(e.time)} for e in self.events[i]],
        }


def simulate_batch(problems, *, workers: int = 1, jit: bool = True, series: bool = False,
                   fold_drag: bool = False) -> BatchResult:
    """Fly every problem of ``problems`` open loop with its guidance program, together.

    ``problems``: a sequence of :class:`Problem` of one structure (model kind, number of
    stages, guidance program, coasts, stop altitude); build them with ``Problem.replace``
    and ``dataclasses.replace`` on the vehicle and stages. ``workers``: processes that fly
    a share of the flights each (this one and ``workers - 1`` forked from it after the
    first flight has built the Functions; where forking is not safe,
    :func:`ascent_opt.forking.fork_context`, every flight is flown here, with a
    RuntimeWarning). ``jit``: compile
    the model to C first (about 1 s per model and steering law, once per process; only
    models that fly at least :data:`JIT_MIN_FLIGHTS` flights of the batch). ``series``:
    also return the sampled series of each flight. ``fold_drag``: fly drag coefficients
    that are multiples of another flight's through the reference area, so C_D dispersions
    share one model (see the module docstring; agreement with :func:`simulate` then about
    1e-8, not exact).

    The result per flight equals :func:`simulate`'s (final state and time, max q, max load
    factor, losses, success, message, events) to rounding, whatever ``workers``; see the
    module docstring.
    """
    problems = _check(problems)
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ProblemError(f"workers = {show(workers)}: must be a positive integer")
    jit = jit and _can_jit()
    shapes = {}  # per model family, the drag coefficients met first in this batch
    contexts = [_Context(p, shapes if fold_drag else None) for p in problems]
    uses = {}
    for c in contexts:
        for m in set(c.models):
            uses[m] = uses.get(m, 0) + 1
    for c in contexts:
        c.jit = jit and all(uses[m] >= JIT_MIN_FLIGHTS for m in c.models)
    n = len(problems)
    fork = fork_context() if workers > 1 and n > 2 else None
    if workers > 1 and n > 2 and fork is None:
        warnings.warn(f"simulate_batch: workers = {workers}, but worker processes are forked "
                      "only on Linux from a process with no other thread running (not a "
                      "Jupyter kernel) that may start processes (not a study's or Dask's "
                      "worker); all flights are flown in this process",
                      RuntimeWarning, stacklevel=2)
    if fork is None:
        rows = _fly_share(contexts, series, 0, n)
    else:  # the first flight builds (and compiles) the Functions the forked ones inherit
        rows = _fly_share(contexts, series, 0, 1)
        bounds = np.linspace(1, n, min(int(workers), n - 1) + 1).round().astype(int)
        shares = [_Share(fork, contexts, series, lo, hi)
                  for lo, hi in zip(bounds[1:-1], bounds[2:], strict=True)]
        rows += _fly_share(contexts, series, bounds[0], bounds[1])
        for share in shares:
            rows += share.rows()
    records, alone = zip(*rows, strict=True)
    return _result(contexts[0], list(records), np.array(alone, dtype=bool), series)


def _fly_share(contexts, series, lo, hi):
    """``[(record, alone)]`` of flights ``lo`` to ``hi - 1``, flown together; a flight that
    fails in the batch is flown again alone by :func:`simulate`."""
    records = _drive([_fly(c, series) for c in contexts[lo:hi]])
    return [(_from_flight(r), False) if r is not None
            else (_from_trajectory(simulate(c.problem), c, series), True)
            for c, r in zip(contexts[lo:hi], records, strict=True)]


class _Share:
    """Flights ``lo`` to ``hi - 1`` flown by a forked process, their rows sent back."""

    def __init__(self, fork, contexts, series, lo, hi):
        self.args = (contexts, series, lo, hi)
        self.conn, child = fork.Pipe(duplex=False)
        self.proc = fork.Process(target=self._main, args=(child, os.getpid(), *self.args),
                                 daemon=True)
        self.proc.start()
        child.close()

    @staticmethod
    def _main(conn, parent_pid, contexts, series, lo, hi):
        die_with_parent(parent_pid)  # a killed batch leaves no flights flying on
        try:
            conn.send(_fly_share(contexts, series, lo, hi))
        finally:
            conn.close()

    def rows(self):
        """The share's rows; flown here if the process sent none (it died)."""
        try:
            rows = self.conn.recv()
        except (EOFError, OSError):
            rows = None
        self.conn.close()
        self.proc.join()
        return rows if rows is not None else _fly_share(*self.args)


# ---------------------------------------------------------------- structure check


def _check(problems):
    problems = tuple(problems)
    if not problems:
        raise ProblemError("problems is empty: give at least one Problem to simulate_batch")
    for i, p in enumerate(problems):
        if not isinstance(p, Problem):
            raise ProblemError(f"problems[{i}] = {show(p)}: must be a Problem")
    ref = problems[0]
    keys = {
        "model": lambda p: p.model,
        "number of stages": lambda p: len(p.vehicle.stages),
        "guidance.program": lambda p: p.guidance.program,
        "guidance.pitch_table": lambda p: p.guidance.pitch_table,
        "stages coasting after burn-out (coast_after > 0)":
            lambda p: tuple(s.coast_after > 0 for s in p.vehicle.stages[:-1]),
        "stop_altitude set": lambda p: p.stop_altitude is not None,
    }
    for i, p in enumerate(problems[1:], 1):
        for what, key in keys.items():
            if key(p) != key(ref):
                raise ProblemError(
                    f"problems[{i}] {what} = {show(key(p))} differs from problems[0]'s "
                    f"{show(key(ref))}: a batch flies one phase sequence; batch such flights "
                    "separately (or simulate them one by one)")
    return problems


@lru_cache(maxsize=1)
def _can_jit():
    """Whether CasADi's JIT compiles here (a C compiler on the path)."""
    try:
        x = ca.SX.sym("x")
        f = ca.Function("probe", [x], [2 * x], _jit_options())
        return float(f(1.0)) == 2.0
    except Exception:  # no compiler, no permission to write: interpreted Functions
        return False


def _jit_options():
    # the compiler's sources and objects go to the temporary directory, not the working one
    return {"jit": True, "compiler": "shell",
            "jit_options": {"flags": ["-O2"], "verbose": False,
                            "directory": tempfile.gettempdir()}}


# ---------------------------------------------------------------- per-flight data


class _Context:
    """What one flight needs: its problem, the shared model of each stage, the folded
    drag-coefficient factor of each stage, the state scale."""

    def __init__(self, problem, shapes):
        self.problem = problem
        self.jit = False
        self.models, self.factors = [], []
        for st in problem.vehicle.stages:
            model, k = _shared_model(problem, st.drag_coefficient, shapes)
            self.models.append(model)
            self.factors.append(k)
        self.model = self.models[0]
        self.scale = self.model.state_scale(problem)
        self.state_names = tuple(s.name for s in self.model.states)
        self._functions = {}

    def params(self, stage, vertical):
        st = self.problem.vehicle.stages[stage]
        p = self.models[stage].stage_parameters(st, self.problem.earth.g0, vertical)
        k = self.factors[stage]
        if k != 1.0:
            names = [s.name for s in self.models[stage].parameters]
            p[names.index("reference_area")] *= k
            p[names.index("lift_curve_slope")] /= k
        return p

    def functions(self, stage, kind, table):
        key = (stage, kind, table)
        if key not in self._functions:  # (hashing a model per segment costs more)
            self._functions[key] = _functions(self.models[stage], kind, table, self.jit)
        return self._functions[key]


def _shared_model(problem, cd, shapes):
    """``(model, factor)``: the model to fly a stage of drag coefficient ``cd`` and the
    ratio cd / (the model's C_D), 1.0 unless C_D is folded into the reference area of a
    model met before in ``shapes`` (per model family, the drag coefficients met first)."""
    build = dynamics.MODELS[problem.model]
    if shapes is None or problem.model not in _FOLDABLE or np.isscalar(cd):
        return build(problem, cd), 1.0  # a constant C_D is a parameter: one model already
    ref_model = build(problem, 0.0)  # the family: everything but C_D
    family = shapes.setdefault(ref_model, [])
    for ref in family:
        k = drag_ratio(cd, ref)
        if k is not None:
            return build(problem, ref), k
    family.append(cd)
    return build(problem, cd), 1.0


@dataclass(frozen=True)
class _Functions:
    grid: ca.Function
    step: ca.Function
    outputs: ca.Function  # (t, x, w, p) -> summary outputs stacked
    output_names: tuple


@lru_cache(maxsize=64)
def _functions(model, kind, table, jit):
    """The simulator's integrators of ``model`` (compiled when ``jit``) and the summary
    outputs as one Function."""
    base = integrators(model, kind, table)
    names = tuple(n for n in SUMMARY_OUTPUTS if n in base.output_names)
    if model.speed_series not in {s.name for s in model.states} | set(names):
        names += (model.speed_series,)
    ev = base.evaluate  # (t, x, w, p) -> (u, every output)
    t, x, w, p = ev.sx_in()
    every = ev.call([t, x, w, p])[1]
    rows = [base.output_names.index(n) for n in names]
    opts = _jit_options() if jit else {}
    outputs = ca.Function("summary_outputs", [t, x, w, p], [every[rows]], opts)
    if not jit:
        return _Functions(base.grid, base.step, outputs, names)
    dae = base.grid.oracle()  # the simulator's own DAE, compiled
    ins = dae.sx_in()
    res = dae.call(ins)
    rhs = ca.Function("rhs", [ins[0], ins[1], ins[3]], [res[0], res[2]], _jit_options())
    tau, z, par = ca.MX.sym("t"), ca.MX.sym("z", ins[1].numel()), ca.MX.sym("p", ins[3].numel())
    ode, quad = rhs(tau, z, par)
    mx = {"t": tau, "x": z, "p": par, "ode": ode, "quad": quad}
    return _Functions(*grid_and_step(mx), outputs, names)


# ---------------------------------------------------------------- one flight, as asked


class _Alone(Exception):
    """The flight leaves the batch: :func:`simulate` flies it alone."""


@dataclass
class _Flight:
    ctx: _Context
    t: float
    x: np.ndarray
    loss: np.ndarray
    events: list
    keep: bool
    best: dict  # output -> (value, time)
    last: dict  # output -> last sample
    chunks: list
    m_last: float
    m_rise: float = 0.0  # largest mass rise between samples (kg)
    pieces: list = None  # the samples of each flown piece, when kept

    @property
    def problem(self):
        """The flight's problem (what the simulator's stage logic reads)."""
        return self.ctx.problem


def _fly(ctx, keep):
    """Generator of one flight: :func:`simulate`'s flight logic, yielding its integrations
    (``("run", fn, z0, pvec)``) and output evaluations (``("out", fn, ts, xs, w, p)``);
    returns the flight's record, or None when it must be flown alone."""
    problem = ctx.problem
    g = problem.guidance
    x0 = ctx.model.initial_state(problem)
    fl = _Flight(ctx, 0.0, x0, np.zeros(len(LOSS_SERIES)), [], keep,
                 {"dynamic_pressure": (-np.inf, 0.0), "load_factor": (-np.inf, 0.0)}, {}, [],
                 float(x0[ctx.model.index("m")]), pieces=[])
    stops = terminal_stops(problem)
    try:
        tw = liftoff_thrust_to_weight(problem, g.throttle)
        if tw is not None and not tw >= 1.0:
            raise _Alone
        ended = yield from _gathered(fl, fly_stages(fl, g, stops))
        if not fl.chunks:
            raise _Alone
    except _Alone:
        return None
    if fl.m_rise > MASS_RISE_TOL * x0[ctx.model.index("m")]:
        return None  # impossible: simulate names it
    success, message = outcome(problem, ended, fl.t, fl.last["altitude"])
    return fl, success, message


def _gathered(fl, steps):
    """Run the simulator's stage logic ``steps`` (a generator of segment requests,
    :func:`~ascent_opt.simulation.simulate.fly_stages`), each request flown by
    :func:`_segment`, whose integrations the batch gathers across flights."""
    try:
        args, kwargs = next(steps)
        while True:
            result = yield from _segment(fl, *args, **kwargs)
            args, kwargs = steps.send(result)
    except StopIteration as done:
        return done.value


def _segment(fl, name, stage, kind, w, duration, vertical=False, stops=(), table=(),
             horizon=None):
    """:meth:`Flight.segment` of the simulator: the same
    :func:`~ascent_opt.simulation.simulate.segment_steps`, its integrations and output
    evaluations asked of the driver; returns the stop's name."""
    ctx = fl.ctx
    fns = ctx.functions(stage, kind, table)
    p = ctx.params(stage, vertical)
    scale = ctx.scale
    w = np.atleast_1d(np.asarray(w, dtype=float))
    tail = np.concatenate([scale, p, w])
    if duration < 0:
        raise _Alone
    rows = [fns.output_names.index(s.output) for s in stops]
    flown = []
    steps = segment_steps(fl.t, fl.x, duration, stops, rows, horizon, flown)
    try:
        request = next(steps)
        while True:
            what, *args = request
            if what == "evaluate":
                answer = yield ("out", fns.outputs, np.atleast_2d(args[0]), args[1], w, p)
            else:
                t0, x0, dt = args
                fn = fns.grid if what == "grid" else fns.step
                xs, qs = yield ("run", fn, x0 / scale, np.concatenate([[t0, dt], tail]))
                answer = (xs * scale[:, None], qs)
            request = steps.send(answer)
    except StopIteration as done:
        hit = done.value
    for ts, xs, out, losses in flown:
        _record(fl, len(fl.chunks), ts, xs, out, fl.loss[:, None] + losses, fns.output_names)
    t, x, loss = segment_end(flown, fl.t, fl.x)
    fl.chunks.append(name)
    fl.t, fl.x, fl.loss = t, x, fl.loss + loss
    if hit is not None:
        fl.events.append(Event(hit.name, fl.t))
    return hit.name if hit is not None else None


def _record(fl, phase, ts, xs, out, losses, output_names):
    """Keep a flown piece's maxima, last sample (and, when asked, its samples)."""
    if not ts.size:
        return
    for n in fl.best:
        if n not in output_names:
            continue
        v = out[output_names.index(n)]
        i = int(np.argmax(v))
        if v[i] > fl.best[n][0]:
            fl.best[n] = (float(v[i]), float(ts[i]))
    im = fl.ctx.model.index("m")
    m = xs[im]
    rise = np.diff(np.concatenate([[fl.m_last], m]))
    fl.m_rise = max(fl.m_rise, float(rise.max()))
    fl.m_last = float(m[-1])
    fl.last = {n: float(out[i, -1]) for i, n in enumerate(output_names)}
    fl.last["time"] = float(ts[-1])
    if fl.keep:
        piece = {"time": ts, "phase": np.full(ts.size, phase)}
        piece.update({n: xs[i] for i, n in enumerate(fl.ctx.state_names)})
        piece.update({n: out[i] for i, n in enumerate(output_names)})
        piece.update({n: losses[i] for i, n in enumerate(LOSS_SERIES)})
        fl.pieces.append(piece)


# ---------------------------------------------------------------- the driver


def _drive(gens):
    """Run the flight generators together: each round, every request of the same Function
    is flown in mapped calls (:func:`_chunks`). Returns each generator's record (None: fly
    it alone)."""
    records = [None] * len(gens)
    pending = {}
    for i in range(len(gens)):
        _advance(gens, i, None, pending, records)
    while pending:
        groups = {}
        for i, req in pending.items():
            groups.setdefault((req[0], req[1]), []).append(i)
        answers = {}
        for (what, fn), ids in groups.items():
            reqs = [pending[i] for i in ids]
            answers.update(zip(ids, (_runs if what == "run" else _outputs)(fn, reqs),
                               strict=True))
        pending = {}
        for i, ans in answers.items():
            if ans is None:
                gens[i].close()
                continue
            _advance(gens, i, ans, pending, records)
    return records


def _advance(gens, i, answer, pending, records):
    try:
        pending[i] = gens[i].send(answer)
    except StopIteration as stop:
        records[i] = stop.value


#: Columns of one mapped call at most. A map of n columns costs more to build than n
#: calls (about 70 ms for a 1000-column grid integrator against 2.5 ms for 64), so a
#: batch calls maps of a few sizes only: full chunks, the rest padded to a power of two.
CHUNK = 64
#: Samples of one mapped call of the summary outputs at most.
OUTPUT_CHUNK = 4096


def _chunks(n, chunk=CHUNK):
    """``(lo, hi, size)`` of the mapped calls covering ``n`` columns: columns lo..hi-1 in
    a map of ``size`` >= hi - lo columns (the last column repeated to fill it; each column
    is computed on its own, so padding changes no result)."""
    out = []
    for lo in range(0, n, chunk):
        hi = min(lo + chunk, n)
        out.append((lo, hi, 1 << (hi - lo - 1).bit_length()))
    return out


def _padded(a, lo, hi, size):
    """Columns lo..hi-1 of ``a``, the last one repeated to ``size`` columns."""
    block = a[:, lo:hi]
    if size == hi - lo:
        return block
    return np.hstack([block, np.repeat(block[:, -1:], size - (hi - lo), axis=1)])


@lru_cache(maxsize=256)
def _mapped(fn, n):
    return fn.map(n) if n > 1 else fn


def _call(fn, args, outs):
    """``fn`` at dense numpy inputs ``{index: array}``, returning its outputs at indices
    ``outs`` as arrays. Through a FunctionBuffer, CasADi reads and writes the arrays'
    memory (column-major: a transposed C array), so no DM is made either way; it raises
    what a call raises."""
    if not all(fn.sparsity_out(i).is_dense() for i in outs):
        sol = fn.call({fn.name_in(i): a for i, a in args.items()})
        return [sol[fn.name_out(i)].full() for i in outs]
    buf, trigger = fn.buffer()
    memory = {i: np.ascontiguousarray(np.asarray(a, dtype=float).T) for i, a in args.items()}
    for i, a in memory.items():
        buf.set_arg(i, memoryview(a))
    res = [np.empty((fn.size2_out(i), fn.size1_out(i))) for i in outs]
    for i, r in zip(outs, res, strict=True):
        buf.set_res(i, memoryview(r))
    trigger()
    return [r.T for r in res]


def _runs(fn, reqs):
    """Integrations ``fn(x0, p)`` of every request, in mapped calls; a failing one (None)
    leaves the batch."""
    z0 = np.column_stack([r[2] for r in reqs])
    par = np.column_stack([r[3] for r in reqs])
    answers = []
    for lo, hi, size in _chunks(len(reqs)):
        f = _mapped(fn, size)
        try:
            with interruptible():  # Ctrl-C: KeyboardInterrupt, not failed flights
                xf, qf = _call(f, {f.index_in("x0"): _padded(z0, lo, hi, size),
                                   f.index_in("p"): _padded(par, lo, hi, size)},
                               [f.index_out("xf"), f.index_out("qf")])
        except RuntimeError:
            if hi - lo == 1:
                answers.append(None)
            else:  # find the failing ones
                answers += [a for r in reqs[lo:hi] for a in _runs(fn, [r])]
            continue
        k = xf.shape[1] // size
        answers += [(xf[:, j * k:(j + 1) * k], qf[:, j * k:(j + 1) * k])
                    for j in range(hi - lo)]
    return answers


def _outputs(fn, reqs):
    """The summary outputs at every request's samples: all samples of all requests (each
    with its request's w and p) in calls of ``fn`` mapped over :data:`OUTPUT_CHUNK`
    samples."""
    sizes = [r[2].shape[1] for r in reqs]
    t = np.hstack([r[2] for r in reqs])
    x = np.hstack([r[3] for r in reqs])
    w = np.repeat(np.column_stack([r[4] for r in reqs]), sizes, axis=1)
    p = np.repeat(np.column_stack([r[5] for r in reqs]), sizes, axis=1)
    out = np.hstack([
        _call(_mapped(fn, size), dict(enumerate(_padded(a, lo, hi, size) for a in (t, x, w, p))),
              [0])[0][:, :hi - lo]
        for lo, hi, size in _chunks(t.shape[1], OUTPUT_CHUNK)])
    return np.split(out, np.cumsum(sizes)[:-1], axis=1)


# ---------------------------------------------------------------- results


def _from_trajectory(tr, ctx, keep):
    """The record of a flight flown alone by :func:`simulate`."""
    s = tr.summary()
    x = np.array([tr[n][-1] for n in ctx.state_names])
    pieces = None
    if keep:
        pieces = {"time": np.asarray(tr.time), "phase": np.asarray(tr.phase)}
        for n in ctx.state_names + tuple(SUMMARY_OUTPUTS) + LOSS_SERIES:
            if n in tr.series:
                pieces[n] = np.asarray(tr[n])
    return {"x": x, "t": s["final_time"], "mass": s["final_mass"],
            "altitude": s["final_altitude"], "speed": s["final_speed"],
            "q": (s["max_q"], s["max_q_time"]),
            "n": (s["max_load_factor"], s["max_load_factor_time"]),
            "loss": np.array([tr[n][-1] for n in LOSS_SERIES]),
            "success": bool(tr.success), "message": tr.message, "events": tuple(tr.events),
            "series": pieces}


def _from_flight(record):
    fl, success, message = record
    ctx = fl.ctx
    model = ctx.model
    speed = (fl.x[model.index(model.speed_series)]
             if model.speed_series in ctx.state_names else fl.last[model.speed_series])
    pieces = None
    if fl.keep:
        pieces = {k: np.concatenate([c[k] for c in fl.pieces]) for k in fl.pieces[0]}
    q, n = fl.best["dynamic_pressure"], fl.best["load_factor"]
    return {"x": np.array(fl.x), "t": fl.last["time"], "mass": float(fl.x[model.index("m")]),
            "altitude": fl.last["altitude"], "speed": float(speed),
            "q": (q[0], q[1]), "n": (n[0], n[1]), "loss": fl.loss.copy(),
            "success": success, "message": message, "events": tuple(fl.events),
            "series": pieces}


def _result(ctx, recs, alone, keep):

    def col(key, j=None):
        return np.array([r[key] if j is None else r[key][j] for r in recs], dtype=float)

    return BatchResult(
        state_names=ctx.state_names,
        final_state=np.vstack([r["x"] for r in recs]),
        final_time=col("t"), final_mass=col("mass"), final_altitude=col("altitude"),
        final_speed=col("speed"), max_q=col("q", 0), max_q_time=col("q", 1),
        max_load_factor=col("n", 0), max_load_factor_time=col("n", 1),
        losses=np.vstack([r["loss"] for r in recs]),
        success=np.array([r["success"] for r in recs], dtype=bool),
        messages=tuple(r["message"] for r in recs),
        events=tuple(r["events"] for r in recs),
        alone=alone,
        series=tuple(r["series"] for r in recs) if keep else None,
    )
