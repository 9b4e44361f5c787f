"""Benchmark: ascent_opt on Delta III (Betts 2010, Example 6.15) against yapss and ASSET.

The problem is ``problems/delta3.toml`` (four phases, round rotating Earth, free steering,
maximize final mass). Reference (yapss, LGL 4 x 5 x 5): final mass 7529.712287 kg, final
time 924.139 s. This runs, in one invocation:

* ascent_opt in-process: ``solve(load_problem("delta3"), method, resimulate=False)`` for
  ``Radau(5, 4)``, ``Radau(5, 5)``, ``Radau(8, 4)`` and ``HermiteSimpson(40)``; one untimed
  warm-up solve per mesh, then ``--repeats`` timed solves (median). "b+s" is the wall time of
  the ``solve`` call (guess simulation, NLP assembly, nlpsol, IPOPT, solution extraction);
  "build" is ``Solution.build_seconds``, "solve" ``Solution.solve_seconds`` (the IPOPT call
  alone);
* ascent_opt in a fresh process: ``python -m ascent_opt solve delta3 --method lgr --nodes 5
  --json`` (interpreter start, imports, build, solve and the CLI's CVODES re-flight of the
  optimal controls), wall time measured here around the subprocess;
* the peers, each with its own venv's python, parsing the one JSON line they print on stdout:
  yapss (``$PEERS_DIR/yapss_run.py delta_iii_ascent``; its ``solve_s`` is
  ``Problem.solve()``, i.e. yapss's NLP set-up plus IPOPT) and ASSET single-threaded
  (``PEERS2_ASSET_THREADS=1 $PEERS_DIR/asset_test_run.py LGL3 200``, the wheel's own test;
  its ``solve_s`` is ``OptimalControlProblem.optimize()``). The peer code is only called.

Everything runs interleaved round by round (ours ``--repeats`` rounds, CLI and peers in the
first ``--peer-repeats`` = 3 of them) so that all share the machine's noise.
Targets, at yapss's accuracy (|m_f - 7529.7123| <= 0.01 kg):

* ours solve <= ASSET solve (1 thread);
* yapss solve / ours solve >= 4.

Both are reported for ours "solve only" (IPOPT call) and "build + solve" (the whole ``solve``
call). "ok" is IPOPT's success for the in-process runs (not re-flown, so never *verified*)
and the peers, and the verified verdict for the CLI, which re-flies its optimum.

Run: ``python benchmarks/bench_delta3.py [--repeats K] [--peer-repeats K] [--no-peers]``.
Prints a table and the ratios; writes no files.
"""

import argparse
import gc
import math
import os
import platform
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmark the working tree's package
    sys.path.insert(0, str(ROOT))

import casadi  # noqa: E402
from peer_runs import run_process  # noqa: E402

from ascent_opt import HermiteSimpson, Radau, load_problem, solve  # noqa: E402

#: The peer scripts: ``shared/peers`` beside the repository (``$PEERS_DIR`` overrides).
PEERS_DIR = Path(os.environ.get("PEERS_DIR", ROOT.parent / "shared" / "peers")).expanduser()
PEERS_VENVS = Path(os.environ.get("PEERS_VENVS", "~/.cache/peers-work")).expanduser()
PROBLEM = "delta3"
REF_MASS = 7529.712287  # kg, yapss (LGL 4 x 5 x 5); Betts 2010: 7529.712412
REF_TF = 924.139  # s
ACCURACY = 0.01  # kg: "at yapss's accuracy"
TARGET_VS_ASSET = 1.0  # ours / ASSET (1 thread) <= 1
TARGET_VS_YAPSS = 4.0  # yapss / ours >= 4
METHODS = (("Radau(5, 4)", lambda: Radau(5, 4)), ("Radau(5, 5)", lambda: Radau(5, 5)),
           ("Radau(8, 4)", lambda: Radau(8, 4)), ("HermiteSimpson(40)", lambda: HermiteSimpson(40)))
CLI_ARGS = ["solve", PROBLEM, "--method", "lgr", "--nodes", "5", "--json"]
PEER_CMDS = {
    "yapss": (["yapss_run.py", "delta_iii_ascent"], {}),
    "asset": (["asset_test_run.py", "LGL3", "200"], {"PEERS2_ASSET_THREADS": "1"}),
}
PEER_LABEL = {"yapss": "yapss (LGL 4x5x5)", "asset": "ASSET LGL3 200, 1 thr"}


