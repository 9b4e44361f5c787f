"""What verification and default refinement cost, per bundled problem, in one run.

For each bundled problem, medians over ``--repeats`` interleaved runs of
``solve(problem, refine=False, resimulate=False)`` (build and IPOPT only),
``solve(problem, refine=False)`` (plus the CVODES re-flight and the verdict) and
``solve(problem)`` (plus mesh refinement until verified). Then the sweep of the tests
(bundled problems, coarse meshes, halved q limits): how many solves report success and
what the others are.

    python benchmarks/bench_verify.py [--repeats 3] [--json]
"""

import argparse
import dataclasses
import json
import math
import statistics
import time
from collections import Counter

from ascent_opt import HermiteSimpson, Radau, Trapezoidal, load_problem, solve
from ascent_opt.problem import bundled_problems

MODES = {"solve only": {"refine": False, "resimulate": False},
         "+ re-flight and verdict": {"refine": False},
         "default (refined until verified)": {}}


def timings(repeats):
    rows = []
    for name in bundled_problems():
        problem = load_problem(name)
        times = {m: [] for m in MODES}
        for _ in range(repeats):
            for mode, kw in MODES.items():
                t0 = time.perf_counter()
                sol = solve(problem, **kw)
                times[mode].append(time.perf_counter() - t0)
        rows.append({"problem": name, "outcome": sol.outcome, "passes": len(sol.mesh_history),
                     **{m: statistics.median(v) for m, v in times.items()}})
    return rows


def sweep_cases():
    for name in bundled_problems():
        problem = load_problem(name)
        yield name, "default", problem, None
        lim = problem.limits
        if math.isfinite(lim.max_dynamic_pressure):
            yield name, "q_max / 2", problem.replace(limits=dataclasses.replace(
                lim, max_dynamic_pressure=0.5 * lim.max_dynamic_pressure)), None
        meshes = [Radau(s, d) for s in (1, 2) for d in (2, 3, 4)]
        if problem.model == "flat":
            meshes += [HermiteSimpson(n) for n in (2, 3, 4, 5)]
            meshes += [Trapezoidal(n) for n in (5, 8, 10)]
        for m in meshes:
            yield name, repr(m), problem, m


def sweep():
    counts = {False: Counter(), True: Counter()}
    for _name, _case, problem, method in sweep_cases():
        for refine in (False, True):
            counts[refine][solve(problem, method, refine=refine).outcome] += 1
    return {("refined" if k else "single mesh"): dict(v) for k, v in counts.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows, counts = timings(args.repeats), sweep()
    if args.json:
        print(json.dumps({"timings": rows, "sweep": counts}, indent=2))
        return
    print(f"{'problem':22s} {'outcome':10s} passes " + "  ".join(f"{m:>32s}" for m in MODES))
    for r in rows:
        print(f"{r['problem']:22s} {r['outcome']:10s} {r['passes']:6d} "
              + "  ".join(f"{r[m]:30.3f} s" for m in MODES))
    for k, c in counts.items():
        print(f"sweep, {k}: " + ", ".join(f"{n} {o}" for o, n in sorted(c.items())))


if __name__ == "__main__":
    main()
