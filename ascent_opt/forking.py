"""When worker processes may be forked from this one (used by studies and batch flights)."""

import multiprocessing
import sys
import threading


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
