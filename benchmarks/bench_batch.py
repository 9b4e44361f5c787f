"""Benchmark: ``simulate_batch`` against a Python loop over ``simulate`` on open-loop
dispersions of ``two_stage``.

N flights (default 1000) with stage thrust (vacuum and sea level), Isp, dry and propellant
masses and the pitch-over speed and angle dispersed uniformly by a few percent (seeded) are
flown by

* ``simulate_batch`` (mapped CVODES calls per phase over all flights, the model compiled by
  CasADi's JIT, on ``--workers`` processes; the one-off compile is timed apart), and
* a loop over ``simulate`` on the first ``--loop`` flights (default 100), scaled to N.

Prints flights/s of each, their ratio, and the largest relative difference between the two
over the looped flights in final mass, altitude, speed, time and max q (0: bit for bit).
``--cd`` also disperses the C_D(Mach) table (scaled by a factor per stage), flown with
``fold_drag=True``.

``--floor`` also prints what bounds the ratio when the batch must give simulate's numbers:
the seconds the batch (in one process) spends inside the mapped CVODES calls, which no
rearrangement of the same integrations removes, and the ratio the loop would have to a
batch doing only that work on ``--workers`` processes; and how far simulate's own numbers
are from a reference flown at CVODES tolerance 1e-13 (any other integration of the same
flights differs from simulate's by about that much).

Run: ``python benchmarks/bench_batch.py [--n 1000] [--loop 100] [--floor]``.
"""

import argparse
import dataclasses
import os
import time

import numpy as np

from ascent_opt import load_problem, simulate
from ascent_opt.simulation.batch import JIT_MIN_FLIGHTS, simulate_batch

KEYS = ("final_mass", "final_altitude", "final_speed", "final_time", "max_q")


def dispersed(problem, n, seed=12, cd=False):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        stages = []
        for s in problem.vehicle.stages:
            k = rng.uniform(0.9, 1.1)
            table = tuple((m, c * k) for m, c in s.drag_coefficient) if cd else None
            stages.append(dataclasses.replace(
                s, thrust_vac=s.thrust_vac * rng.uniform(0.98, 1.02),
                thrust_sl=s.thrust_sl * rng.uniform(0.97, 1.0),
                isp_vac=s.isp_vac * rng.uniform(0.99, 1.01),
                dry_mass=s.dry_mass * rng.uniform(0.97, 1.03),
                propellant_mass=s.propellant_mass * rng.uniform(0.99, 1.01),
                drag_coefficient=table or s.drag_coefficient))
        g = dataclasses.replace(
            problem.guidance,
            pitchover_speed=problem.guidance.pitchover_speed * rng.uniform(0.9, 1.1),
            pitchover_angle=problem.guidance.pitchover_angle * rng.uniform(0.95, 1.05))
        out.append(problem.replace(
            vehicle=dataclasses.replace(problem.vehicle, stages=tuple(stages)), guidance=g))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="flights in the batch")
    ap.add_argument("--loop", type=int, default=100, help="flights flown by the loop")
    ap.add_argument("--workers", type=int, default=2, help="processes of the batch")
    ap.add_argument("--cd", action="store_true", help="disperse C_D too (fold_drag=True)")
    ap.add_argument("--floor", action="store_true",
                    help="also the CVODES time floor and simulate's own integration error")
    args = ap.parse_args()
    problems = dispersed(load_problem("two_stage"), args.n, cd=args.cd)
    opts = {"workers": args.workers, "fold_drag": args.cd}

    t = time.perf_counter()
    simulate_batch(problems[:JIT_MIN_FLIGHTS], **opts)  # builds and compiles the model
    t_build = time.perf_counter() - t
    t = time.perf_counter()
    batch = simulate_batch(problems, **opts)
    t_batch = time.perf_counter() - t

    simulate(problems[0])
    t = time.perf_counter()
    loop = [simulate(p) for p in problems[: args.loop]]
    t_loop = (time.perf_counter() - t) * args.n / args.loop

    worst = 0.0
    for i, tr in enumerate(loop):
        s, b = tr.summary(), batch.summary(i)
        assert s["success"] == b["success"] and s["message"] == b["message"]
        for k in KEYS:
            worst = max(worst, abs(b[k] - s[k]) / abs(s[k]))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"two_stage, {args.n} dispersed flights ({int(batch.success.sum())} successful, "
          f"{int(batch.alone.sum())} flown alone), {os.cpu_count()} cores, "
          f"load average {load:.2f}")
    print(f"  build + compile (once):  {t_build:8.2f} s")
    print(f"  simulate_batch:          {t_batch:8.2f} s   {args.n / t_batch:8.1f} flights/s")
    print(f"  loop over simulate:      {t_loop:8.2f} s   {args.n / t_loop:8.1f} flights/s "
          f"(timed on {args.loop}, scaled)")
    print(f"  ratio:                   {t_loop / t_batch:8.1f} x")
    print(f"  max relative difference: {worst:.3g} ({', '.join(KEYS)}; {args.loop} flights)")
    if args.floor:
        floor(problems, opts, loop, t_loop, args.workers)


def floor(problems, opts, loop, t_loop, workers):
    """Print the batch's CVODES seconds (one process) and simulate's own error."""
    from ascent_opt.simulation import batch as batch_module
    from ascent_opt.simulation import simulate as simulate_module

    inside = [0.0, 0]  # seconds, depth (a failed chunk's flights are retried one by one
    runs = batch_module._runs  # through the same function: time the outermost call only)

    def timed(fn, reqs):
        inside[1] += 1
        t = time.perf_counter()
        try:
            return runs(fn, reqs)
        finally:
            inside[1] -= 1
            if inside[1] == 0:
                inside[0] += time.perf_counter() - t

    batch_module._runs = timed
    try:
        t = time.perf_counter()
        simulate_batch(problems, **{**opts, "workers": 1})
        total = time.perf_counter() - t
    finally:
        batch_module._runs = runs
    cvodes = inside[0]
    print(f"  one process: {total:.2f} s, of which {cvodes:.2f} s in the mapped CVODES calls; "
          f"loop / (that on {workers} processes) = {t_loop / (cvodes / workers):.1f} x at most")
    options = simulate_module.CVODES_OPTIONS  # what every flight's integrators are made with
    tol = options["reltol"]
    saved = dict(options)
    options.update(abstol=1e-13, reltol=1e-13)
    simulate_module.integrators.cache_clear()
    try:
        reference = [simulate(p).summary() for p in problems[: len(loop)]]
    finally:
        options.update(saved)
        simulate_module.integrators.cache_clear()
    errors = {k: max(abs(tr.summary()[k] - r[k]) / abs(r[k])
                     for tr, r in zip(loop, reference, strict=True)) for k in KEYS}
    print(f"  simulate (tol {tol:g}) against tol 1e-13, largest relative difference over "
          f"{len(loop)} flights: " + ", ".join(f"{k} {v:.1e}" for k, v in errors.items()))


if __name__ == "__main__":
    main()
