"""The study store under abuse: rows lost or duplicated when a sweep is killed (``kill -9``)
at random moments and resumed, two sweeps started on one store at once, ``--retry-failed``
on a store with failed cases (natural ones and rows edited to ``success = False``), and
readers parsing the file while a sweep appends and rewrites it.

Every count is made here with the ``csv`` module on the file itself (not with
``ascent_opt.study.read_table``), against the case numbers the study must end with.
Run by hand (about 2 to 4 minutes on 2 cores)::

    PYTHONPATH=. python benchmarks/audit_store.py [--trials 10] [--seed 1]
"""

import argparse
import csv
import io
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

try:
    import psutil
except ImportError:  # the orphan count is then left out
    psutil = None

#: ascent200 flown open loop (task = "simulate", about 0.02 s a case): a pitch-over at
#: 55 m/s or faster reaches burn-out, slower ones dive into the ground (failed cases).
SPEEDS_OK = [round(60.0 + 0.5 * k, 1) for k in range(240)]          # 240 cases, all succeed
SPEEDS_MIXED = [round(20.0 + 0.5 * k, 1) for k in range(120)]       # 69 fail (slower than 55 m/s)


def study_text(speeds):
    """A simulate study of ascent200 over the pitch-over speeds ``speeds`` (m/s)."""
    return ('problem = "ascent200"\ntask = "simulate"\n[vary]\n"guidance.pitchover_speed" = ['
            + ", ".join(repr(s) for s in speeds) + "]\n")


def sweep_command(study, store, workers=2, *extra):
    return [sys.executable, "-m", "ascent_opt", "sweep", str(study), "--out", str(store),
            "--workers", str(workers), *extra]


def start(cmd):
    """A sweep started in its own session (so whatever it leaves can be found and ended)."""
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def raw_rows(store):
    """``(header, rows, cut)`` of the store read with the csv module: ``cut`` is a last
    line without its newline (a row being written or cut off), left out of ``rows``."""
    if not store.exists():
        return None, [], False
    text = store.read_bytes().decode("utf-8")
    cut = bool(text) and not text.endswith("\n")
    if cut:
        text = text[: text.rfind("\n") + 1]
    lines = list(csv.reader(io.StringIO(text, newline="")))
    return (lines[0] if lines else None), lines[1:], cut


def cases_of(store):
    """The case numbers of the store's rows, in file order (a row of a wrong length is
    an error)."""
    header, rows, _ = raw_rows(store)
    if header is None:
        return []
    i = header.index("case")
    for r in rows:
        if len(r) != len(header):
            raise ValueError(f"{store}: a row of {len(r)} cells under {len(header)}")
    return [int(r[i]) for r in rows]


def lost_and_duplicated(store, n):
    """``(cases missing, rows beyond one per case)`` of a store of cases ``0..n-1``."""
    cases = cases_of(store)
    return n - len(set(cases) & set(range(n))), len(cases) - len(set(cases))


def leftovers(folder, store):
    """Files beside the store other than itself (a lock or temporary file left)."""
    return sorted(p.name for p in folder.iterdir()
                  if p.name.startswith((store.name, "." + store.name)) and p != store)


def survivors(proc):
    """Processes of the sweep's session still running after it died, ended here."""
    if psutil is None:
        return 0
    alive = []
    for p in psutil.process_iter(["pid"]):
        try:
            if os.getsid(p.pid) == proc.pid and p.status() != psutil.STATUS_ZOMBIE:
                alive.append(p)
        except (OSError, psutil.Error):
            pass
    time.sleep(0.6)  # the parent-death watchdog's interval: count only real survivors
    left = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    for p in left:
        p.kill()
    return len(left)


def ran_count(stdout):
    """The "N run" figure of a sweep's last summary line."""
    for line in reversed(stdout.splitlines()):
        if " run in " in line:
            return int(line.split(";")[1].split()[0])
    return None


def full_run_seconds(tmp):
    """Wall time of one whole sweep of SPEEDS_OK on 2 workers (s)."""
    study = tmp / "time.toml"
    study.write_text(study_text(SPEEDS_OK))
    t0 = time.perf_counter()
    subprocess.run(sweep_command(study, tmp / "time.csv"), capture_output=True, check=True)
    return time.perf_counter() - t0


