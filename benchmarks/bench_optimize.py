"""Benchmark: ``ascent_opt.solve`` against the peer tools on the two reference problems.

The problems (defined in ``$PEERS_DIR/README.md``) are the COPS 3.0 Goddard rocket
(``problems/goddard_cops.toml``, reference h(T) = 1.01283) and the flat-earth single-stage
ascent ``ascent200`` (``problems/ascent200.toml``, reference V(tf) = 5102.4 m/s). For every
problem and mesh size N, in one invocation and interleaved round by round so that all tools
share the machine's noise, this runs

* ascent_opt in-process: ``solve(load_problem(name), method, resimulate=False)``, timed as a
  whole (wall clock, ``perf_counter``) with ``Solution.build_seconds`` / ``solve_seconds``
  reported beside it; one untimed warm-up solve per case first (the model Functions are
  compiled and cached on first use). Transcriptions matching the Opti peer: Goddard
  ``Trapezoidal(N)`` (and ``HermiteSimpson(N/4)``, about the same accuracy on 4x fewer
  intervals), ascent200 ``HermiteSimpson(N, midpoint_controls=True)`` (Opti's form, free
  midpoint controls) and the default ``HermiteSimpson(N)`` (linear controls);
* ascent_opt in a fresh process: ``python -m ascent_opt solve NAME --method M --nodes N --json``
  (whole process: interpreter start, imports, build, solve and the CLI's CVODES re-flight of
  the optimal controls, which the peers do not do);
* the peer scripts ``$PEERS_DIR/<goddard|ascent>_<tool>.py N``, each with its own venv's
  python (``$PEERS_VENVS/<tool>/bin/python``), parsing the one JSON line they print:
  casadi (hand-written Opti transcription), rockit and dymos. The peer code is only called,
  never imported.

All whole-process times are measured here around the subprocess (the peers' own ``total_s``
starts after interpreter start-up). Ratios (medians):

* A = ours in-process build+solve / (Opti ``total_s`` - time to import casadi and numpy in the
  casadi venv, measured each round): what Opti needs to build and solve. Target A <= 1.2.
* B = ours whole process (CLI) / Opti whole process.
* C = rockit ``solve_s`` / ours in-process build+solve. Target C >= 20.
* D = dymos ``solve_s`` / ours in-process build+solve. Target D >= 20.

rockit takes 3-150 s per run and is run ``--rockit-repeats`` times (default 1). dymos without
pyoptsparse falls back to SLSQP (minutes per run) and is included only when listed in
``--peers`` or when pyoptsparse is importable in its venv; with SLSQP it runs only for
N <= 100 unless ``--dymos-max-nodes`` says otherwise. A peer run stopped by ``--timeout``
gives a lower bound (``>``) for its ratio.

Run: ``python benchmarks/bench_optimize.py [--quick] [--peers casadi,rockit,dymos]
[--repeats K]``. Prints a table and the ratios; writes no files.
"""

import argparse
import gc
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmark the working tree's package
    sys.path.insert(0, str(ROOT))

import casadi  # noqa: E402
from peer_runs import TIMED_OUT, run_process  # noqa: E402

from ascent_opt import HermiteSimpson, Trapezoidal, load_problem, solve  # noqa: E402

#: The peer scripts: ``shared/peers`` beside the repository (``$PEERS_DIR`` overrides).
PEERS_DIR = Path(os.environ.get("PEERS_DIR", ROOT.parent / "shared" / "peers")).expanduser()
PEERS_VENVS = Path(os.environ.get("PEERS_VENVS", "~/.cache/peers-work")).expanduser()
PEERS = ("casadi", "rockit", "dymos")
PEER_LABEL = {"casadi": "casadi-opti", "rockit": "rockit", "dymos": "dymos"}
SCRIPT_PREFIX = {"goddard_cops": "goddard", "ascent200": "ascent"}
#: Reference optima: Goddard h(T) (COPS 3.0), ascent200 V(tf) in m/s (peer README).
REFERENCE = {"goddard_cops": 1.01283, "ascent200": 5102.4}
TARGET_A, TARGET_C, TARGET_D = 1.2, 20.0, 20.0
IMPORT_CMD = ("import time; t = time.perf_counter(); import casadi, numpy; "
              "print(time.perf_counter() - t)")