@dataclass
class Row:
    """One line of the table: a tool/mesh and its timed runs."""

    label: str
    runs: list = field(default_factory=list)
    errors: list = field(default_factory=list)

    def median(self, key):
        vals = [r[key] for r in self.runs if isinstance(r.get(key), (int, float))
                and not (isinstance(r[key], float) and math.isnan(r[key]))]
        return statistics.median(vals) if vals else math.nan

    def spread(self, key):
        vals = [r[key] for r in self.runs if isinstance(r.get(key), (int, float))]
        return f"{min(vals):.3f}-{max(vals):.3f}" if len(vals) > 1 else ""

    def ok(self):
        return bool(self.runs) and all(r.get("success") for r in self.runs) and not self.errors


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- runners


def run_ours(problem, make_method):
    gc.collect()
    t0 = time.perf_counter()
    sol = solve(problem, make_method(), resimulate=False)
    wall = time.perf_counter() - t0
    return {"bs": wall, "build": sol.build_seconds, "solve": sol.solve_seconds,
            "iterations": sol.iterations, "mass": sol.objective, "tf": sol.final_time,
            "success": sol.converged, "status": sol.status}  # resimulate=False: unverified


def run_cli(timeout):
    doc, wall, err = run_process([sys.executable, "-m", "ascent_opt", *CLI_ARGS], ROOT, timeout)
    if doc is None:
        return None, err
    return {"whole": wall, "bs": doc["build_seconds"] + doc["solve_seconds"],
            "build": doc["build_seconds"], "solve": doc["solve_seconds"],
            "iterations": doc["iterations"], "mass": doc["objective"],
            "tf": doc["final_time"], "success": doc["success"]}, None


def peer_python(tool):
    return PEERS_VENVS / tool / "bin" / "python"


def run_peer(tool, workdir, timeout):
    args, env = PEER_CMDS[tool]
    cmd = [str(peer_python(tool)), str(PEERS_DIR / args[0]), *args[1:]]
    doc, wall, err = run_process(cmd, workdir, timeout, env, stderr_lines=12)
    if doc is None:
        return None, err
    if tool == "yapss":
        success = doc.get("ipopt_status") in (0, 1)  # solved / solved to acceptable level
        internal = doc.get("ipopt_internal_s")
    else:
        success = str(doc.get("flag", "")).rsplit(".", 1)[-1] == "CONVERGED"
        internal = doc.get("psiopt_last_total_s")
        if doc.get("threads") not in (None, 1) or doc.get("qp_threads") not in (None, 1):
            _say(f"warning: ASSET ran with {doc.get('threads')}/{doc.get('qp_threads')} threads")
    return {"whole": wall, "solve": doc.get("solve_s"), "internal": internal,
            "iterations": doc.get("iterations"), "mass": doc.get("objective"),
            "tf": doc.get("final_time"), "total_s": doc.get("total_s"),
            "success": bool(success)}, None


# ---------------------------------------------------------------- output


