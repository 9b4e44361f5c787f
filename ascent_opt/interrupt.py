"""Ctrl-C during long CasADi calls: stop at once and raise KeyboardInterrupt.

Python runs its SIGINT handler only between bytecodes of the main thread, so a call into
CasADi's C++ would hold a Ctrl-C until it returns. Two kinds of call are covered:

* calls that check for an interrupt themselves (IPOPT's iterations, the right-hand side
  of every CVODES step): :func:`interruptible` lets them stop at their next check and
  raises KeyboardInterrupt once they have returned, where CasADi alone would turn the
  interrupt into a failed IPOPT status or a failed integration (``CV_RHSFUNC_FAIL``) and
  the run would carry on;
* calls that never check (building an IPOPT solver, seconds for a large NLP):
  :func:`in_thread` runs them in a worker thread (CasADi releases the GIL while it works)
  while the main thread waits, so a Ctrl-C reaches the main thread at once. A program
  that may end then (the command line, :func:`exit_on_interrupt`) ends at once; else
  the call is waited for before KeyboardInterrupt is raised, because CasADi's objects
  must not be freed by one thread while another uses them.

And one handler, :func:`on_sigint`, for a program that wants every Ctrl-C to arrive
(the command line): CasADi's Python wrapper swallows an exception raised while it converts
its arguments, so a KeyboardInterrupt raised there would be lost; there the handler
raises nothing and sends the signal again 20 ms later.

Standard library only: the command line imports this before anything heavy.
"""

import contextlib
import os
import signal
import sys
import threading

__all__ = ["interruptible", "in_thread", "on_sigint", "exit_on_interrupt", "received",
           "forget_received"]

#: Seconds after which a Ctrl-C that arrived inside CasADi's wrapper is delivered again.
RETRY = 0.02
_exit = []  # (status, message) of exit_on_interrupt
_received = []  # the signals on_sigint has taken


def received():
    """Whether :func:`on_sigint` has taken a Ctrl-C: an exception that follows one may be
    its disguise (an extension module interrupted while it loads raises ImportError)."""
    return bool(_received)


def forget_received():
    """Start afresh: :func:`received` is False until the next Ctrl-C."""
    _received.clear()


def _on_main_thread():
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def interruptible():
    """Ctrl-C inside the block stops a CasADi call at its next check and raises
    KeyboardInterrupt once the call has returned; further Ctrl-C meanwhile are ignored.
    CasADi's own line about the interrupt (``rhs failed: KeyboardInterrupt``) is not
    printed. Off the main thread (no signals there) the block runs as it is."""
    if not _on_main_thread():
        yield
        return
    hit = []
    stderr = sys.stderr

    def stop(signum, frame):
        hit.append(signum)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        sys.stderr = open(os.devnull, "w")  # CasADi's warning that it caught the interrupt
        raise KeyboardInterrupt  # CasADi catches it and stops the call

    previous = signal.signal(signal.SIGINT, stop)
    try:
        yield
    except Exception:
        if not hit:
            raise  # else the call failed because it was interrupted: KeyboardInterrupt below
    finally:
        signal.signal(signal.SIGINT, previous)
        if sys.stderr is not stderr:
            sys.stderr.close()
            sys.stderr = stderr
    if hit:
        raise KeyboardInterrupt


def in_thread(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` run in a daemon worker thread while the main thread waits
    for it, so a Ctrl-C raises KeyboardInterrupt in the main thread at once even while
    ``fn`` is a long C++ call that does not check for one: the process ends at once if
    :func:`exit_on_interrupt` asked for it, else KeyboardInterrupt is raised once ``fn``
    has returned. ``fn``'s exception, if any, is raised here. Off the main thread ``fn``
    is simply called."""
    if not _on_main_thread():
        return fn(*args, **kwargs)
    box = {}
    done = threading.Lock()  # held until the call has returned
    done.acquire()

    def work():
        try:
            box["value"] = fn(*args, **kwargs)
        except BaseException as e:  # handed to the waiting thread
            box["error"] = e
        finally:
            done.release()

    # a lock, not Thread.join: an interrupted join of Python 3.11 takes the thread as ended
    worker = threading.Thread(target=work, name=f"ascent_opt {getattr(fn, '__name__', fn)}")
    worker.start()
    try:
        done.acquire()  # a signal interrupts the wait
    except KeyboardInterrupt:
        if _exit:  # before anything is freed: CasADi's objects are not thread-safe
            status, message = _exit[-1]
            sys.stdout.flush()
            print(message, file=sys.stderr, flush=True)
            os._exit(status)
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            done.acquire()
        finally:
            signal.signal(signal.SIGINT, previous)
        raise
    worker.join()  # it has returned: gone at once (a process with one thread may fork)
    if "error" in box:
        raise box.pop("error")
    return box["value"]


@contextlib.contextmanager
def exit_on_interrupt(status, message):
    """Inside the block, a Ctrl-C during :func:`in_thread` prints ``message`` on stderr
    and ends the process with ``status`` at once (``os._exit``: no clean-up)."""
    _exit.append((status, message))
    try:
        yield
    finally:
        _exit.pop()


def on_sigint(signum, frame):
    """SIGINT handler raising KeyboardInterrupt, except inside CasADi's Python wrapper
    (whose argument conversion would swallow it, and the run would go on as if no Ctrl-C
    came): there the signal is sent again to the main thread :data:`RETRY` s later."""
    _received.append(signum)
    module = frame.f_globals.get("__name__", "") if frame is not None else ""
    if module.partition(".")[0] == "casadi":
        retry = threading.Timer(RETRY, signal.pthread_kill,
                                (threading.main_thread().ident, signal.SIGINT))
        retry.daemon = True
        retry.start()
        return
    raise KeyboardInterrupt