OURS = "ascent_opt"
OURS_CLI = "ascent_opt CLI"
#: dymos mesh sizes run by default when it falls back to SLSQP (N=100: 2-30 min, N=400: hours)
SLSQP_MAX_NODES = 100


# ---------------------------------------------------------------- cases


def our_methods(problem, n):
    """``(cli method, nodes, primary)``: the transcriptions timed for ``problem`` at mesh N."""
    if problem == "goddard_cops":
        return [("trapezoidal", n, True), ("hs", max(n // 4, 1), False)]
    # the Opti peer's Hermite-Simpson has free midpoint controls: the matching form first
    return [("hs-midpoint", n, True), ("hs", n, False)]


def make_method(kind, nodes):
    if kind == "trapezoidal":
        return Trapezoidal(nodes)
    return HermiteSimpson(nodes, midpoint_controls=kind == "hs-midpoint")


def transcription_name(kind, nodes):
    return repr(make_method(kind, nodes))


def normalized_objective(problem, tool, value):
    """Objective on the reference's scale: ascent_opt reports Goddard's h(T) - 1 (altitude
    above the unit radius), the peers h(T)."""
    if value is None:
        return math.nan
    if problem == "goddard_cops" and tool in (OURS, OURS_CLI):
        return 1.0 + value
    return float(value)


@dataclass
class Line:
    """One row of the table: a tool on one problem, mesh and transcription."""

    tool: str
    problem: str
    n: int
    transcription: str
    primary: bool = True
    runs: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    timeouts: list = field(default_factory=list)  # wall s of runs stopped by --timeout

    def median(self, key):
        vals = [r[key] for r in self.runs if r.get(key) is not None
                and not (isinstance(r[key], float) and math.isnan(r[key]))]
        return statistics.median(vals) if vals else math.nan

    def spread(self, key):
        """``min-max`` of ``key`` over the runs (empty for a single run)."""
        vals = [r[key] for r in self.runs if r.get(key) is not None]
        return f"{min(vals):.3f}-{max(vals):.3f}" if len(vals) > 1 else ""

    def last(self, key):
        return self.runs[-1].get(key) if self.runs else None


# ---------------------------------------------------------------- runners


def run_ours(problem, kind, nodes):
    """One in-process solve; the wall time covers load_problem + build + solve."""
    gc.collect()
    t0 = time.perf_counter()
    sol = solve(load_problem(problem), make_method(kind, nodes), resimulate=False)
    wall = time.perf_counter() - t0
    return {"main": wall, "build": sol.build_seconds, "ipopt": sol.solve_seconds,
            "objective": normalized_objective(problem, OURS, sol.objective),
            "tf": sol.final_time, "iterations": sol.iterations,
            "success": sol.converged}  # resimulate=False: never verified, as the peers


def run_cli(problem, kind, nodes, timeout):
    cmd = [sys.executable, "-m", "ascent_opt", "solve", problem, "--method", kind,
           "--nodes", str(nodes), "--json"]
    doc, wall, err = run_process(cmd, ROOT, timeout)
    if doc is None:
        return None, err
    return {"main": doc["build_seconds"] + doc["solve_seconds"], "build": doc["build_seconds"],
            "ipopt": doc["solve_seconds"], "whole": wall,
            "objective": normalized_objective(problem, OURS_CLI, doc["objective"]),
            "tf": doc["final_time"], "iterations": doc["iterations"],
            "success": doc["success"]}, None


def peer_python(tool):
    return PEERS_VENVS / tool / "bin" / "python"


def run_peer(tool, problem, n, workdir, timeout):
    script = PEERS_DIR / f"{SCRIPT_PREFIX[problem]}_{tool}.py"
    env = None
    if tool == "dymos":  # its temporary run directory inside ours: removed after a time-out
        env = {"TMPDIR": str(workdir)}
    doc, wall, err = run_process([str(peer_python(tool)), str(script), str(n)], workdir, timeout,
                                 env)
    if doc is None:
        return None, None, err, wall
    nlp = doc.get("nlp_solver_s")
    return {"main": doc.get("solve_s"), "ipopt": nlp, "whole": wall,
            "total_s": doc.get("total_s"), "build": None,
            "objective": normalized_objective(problem, tool, doc.get("objective")),
            "tf": doc.get("tf"), "iterations": doc.get("iterations"),
            "success": bool(doc.get("success"))}, doc, None, wall


def casadi_import_seconds(workdir):
    p = subprocess.run([str(peer_python("casadi")), "-c", IMPORT_CMD], cwd=workdir,
                       capture_output=True, text=True, check=True)
    return float(p.stdout.strip().splitlines()[-1])


def pyoptsparse_available():
    py = peer_python("dymos")
    if not py.exists():
        return False
    p = subprocess.run([str(py), "-c", "import pyoptsparse"], capture_output=True, check=False)
    return p.returncode == 0


# ---------------------------------------------------------------- output


def fmt(x, spec):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def print_table(lines):
    head = (f"{'tool':15s} {'problem':12s} {'N':>4s} {'transcription':28s} {'objective':>11s} "
            f"{'|obj-ref|':>9s} {'tf':>9s} {'iters':>5s} {'build s':>8s} {'ipopt s':>8s} "
            f"{'b+s|solve':>9s} {'[min-max]':13s} {'whole s':>8s} {'runs':>4s} {'ok':>3s}")
    print(head)
    print("-" * len(head))
    prev = None
    for ln in lines:
        if prev is not None and (ln.problem, ln.n) != prev:
            print()
        prev = (ln.problem, ln.n)
        if not ln.runs:
            print(f"{ln.tool:15s} {ln.problem:12s} {ln.n:4d} {ln.transcription:28s} FAILED: "
                  + "; ".join(ln.errors))
            continue
        obj = ln.median("objective")
        err = abs(obj - REFERENCE[ln.problem])
        obj_s = f"{obj:.6f}" if ln.problem == "goddard_cops" else f"{obj:.2f}"
        it = ln.last("iterations")
        ok = "yes" if all(r["success"] for r in ln.runs) and not ln.errors else "NO"
        print(f"{ln.tool:15s} {ln.problem:12s} {ln.n:4d} {ln.transcription:28s} {obj_s:>11s} "
              f"{err:9.1e} {fmt(ln.median('tf'), '.4f'):>9s} {fmt(it, 'd'):>5s} "
              f"{fmt(ln.median('build'), '.3f'):>8s} {fmt(ln.median('ipopt'), '.3f'):>8s} "
              f"{fmt(ln.median('main'), '.3f'):>9s} {ln.spread('main'):13s} "
              f"{fmt(ln.median('whole'), '.3f'):>8s} "
              f"{len(ln.runs):4d} {ok:>3s}")
    failed = [ln for ln in lines if ln.runs and ln.errors]
    for ln in failed:
        print(f"  note: {ln.tool} {ln.problem} N={ln.n} {ln.transcription}: {len(ln.errors)} "
              f"failed run(s), not in the medians: {'; '.join(dict.fromkeys(ln.errors))}")


def peer_seconds(ln):
    """Median solve_s of a peer line, or ``(longest timed-out run, True)``: a lower bound."""
    if ln is None:
        return math.nan, False
    if ln.runs:
        return ln.median("main"), False
    if ln.timeouts:
        return max(ln.timeouts), True
    return math.nan, False


def _bound(value, lower_bound, spec=".1f"):
    """``value`` formatted, with ``>`` when it is a lower bound (the peer timed out)."""
    text = fmt(value, spec)
    return ">" + text if lower_bound and text != "-" else text


def _verdict(value, target, at_most, lower_bound=False):
    if math.isnan(value):
        return "n/a"
    met = value <= target if at_most else value >= target
    if lower_bound and not met:
        return "undecided (peer timed out)"
    return "met" if met else "NOT met"


def print_ratios(lines):
    find = {(ln.tool, ln.problem, ln.n, ln.transcription): ln for ln in lines}
    cases = list(dict.fromkeys((ln.problem, ln.n) for ln in lines))
    imports = [r["import_s"] for ln in lines if ln.tool == "casadi-opti" for r in ln.runs]
    import_s = statistics.median(imports) if imports else math.nan
    print(f"\nratios (medians; casadi+numpy import in the casadi venv, measured just before "
          f"every Opti run: median {import_s:.3f} s over {len(imports)})")
    print("  A = ours in-process build+solve / (Opti total_s - import)   target <= "
          f"{TARGET_A}")
    print("  B = ours whole process (CLI, incl. CVODES re-flight) / Opti whole process")
    print(f"  C = rockit solve_s / ours in-process build+solve             target >= {TARGET_C:g}")
    print(f"  D = dymos solve_s / ours in-process build+solve              target >= {TARGET_D:g}")
    head = (f"  {'problem':12s} {'N':>4s} {'ours':26s} {'ours s':>7s} {'Opti net s':>10s} "
            f"{'Opti solve_s':>12s} "
            f"{'A':>6s} {'B':>6s} {'C':>7s} {'D':>7s}")
    print(head)
    print("  " + "-" * (len(head) - 2))
    verdicts = {"A": [], "C": [], "D": []}
    noisy = False
    for problem, n in cases:
        opti = next((ln for ln in lines if ln.tool == "casadi-opti" and ln.problem == problem
                     and ln.n == n and ln.runs), None)
        rockit_s, rockit_lb = peer_seconds(next((ln for ln in lines if ln.tool == "rockit"
                                                 and ln.problem == problem and ln.n == n), None))
        dymos_s, dymos_lb = peer_seconds(next((ln for ln in lines if ln.tool == "dymos"
                                               and ln.problem == problem and ln.n == n), None))
        opti_net = opti.median("net") if opti else math.nan
        opti_solve = opti.median("main") if opti else math.nan
        opti_whole = opti.median("whole") if opti else math.nan
        for kind, nodes, primary in our_methods(problem, n):
            tname = transcription_name(kind, nodes)
            ours = find.get((OURS, problem, n, tname))
            cli = find.get((OURS_CLI, problem, n, tname))
            t = ours.median("main") if ours and ours.runs else math.nan
            a = t / opti_net
            b = (cli.median("whole") if cli and cli.runs else math.nan) / opti_whole
            c, d = rockit_s / t, dymos_s / t
            mark = "" if primary else "  (not the primary form)"
            if opti_net < opti_solve:  # build+solve cannot be shorter than the solve call
                mark += "  * Opti net < its solve_s: import-time noise, A too high"
                noisy = True
            print(f"  {problem:12s} {n:4d} {tname:26s} {fmt(t, '.3f'):>7s} "
                  f"{fmt(opti_net, '.3f'):>10s} {fmt(opti_solve, '.3f'):>12s} "
                  f"{fmt(a, '.2f'):>6s} {fmt(b, '.2f'):>6s} "
                  f"{_bound(c, rockit_lb):>7s} {_bound(d, dymos_lb):>7s}{mark}")
            if primary:
                verdicts["A"].append((problem, n, fmt(a, ".2f"), _verdict(a, TARGET_A, True)))
                verdicts["C"].append((problem, n, _bound(c, rockit_lb, ".2f"),
                                      _verdict(c, TARGET_C, False, rockit_lb)))
                verdicts["D"].append((problem, n, _bound(d, dymos_lb, ".2f"),
                                      _verdict(d, TARGET_D, False, dymos_lb)))
    if noisy:
        print("  (* the machine was too noisy for the subtraction; A <= ours s / Opti solve_s)")
    print("\ntargets (matching transcription: Goddard trapezoidal N, ascent200 Hermite-Simpson N)")
    for key, target, rel in (("A", TARGET_A, "<="), ("C", TARGET_C, ">="),
                             ("D", TARGET_D, ">=")):
        parts = [f"{p} N={n}: {v} {vd}" for p, n, v, vd in verdicts[key]]
        print(f"  {key} {rel} {target:g}: " + "; ".join(parts))


# ---------------------------------------------------------------- main


def _nodes(text):
    return [int(v) for v in text.split(",") if v.strip()]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="skip ascent200 N=400 (the slowest rockit and dymos runs)")
    parser.add_argument("--peers", default=None,
                        help="comma-separated subset of casadi,rockit,dymos (default: casadi,"
                        "rockit, plus dymos if pyoptsparse is importable in its venv)")
    parser.add_argument("--repeats", type=int, default=5,
                        help="timed runs of ascent_opt and Opti per case (median; default 5)")
    parser.add_argument("--rockit-repeats", type=int, default=1,
                        help="timed rockit runs per case (default 1)")
    parser.add_argument("--dymos-repeats", type=int, default=1,
                        help="timed dymos runs per case (default 1)")
    parser.add_argument("--goddard-nodes", type=_nodes, default=[100, 400], metavar="N,N",
                        help="Goddard mesh sizes (default 100,400)")
    parser.add_argument("--ascent-nodes", type=_nodes, default=None, metavar="N,N",
                        help="ascent200 mesh sizes (default 100,400; 100 with --quick)")
    parser.add_argument("--dymos-max-nodes", type=int, default=None, metavar="N",
                        help="run dymos only for meshes N <= this (default: all with "
                        f"pyoptsparse, {SLSQP_MAX_NODES} when dymos falls back to SLSQP)")
    parser.add_argument("--timeout", type=float, default=3600.0,
                        help="seconds allowed per subprocess run (default 3600)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")

    have_pyoptsparse = pyoptsparse_available()
    if args.peers is None:
        peers = ["casadi", "rockit"] + (["dymos"] if have_pyoptsparse else [])
    else:
        peers = [p.strip() for p in args.peers.split(",") if p.strip()]
        bad = sorted(set(peers) - set(PEERS))
        if bad:
            parser.error(f"--peers: unknown {', '.join(bad)} (choose from {', '.join(PEERS)})")
    for p in list(peers):
        if not peer_python(p).exists():
            _say(f"warning: no venv for {p} at {peer_python(p)}; skipped")
            peers.remove(p)
    if "casadi" not in peers:
        _say("warning: without the casadi peer, ratios A and B cannot be computed")
    ascent_nodes = args.ascent_nodes or ([100] if args.quick else [100, 400])
    dymos_max = args.dymos_max_nodes
    if "dymos" in peers and dymos_max is None and not have_pyoptsparse:
        dymos_max = SLSQP_MAX_NODES
        _say(f"dymos falls back to SLSQP (no pyoptsparse): run for N <= {dymos_max} only "
             "(--dymos-max-nodes to change)")
    cases = [("goddard_cops", n) for n in args.goddard_nodes]
    cases += [("ascent200", n) for n in ascent_nodes]
    repeats = {"casadi": args.repeats, "rockit": args.rockit_repeats,
               "dymos": args.dymos_repeats}

    # rows in print order
    lines, key = [], {}

    def line(tool, problem, n, tname, primary=True):
        k = (tool, problem, n, tname)
        if k not in key:
            key[k] = Line(tool, problem, n, tname, primary)
            lines.append(key[k])
        return key[k]

    peer_line = {}
    for problem, n in cases:
        for kind, nodes, primary in our_methods(problem, n):
            line(OURS, problem, n, transcription_name(kind, nodes), primary)
        for kind, nodes, primary in our_methods(problem, n):
            line(OURS_CLI, problem, n, transcription_name(kind, nodes), primary)
        for p in peers:
            if p == "dymos" and dymos_max is not None and n > dymos_max:
                continue
            peer_line[(p, problem, n)] = line(PEER_LABEL[p], problem, n, "-")

    print(f"bench_optimize: {time.strftime('%Y-%m-%d %H:%M')}, {platform.node()}, "
          f"{os.cpu_count()} CPUs, python {platform.python_version()}, casadi "
          f"{casadi.__version__}; peers {', '.join(peers) or 'none'} from {PEERS_DIR}; "
          f"{args.repeats} repeats (rockit {args.rockit_repeats}, dymos {args.dymos_repeats})",
          flush=True)

    with tempfile.TemporaryDirectory(prefix="bench_optimize_") as workdir:
        # warm-ups (untimed): cached CasADi Functions in this process, disk caches for the
        # fresh processes
        _say("warm-up ...")
        for problem, n in cases:
            for kind, nodes, _ in our_methods(problem, n):
                try:
                    run_ours(problem, kind, nodes)
                except Exception as e:  # reported by the timed runs
                    _say(f"warm-up {problem} {transcription_name(kind, nodes)}: {e!r}"[:300])
        kind0, nodes0, _ = our_methods(*cases[0])[0]
        run_cli(cases[0][0], kind0, nodes0, args.timeout)
        if "casadi" in peers:
            casadi_import_seconds(workdir)
            run_peer("casadi", cases[0][0], cases[0][1], workdir, args.timeout)

        for r in range(max([args.repeats] + [repeats[p] for p in peers])):
            tag = f"[round {r + 1}]"
            for problem, n in cases:
                if r < args.repeats:
                    for kind, nodes, _ in our_methods(problem, n):
                        tname = transcription_name(kind, nodes)
                        ln = line(OURS, problem, n, tname)
                        try:
                            res = run_ours(problem, kind, nodes)
                        except Exception as e:  # a failed run is data, as for the peers
                            ln.errors.append(f"{type(e).__name__}: {e}"[:200])
                            _say(f"{tag} {OURS} {problem} N={n} {tname}: {ln.errors[-1]}")
                            continue
                        ln.runs.append(res)
                        _say(f"{tag} {OURS} {problem} N={n} {tname}: {res['main']:.3f} s, "
                             f"{res['iterations']} it")
                    for kind, nodes, _ in our_methods(problem, n):
                        tname = transcription_name(kind, nodes)
                        ln = line(OURS_CLI, problem, n, tname)
                        res, err = run_cli(problem, kind, nodes, args.timeout)
                        if res is None:
                            ln.errors.append(err)
                            _say(f"{tag} {OURS_CLI} {problem} N={n}: {err}")
                        else:
                            ln.runs.append(res)
                            _say(f"{tag} {OURS_CLI} {problem} N={n} {tname}: "
                                 f"{res['whole']:.3f} s")
                for p in peers:
                    if r >= repeats[p] or (p, problem, n) not in peer_line:
                        continue
                    ln = peer_line[(p, problem, n)]
                    # A's denominator: Opti's total_s less the import of casadi and numpy,
                    # measured right before (paired, so that slow phases of the machine cancel)
                    imp = casadi_import_seconds(workdir) if p == "casadi" else None
                    res, doc, err, wall = run_peer(p, problem, n, workdir, args.timeout)
                    if res is None:
                        ln.errors.append(err)
                        if err.startswith(TIMED_OUT):
                            ln.timeouts.append(wall)
                        _say(f"{tag} {p} {problem} N={n}: {err}")
                        continue
                    if imp is not None and res["total_s"] is not None:
                        res["import_s"] = imp
                        res["net"] = res["total_s"] - imp
                    ln.runs.append(res)
                    ln.transcription = doc.get("transcription", "-")
                    if doc.get("optimizer"):  # dymos: "scipy-SLSQP" or "pyoptsparse-IPOPT"
                        ln.transcription += " " + doc["optimizer"].split("-")[-1]
                    _say(f"{tag} {p} {problem} N={n}: solve {res['main']:.3f} s, whole "
                         f"{res['whole']:.3f} s, {res['iterations']} it")

    print("\nobjective: Goddard h(T) (ascent_opt's h(T) - 1 shifted by 1), reference 1.01283; "
          "ascent200 V(tf) m/s, reference 5102.4")
    print("build s: Solution.build_seconds (guess simulation, NLP assembly, nlpsol); ipopt s: "
          "ours Solution.solve_seconds, peers IPOPT's own t_wall_total")
    print("b+s|solve: ascent_opt in-process = wall of solve(load_problem(...)); CLI = its "
          "build+solve; peers = their solve_s (rockit: transcription + IPOPT; Opti: nlpsol + "
          "IPOPT; dymos: run_driver)")
    print("whole s: wall of the fresh process, timed from outside; iters: last run\n")
    print_table(lines)
    if "casadi" in peers:
        print_ratios(lines)


if __name__ == "__main__":
    main()