def trial_kill(tmp, k, rng, span, retry=False):
    """kill -9 of a sweep (or of a --retry-failed rewriting a store of failed rows) after
    a random delay; then the sweep resumed to completion. One dict of counts."""
    folder = tmp / f"kill{'r' if retry else ''}{k}"
    folder.mkdir()
    speeds = SPEEDS_MIXED if retry else SPEEDS_OK
    study, store = folder / "s.toml", folder / "store.csv"
    study.write_text(study_text(speeds))
    extra = ()
    if retry:
        subprocess.run(sweep_command(study, store), capture_output=True)
        extra = ("--retry-failed",)
    delay = rng.uniform(0.3, span)
    proc = start(sweep_command(study, store, 2, *extra))
    time.sleep(delay)
    finished = proc.poll() is not None
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    orphans = survivors(proc)
    temporaries = len([f for f in leftovers(folder, store) if f.endswith(".tmp")])
    _, rows, cut = raw_rows(store)
    stored = len(set(cases_of(store)))
    resumed = subprocess.run(sweep_command(study, store, 2, *extra), capture_output=True,
                             text=True)
    lost, dup = lost_and_duplicated(store, len(speeds))
    expect_ran = (len(speeds) - stored) if not retry else None
    ran = ran_count(resumed.stdout)
    return {"delay": delay, "finished": finished, "stored": stored, "cut": cut,
            "rc": resumed.returncode, "lost": lost, "dup": dup, "orphans": orphans,
            "tmp_after_kill": temporaries,
            "rerun_stored": (ran - expect_ran) if expect_ran is not None and ran is not None
            else 0, "left": leftovers(folder, store),
            "traceback": "Traceback" in resumed.stderr}


def trial_two(tmp, k, rng):
    """Two sweeps started on one store at once (the second 0 to 0.5 s later)."""
    folder = tmp / f"two{k}"
    folder.mkdir()
    study, store = folder / "s.toml", folder / "store.csv"
    study.write_text(study_text(SPEEDS_OK))
    a = start(sweep_command(study, store))
    time.sleep(rng.uniform(0.0, 0.5))
    b = start(sweep_command(study, store))
    errs = [p.communicate()[1] for p in (a, b)]
    rcs = [a.returncode, b.returncode]
    lost, dup = lost_and_duplicated(store, len(SPEEDS_OK))
    refused = [e for p, e in zip((a, b), errs, strict=True) if p.returncode == 2]
    clear = all(e.count("\n") == 1 and "being written by another study" in e
                for e in refused)
    return {"both0": rcs == [0, 0], "one_refused": sorted(rcs) == [0, 2], "clear": clear,
            "lost": lost, "dup": dup, "rcs": rcs, "refusal": refused[0].strip() if refused
            else "", "left": leftovers(folder, store)}


def edit_success(store, rng, count):
    """Rows of ``count`` random succeeded cases set to success = False (by hand, with the
    csv module), as a user marking results to run again would."""
    header, rows, _ = raw_rows(store)
    i = header.index("success")
    ok = [r for r in rows if r[i] == "True"]
    for r in rng.sample(ok, count):
        r[i] = "False"
    buf = io.StringIO(newline="")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    store.write_text(buf.getvalue(), encoding="utf-8")
    return count


def trial_retry(tmp, k, rng):
    """--retry-failed on a store with 69 failed cases (pitch-over too slow) and a few
    succeeded ones edited to failed: rows per case after the retry."""
    folder = tmp / f"retry{k}"
    folder.mkdir()
    study, store = folder / "s.toml", folder / "store.csv"
    study.write_text(study_text(SPEEDS_MIXED))
    subprocess.run(sweep_command(study, store), capture_output=True)
    header, rows, _ = raw_rows(store)
    failed = sum(r[header.index("success")] == "False" for r in rows)
    edited = edit_success(store, rng, 5)
    retry = subprocess.run(sweep_command(study, store, 2, "--retry-failed"),
                           capture_output=True, text=True)
    header, rows, _ = raw_rows(store)
    per_case = {}
    for r in rows:
        per_case[int(r[0])] = per_case.get(int(r[0]), 0) + 1
    ok_after = sum(r[header.index("success")] == "True" for r in rows)
    return {"failed": failed, "edited": edited, "ran": ran_count(retry.stdout),
            "rows": len(rows), "cases": len(per_case),
            "not_one": sum(v != 1 for v in per_case.values()) + len(SPEEDS_MIXED)
            - len(per_case), "ok_after": ok_after, "rc": retry.returncode,
            "left": leftovers(folder, store)}


def trial_readers(tmp, k):
    """Two reader threads parsing the store with the csv module in a loop while a sweep
    appends 120 rows and then a --retry-failed rewrites it once per failed case."""
    folder = tmp / f"read{k}"
    folder.mkdir()
    study, store = folder / "s.toml", folder / "store.csv"
    study.write_text(study_text(SPEEDS_MIXED))
    stop = threading.Event()
    counts = {"reads": 0, "csv_errors": 0, "short_rows": 0, "cut_seen": 0, "dup_seen": 0,
              "other_errors": 0}
    lock = threading.Lock()

    def read():
        while not stop.is_set():
            try:
                header, rows, cut = raw_rows(store)
                if header is None:
                    continue
                short = sum(len(r) != len(header) for r in rows)
                cases = [r[0] for r in rows]
                dup = len(cases) - len(set(cases))
                with lock:
                    counts["reads"] += 1
                    counts["short_rows"] += short
                    counts["cut_seen"] += cut
                    counts["dup_seen"] += dup > 0
            except csv.Error:
                with lock:
                    counts["csv_errors"] += 1
            except FileNotFoundError:
                pass
            except Exception:  # counted: a reader must never fail
                with lock:
                    counts["other_errors"] += 1

    readers = [threading.Thread(target=read) for _ in range(2)]
    for t in readers:
        t.start()
    try:
        subprocess.run(sweep_command(study, store), capture_output=True)
        subprocess.run(sweep_command(study, store, 2, "--retry-failed"), capture_output=True)
    finally:
        stop.set()
        for t in readers:
            t.join()
    return counts


