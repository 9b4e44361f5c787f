"""The ``ascent-opt`` command line.

::

    ascent-opt simulate [PROBLEM] [--json] [--out FILE.json|FILE.csv] [--plot FILE.png]
    ascent-opt solve [PROBLEM] [--method hs|lgr|trapezoidal] [--nodes N] [--steering MODE]
                     [--json] [--out FILE.json|FILE.csv] [--plot FILE.png] [--sensitivities]
                     [--mesh-tolerance TOL] [--max-iter N] [--log FILE]
    ascent-opt compare [PROBLEM] [--pitchover SPEED ANGLE] [--method M] [--nodes N]
                       [--json] [--out FILE.json|FILE.csv] [--plot FILE.png]
                       [--max-iter N] [--log FILE]
    ascent-opt loads [PROBLEM] [--winds FILE.toml] [--simulate] [--method M] [--nodes N]
                     [--json] [--out FILE.json] [--plot FILE.png]
    ascent-opt sweep STUDY [--workers N] [--timeout S] [--out FILE.csv] [--json] [--progress]
                     [--sensitivities] [--no-reuse] [--scheduler ADDRESS] [--plot FILE.png]
                     [--retry-failed] [--connect-timeout S]
                     [--tls-ca-file FILE --tls-cert FILE [--tls-key FILE]]
    ascent-opt validate [PROBLEM] [--json] [--out FILE.json] [--plot FILE.png]
    ascent-opt list [--json]

PROBLEM is a ``.toml`` file or the name of a bundled problem (``problems/<name>.toml``);
it defaults to the demo problem ``two_stage``.

``--out`` writes the JSON document (``.json``, the same as ``--json`` prints) or the
time series with units and the summary and problem as ``#`` comment lines (``.csv``,
see :mod:`ascent_opt.results`); ``--plot`` saves the dashboard of
:func:`ascent_opt.plotting.dashboard` (``validate``: the model inputs) as PNG, PDF or SVG
by the file's extension. The result is printed first, then its files are written; an
existing file is replaced (the output says ``... (replaced the file that was there)``;
with ``--json``, one line on stderr), one that is not a regular file (a FIFO, a device)
is refused.

Exit status: 0 only on a verified result (a flight that ended as planned; a solve whose
independent re-flight meets every path limit and target, see :mod:`ascent_opt.nlp.verify`),
1 when it is not (a flight that hit the ground; a solve that is *inaccurate* or *failed*;
for ``compare``: any candidate; for ``loads``: a vehicle the gimbal cannot fly through
the winds, one with a stage flying in the air without airframe data or with no gimbal
range given (``not analysed``)
or an optimum that is not verified; the JSON is still printed with
``"success": false``, the ``outcome`` and the reasons, and the table marks the column;
a ``loads`` nominal flight that fails gives one line on stderr instead of a report),
2 on bad input (an invalid
or missing problem, an output path that cannot be written, found before any work, or a
usage error), 3 when the result was printed but a file was not written (a full disk:
``--out``, ``--plot``, or an IPOPT ``--log`` cut short; one line on stderr per file,
whatever the result's own status), 130 when interrupted (Ctrl-C: at once, also while
the modules load, a solver is built or CVODES integrates; one line on stderr, no result
file), 143 when ``sweep`` is terminated (SIGTERM: its workers stopped, its store left
whole). Bad
input is reported as one line ``ascent-opt: error: <message>`` on stderr, never as a
traceback.

Adding a subcommand takes one ``_cmd_<name>(args) -> int`` function and one parser
block in :func:`build_parser`; loading, error reporting and JSON output are shared.
"""

import argparse
import contextlib
import math
import os
import signal
import sys
import textwrap
import threading
from pathlib import Path

# the standard library only: main() is running, and takes Ctrl-C, before anything heavy loads

PROG = "ascent-opt"
#: Figure formats of ``--plot``, by the file's extension.
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
DEFAULT_PROBLEM = "two_stage"
EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_NOT_SAVED = 3  # the result was printed, but a file it was to be written to was not
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a process ended by it
EXIT_BROKEN_PIPE = 141  # as if killed by SIGPIPE, like other command-line tools
INTERRUPTED = f"{PROG}: interrupted"  # the one line of a Ctrl-C

