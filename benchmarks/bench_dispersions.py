"""Benchmark: Monte Carlo dispersions, serial against a process pool.

``ascent200`` with its stage thrust, specific impulse and drag coefficient dispersed
(uniform, +-3 %, +-1 %, +-10 %; seed 0) is solved free-steering on ``HermiteSimpson(40)``
``--cases`` times (default 40), each solve re-flown by CVODES as ``solve`` does by default:

* serially in this process, and
* by a ``concurrent.futures.ProcessPoolExecutor`` with ``--workers`` spawned workers (default:
  the CPU count), which receive only pickled problems and return pickled Solutions.

Problems are plain frozen dataclasses and ``solve`` has no side effects, so the two runs
must agree bit for bit; this is checked. Printed: solves per second of each, the speed-up
(target: at least 0.7 x workers, measured against the serial run of the same invocation),
the spread of the optimal final speed and how many cases were verified (converged, and
re-flown within their limits and targets).

Run: ``python benchmarks/bench_dispersions.py [--cases N] [--workers K]``. Writes no files.
"""

import argparse
import concurrent.futures
import dataclasses
import multiprocessing
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmark the working tree's package
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from ascent_opt import HermiteSimpson, load_problem, solve  # noqa: E402

MESH = HermiteSimpson(40)
SPREAD = {"thrust_vac": 0.03, "isp_vac": 0.01, "drag_coefficient": 0.10}  # relative, uniform
TARGET_EFFICIENCY = 0.7


def dispersed(n, seed=0):
    """``n`` copies of ascent200 with the stage's thrust, Isp and C_D dispersed."""
    base = load_problem("ascent200")
    stage = base.vehicle.stages[0]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        changes = {k: getattr(stage, k) * (1 + rng.uniform(-s, s)) for k, s in SPREAD.items()}
        vehicle = dataclasses.replace(base.vehicle,
                                      stages=(dataclasses.replace(stage, **changes),))
        out.append(base.replace(vehicle=vehicle))
    return out


def solve_case(problem):
    """One dispersion case: the optimum (re-flown), as a worker runs it."""
    return solve(problem, MESH)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=40)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args(argv)
    problems = dispersed(args.cases)
    solve_case(problems[0])  # compile and cache the model Functions once, untimed

    t = time.perf_counter()
    serial = [solve_case(p) for p in problems]
    serial_s = time.perf_counter() - t

    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(args.workers, mp_context=ctx) as pool:
        list(pool.map(solve_case, problems[: args.workers]))  # start and warm the workers
        t = time.perf_counter()
        parallel = list(pool.map(solve_case, problems))
        pool_s = time.perf_counter() - t

    same = all(a.objective == b.objective and np.array_equal(a.raw["z"], b.raw["z"])
               for a, b in zip(serial, parallel, strict=True))
    ok = [s for s in serial if s.success]
    speeds = [s.objective for s in ok]
    speedup = serial_s / pool_s
    print(f"bench_dispersions: {args.cases} cases of ascent200, {MESH}, {args.workers} workers, "
          f"{os.cpu_count()} CPUs")
    print(f"  verified {len(ok)} / {len(serial)}; final speed {min(speeds):.1f} .. "
          f"{max(speeds):.1f} m/s (median {statistics.median(speeds):.1f}); "
          f"re-flight |dV| <= {max(abs(s.resim_final_error['V']) for s in ok):.2f} m/s")
    print(f"  serial {serial_s:.2f} s ({args.cases / serial_s:.1f} solves/s); "
          f"pool {pool_s:.2f} s ({args.cases / pool_s:.1f} solves/s)")
    efficiency = speedup / args.workers
    verdict = "met" if efficiency >= TARGET_EFFICIENCY else "NOT met"
    print(f"  speed-up {speedup:.2f}x on {args.workers} workers (efficiency {efficiency:.2f}, "
          f"target >= {TARGET_EFFICIENCY}: {verdict}); pool results identical to serial: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
