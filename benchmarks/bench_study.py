"""Benchmark: a Monte Carlo dispersion through :func:`ascent_opt.study.study`: serially with
every case's NLP rebuilt, serially built once (``reuse``), on local worker processes and on
a Dask LocalCluster, in one run.

``ascent200`` with its stage thrust, specific impulse and drag coefficient dispersed as in
``bench_dispersions.py`` (uniform, +-3 %, +-1 %, +-10 %; seed 0) is solved free-steering on
``HermiteSimpson(40)`` for ``--cases`` cases (default 40), each re-flown by CVODES:

* in this process, every case's NLP and solver built afresh (``reuse=False``), and built
  once (the default) after one untimed solve that builds the model Functions;
* on ``--workers`` (default 2) local worker processes (forked on Linux, spawned elsewhere),
  each case's Problem pickled to a worker and its flat output row sent back; the time
  includes starting the workers;
* on a Dask ``LocalCluster`` of as many one-thread worker processes (``--no-dask``: skip);
* serially built once with the sensitivities of the objective to the three inputs
  (``sensitivities=True``: from the shared NLP's parameter multipliers), whose cost is
  printed as a ratio to the run without them.

Every run starts without a frozen solver cache (``ascent_opt.study._CACHES`` cleared), so
each builds its own: serially once, on every worker once. The built-once tables must agree
bit for bit (timings apart); this is checked. Printed:
cases per second of each, the ratio to the rebuilt run, and how far built-once objectives
are from rebuilt ones.

Run: ``python benchmarks/bench_study.py [--cases N] [--workers K] [--no-dask]``. Writes no files.
"""

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmark the working tree's package
    sys.path.insert(0, str(ROOT))

from ascent_opt import HermiteSimpson, load_problem, solve  # noqa: E402
from ascent_opt import study as study_module  # noqa: E402
from ascent_opt.study import TIMING_COLUMNS, Uniform, get_path, study  # noqa: E402

MESH = HermiteSimpson(40)
SPREAD = {"thrust_vac": 0.03, "isp_vac": 0.01, "drag_coefficient": 0.10}  # relative, uniform


def dispersions(problem):
    """``vary`` of the study: each stage-1 input uniform within its relative spread."""
    out = {}
    for name, s in SPREAD.items():
        path = f"vehicle.stages[0].{name}"
        x = get_path(problem, path)
        out[path] = Uniform(x * (1 - s), x * (1 + s))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=40)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster run")
    args = parser.parse_args(argv)
    problem = load_problem("ascent200")
    vary = dispersions(problem)
    solve(problem, MESH)  # build and cache the model Functions once, untimed
    runs = {}

    def run(name, **kwargs):
        study_module._CACHES.clear()  # no run inherits another's solver cache
        runs[name] = study(problem, vary, "montecarlo", n=args.cases, method=MESH, **kwargs)

    run("serial, rebuilt per case", reuse=False)
    run("serial, built once")
    run(f"{args.workers} local workers, built once", workers=args.workers)
    if not args.no_dask:
        from distributed import Client, LocalCluster

        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            run(f"Dask LocalCluster, {args.workers} workers", scheduler=client)
    rates = "serial, built once, sensitivities"
    run(rates, sensitivities=True)
    with_rates = runs.pop(rates)

    def untimed(rows):
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]

    names = list(runs)
    reference = runs[names[1]]
    same = all(untimed(runs[n].rows) == untimed(reference.rows) for n in names[2:])
    rebuilt = [r["objective"] for r in runs[names[0]].rows]
    once = [r["objective"] for r in reference.rows]
    diff = max(abs(a - b) / abs(b) for a, b in zip(once, rebuilt, strict=True)
               if a is not None and b is not None)
    base = runs[names[0]].summary()["seconds"]
    print(f"bench_study: {args.cases} cases of ascent200, {MESH}, {os.cpu_count()} CPUs")
    for name in names:
        s = runs[name].summary()
        print(f"  {name:<34} {s['seconds']:6.2f} s  {s['cases_per_second']:6.2f} cases/s  "
              f"{base / s['seconds']:5.2f}x  verified {s['succeeded']}/{s['cases']}")
    cost = with_rates.summary()["seconds"] / reference.summary()["seconds"]
    columns = set(reference.rows[0])
    same_rates = untimed(reference.rows) == untimed(
        [{k: v for k, v in r.items() if k in columns} for r in with_rates.rows])
    print(f"  built-once tables identical across serial, workers and Dask: {same}; "
          f"largest relative objective difference built once vs rebuilt: {diff:.1e}")
    print(f"  with the sensitivities to {len(vary)} inputs: {cost:.2f}x the time of the "
          f"built-once run, its other columns identical: {same_rates}")
    return 0 if same and same_rates else 1


if __name__ == "__main__":
    sys.exit(main())
