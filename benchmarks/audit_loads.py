"""Loads verdicts against an independent check: ``ascent-opt loads PROBLEM [--simulate]
--json`` on the bundled problems with airframe data and on variants of them (airframe data
moved to another stage or removed from one, every gimbal range set just below and just
above the reported budget, limits.max_gimbal_angle just below it, no gimbal range at all),
each verdict checked here:

- "flyable" never while a stage without airframe data flies in the air: its q above 10 %
  of the flight's max q, found here on the nominal and every design-wind case flown again
  with output every 0.02 s (``fly_attitude_program``), not from the report's samples;
- and no stage called NOT analysed that this dense check finds out of the air;
- flyable only with a gimbal given and the budget total within it (the smallest ``gimbal_range`` of
  the stages with airframe data, and ``limits.max_gimbal_angle``, read here from the
  problem file), and a budget-only "NOT flyable" only with the total beyond it;
- the exit status 0 exactly for flyable (and, solved, a verified optimum), else 1 (2 for
  a problem refused as bad input, e.g. no airframe data at all).

Run by hand (several minutes: every case is flown, half of them after a solve)::

    PYTHONPATH=. python benchmarks/audit_loads.py [--only-simulate] [--problems a,b]
"""

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np

from ascent_opt import load_problem
from ascent_opt.models.winds import DesignWind, design_cases
from ascent_opt.nlp.optimize import solve
from ascent_opt.problem import resolve_problem_path
from ascent_opt.simulation.simulate import simulate
from ascent_opt.simulation.windcases import fly_attitude_program

PROBLEMS = ("ascent200", "two_stage", "two_stage_leo", "delta3")
AIRBORNE = 0.1   # the share of max q above which a stage flies "in the air"
BAND = 0.1       # relative band around it where this check calls a stage ambiguous
DENSE = 0.02     # s, output spacing of the flights flown again here


# ---------------------------------------------------------------- problem-file variants


def stage_blocks(text):
    """``(head, [stage text, ...])``: the problem file cut at each ``[[vehicle.stages]]``
    (the last stage runs to the end of the file: the bundled files end with the stages)."""
    parts = re.split(r"(?m)^(?=\[\[vehicle\.stages\]\])", text)
    return parts[0], parts[1:]


def airframe_of(stage):
    """``(stage text without its airframe table, the table's text or "")``."""
    m = re.search(r"(?ms)^\[vehicle\.stages\.airframe\].*?(?=^\[|\Z)", stage)
    if m is None:
        return stage, ""
    return stage[: m.start()] + stage[m.end():], m.group(0)


def moved(text, src, dst):
    """The file with stage ``src``'s airframe table moved to stage ``dst`` (which has none)."""
    head, stages = stage_blocks(text)
    stages[src], table = airframe_of(stages[src])
    stages[dst] = stages[dst].rstrip("\n") + "\n\n" + table
    return head + "".join(stages)


def removed(text, k):
    """The file without stage ``k``'s airframe table."""
    head, stages = stage_blocks(text)
    stages[k] = airframe_of(stages[k])[0]
    return head + "".join(stages)


def with_gimbal(text, deg):
    """The file with every ``gimbal_range`` set to ``deg`` (and limits.max_gimbal_angle, if
    given, raised to at least it so that it does not decide instead)."""
    text = re.sub(r"(?m)^gimbal_range\s*=\s*[0-9.eE+-]+", f"gimbal_range = {deg!r}", text)
    return re.sub(r"(?m)^max_gimbal_angle\s*=\s*[0-9.eE+-]+",
                  f"max_gimbal_angle = {max(deg, 90.0)!r}", text)


def without_gimbal(text):
    """The file with no gimbal_range nor limits.max_gimbal_angle: no gimbal to judge by."""
    return re.sub(r"(?m)^(gimbal_range|max_gimbal_angle)\s*=.*$", "", text)


def with_limit(text, deg):
    """The file with limits.max_gimbal_angle = ``deg`` (the airframes' ranges kept)."""
    line = f"max_gimbal_angle = {deg!r}\n"
    if re.search(r"(?m)^\[limits\]", text):
        return re.sub(r"(?m)^\[limits\].*\n", lambda m: m.group(0) + line, text, count=1)
    return text.rstrip("\n") + "\n\n[limits]\n" + line