class _BadInput(Exception):
    """Bad input found by the CLI itself (reported like a ProblemError)."""


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line ``ascent-opt: error: <message> (see <command> --help)``."""

    def error(self, message):
        print(f"{PROG}: error: {message} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


# ---------------------------------------------------------------- entry point


def run():
    """The ``ascent-opt`` program: :func:`main` on ``sys.argv[1:]``, then exit with its
    status. An interrupted run ends at once (``os._exit``): a Ctrl-C that came while a
    module loaded can leave CPython's "unhandled KeyboardInterrupt" mark set, and at a
    normal exit CPython would then end the process by SIGINT (status -2) instead of 130."""
    status = main()
    if status == EXIT_INTERRUPTED:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


def main(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status.

    Ctrl-C at any point, while the modules load too, ends the run with one line
    ``ascent-opt: interrupted`` on stderr and status 130 (a long CasADi call stops at once:
    :mod:`ascent_opt.interrupt`)."""
    from . import interrupt  # the standard library only

    previous = signal.getsignal(signal.SIGINT)
    ours = previous is signal.default_int_handler and threading.current_thread() is \
        threading.main_thread()  # a Ctrl-C the caller ignores stays ignored
    if ours:
        interrupt.forget_received()
        signal.signal(signal.SIGINT, interrupt.on_sigint)
    try:
        with interrupt.exit_on_interrupt(EXIT_INTERRUPTED, INTERRUPTED):
            return _run(argv)
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C: no traceback
        print(INTERRUPTED, file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    except Exception:
        if not (ours and interrupt.received()):
            raise
        # a Ctrl-C that landed in an extension module's import comes out as its ImportError
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        print(INTERRUPTED, file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    finally:
        if ours and signal.getsignal(signal.SIGINT) is interrupt.on_sigint:
            signal.signal(signal.SIGINT, previous)


def _run(argv):
    """:func:`main` but for Ctrl-C: parse, run the subcommand, report its errors."""
    from .validation import ProblemError  # the first heavy import (NumPy)

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # usage error (status 2) or --help / --version (status 0)
        return e.code if isinstance(e.code, int) else EXIT_BAD_INPUT
    try:
        return args.func(args)
    except (ProblemError, _BadInput) as e:
        return _error(str(e))
    except BrokenPipeError:  # the reader went away (``ascent-opt list | head``)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as e:  # unreadable problem, unwritable --out / --plot
        where = f": {e.filename}" if e.filename else ""
        return _error(f"{e.strerror or e}{where}")
    except NotImplementedError as e:  # e.g. a model the optimizer does not handle yet
        return _error(f"not supported: {e}")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser: one block per subcommand, each ending in ``set_defaults(func=...)``."""
    from . import __version__
    parser = _Parser(
        prog=PROG,
        description="Launch-vehicle ascent simulation and optimization.",
        epilog="PROBLEM is a .toml file or a bundled problem name (see 'ascent-opt list').",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "simulate",
        help="fly a problem's guidance program and report the result",
        description="Simulate PROBLEM open loop with its guidance program; print a summary "
        "(or, with --json, one JSON document: angles in degrees, everything else SI).",
    )
    _problem_argument(p)
    _output_arguments(p, "altitude, speed, angles, q, load factor, mass, throttle")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser(
        "solve",
        help="optimize the ascent by direct collocation and IPOPT",
        description="Solve PROBLEM's optimal ascent; the optimal controls are re-flown by an "
        "adaptive integrator and the terminal miss and worst path-limit violation between "
        "nodes are reported. IPOPT's log never reaches stdout (see --log).",
    )
    _problem_argument(p)
    _method_arguments(p)
    p.add_argument("--steering", choices=("gravity_turn", "free", "vertical"), default=None,
                   help="override the problem's steering mode")
    _output_arguments(p, "the re-flown optimum over its collocation points")
    p.add_argument("--mesh-tolerance", type=float, default=None, metavar="TOL",
                   help="refine the mesh until every interval's error estimate is below TOL")
    p.add_argument("--no-refine", action="store_true",
                   help="solve on the given mesh only; by default the mesh is refined until "
                   "the re-flight verifies the solution (or the refinement stalls)")
    p.add_argument("--sensitivities", action="store_true",
                   help="also report d objective / d input for each stage's thrust, Isp, "
                   "masses, area and C_D, the payload and the limits in force (from the "
                   "optimum's multipliers, no re-solve)")
    _ipopt_arguments(p)
    p.set_defaults(func=_cmd_solve)

    p = sub.add_parser(
        "compare",
        help="free-steering optimum vs best gravity turn (vs your pitch-over)",
        description="Solve PROBLEM three ways on the same model and mesh: free steering, the "
        "best gravity turn (pitch-over speed, kick angle and throttle optimized) and, with "
        "--pitchover, a gravity turn with your pitch-over (only the throttle optimized). "
        "Print a side-by-side table: final mass, speed and time, the velocity-loss budget, "
        "max q and max load factor with when and where, the pitch-over.",
    )
    _problem_argument(p)
    p.add_argument("--pitchover", nargs=2, type=float, metavar=("SPEED", "ANGLE"),
                   help="add a hand-picked gravity turn: pitch-over at SPEED m/s, kick "
                   "ANGLE deg from vertical")
    _method_arguments(p)
    _output_arguments(p, "every candidate overlaid, and their loss budgets")
    _ipopt_arguments(p)
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "loads",
        help="fly the optimum (or the guidance program) through design winds: q alpha, "
        "stability, thrust-vector budget",
        description="Solve PROBLEM (or, with --simulate, fly its guidance program), fly that "
        "attitude program open loop through the design winds (head, tail and both cross "
        "winds of a 95th-percentile jet stream with its gust, or the cases of --winds) and "
        "report per case max q alpha, alpha, normal load factor and trim gimbal angle; the "
        "static-stability verdict; the attitude loop's poles and gust response; and the "
        "thrust-vector budget against limits.max_gimbal_angle. The stages flying in the air "
        "need [vehicle.stages.airframe] data.",
    )
    _problem_argument(p)
    p.add_argument("--winds", metavar="FILE.toml", type=Path,
                   help="wind cases: [[case]] tables of design-profile fields or measured "
                   "rows (see ascent_opt.models.winds.load_wind_cases)")
    p.add_argument("--simulate", action="store_true",
                   help="fly the problem's guidance program instead of solving for the optimum")
    _method_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON document (Pa deg, deg, s)")
    p.add_argument("--out", metavar="FILE.json", type=Path,
                   help="also write the JSON document to FILE.json")
    p.add_argument("--plot", metavar="FILE.png", type=Path,
                   help="save the loads dashboard: winds, q alpha, alpha, trim, static margin, "
                   "budget")
    p.set_defaults(func=_cmd_loads)

    p = sub.add_parser(
        "validate",
        help="load and check a problem",
        description="Load PROBLEM and check every field; print 'ok: <name>'.",
    )
    _problem_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.add_argument("--out", metavar="FILE.json", type=Path,
                   help="also write the JSON document to FILE.json")
    p.add_argument("--plot", metavar="FILE.png", type=Path,
                   help="save the model inputs (C_D(Mach), thrust, atmosphere) as FILE.png")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser(
        "list",
        help="list the bundled problems",
        description="Names and descriptions of the problems shipped in problems/.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser(
        "sweep",
        help="run a trade study or dispersion: one problem, many cases, a table",
        description="Run the cases of STUDY (a study .toml file or a bundled study name: "
        "problem, task, design, n, seed, method and a [vary] table of problem-file paths, "
        "see ascent_opt.study.load_study) and print one row per case (SI units). Exit 0 "
        "only if every case succeeded.",
    )
    p.add_argument("study", metavar="STUDY", help="a study .toml file or a bundled study name")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="worker processes, forked on Linux (default 1: in this process)")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="seconds per case; a case past it is failed and its worker replaced")
    p.add_argument("--out", metavar="FILE.csv", type=Path,
                   help="the store: each finished case is appended as it finishes (one row "
                   "per case); running again with the same file runs only the cases not in "
                   "it; one sweep writes a store at a time (FILE.csv.lock)")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --out: also run again the stored cases that failed (their new "
                   "rows replace them)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document: the study, its summary and every row")
    p.add_argument("--progress", action="store_true",
                   help="one updating line on stderr: cases done/total, failed, rate")
    p.add_argument("--sensitivities", action="store_true",
                   help="solve studies: also d objective / d input of every varied input at "
                   "each optimum (columns d_objective/d_<path>) and its discretization error "
                   "estimate (d_objective_error/d_<path>)")
    p.add_argument("--no-reuse", action="store_true",
                   help="build every solve case's NLP afresh (by default cases of one structure "
                   "share one parametric NLP and solver, warm-started from a finished case)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run the cases on a Dask cluster (tcp://host:8786, tls://host:8786; "
                   "workers started with --nthreads 1) instead of local processes; the "
                   "scheduler and its workers must be trusted (cases and results are pickles)")
    p.add_argument("--connect-timeout", type=float, default=None, metavar="S",
                   help="seconds to wait for the connection to --scheduler (default 5)")
    p.add_argument("--tls-ca-file", type=Path, metavar="FILE",
                   help="with a tls:// --scheduler: the cluster's CA certificate (PEM)")
    p.add_argument("--tls-cert", type=Path, metavar="FILE",
                   help="with --tls-ca-file: this client's certificate (PEM)")
    p.add_argument("--tls-key", type=Path, metavar="FILE",
                   help="with --tls-cert: its private key (PEM), if not in the certificate "
                   "file")
    p.add_argument("--plot", metavar="FILE.png", type=Path,
                   help="save the study's plot: a carpet of the objective over the first two "
                   "varied inputs (a grid), or histograms of a dispersion")
    p.set_defaults(func=_cmd_sweep)

    return parser


def _problem_argument(p):
    p.add_argument(
        "problem", metavar="PROBLEM", nargs="?", default=DEFAULT_PROBLEM,
        help=f"a .toml file or a bundled problem name (default: {DEFAULT_PROBLEM})",
    )


def _output_arguments(p, what):
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (angles in degrees, everything else SI)")
    p.add_argument("--out", metavar="FILE.json|FILE.csv", type=Path,
                   help="also write the JSON document (.json) or the time series with units "
                   "(.csv)")
    p.add_argument("--plot", metavar="FILE.png", type=Path,
                   help=f"save a dashboard PNG: {what}")


def _method_arguments(p):
    from .nlp.transcription import METHOD_KINDS

    p.add_argument("--method", choices=METHOD_KINDS,
                   default=None,
                   help="Hermite-Simpson (linear controls; hs-midpoint: free midpoint "
                   "controls), Legendre-Gauss-Radau or trapezoidal collocation (default: hs "
                   "on the flat model, lgr on the round Earth)")
    p.add_argument("--nodes", type=int, default=None, metavar="N",
                   help="mesh size per phase: Hermite-Simpson / trapezoidal intervals "
                   "(default 100 / 400) or Radau segments of degree 4 (default 8)")


def _ipopt_arguments(p):
    p.add_argument("--max-iter", type=int, default=None, metavar="N",
                   help="stop IPOPT after N iterations (default 3000); a solve that stops "
                   "there counts as failed")
    p.add_argument("--log", metavar="FILE", type=Path,
                   help="write IPOPT's log of every solve pass to FILE (replaced)")
    p.add_argument("--progress", action="store_true",
                   help="print each IPOPT iteration (objective, infeasibility) on stderr")


def _ipopt(args):
    if args.max_iter is None:
        return None
    if args.max_iter < 0:
        raise _BadInput(f"--max-iter {args.max_iter}: must be zero or a positive integer")
    return {"max_iter": args.max_iter}


def _method(args, problem):
    from .nlp.optimize import default_method
    from .nlp.transcription import check_memory, transcription

    if args.nodes is not None and args.nodes < 1:
        raise _BadInput(f"--nodes {args.nodes}: must be a positive integer")
    method = transcription(args.method or default_method(problem).name, args.nodes)
    check_memory(problem, method, f"--nodes {args.nodes}")
    return method


# ---------------------------------------------------------------- subcommands


def _cmd_simulate(args) -> int:
    from .simulation.simulate import simulate  # imported here so 'list' and 'validate' stay fast

    problem, source = _load(args.problem)
    _check_outputs(args, source)
    traj = simulate(problem)
    doc = result_document(problem, traj, source)

    def figure():
        from .plotting import dashboard

        return dashboard(traj, labels=[f"{problem.guidance.program.replace('_', ' ')} "
                                       "(simulated)"], limits=problem.limits,
                         title=f"{problem.name}: {traj.message}", problem=problem)

    return _finish(args, doc, format_summary(doc), EXIT_OK if traj.success else EXIT_FAILED,
                   lambda path: _write_out(path, doc, traj, problem, source), figure)


def _cmd_solve(args) -> int:
    from .nlp.optimize import solve

    problem, source = _load(args.problem)
    _check_outputs(args, source)
    method = _method(args, problem)
    if args.mesh_tolerance is not None and not args.mesh_tolerance > 0:
        raise _BadInput(f"--mesh-tolerance {args.mesh_tolerance}: must be positive")
    if args.mesh_tolerance is not None and args.no_refine:
        raise _BadInput("--mesh-tolerance refines the mesh until it is met; --no-refine "
                        "solves on the given mesh alone: give one or the other")
    _new_log(args.log)
    sol = solve(problem, method, args.steering, log_file=args.log, progress=args.progress,
                mesh_tolerance=args.mesh_tolerance, ipopt=_ipopt(args),
                refine=not args.no_refine)
    doc = result_document(problem, sol, source)
    if args.sensitivities:
        from .sensitivity import sensitivities, sensitivity_errors

        doc["sensitivities"] = sensitivities(sol) if sol.converged else None
        doc["sensitivity_errors"] = (sensitivity_errors(sol, doc["sensitivities"])
                                     if sol.converged else None)
    flown = sol if sol.resimulation is not None else None
    unwritten = args.out is not None and args.out.suffix.lower() == ".csv" and flown is None
    if unwritten:  # a failed solve has no flown trajectory: reported, no table written
        args.out = None

    def figure():
        from .plotting import dashboard

        state = "verified" if sol.success else f"{sol.outcome.upper()}: {sol.status}"
        return dashboard(sol, losses=True, title=f"{problem.name} ({state})")

    text = format_solution(doc)
    if args.sensitivities and not sol.converged:
        text += "\nsensitivities: none (the solve did not converge)"
    status = _finish(args, doc, text, EXIT_OK if sol.success else EXIT_FAILED,
                     lambda path: _write_out(path, doc, flown, problem, source), figure)
    if unwritten:
        _error("--out: no CSV written, the solve produced no re-flight to tabulate (use a "
               ".json file for its report)")
    return status


def format_solution(doc):
    """Readable report of a ``solve`` document (display units: km, kPa, deg; a
    nondimensional problem's plain numbers say so)."""
    from .models.signals import unit_text

    lo = doc["losses"]
    lines = [
        f"{doc['problem']}: {doc['outcome'].upper()} (IPOPT {doc['status']}, "
        f"{doc['iterations']} iterations, {doc['solve_seconds']:.2f} s solve, "
        f"{doc['build_seconds']:.2f} s build)",
        f"  method {doc['method']}, steering {doc['steering']}",
        f"  objective ({doc['objective_name']}): {_shown(doc, 'objective', '.6g')}",
    ]
    if doc["refinement"]:
        lines.append(f"  {doc['refinement']}")
    estimate = next((c for c in doc["checks"] if c["name"] == "objective discretization"), None)
    if estimate is not None and estimate["ok"]:
        lines.append(f"  discretization: {estimate['text']}")
    if doc["outcome"] == "failed":
        lines += ["", "most violated constraints:"] + [f"  {d}" for d in doc["diagnosis"]]
        return "\n".join(lines)
    if doc["outcome"] != "verified":
        lines += ["", "the re-flight misses (not a verified answer):"]
        lines += [f"  {c['text']}" for c in doc["checks"] if not c["ok"]]
    tower = doc.get("tower_clearance")
    if tower is not None:
        what = (f"{tower['value']:g} m/s" if tower["until"] == "speed"
                else f"{tower['value']:g} m altitude")
        lines.append(f"  vertical rise clearing the tower: to {what}, until t = "
                     f"{tower['end']:.2f} s")
    if doc["pitchover_speed"] is not None:
        lines.append(f"  pitch-over at {_shown(doc, 'pitchover_speed', '.2f')}"
                     + (f", kick {_shown(doc, 'pitchover_angle', '.3f')}"
                        if doc["pitchover_angle"] is not None else ""))
    miss_units = doc["units"].get("resim_final_error", {})
    lines += [
        "",
        f"  final time         {_shown(doc, 'final_time', '12.2f')}",
        f"  final mass         {_shown(doc, 'final_mass', '12.1f')}",
        f"  final altitude     {_shown(doc, 'final_altitude', '12.3f')}",
        f"  final speed        {_shown(doc, 'final_speed', '12.1f')}",
        *([f"  max q              {_shown(doc, 'max_q', '12.2f')} at t = "
           f"{_shown(doc, 'max_q_time', '.1f')}"] if doc.get("has_air", True) else []),
        f"  max load factor    {_shown(doc, 'max_load_factor', '12.2f')}",
        "",
        f"velocity budget ({_unit(doc, 'losses')})",
        "  " + ", ".join(f"{text} {_shown(doc, 'losses', '.1f', lo[k], with_unit=False)}"
                         for text, k in (("ideal", "ideal"), ("gravity", "gravity"),
                                         ("drag", "drag"), ("steering", "steering"),
                                         ("total loss", "total_loss"))),
        "",
        "re-flown with CVODES: final miss "
        + ", ".join(f"{k} {v:+.3g} {unit_text(miss_units.get(k, ''))}".rstrip()
                    for k, v in doc["resim_final_error"].items())
        + f"; worst path-limit excess between nodes {100 * doc['resim_max_path_violation']:.2f} %",
    ]
    rates = doc.get("sensitivities") or {}
    if rates:
        errors = doc.get("sensitivity_errors") or {}
        lines += ["", f"sensitivities (d {doc['objective_name'].split()[-1]} / d input, per SI "
                  "unit of the input; error: discretization error estimate, the change on a "
                  "mesh twice as fine)",
                  f"  {'input':<36} {'d/d input':>11} {'error':>9}"]
        lines += [f"  {name:<36} {value:+11.4g} {errors.get(name, math.nan):9.2g}"
                  for name, value in rates.items()]
    prices = doc.get("shadow_prices") or {}
    if prices:
        units = doc["units"].get("shadow_prices", {})
        lines += ["", "shadow prices (d objective / d limit; 0: not active)"]
        lines += [f"  {name:<24} {value:+.4g} {units.get(name, '')}".rstrip()
                  for name, value in prices.items()]
    return "\n".join(lines)


def _cmd_compare(args) -> int:
    from .compare import compare

    problem, source = _load(args.problem)
    _check_outputs(args, source)
    method = _method(args, problem)
    _new_log(args.log)
    result = compare(problem, tuple(args.pitchover) if args.pitchover else None, method,
                     log_file=args.log, ipopt=_ipopt(args), progress=args.progress)
    doc = comparison_document(result, source)

    def out(path):
        write_atomic(path, comparison_csv(result) if path.suffix.lower() == ".csv"
                     else _dumps(doc) + "\n")

    def figure():
        from .plotting import dashboard

        return dashboard(result, losses=True,
                         title=f"{problem.name}: {problem.objective.replace('_', ' ')}")

    return _finish(args, doc, result.table(), EXIT_OK if result.success else EXIT_FAILED,
                   out, figure, "table")


def comparison_document(result, source=None):
    """The ``compare --json`` document: :meth:`ascent_opt.compare.Comparison.to_dict` plus
    ``source`` (surface units, the same as ``solve --json``: SI, angles in deg, load factors
    in g0; one entry of ``rows`` per candidate, in table order)."""
    doc = result.to_dict()
    doc["source"] = None if source is None else str(source)
    return doc


def comparison_csv(result):
    """One CSV line per candidate, the units of ``compare --json`` in the header, losses as
    ``loss_<term>``."""
    import csv
    import io

    doc = result.to_dict()
    units = doc["units"]
    rows = []
    for r in doc["rows"]:
        d = dict(r)
        losses = d.pop("losses")
        d.update({f"loss_{k}": v for k, v in losses.items()})
        rows.append(d)

    def head(k):
        u = units.get("losses") if k.startswith("loss_") else units.get(k)
        return f"{k} [{u}]" if isinstance(u, str) and u not in ("", "-") else k

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([head(k) for k in rows[0]])
    for d in rows:
        writer.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v)
                         for v in d.values()])
    return buf.getvalue()


