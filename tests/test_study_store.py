"""The study store: one row per case (a retried case's row replaces the old one, a file
with two rows of a case is read as the later one), one writer at a time (a lock; a
second study is refused, naming the store), readers safe while a study writes, and a
store left by a study killed mid-run (``kill -9``) resumed to exactly one row per case."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from ascent_opt import ProblemError, load_problem
from ascent_opt.cli import main
from ascent_opt.study import read_table, study

Q = "limits.max_dynamic_pressure"
VARY = {Q: [100.0, 200.0, 300.0]}  # Pa: above the 61 Pa of the start


@pytest.fixture(scope="module")
def ascent200():
    return load_problem("ascent200")


def echo(problem):
    """A cheap task: the varied input back."""
    return {"success": True, "q": problem.limits.max_dynamic_pressure}


def flaky(problem):
    """Fails the case at q = $STUDY_FAIL_AT, else echoes (a transient fault)."""
    q = problem.limits.max_dynamic_pressure
    fail = os.environ.get("STUDY_FAIL_AT")
    return {**echo(problem), "success": fail not in (str(q), "all"),
            "run": os.environ.get("STUDY_RUN", "")}


#: Set by a test to let a blocked study go on.
RELEASE = threading.Event()


def blocking(problem):
    """Waits (at most 30 s) until the test sets :data:`RELEASE`, then echoes."""
    RELEASE.wait(30)
    return echo(problem)


def test_retry_failed_replaces_the_failed_rows(ascent200, tmp_path, monkeypatch):
    """The store keeps one row per case: a retried case's new row in place of its old one
    (the file had 5 rows for 3 cases, cases 0, 1, 2, 0, 2, when retries were appended)."""
    store = tmp_path / "store.csv"
    monkeypatch.setenv("STUDY_RUN", "first")
    monkeypatch.setenv("STUDY_FAIL_AT", "200.0")
    study(ascent200, VARY, task=flaky, store=store)
    monkeypatch.setenv("STUDY_RUN", "retry")
    monkeypatch.setenv("STUDY_FAIL_AT", "300.0")  # case 1 now succeeds; case 2 still kept
    retried = study(ascent200, VARY, task=flaky, store=store, retry_failed=True)
    assert retried.summary()["ran"] == 1
    rows = read_table(store)
    assert [r["case"] for r in rows] == [0, 1, 2]
    assert [r["run"] for r in rows] == ["first", "retry", "first"]
    assert [r["success"] for r in rows] == [True, True, True]
    assert len(store.read_text().splitlines()) == 1 + 3  # the file itself: header, 3 rows
    assert sorted(os.listdir(tmp_path)) == ["store.csv"]  # no temporary or lock file left


def test_a_store_with_two_rows_of_a_case_is_read_as_the_later(ascent200, tmp_path):
    """read_table collapses duplicates (the later row wins, in the earlier's place), and a
    study resuming from such a file rewrites it to one row per case."""
    store = tmp_path / "store.csv"
    study(ascent200, VARY, task=echo, store=store)
    lines = store.read_text().splitlines()
    header = lines[0].split(",")
    later = lines[2].split(",")
    later[header.index("q")] = "250.0"  # the later row of case 1 tells itself apart
    store.write_text("\n".join([*lines, ",".join(later)]) + "\n")
    rows = read_table(store)
    assert [r["case"] for r in rows] == [0, 1, 2]
    assert [r["q"] for r in rows] == [100.0, 250.0, 300.0]
    again = study(ascent200, VARY, task=echo, store=store)
    assert again.summary()["ran"] == 0 and again.rows[1]["q"] == 250.0
    assert len(store.read_text().splitlines()) == 4


@pytest.mark.parametrize("lock", ["flock", "exclusive file"])
def test_a_second_study_on_a_held_store_is_refused(ascent200, tmp_path, capsys, monkeypatch,
                                                   lock):
    """While one study runs on a store (here in a thread, blocked in its first case), a
    second one (the library or the command line) is refused naming the store; a reader
    meanwhile sees the finished rows; once the first ends, the store is free. The same
    where ``fcntl`` is missing (the lock is then a file created exclusively)."""
    if lock == "exclusive file":
        monkeypatch.setitem(sys.modules, "fcntl", None)  # import fcntl: ImportError
    store = tmp_path / "store.csv"
    RELEASE.clear()
    first = {}
    thread = threading.Thread(target=lambda: first.update(
        result=study(ascent200, VARY, task=blocking, store=store)))
    thread.start()
    try:
        deadline = time.monotonic() + 30
        while not store.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        with pytest.raises(ProblemError, match="being written by another study") as e:
            study(ascent200, VARY, task=blocking, store=store)
        assert f"store {str(store)!r}" in str(e.value) and f"process {os.getpid()}" in str(e.value)
        assert ("remove the lock file" in str(e.value)) == (lock == "exclusive file")
        assert read_table(store) == []  # the header, no case finished yet
        study_file = tmp_path / "s.toml"
        study_file.write_text('problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                              '"guidance.pitchover_speed" = [150.0]\n')
        assert main(["sweep", str(study_file), "--out", str(store)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "being written by another study" in err
    finally:
        RELEASE.set()
        thread.join(60)
    assert [r["q"] for r in first["result"].rows] == [100.0, 200.0, 300.0]
    assert not (tmp_path / "store.csv.lock").exists()
    assert study(ascent200, VARY, task=blocking, store=store).summary()["ran"] == 0


def test_a_reader_never_sees_part_of_a_row(ascent200, tmp_path, monkeypatch):
    """read_table in a loop while a study writes 60 rows (appends), then while a retry
    replaces each of them (60 atomic rewrites): every read is whole rows of finished
    cases, never an error."""
    store = tmp_path / "store.csv"
    vary = {Q: [100.0 * q for q in range(1, 61)]}
    seen, errors = [], []
    stop = threading.Event()

    def read():
        while not stop.is_set():
            try:
                rows = read_table(store) if store.exists() else []
                seen.append(sum(r["success"] is True for r in rows))
                assert all(r["q"] == r[Q] and r["run"] in ("first", "retry") for r in rows)
            except Exception as e:  # reported below
                errors.append(e)

    reader = threading.Thread(target=read)
    reader.start()
    try:
        monkeypatch.setenv("STUDY_FAIL_AT", "all")
        monkeypatch.setenv("STUDY_RUN", "first")
        study(ascent200, vary, task=flaky, store=store)
        monkeypatch.setenv("STUDY_FAIL_AT", "none")
        monkeypatch.setenv("STUDY_RUN", "retry")
        retried = study(ascent200, vary, task=flaky, store=store, retry_failed=True)
    finally:
        stop.set()
        reader.join()
    assert errors == []
    assert retried.summary()["ran"] == 60 and len(seen) > 2 and seen[-1] == 60
    assert [r["run"] for r in read_table(store)] == ["retry"] * 60


TASKS = '''
import os, time

def slow(problem):
    """A case of 0.1 s: the varied input back."""
    time.sleep(0.1)
    return {"success": True, "q": problem.limits.max_dynamic_pressure}
'''


def test_a_store_killed_mid_run_resumes_to_one_row_per_case(ascent200, tmp_path,
                                                              monkeypatch):
    """A study on two workers killed by SIGKILL once some rows are stored: the store it
    leaves is locked by nobody, and the resumed study runs only the missing cases and
    ends with exactly one row per case."""
    (tmp_path / "slow_tasks.py").write_text(TASKS)
    monkeypatch.syspath_prepend(str(tmp_path))
    import slow_tasks

    store = tmp_path / "store.csv"
    vary = {Q: [100.0 * q for q in range(1, 41)]}
    script = textwrap.dedent(f"""
        from ascent_opt import load_problem
        from ascent_opt.study import study
        from slow_tasks import slow
        study(load_problem("ascent200"), {vary!r}, task=slow, store={str(store)!r},
              workers=2)
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if store.exists() and len(store.read_text().splitlines()) > 6:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(30)
    stored = {r["case"] for r in read_table(store)}
    assert 5 <= len(stored) < 40
    resumed = study(ascent200, vary, task=slow_tasks.slow, store=store, workers=2)
    assert resumed.summary()["ran"] == 40 - len(stored)
    rows = read_table(store)
    assert sorted(r["case"] for r in rows) == list(range(40))  # each case exactly once
    assert [r["q"] for r in sorted(rows, key=lambda r: r["case"])] == vary[Q]


def test_a_store_that_is_not_utf8_text_is_one_clear_error(ascent200, tmp_path, capsys):
    store = tmp_path / "store.csv"
    store.write_bytes(b"case,study\n\xff\xfe,1\n")
    with pytest.raises(ProblemError, match=r"store.csv' is not a UTF-8 text file \(byte "
                                           r"0xff at offset 11\)"):
        study(ascent200, VARY, task=echo, store=store)
    with pytest.raises(ProblemError, match="not a UTF-8 text file"):
        read_table(store)
    study_file = tmp_path / "s.toml"
    study_file.write_text('problem = "ascent200"\ntask = "simulate"\n[vary]\n'
                          '"guidance.pitchover_speed" = [150.0]\n')
    assert main(["sweep", str(study_file), "--out", str(store)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "store.csv' is not a UTF-8 text file" in err
    assert store.read_bytes() == b"case,study\n\xff\xfe,1\n"  # left as it was


def test_a_temporary_file_left_by_a_killed_rewrite_is_removed(ascent200, tmp_path):
    """A study killed by SIGKILL while rewriting its store leaves the temporary file of the
    rewrite (``.store.csv.PID.HEX.tmp``) beside it; the next study on the store removes
    those of processes that have ended and leaves those of running ones alone."""
    store = tmp_path / "store.csv"
    study(ascent200, VARY, task=echo, store=store)
    ended = subprocess.Popen([sys.executable, "-c", "pass"])
    ended.wait()
    stale = tmp_path / f".store.csv.{ended.pid}.0123456789ab.tmp"
    live = tmp_path / f".store.csv.{os.getpid()}.0123456789ab.tmp"
    other = tmp_path / f".other.csv.{ended.pid}.0123456789ab.tmp"
    for f in (stale, live, other):
        f.write_text("case,q\n0,1.0\n")  # a rewrite cut off by the kill
    assert study(ascent200, VARY, task=echo, store=store).summary()["ran"] == 0
    assert sorted(os.listdir(tmp_path)) == sorted(["store.csv", live.name, other.name])