def gimbal_of(text):
    """The gimbal (deg) the verdict must use, read from the problem file: the smallest
    gimbal_range of the stages with airframe data and limits.max_gimbal_angle."""
    data = tomllib.loads(text)
    ranges = [s["airframe"].get("gimbal_range", math.inf) for s in data["vehicle"]["stages"]
              if "airframe" in s]
    return min([data.get("limits", {}).get("max_gimbal_angle", math.inf), *ranges])


def airframe_stages(text):
    return [k for k, s in enumerate(tomllib.loads(text)["vehicle"]["stages"]) if "airframe" in s]


# ---------------------------------------------------------------- the independent check


def flights(problem, simulated):
    """The nominal (simulated or the solve's re-flight) and every default design wind
    case (and its steady part), flown here with output every DENSE s."""
    if simulated:
        nominal = simulate(problem)
    else:
        sol = solve(problem)
        nominal = sol.resimulation
    if nominal is None or not nominal.success:
        return []
    out = [fly_attitude_program(problem, nominal, problem.atmosphere, spacing=DENSE)]
    winds = list(design_cases())
    winds += [w.steady() for w in winds if isinstance(w, DesignWind) and w.gust_amplitude > 0]
    for w in winds:
        atm = replace(problem.atmosphere, wind=w.rows(problem.site.azimuth))
        out.append(fly_attitude_program(problem, nominal, atm, spacing=DENSE))
    return out


def airborne_share(problem, flown):
    """``{stage: largest share of its flight's max q}`` over the flights ``flown``."""
    share = {}
    for f in flown:
        q = np.asarray(f["dynamic_pressure"])
        qmax = float(np.max(q))
        for i, stage in enumerate(f.phase_stages):
            sel = np.asarray(f.phase) == i
            if sel.any():
                share[stage] = max(share.get(stage, 0.0), float(np.max(q[sel])) / qmax)
    return share


# ---------------------------------------------------------------- one run


def run_loads(path, simulated):
    cmd = [sys.executable, "-m", "ascent_opt", "loads", str(path), "--json"]
    if simulated:
        cmd.append("--simulate")
    r = subprocess.run(cmd, capture_output=True, text=True)
    doc = None
    if r.stdout.strip():
        try:
            doc = json.loads(r.stdout)
        except json.JSONDecodeError:
            doc = None
    return r.returncode, doc, r.stderr


def judge(name, text, rc, doc, stderr, share):
    """``(outcome, [false verdict, ...], ambiguous stages)`` of one run."""
    if "Traceback" in stderr:
        return "traceback", [f"{name}: traceback"], []
    if doc is None:  # refused as bad input (2), or a nominal that cannot be flown (1)
        one_line = stderr.count("\n") == 1
        if rc == 1 and one_line and ("flight fails" in stderr or "could not be flown" in stderr):
            return "no nominal", [], []
        return ("refused" if rc == 2 else "no report"), (
            [] if rc == 2 and one_line else [f"{name}: rc {rc}, {stderr!r}"]), []
    bad = []
    with_af = airframe_stages(text)
    lacking = {k: s for k, s in share.items() if k not in with_af}
    air = {k for k, s in lacking.items() if s > AIRBORNE * (1 + BAND)}
    ground = {k for k, s in lacking.items() if s < AIRBORNE * (1 - BAND)}
    ambiguous = sorted(set(lacking) - air - ground)
    listed = {int(re.search(r"stage '.*?' \((\d+) of", s).group(1)) - 1
              if isinstance(s, str) else int(s.get("stage", -1)) for s in doc["not_analysed"]}
    outcome, flyable = doc["outcome"], doc["flyable"]
    total, gimbal = doc["budget"]["total"], gimbal_of(text)
    verified = doc.get("optimum_outcome", "verified") == "verified"
    if flyable and air:
        bad.append(f"{name}: flyable with stage(s) {sorted(air)} in the air without airframe")
    if listed & ground:
        bad.append(f"{name}: stage(s) {sorted(listed & ground)} called NOT analysed, "
                   "out of the air here")
    if air - listed:
        bad.append(f"{name}: stage(s) {sorted(air - listed)} in the air not listed")
    reported = math.inf if doc["max_gimbal_angle"] is None else doc["max_gimbal_angle"]
    if not (reported == gimbal or math.isclose(reported, gimbal)):
        bad.append(f"{name}: gimbal {reported} in the report, {gimbal} in the file")
    if flyable and not math.isfinite(gimbal):
        bad.append(f"{name}: flyable with no gimbal range given")
    if flyable and not total <= gimbal:
        bad.append(f"{name}: flyable with budget {total} > gimbal {gimbal}")
    if outcome == "not flyable" and "budget" in doc["verdict"] and not total > gimbal:
        bad.append(f"{name}: NOT flyable by budget {total} <= gimbal {gimbal}")
    if (outcome == "flyable") != bool(flyable):
        bad.append(f"{name}: outcome {outcome!r} but flyable {flyable}")
    if outcome == "not analysed" and not doc["not_analysed"] and math.isfinite(gimbal):
        bad.append(f"{name}: NOT analysed naming no stage")
    want_rc = 0 if flyable and verified else 1
    if rc != want_rc:
        bad.append(f"{name}: exit {rc}, expected {want_rc} ({outcome})")
    return outcome, bad, ambiguous


