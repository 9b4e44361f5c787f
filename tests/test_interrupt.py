"""Ctrl-C stops every command at once (exit 130, one line, no traceback): during the
imports, a solve's build and a long CVODES integration; in the library, a flight that is
interrupted raises KeyboardInterrupt instead of returning a failed trajectory."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from ascent_opt import interrupt, load_problem, simulate
from ascent_opt.problem import resolve_problem_path

#: Seconds from SIGINT to the end of the process that the tests allow.
LATENCY = 1.5


def long_flight(tmp_path):
    """two_stage with a 10^7 s coast after its first stage: CVODES integrates the coast
    (into and under the ground, the output grid spaced 5e4 s) for about 35 s."""
    text = resolve_problem_path("two_stage").read_text()
    path = tmp_path / "long.toml"
    path.write_text(text.replace("coast_after = 5.0  # s", "coast_after = 1e7  # s", 1))
    return path


def interrupt_after(delay, *argv, cwd):
    """``(status, stdout, stderr, seconds from SIGINT to exit)`` of ``ascent-opt argv``
    sent SIGINT ``delay`` s after it started."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "ascent_opt", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=cwd)
    time.sleep(delay)
    assert proc.poll() is None, "the command ended before it could be interrupted"
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    return proc.returncode, out, err, time.perf_counter() - t0


def assert_interrupted(status, out, err, seconds):
    assert status == 130, (status, err[-2000:])
    assert err.splitlines() == ["ascent-opt: interrupted"], err[-2000:]
    assert out == ""
    assert seconds < LATENCY


@pytest.mark.parametrize("delay", [0.3, 2.0], ids=["imports", "integration"])
def test_ctrl_c_stops_a_long_simulation_at_once(tmp_path, delay):
    """Measured: 0.02-0.25 s from SIGINT to exit. Before: at 0.3 s (the imports) a
    KeyboardInterrupt traceback and status -2; in the integration, status 1 and the
    failed flight printed ("integrator failed ...: CV_RHSFUNC_FAIL"), or the Ctrl-C lost
    inside CasADi's argument conversion and the whole 35-110 s flight flown."""
    path = long_flight(tmp_path)
    assert_interrupted(*interrupt_after(delay, "simulate", str(path), cwd=tmp_path))


def test_ctrl_c_stops_a_solve_during_its_build(tmp_path):
    """Building IPOPT's solver for Trapezoidal(3000) is one C++ call of 1-5 s that never
    checks for Ctrl-C: it now runs in a worker thread (0.01-0.2 s). Before: 0.4-2.4 s late; with
    the worker thread alone (no exit at once) a crash at exit (std::terminate)."""
    status, out, err, seconds = interrupt_after(
        1.2, "solve", "two_stage", "--method", "trapezoidal", "--nodes", "3000", "--progress",
        "--out", str(tmp_path / "r.json"), cwd=tmp_path)
    assert "ipopt iter" not in err  # stopped before IPOPT's first iteration
    assert_interrupted(status, out, err, seconds)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_interrupted_flight_raises_keyboard_interrupt(tmp_path):
    """In the library, Ctrl-C during a CVODES integration raises KeyboardInterrupt at once
    (before: a Trajectory with success False and message "... CV_RHSFUNC_FAIL")."""
    problem = load_problem(long_flight(tmp_path))
    main = threading.main_thread().ident
    timer = threading.Timer(1.0, signal.pthread_kill, (main, signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        simulate(problem)
    assert time.perf_counter() - t0 < 1.0 + LATENCY
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_a_ctrl_c_inside_casadis_wrapper_comes_again():
    """CasADi's argument conversion swallows an exception raised in it: inside a frame of
    the casadi module the handler raises nothing and sends SIGINT again 20 ms later."""
    namespace = {"__name__": "casadi.casadi", "sys": sys}
    exec("def frame():\n    return sys._getframe()", namespace)
    got = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        assert interrupt.on_sigint(signal.SIGINT, namespace["frame"]()) is None
        t0 = time.perf_counter()
        while not got and time.perf_counter() - t0 < 2.0:
            time.sleep(0.005)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert got == [signal.SIGINT]
    assert interrupt.RETRY <= time.perf_counter() - t0 < 1.0
    with pytest.raises(KeyboardInterrupt):
        interrupt.on_sigint(signal.SIGINT, sys._getframe())


def test_in_thread_returns_raises_and_waits_for_the_call_when_interrupted():
    threads = threading.active_count()
    assert interrupt.in_thread(divmod, 7, 2) == (3, 1)
    with pytest.raises(ZeroDivisionError):
        interrupt.in_thread(divmod, 1, 0)
    assert threading.active_count() == threads  # no thread left: forking stays possible
    main = threading.main_thread().ident
    threading.Timer(0.1, signal.pthread_kill, (main, signal.SIGINT)).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):  # outside the command line: after the call
        interrupt.in_thread(time.sleep, 0.6)
    assert 0.6 <= time.perf_counter() - t0 < 0.6 + LATENCY


def test_an_interrupted_batch_raises_keyboard_interrupt(tmp_path):
    """The batch simulator likewise (before: the interrupted mapped integration counted as
    failed flights, flown again one by one, and the batch ran to its end)."""
    from ascent_opt.simulation.batch import simulate_batch

    problem = load_problem(long_flight(tmp_path))
    timer = threading.Timer(1.0, signal.pthread_kill,
                            (threading.main_thread().ident, signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        simulate_batch([problem] * 2, jit=False)
    assert time.perf_counter() - t0 < 1.0 + LATENCY


def test_ctrl_c_at_any_moment_of_the_imports_exits_130(tmp_path):
    """A Ctrl-C that lands while a module loads: once every 10 ms over the imports, the
    command still ends with status 130 and its one line. Before: about 1 run in 8 ended
    by SIGINT (status -2, CPython's mark of an unhandled interrupt left by an import) or
    with an ImportError traceback (status 1, numpy's extension interrupted as it loaded)."""
    path = long_flight(tmp_path)
    outcomes = [interrupt_after(0.12 + 0.01 * k, "simulate", str(path), cwd=tmp_path)
                for k in range(30)]
    bad = [(s, err[-300:]) for s, _, err, _ in outcomes
           if s != 130 or err.splitlines() != ["ascent-opt: interrupted"]]
    assert bad == []