def _cmd_loads(args) -> int:
    from .loads import require_airframe, wind_loads
    from .models.winds import load_wind_cases
    from .simulation.simulate import simulate

    problem, source = _load(args.problem)
    _check_outputs(args, source)
    require_airframe(problem)  # before a solve
    winds = None if args.winds is None else load_wind_cases(args.winds)
    outcome = {}
    if args.simulate:
        if args.method is not None or args.nodes is not None:
            raise _BadInput("--method and --nodes pick the solve's mesh; --simulate flies the "
                            "guidance program without a solve: give one or the other")
        nominal, origin, verified = simulate(problem), "guidance program", True
        if not nominal.success:  # a flight that fails: no loads to judge
            _error(f"the guidance program's flight fails ({nominal.message}); fix the "
                   "problem's [guidance] or drop --simulate")
            return EXIT_FAILED
    else:
        from .nlp.optimize import solve

        sol = solve(problem, _method(args, problem))
        verified = sol.success
        if sol.resimulation is None or not sol.resimulation.success:
            _error(f"the optimum could not be flown ({sol.outcome}: {sol.status}); try "
                   "--simulate")
            return EXIT_FAILED
        nominal, origin = sol.resimulation, f"optimum ({sol.outcome})"
        outcome = {"optimum_outcome": sol.outcome}
        if not verified:  # the optimum's outcome first: its loads are an unverified one's
            outcome.update(outcome=sol.outcome, reasons=list(sol.verdict.reasons))
    report = wind_loads(problem, nominal, winds)
    summary = report.summary()
    doc = {"source": str(source), "nominal_from": origin, **summary, **outcome}
    if not verified:
        doc["reasons"] = doc["reasons"] + summary["reasons"]
    doc["success"] = report.flyable and verified  # an unverified optimum is no success

    def figure():
        from .plotting import loads_dashboard

        return loads_dashboard(report, title=f"{problem.name}: {report.verdict}")

    text = f"{problem.name}: attitude program of the {origin}\n" + report.table()
    if not verified:
        text += (f"\nnot verified ({sol.verdict.text()}): these are the loads of an "
                 "unverified optimum")
    return _finish(args, doc, text, EXIT_OK if report.flyable and verified else EXIT_FAILED,
                   lambda path: write_atomic(path, _dumps(doc) + "\n"), figure)


