"""A study's worker processes end with it, however it ends: ``kill -9`` of ``ascent-opt
sweep --workers 2`` (no clean-up runs in it) leaves no worker running; SIGTERM stops the
sweep like Ctrl-C, its workers ended, exit status 143; the watchdog that stands in for
Linux's parent-death signal elsewhere ends a worker whose parent died."""

import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from ascent_opt.forking import die_with_parent
from ascent_opt.study import read_table

psutil = pytest.importorskip("psutil")

#: 20 solve cases on a coarse mesh: long enough (several seconds on two workers) to be
#: stopped while both workers run.
STUDY = ('problem = "ascent200"\ntask = "solve"\nmethod = {kind = "hs", nodes = 40}\n'
         '[vary]\n"limits.max_dynamic_pressure" = ['
         + ", ".join(f"{30e3 + 1e3 * k:.1f}" for k in range(20)) + "]\n")


def alive(procs):
    """The processes of ``procs`` still running (a zombie has ended)."""
    out = []
    for p in procs:
        try:
            if p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def started_sweep(tmp_path):
    """``(process, psutil process, its two workers)`` of a sweep started with 2 workers."""
    study_file = tmp_path / "long.toml"
    study_file.write_text(STUDY)
    proc = subprocess.Popen([sys.executable, "-m", "ascent_opt", "sweep", str(study_file),
                             "--workers", "2", "--out", str(tmp_path / "table.csv")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            cwd=tmp_path)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 60
    while len(parent.children()) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = parent.children()
    if len(workers) != 2:
        proc.kill()
        pytest.fail(f"the sweep did not start 2 workers: {proc.communicate()[1]}")
    return proc, parent, workers


def wait_gone(procs, seconds):
    """Seconds until none of ``procs`` runs, or None if some still run after ``seconds``."""
    t0 = time.monotonic()
    while alive(procs):
        if time.monotonic() - t0 > seconds:
            return None
        time.sleep(0.02)
    return time.monotonic() - t0


def assert_workers_die_with(proc, workers, n):
    """``proc`` has ``n`` ``workers``; after ``kill -9`` of ``proc`` none is left within 5 s
    (every process is killed at the end, whatever the outcome)."""
    try:
        assert len(workers) == n
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(30)
        assert wait_gone(workers, 5.0) is not None
    finally:
        proc.kill()
        for w in alive(workers):
            w.kill()


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_the_workers_end_with_the_sweep(tmp_path, sig):
    proc, parent, workers = started_sweep(tmp_path)
    try:
        os.kill(proc.pid, sig)
        proc.wait(30)
        gone = wait_gone(workers, 5.0)
        assert gone is not None, f"workers {[w.pid for w in alive(workers)]} outlived the sweep"
    finally:
        for w in alive(workers):
            w.kill()
    if sig == signal.SIGTERM:
        assert proc.returncode == 143
        assert proc.stderr.read() == "ascent-opt: terminated\n"
        rows = read_table(tmp_path / "table.csv")  # the store left whole, one row per case
        assert len({r["case"] for r in rows}) == len(rows) < 20
        assert not (tmp_path / "table.csv.lock").exists()
    else:
        assert proc.returncode == -signal.SIGKILL


def _child_of_a_doomed_parent(pid_file):
    """A worker started by a process that is about to be killed: watches its parent."""
    die_with_parent(os.getppid())
    with open(pid_file, "w") as f:
        f.write(str(os.getpid()))
    time.sleep(60)


def test_the_watchdog_ends_a_worker_whose_parent_died(tmp_path):
    """Without prctl (as off Linux) the watchdog thread ends the worker within about
    its 0.5 s interval of the parent's death."""
    pid_file = tmp_path / "worker.pid"
    script = textwrap.dedent(f"""
        import multiprocessing, os, signal, time
        from ascent_opt import forking
        forking._set_parent_death_signal = lambda: False   # as where prctl is missing
        from test_study_processes import _child_of_a_doomed_parent
        p = multiprocessing.get_context("fork").Process(
            target=_child_of_a_doomed_parent, args=({str(pid_file)!r},))
        p.start()
        while not os.path.exists({str(pid_file)!r}):
            time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([os.path.dirname(__file__), *sys.path])}
    run = subprocess.run([sys.executable, "-c", script], env=env, timeout=60)
    assert run.returncode == -signal.SIGKILL
    worker = psutil.Process(int(pid_file.read_text()))
    gone = wait_gone([worker], 3.0)
    if gone is None:
        worker.kill()
    assert gone is not None and gone < 1.5


def _report_exit():
    die_with_parent(os.getppid() + 1_000_000)  # a parent that is not this process's


def test_a_worker_whose_parent_is_already_gone_ends_at_once():
    """The parent may die before the worker asks to die with it: the worker checks."""
    p = multiprocessing.get_context("fork").Process(target=_report_exit)
    p.start()
    p.join(10)
    assert p.exitcode == 1


def test_spawned_workers_end_with_their_study_too(tmp_path):
    """Where workers are spawned (here: another thread runs, as in a Jupyter kernel), they
    too end when the study's process is killed."""
    (tmp_path / "sleepy_tasks.py").write_text(
        "import time\n\ndef sleepy(problem):\n    time.sleep(30)\n    return {}\n")
    script = textwrap.dedent("""
        import threading
        from ascent_opt import load_problem
        from ascent_opt.study import study
        from sleepy_tasks import sleepy
        threading.Thread(target=threading.Event().wait, daemon=True).start()
        study(load_problem("ascent200"), {"limits.max_dynamic_pressure": [100.0, 200.0]},
              task=sleepy, workers=2)
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, cwd=tmp_path)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 60
    workers = []
    while time.monotonic() < deadline:  # the spawned workers, not the resource tracker
        workers = [c for c in parent.children() if "spawn_main" in " ".join(c.cmdline())]
        if len(workers) == 2:
            break
        time.sleep(0.05)
    assert_workers_die_with(proc, workers, 2)


def test_batch_flight_workers_end_with_their_process(tmp_path):
    """``simulate_batch(workers=2)`` forks a process for a share of the flights: killing
    the batch's process leaves it flying nothing on."""
    script = textwrap.dedent("""
        from ascent_opt import load_problem
        from ascent_opt.simulation.batch import simulate_batch
        base = load_problem("two_stage")
        simulate_batch([base] * 4000, jit=False, workers=2)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=tmp_path)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    while not parent.children() and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = parent.children()
    assert_workers_die_with(proc, workers, 1)