def variants(problem_name, budget):
    """``[(label, text), ...]`` of one bundled problem: as bundled, airframe data moved /
    removed, every gimbal range just below and above ``budget`` (deg)."""
    text = resolve_problem_path(problem_name).read_text()
    n = len(tomllib.loads(text)["vehicle"]["stages"])
    have = airframe_stages(text)
    out = [("bundled", text)]
    for k in have:
        free = [j for j in range(n) if j not in have]
        if free:
            out.append((f"airframe {k}->{free[0]}", moved(text, k, free[0])))
        out.append((f"airframe {k} removed", removed(text, k)))
    if budget is not None:
        for f, tag in ((0.999, "gimbal -0.1 %"), (1.001, "gimbal +0.1 %")):
            out.append((tag, with_gimbal(text, round(budget * f, 6))))
        if budget < 90:
            out.append(("limit -0.1 %", with_limit(text, round(budget * 0.999, 6))))
    out.append(("no gimbal range", without_gimbal(text)))
    return out


def gimbal_free(text):
    """The text without its gimbal lines: variants that differ only there fly alike (a
    max_gimbal_angle, a path limit of the solve, keeps its own flights)."""
    return re.sub(r"(?m)^gimbal_range\s*=.*$", "", text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only-simulate", action="store_true")
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    args = ap.parse_args()
    modes = (True,) if args.only_simulate else (True, False)
    t0 = time.perf_counter()
    rows, false, ambiguous_total = [], [], 0
    cache = {}
    with tempfile.TemporaryDirectory(prefix="audit_loads_") as d:
        for pname in args.problems.split(","):
            for simulated in modes:
                mode = "simulate" if simulated else "solve"
                rc, doc, err = run_loads(pname, simulated)
                budget = doc["budget"]["total"] if doc else None
                for label, text in variants(pname, budget):
                    path = Path(d) / f"{pname}_{abs(hash(label))}.toml"
                    path.write_text(text)
                    name = f"{pname} {mode} {label}"
                    rc, doc, err = run_loads(path, simulated)
                    key = (gimbal_free(text), simulated)
                    if key not in cache:
                        try:
                            cache[key] = airborne_share(load_problem(path),
                                                        flights(load_problem(path), simulated))
                        except Exception as e:  # a variant the package refuses to load
                            cache[key] = {"error": str(e).splitlines()[0]}
                    share = cache[key]
                    if "error" in share:
                        share = {}
                    outcome, bad, amb = judge(name, text, rc, doc, err, share)
                    ambiguous_total += len(amb)
                    false += bad
                    rows.append((name, outcome, rc,
                                 "-" if doc is None else f"{doc['budget']['total']:.3f}",
                                 "-" if doc is None else doc["max_gimbal_angle"],
                                 " ".join(f"{k}:{v:.3f}" for k, v in sorted(share.items())),
                                 len(bad)))
                    print(" | ".join(str(x) for x in rows[-1]), flush=True)
    print()
    head = ("case", "outcome", "rc", "budget", "gimbal", "stage: max q share", "false")
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    for r in [head, *rows]:
        print("  ".join(str(x).ljust(w) for x, w in zip(r, widths, strict=True)))
    count = {o: sum(r[1] == o for r in rows) for o in
             ("flyable", "not flyable", "not analysed", "no nominal", "refused", "no report",
              "traceback")}
    print(f"\ncases tried {len(rows)}: " + ", ".join(f"{k} {v}" for k, v in count.items())
          + f"; false verdicts {len(false)}; stages in the ambiguous band {ambiguous_total}; "
          f"{time.perf_counter() - t0:.0f} s")
    for b in false:
        print("  FALSE:", b)


if __name__ == "__main__":
    main()