def _cmd_validate(args) -> int:
    from .validation import ProblemError

    _check_outputs(args, None)
    try:
        problem, source = _load(args.problem)
    except ProblemError as e:
        if args.json:
            print(_dumps({"valid": False, "problem": args.problem, "error": str(e)}))
        raise
    _check_outputs(args, source)
    v = problem.vehicle
    doc = {
        "valid": True,
        "problem": problem.name,
        "description": problem.description,
        "source": str(source),
        "model": problem.model,
        "stages": len(v.stages),
        "liftoff_mass": v.liftoff_mass,
        "liftoff_thrust_to_weight": problem.liftoff_thrust_to_weight,
        "objective": problem.objective,
    }

    def figure():
        from .plotting import plot_problem

        return plot_problem(problem)

    return _finish(args, doc, f"ok: {problem.name}", EXIT_OK,
                   lambda path: write_atomic(path, _dumps(doc) + "\n"), figure)


def _cmd_list(args) -> int:
    from .problem import bundled_problems, load_problem
    from .validation import ProblemError

    rows, status = [], EXIT_OK
    for name in bundled_problems():
        try:
            description = load_problem(name).description
        except ProblemError as e:
            _error(f"bundled problem {name!r} is invalid: {e}")
            description, status = "INVALID (see 'ascent-opt validate')", EXIT_BAD_INPUT
        rows.append({"name": name, "description": description})
    if args.json:
        print(_dumps({"problems": rows}))
        return status
    width = max((len(r["name"]) for r in rows), default=0) + 2
    for r in rows:
        text = textwrap.fill(r["description"] or "-", width=100, initial_indent=" " * width,
                             subsequent_indent=" " * width, break_on_hyphens=False)
        print(r["name"].ljust(width) + text[width:])
    return status