def fmt(x, spec):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def print_table(rows):
    head = (f"{'tool / mesh':30s} {'final mass kg':>14s} {'|m-ref| kg':>10s} {'tf s':>9s} "
            f"{'tf-ref s':>9s} {'iters':>5s} {'build s':>8s} {'solve s':>8s} "
            f"{'[min-max]':13s} {'b+s s':>7s} {'[min-max]':13s} {'whole s':>7s} "
            f"{'runs':>4s} {'ok':>3s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        if not r.runs:
            print(f"{r.label:30s} FAILED: " + "; ".join(e.splitlines()[0] for e in r.errors))
            continue
        mass, tf = r.median("mass"), r.median("tf")
        it = r.runs[-1].get("iterations")
        print(f"{r.label:30s} {fmt(mass, '.6f'):>14s} {fmt(abs(mass - REF_MASS), '.6f'):>10s} "
              f"{fmt(tf, '.4f'):>9s} {fmt(tf - REF_TF, '+.4f'):>9s} {fmt(it, 'd'):>5s} "
              f"{fmt(r.median('build'), '.3f'):>8s} {fmt(r.median('solve'), '.3f'):>8s} "
              f"{r.spread('solve'):13s} {fmt(r.median('bs'), '.3f'):>7s} "
              f"{r.spread('bs'):13s} {fmt(r.median('whole'), '.3f'):>7s} "
              f"{len(r.runs):4d} {'yes' if r.ok() else 'NO':>3s}")
    for r in rows:
        if r.runs and r.errors:
            print(f"  note: {r.label}: {len(r.errors)} failed run(s), not in the medians: "
                  + "; ".join(dict.fromkeys(e.splitlines()[0] for e in r.errors)))


def _verdict(value, target, at_most, accurate):
    if math.isnan(value):
        return "n/a"
    met = value <= target if at_most else value >= target
    if not accurate:
        return "met (but NOT at yapss accuracy)" if met else "NOT met (nor accuracy)"
    return "met" if met else "NOT met"


def print_ratios(ours_rows, peers):
    yapss, asset = peers.get("yapss"), peers.get("asset")
    y_solve = yapss.median("solve") if yapss and yapss.runs else math.nan
    a_solve = asset.median("solve") if asset and asset.runs else math.nan
    y_int = yapss.median("internal") if yapss and yapss.runs else math.nan
    a_int = asset.median("internal") if asset and asset.runs else math.nan
    print(f"\npeer solve s (median): yapss {fmt(y_solve, '.3f')} (IPOPT's own "
          f"{fmt(y_int, '.3f')}), ASSET 1 thread {fmt(a_solve, '.3f')} (PSIOPT's own "
          f"{fmt(a_int, '.3f')})")
    print(f"ratios: R_A = ours / ASSET solve (target <= {TARGET_VS_ASSET:g}); "
          f"R_Y = yapss solve / ours (target >= {TARGET_VS_YAPSS:g}); accuracy "
          f"|m_f - {REF_MASS}| <= {ACCURACY} kg")
    head = (f"  {'ours mesh':20s} {'|m-ref|':>9s} {'acc':>4s} {'solve s':>8s} {'b+s s':>7s} "
            f"{'R_A solve':>9s} {'R_A b+s':>8s} {'R_Y solve':>9s} {'R_Y b+s':>8s}")
    print(head)
    print("  " + "-" * (len(head) - 2))
    results = []
    for label, r in ours_rows:
        if not r.runs:
            print(f"  {label:20s} FAILED")
            continue
        err = abs(r.median("mass") - REF_MASS)
        acc = err <= ACCURACY and r.ok()
        s, bs = r.median("solve"), r.median("bs")
        ra_s, ra_bs = s / a_solve, bs / a_solve
        ry_s, ry_bs = y_solve / s, y_solve / bs
        results.append((label, acc, bs, ra_s, ra_bs, ry_s, ry_bs))
        print(f"  {label:20s} {err:9.2e} {'yes' if acc else 'NO':>4s} {s:8.3f} {bs:7.3f} "
              f"{fmt(ra_s, '.2f'):>9s} {fmt(ra_bs, '.2f'):>8s} {fmt(ry_s, '.1f'):>9s} "
              f"{fmt(ry_bs, '.1f'):>8s}")
    accurate = [x for x in results if x[1]]
    best = min(accurate or results, key=lambda x: x[2], default=None)
    if best is None:
        return
    label, acc, _, ra_s, ra_bs, ry_s, ry_bs = best
    print(f"\ntargets (fastest {'accurate ' if acc else ''}mesh by build+solve: {label})")
    print(f"  ours <= ASSET (1 thread):   solve only {fmt(ra_s, '.2f')} "
          f"{_verdict(ra_s, TARGET_VS_ASSET, True, acc)}; build + solve {fmt(ra_bs, '.2f')} "
          f"{_verdict(ra_bs, TARGET_VS_ASSET, True, acc)}")
    print(f"  yapss / ours >= {TARGET_VS_YAPSS:g}:         solve only {fmt(ry_s, '.1f')} "
          f"{_verdict(ry_s, TARGET_VS_YAPSS, False, acc)}; build + solve {fmt(ry_bs, '.1f')} "
          f"{_verdict(ry_bs, TARGET_VS_YAPSS, False, acc)}")


# ---------------------------------------------------------------- main


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5,
                        help="timed in-process solves per mesh (median; default 5)")
    parser.add_argument("--peer-repeats", type=int, default=3,
                        help="runs of each peer and of the CLI (median; default 3)")
    parser.add_argument("--no-peers", action="store_true", help="skip yapss and ASSET")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds allowed per subprocess run (default 600)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.peer_repeats < 1:
        parser.error("--repeats and --peer-repeats must be >= 1")

    peers = [] if args.no_peers else list(PEER_CMDS)
    for p in list(peers):
        if not peer_python(p).exists():
            _say(f"warning: no venv for {p} at {peer_python(p)}; skipped")
            peers.remove(p)
    print(f"bench_delta3: {time.strftime('%Y-%m-%d %H:%M')}, {platform.node()}, "
          f"{os.cpu_count()} CPUs, python {platform.python_version()}, casadi "
          f"{casadi.__version__}; {args.repeats} in-process repeats, {args.peer_repeats} "
          f"CLI/peer runs; peers {', '.join(peers) or 'none'} from {PEERS_DIR}", flush=True)

    problem = load_problem(PROBLEM)
    ours = [(label, Row(f"ascent_opt {label}")) for label, _ in METHODS]
    cli = Row("ascent_opt CLI lgr 5 (+resim)")
    peer_rows = {p: Row(PEER_LABEL[p]) for p in peers}

    _say("warm-up ...")
    for label, make in METHODS:
        try:
            run_ours(problem, make)  # untimed: model Functions compiled and cached on first use
        except Exception as e:  # reported by the timed runs
            _say(f"warm-up {label}: {e!r}"[:300])
    with tempfile.TemporaryDirectory(prefix="bench_delta3_") as workdir:
        run_cli(args.timeout)  # untimed (disk caches)
        # interleaved round by round, so that ours and the peers share the machine's noise
        for k in range(max(args.repeats, args.peer_repeats)):
            tag = f"[round {k + 1}]"
            for (label, row), (_, make) in zip(ours, METHODS, strict=True):
                if k >= args.repeats:
                    break
                try:
                    res = run_ours(problem, make)
                except Exception as e:  # a failed run is data
                    row.errors.append(f"{type(e).__name__}: {e}"[:300])
                    _say(f"{tag} {label}: {row.errors[-1]}")
                    continue
                row.runs.append(res)
                _say(f"{tag} {label}: b+s {res['bs']:.3f} s, solve {res['solve']:.3f} s, "
                     f"{res['iterations']} it, {res['status']}")
            if k >= args.peer_repeats:
                continue
            res, err = run_cli(args.timeout)
            if res is None:
                cli.errors.append(err)
                _say(f"{tag} CLI: {err}")
            else:
                cli.runs.append(res)
                _say(f"{tag} CLI: whole {res['whole']:.3f} s")
            for p in peers:
                res, err = run_peer(p, workdir, args.timeout)
                if res is None:
                    peer_rows[p].errors.append(err)
                    _say(f"{tag} {p}: {err}")
                    continue
                peer_rows[p].runs.append(res)
                _say(f"{tag} {p}: solve {fmt(res['solve'], '.3f')} s, whole "
                     f"{res['whole']:.3f} s, {res['iterations']} it")
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    print(f"load average at the end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
          f"({os.cpu_count()} CPUs; other work on the machine inflates all times)")

    print(f"\nreference: final mass {REF_MASS} kg (yapss), final time {REF_TF} s")
    print("build s: Solution.build_seconds (guess simulation, NLP assembly, nlpsol); solve s: "
          "ours Solution.solve_seconds (IPOPT call alone), yapss Problem.solve() (its set-up + "
          "IPOPT), ASSET optimize() (1 thread)")
    print("b+s s: wall of the in-process solve() call (CLI: its build+solve); whole s: wall of "
          "the fresh process timed from outside (CLI includes the CVODES re-flight); iters: "
          "last run\n")
    print_table([r for _, r in ours] + [cli] + [peer_rows[p] for p in peers])
    if peers:
        print_ratios(ours, peer_rows)
    else:
        print("\n(--no-peers: no ratios)")


if __name__ == "__main__":
    main()
