"""When worker processes may be forked from this one (used by studies and batch flights)."""

import multiprocessing
import sys
import threading


def fork_context():
    """The ``multiprocessing`` context that forks this process, or None where forking is
    not safe: off Linux (macOS and Windows spawn), or while another Python thread runs
    (it may hold a lock the child would wait on forever: a Dask client's event loop, a
    user's thread; a Jupyter kernel runs several, so workers are spawned there). A forked
    worker starts in milliseconds with this process's imported modules and built CasADi
    Functions."""
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    return None
