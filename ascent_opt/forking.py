"""When worker processes may be forked from this one (used by studies and batch flights),
and how a worker ends with its parent."""

import multiprocessing
import os
import signal
import sys
import threading
import time


def may_start_processes():
    """False in a daemonic process (a study's worker, a Dask worker), which
    ``multiprocessing`` does not let have children."""
    return not multiprocessing.current_process().daemon


def fork_context():
    """The ``multiprocessing`` context that forks this process, or None where forking is
    not safe or not allowed: off Linux (macOS and Windows spawn), while another Python
    thread runs (it may hold a lock the child would wait on forever: a Dask client's event
    loop, a user's thread; a Jupyter kernel runs several, so workers are spawned there),
    or in a daemonic process (:func:`may_start_processes`). A forked worker starts in
    milliseconds with this process's imported modules and built CasADi Functions."""
    if (sys.platform.startswith("linux") and threading.active_count() == 1
            and may_start_processes()):
        return multiprocessing.get_context("fork")
    return None


#: ``prctl`` option that has the kernel send a signal to a process when its parent dies.
_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid, interval=0.5):
    """Make this worker process end when its parent (pid ``parent_pid``) ends, however it
    ends (``kill -9`` included, which runs no clean-up in the parent). On Linux the kernel
    sends SIGKILL on the parent's death (``prctl(PR_SET_PDEATHSIG)``); the parent may have
    died before that call, so the parent is checked once after it. Elsewhere (or if prctl
    fails) a daemon thread ends the process (exit code 1) once the parent has ended
    (:func:`_watch_parent`, checking every ``interval`` seconds)."""
    if not (sys.platform.startswith("linux") and _set_parent_death_signal()):
        threading.Thread(target=_watch_parent, args=(parent_pid, interval), daemon=True,
                         name="ascent-opt-parent-watch").start()
    if os.getppid() != parent_pid:
        os._exit(1)


def _set_parent_death_signal():
    """``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through libc; whether it took effect."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent_pid, interval):
    """End this process when its parent has ended: on POSIX it is then re-parented (its
    parent pid changes); Windows keeps the pid, so there the parent's process handle
    (``multiprocessing.parent_process()``) is waited on."""
    parent = multiprocessing.parent_process()
    if os.name == "nt" and parent is not None:
        parent.join()
    else:
        while os.getppid() == parent_pid:
            time.sleep(interval)
    os._exit(1)