def _cmd_sweep(args) -> int:
    from .study import load_study, study

    spec = load_study(args.study)
    _check_suffix(args.out, ".csv", "--out")
    _check_outputs(args, spec["source"])
    if args.workers < 1:
        raise _BadInput(f"--workers {args.workers}: must be a positive integer")
    if args.timeout is not None and not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise _BadInput(f"--timeout {args.timeout:g}: must be a positive number of seconds")
    if args.retry_failed and args.out is None:
        raise _BadInput("--retry-failed needs --out FILE.csv, the store of the earlier run")
    if args.sensitivities and spec["task"] != "solve":
        raise _BadInput(f"--sensitivities needs a solve study; {spec['name']} has task = "
                        f"{spec['task']!r}")
    connect_timeout = 5.0 if args.connect_timeout is None else args.connect_timeout
    if not (connect_timeout > 0 and math.isfinite(connect_timeout)):
        raise _BadInput(f"--connect-timeout {connect_timeout:g}: must be a positive number "
                        "of seconds")
    if args.connect_timeout is not None and args.scheduler is None:
        raise _BadInput("--connect-timeout needs --scheduler (it is the wait for the "
                        "connection to a Dask scheduler)")
    try:
        with _sigterm_stops_the_sweep():
            result = study(spec["problem"], spec["vary"], spec["design"], spec["n"],
                           spec["seed"], spec["task"], spec["method"], workers=args.workers,
                           timeout=args.timeout, store=args.out, progress=args.progress,
                           sensitivities=args.sensitivities, scheduler=args.scheduler,
                           reuse=not args.no_reuse, retry_failed=args.retry_failed,
                           security=_tls_security(args),
                           connect_timeout=connect_timeout)
    except _Terminated:
        print(f"{PROG}: terminated", file=sys.stderr, flush=True)
        return EXIT_TERMINATED
    if args.plot is not None:
        from .plotting import study_figure

        _save_figure(study_figure(result)[0].figure, args.plot)
    doc = {"study": spec["name"], "description": spec["description"],
           "source": str(spec["source"]), "problem": spec["problem"].name,
           "task": spec["task"], "design": spec["design"],
           "method": None if spec["method"] is None else repr(spec["method"]),
           "inputs": list(result.inputs), "units": "SI (kg, m, s, m/s, Pa; load factors in g0)",
           "summary": result.summary(), "rows": result.rows}
    s = doc["summary"]
    _print_report(args, doc, "\n".join([
        f"{spec['name']}: {spec['problem'].name}, {spec['task']} "
        f"{'' if spec['method'] is None else repr(spec['method']) + ' '}"
        f"over a {spec['design']} of {s['cases']} cases (SI units)",
        result.table(),
        f"{s['succeeded']} of {s['cases']} cases succeeded, {s['failed']} failed; "
        f"{s['ran']} run in {s['seconds']:.2f} s ({s['cases_per_second']:.2f} cases/s)"]),
        "table")
    return EXIT_OK if result.success else EXIT_FAILED