def table(title, head, rows):
    print(f"\n{title}")
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows, strict=True)]
    for r in [head, *rows]:
        print("  ".join(str(x).rjust(w) for x, w in zip(r, widths, strict=True)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="audit_store_") as d:
        tmp = Path(d)
        span = full_run_seconds(tmp)
        print(f"one sweep of {len(SPEEDS_OK)} simulate cases on 2 workers: {span:.2f} s")

        kills = [trial_kill(tmp, k, rng, span) for k in range(args.trials)]
        table("1. kill -9 at a random moment, then resumed", [
            "trial", "delay_s", "ended", "stored", "cut", "rc", "lost", "dup", "rerun",
            "orphans", "left", "tb"],
            [[k, f"{r['delay']:.2f}", r["finished"], r["stored"], r["cut"], r["rc"],
              r["lost"], r["dup"], r["rerun_stored"], r["orphans"], ",".join(r["left"]) or "-",
              r["traceback"]] for k, r in enumerate(kills)])
        kills_r = [trial_kill(tmp, k, rng, 1.5, retry=True) for k in range(args.trials)]
        table("1b. kill -9 of --retry-failed (rewriting), then resumed", [
            "trial", "delay_s", "rc", "lost", "dup", "orphans", "tmp_after_kill", "left", "tb"],
            [[k, f"{r['delay']:.2f}", r["rc"], r["lost"], r["dup"], r["orphans"],
              r["tmp_after_kill"],
              ",".join(r["left"]) or "-", r["traceback"]] for k, r in enumerate(kills_r)])

        twos = [trial_two(tmp, k, rng) for k in range(args.trials)]
        table("2. two sweeps on one store at once", [
            "trial", "rcs", "both_0", "one_refused", "clear_1_line", "lost", "dup", "left"],
            [[k, r["rcs"], r["both0"], r["one_refused"], r["clear"], r["lost"], r["dup"],
              ",".join(r["left"]) or "-"] for k, r in enumerate(twos)])
        refusals = {r["refusal"] for r in twos if r["refusal"]}
        for text in sorted(refusals)[:1]:
            print(f"  the refused sweep printed: {text}")

        retries = [trial_retry(tmp, k, rng) for k in range(3)]
        table("3. --retry-failed on a store with failed rows", [
            "trial", "failed", "edited", "ran", "rows", "cases", "cases_not_1_row",
            "ok_after", "rc", "left"],
            [[k, r["failed"], r["edited"], r["ran"], r["rows"], r["cases"], r["not_one"],
              r["ok_after"], r["rc"], ",".join(r["left"]) or "-"]
             for k, r in enumerate(retries)])

        reads = [trial_readers(tmp, k) for k in range(3)]
        keys = list(reads[0])
        table("4. csv readers while a sweep appends, then a retry rewrites", ["trial", *keys],
              [[k, *(r[c] for c in keys)] for k, r in enumerate(reads)])

    every = kills + kills_r
    print("\nsummary")
    print(f"  kill -9 trials {len(every)}: rows lost {sum(r['lost'] for r in every)}, "
          f"duplicated {sum(r['dup'] for r in every)}, stored cases run again "
          f"{sum(r['rerun_stored'] for r in kills)}, workers outliving the sweep "
          f"{sum(r['orphans'] for r in every)}, temporary files left by the kill "
          f"{sum(r['tmp_after_kill'] for r in every)} (after the resume "
          f"{sum(any(f.endswith('.tmp') for f in r['left']) for r in every)}), tracebacks "
          f"{sum(r['traceback'] for r in every)}")
    print(f"  two-sweep trials {len(twos)}: both exit 0 {sum(r['both0'] for r in twos)}, "
          f"one refused {sum(r['one_refused'] for r in twos)} (clear one-line error "
          f"{sum(r['clear'] and r['one_refused'] for r in twos)}), rows duplicated "
          f"{sum(r['dup'] for r in twos)}, lost {sum(r['lost'] for r in twos)}")
    print(f"  retry trials {len(retries)}: cases without exactly one row "
          f"{sum(r['not_one'] for r in retries)}")
    print(f"  reader trials {len(reads)}: reads {sum(r['reads'] for r in reads)}, csv errors "
          f"{sum(r['csv_errors'] for r in reads)}, rows of a wrong length "
          f"{sum(r['short_rows'] for r in reads)}, unterminated last lines seen "
          f"{sum(r['cut_seen'] for r in reads)}, reads with a duplicated case "
          f"{sum(r['dup_seen'] for r in reads)}, other errors "
          f"{sum(r['other_errors'] for r in reads)}")
    print(f"  total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