class _Terminated(BaseException):
    """SIGTERM received while a sweep runs (a BaseException, like KeyboardInterrupt, so
    that no ``except Exception`` of a case takes it for the case's fault)."""


def _raise_terminated(signum, frame):
    raise _Terminated


@contextlib.contextmanager
def _sigterm_stops_the_sweep():
    """While a sweep runs, SIGTERM raises :class:`_Terminated` (in the main thread only,
    where Python runs signal handlers) so that the study stops its workers and releases
    its store as on Ctrl-C, instead of the process ending at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def _tls_security(args):
    """The ``distributed.Security`` of ``--tls-ca-file``, ``--tls-cert`` and ``--tls-key``
    (encryption required), or None without them."""
    flags = {"--tls-ca-file": args.tls_ca_file, "--tls-cert": args.tls_cert,
             "--tls-key": args.tls_key}
    given = [f for f, v in flags.items() if v is not None]
    if not given:
        return None
    if args.scheduler is None:
        raise _BadInput(f"{given[0]} needs --scheduler tls://host:port (TLS is the "
                        "connection's to a Dask scheduler)")
    for need in ("--tls-ca-file", "--tls-cert"):
        if flags[need] is None:
            raise _BadInput(f"{given[0]} needs {need} too (TLS to a Dask scheduler takes the "
                            "cluster's CA certificate and this client's certificate)")
    for name, path in flags.items():
        if path is not None and not path.is_file():
            raise _BadInput(f"{name} {path}: no such file")
    try:
        from distributed import Security
    except ImportError:
        raise _BadInput(f"{given[0]} needs dask.distributed: pip install "
                        "'ascent-opt[dask]'") from None
    return Security(tls_ca_file=str(args.tls_ca_file), tls_client_cert=str(args.tls_cert),
                    tls_client_key=None if args.tls_key is None else str(args.tls_key),
                    require_encryption=True)


# ---------------------------------------------------------------- shared helpers


def _load(name_or_path):
    """``(problem, path)`` of a bundled problem name or a .toml path; ProblemError if bad."""
    from .problem import load_problem, resolve_problem_path

    path = resolve_problem_path(name_or_path)
    if path.is_dir():
        raise _BadInput(f"problem {str(path)!r} is a directory, not a .toml file")
    return load_problem(path), path


def _check_suffix(path, suffix, flag):
    allowed = (suffix,) if isinstance(suffix, str) else tuple(suffix)
    if path is not None and path.suffix.lower() not in allowed:
        raise _BadInput(f"{flag} {str(path)!r}: the file name must end in "
                        + " or ".join(allowed))


def _limit_lines(limits):
    """The path limits in force against a flight: peak as a share of the limit, EXCEEDED
    where it is above (an open-loop flight is not held to them)."""
    if not limits:
        return []
    lines = ["", "path limits (peak / limit)"]
    for name, p in limits.items():
        over = p["excess"] > 0
        lines.append(f"  {name:<24} {100.0 * (1.0 + p['excess']):7.1f} %"
                     + (f"  EXCEEDED at t = {p['time']:.1f} s" if over else ""))
    return lines


def _new_log(path):
    """Empty the ``--log`` file: the solves append their passes to it."""
    if path is not None:
        try:
            path.write_text("")
        except OSError as e:
            raise _BadInput(f"--log {str(path)!r}: cannot be written ({e.strerror})") from None


def _write_out(path, doc, obj, problem, source):
    """``--out``: the JSON document (.json) or the time series of the flown ``obj``
    (.csv; a failed solve has none: :func:`_cmd_solve` does not ask for it)."""
    if path.suffix.lower() == ".csv":
        from .results import save_result

        save_result(obj, path, problem=problem, source=source)
    else:
        write_atomic(path, _dumps(doc) + "\n")


def write_atomic(path, text):
    """:func:`ascent_opt.results.write_atomic` (imported late: ``list`` stays fast)."""
    from .results import write_atomic as write

    return write(path, text)


def _save_figure(fig, path, dpi=120):
    """Save through a temporary file and a rename (never a half-written figure)."""
    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _check_outputs(args, source):
    """Check every output path before any work: suffix, an existing writable directory,
    not a directory, FIFO or device itself, not the problem file that was read (an
    existing regular file is replaced, and the output says so: see :func:`_finish`)."""
    _check_suffix(getattr(args, "out", None), ".json" if args.func in (_cmd_validate, _cmd_loads)
                  else (".json", ".csv"), "--out")
    _check_suffix(getattr(args, "plot", None), PLOT_SUFFIXES, "--plot")
    for flag in ("out", "plot", "log"):
        path = getattr(args, flag, None)
        if path is None:
            continue
        name = f"--{flag} {str(path)!r}"
        parent = path.parent if str(path.parent) else Path(".")
        if not parent.is_dir():
            raise _BadInput(f"{name}: the directory {str(parent)!r} does not exist; create it "
                            "or write elsewhere")
        if path.is_dir():
            raise _BadInput(f"{name} is a directory; give a file name")
        if not os.access(parent, os.W_OK):
            raise _BadInput(f"{name}: the directory {str(parent)!r} is not writable")
        if path.exists() and not path.is_file():  # a FIFO, a device: no rename over it
            raise _BadInput(f"{name} is not a regular file (a FIFO, device or socket); "
                            "give the name of a file")
        if source is not None and path.exists() and path.resolve() == Path(source).resolve():
            raise _BadInput(f"{name} is the problem file that was read; write elsewhere")


def _finish(args, doc, text, status, write_out, figure, out_name="results"):
    """Print the result, then write its files; return the exit status.

    The result comes first on stdout (``doc`` as JSON with ``--json``, else ``text``), so
    a file that cannot be written (a full disk) never costs it. Then ``--out`` is written
    by ``write_out(path)`` and ``--plot`` saves ``figure()``; the text says where
    (``results written to FILE``, ``... (replaced the file that was there)``; with
    ``--json`` a replaced file is one line on stderr). ``--log``, written by IPOPT, is
    checked to be whole. Each file that was not written is one line
    ``ascent-opt: error: --out 'FILE': not written: <reason>`` on stderr and makes the
    status :data:`EXIT_NOT_SAVED`; else it is ``status``."""
    print(_dumps(doc) if args.json else text, flush=True)
    saved = True
    files = (("out", out_name, write_out), ("plot", "plot", lambda p: _save_figure(figure(), p)))
    for flag, what, write in files:
        path = getattr(args, flag, None)
        if path is None:
            continue
        existed = path.exists()
        try:
            write(path)
        except OSError as e:
            _error(f"--{flag} {str(path)!r}: not written: {e.strerror or e}")
            saved = False
            continue
        replaced = " (replaced the file that was there)" if existed else ""
        if not args.json:
            print(f"{what} written to {path}{replaced}", flush=True)
        elif existed:
            print(f"{PROG}: replaced {path} (--{flag})", file=sys.stderr, flush=True)
    log = getattr(args, "log", None)
    if log is not None and not _whole_log(log):
        _error(f"--log {str(log)!r}: incomplete: IPOPT could not write all of its log "
               "(is the disk full?)")
        saved = False
    return status if saved else EXIT_NOT_SAVED


def _whole_log(path):
    """Whether IPOPT's log ``path`` ends with its ``EXIT:`` line (IPOPT's writes to its
    log fail silently: a full disk leaves it cut short or empty)."""
    try:
        with open(path, "rb") as f:
            f.seek(max(0, os.fstat(f.fileno()).st_size - 4096))
            lines = f.read().decode(errors="replace").rstrip("\n").splitlines()
    except OSError:
        return False
    return bool(lines) and lines[-1].startswith("EXIT:")


def _print_report(args, doc, text, out_name="results"):
    """``doc`` as JSON with ``--json``, else ``text`` and where ``--out`` and ``--plot``
    wrote (``out_name``: what ``--out`` holds)."""
    if args.json:
        print(_dumps(doc))
        return
    print(text)
    for flag, path in ((out_name, args.out), ("plot", args.plot)):
        if path is not None:
            print(f"{flag} written to {path}")


def _error(message) -> int:
    """Print ``ascent-opt: error: <message>`` as one line on stderr; return the bad-input status."""
    print(f"{PROG}: error: {' '.join(str(message).split())}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _dumps(doc):
    """:func:`ascent_opt.results.dumps`, the one JSON encoder (strict, non-finite as null)."""
    from .results import dumps

    return dumps(doc)


def result_document(problem, result, source=None):
    """The ``--json`` document of ``simulate`` (a Trajectory) or ``solve`` (a Solution):
    :func:`ascent_opt.results.result_document` without the time series.

    Keys: ``problem`` (name), ``description``, ``source`` (the TOML path), every entry of
    the summary (``success``, ``final_time``, ``final_mass``, ..., ``losses``; a Solution
    adds ``objective``, ``status``, ``iterations``, timings and the re-simulation check)
    in surface units (SI, angles in deg, load factors in g0), ``path_limits``, ``units``
    (of every entry; ``"nondimensional"`` for a nondimensional problem's lengths and
    speeds) and ``definition`` (the whole problem as a nested dict).
    """
    from .results import result_document as document

    return document(result, problem, source, series=False)


def _unit(doc, key):
    """The display unit of document entry ``key`` (``km`` for m, ``kPa`` for Pa)."""
    from .models.signals import surface_unit

    unit = doc["units"].get(key, "")
    return surface_unit(key, unit if isinstance(unit, str) else "", display=True,
                        nondimensional=doc.get("nondimensional", False))[0]


def _shown(doc, key, fmt, value=None, with_unit=True):
    """``"<number> <unit>"`` of document entry ``key`` (or of ``value``, held in that
    entry's unit) in display units: ``"186.103 km"``, ``"2.17 deg"`` (without ``with_unit``:
    the number alone). A nondimensional problem's lengths, speeds, times and masses are
    plain numbers (6 significant digits) followed by ``(nondimensional)``."""
    from .models.signals import surface_unit, unit_text

    unit = doc["units"].get(key, "")
    shown, factor = surface_unit(key, unit if isinstance(unit, str) else "", display=True,
                                 nondimensional=doc.get("nondimensional", False))
    x = doc[key] if value is None else value
    if shown.startswith("nondimensional") and fmt.endswith("f"):
        fmt = fmt.split(".")[0] + ".6g"
    text = "-" if x is None or not math.isfinite(x) else format(x * factor, fmt)
    return f"{text} {unit_text(shown)}".rstrip() if with_unit else text


def format_summary(doc):
    """Readable report of a ``simulate`` document (display units: km, kPa, deg; a
    nondimensional problem's plain numbers say so)."""
    lo = doc["losses"]

    def budget(value, fmt="12.1f"):
        return _shown(doc, "losses", fmt, value, with_unit=False)

    lines = [
        f"{doc['problem']}: {doc['message']}"
        + (f" at t = {_shown(doc, 'final_time', '.2f')}" if doc["success"] else "  (FAILED)"),
        "",
        "final state",
        f"  time               {_shown(doc, 'final_time', '12.2f')}",
        f"  mass               {_shown(doc, 'final_mass', '12.1f')}",
        f"  altitude           {_shown(doc, 'final_altitude', '12.3f')}",
        f"  speed              {_shown(doc, 'final_speed', '12.1f')}",
        f"  flight-path angle  {_shown(doc, 'final_flight_path_angle', '12.2f')}",
        "",
        *([f"max dynamic pressure {_shown(doc, 'max_q', '10.2f')} at t = "
           f"{_shown(doc, 'max_q_time', '.1f')}, h = {_shown(doc, 'max_q_altitude', '.2f')}"]
          if doc.get("has_air", True) else ["in vacuum: no dynamic pressure, no drag"]),
        f"max load factor      {_shown(doc, 'max_load_factor', '10.2f')}  at t = "
        f"{_shown(doc, 'max_load_factor_time', '.1f')}",
        *_limit_lines(doc.get("path_limits") or {}),
        "",
        f"velocity budget ({_unit(doc, 'losses')})",
        f"  ideal (rocket)     {budget(lo['ideal'])}",
        f"  gravity loss       {budget(_minus(lo['gravity']))}",
        f"  drag loss          {budget(_minus(lo['drag']))}",
        f"  steering loss      {budget(_minus(lo['steering']))}",
        f"  Earth rotation     {budget(lo['rotation'], '+12.1f')}",
        f"  total loss         {budget(lo['total_loss'])}",
        f"  achieved           {budget(lo['achieved'])}",
        f"  closure error      {lo['closure_error']:12.1e}",
        "",
        "events",
    ]
    lines += [f"  {e['name']:<18} {_shown(doc, 'events', '9.2f', e['time'])}"
              for e in doc["events"]] or ["  (none)"]
    return "\n".join(lines)


def _minus(x):
    return 0.0 - x + 0.0  # no "-0.0" for a zero loss
