"""The files of the command line: a result is printed before its files are written, so a
full disk costs the file only (one line naming it, exit status 3); an existing file that
is replaced is said to be; a FIFO or device is refused; errors name the user's path, never
a temporary file; IPOPT's log cut short is an error, not silent."""

import errno
import json
import os
import shutil
import stat
import subprocess

import pytest

import ascent_opt.results
from ascent_opt.cli import EXIT_NOT_SAVED, main
from ascent_opt.results import write_atomic


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def full_disk(monkeypatch):
    """Every write of a result file fails as on a full disk (ENOSPC)."""

    def no_space(path, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(ascent_opt.results, "write_atomic", no_space)


def only_error_line(err):
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ascent-opt: error: "), err
    return lines[0]


def test_solve_on_a_full_disk_prints_the_result_then_the_write_error(tmp_path, capsys,
                                                                     full_disk):
    """Before: exit 2, "No space left on device" and nothing printed, though the solve
    had succeeded."""
    path = tmp_path / "r.json"
    code, out, err = run(capsys, "solve", "goddard_cops", "--json", "--out", str(path))
    doc = json.loads(out)  # the whole document, on stdout
    assert doc["success"] is True and doc["outcome"] == "verified"
    assert doc["objective"] == pytest.approx(1.01283 - 1.0, abs=2e-5)  # COPS: h(T) = 1.01283
    assert code == EXIT_NOT_SAVED == 3
    assert only_error_line(err) == (f"ascent-opt: error: --out {str(path)!r}: not written: "
                                    "No space left on device")
    assert not path.exists()


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_compare_on_a_full_disk_prints_the_table(tmp_path, capsys, full_disk, suffix):
    path = tmp_path / f"c{suffix}"
    code, out, err = run(capsys, "compare", "lecture_gravity_drag", "--out", str(path))
    assert code == 3
    lines = out.splitlines()  # the table came
    assert lines[0].startswith("lecture_gravity_drag: maximize final_speed")
    assert lines[1].split() == ["free", "steering", "best", "gravity", "turn"]
    assert "table written to" not in out
    assert "not written: No space left on device" in only_error_line(err)


def test_an_existing_out_file_is_replaced_and_the_output_says_so(tmp_path, capsys):
    path = tmp_path / "s.json"
    code, out, _ = run(capsys, "simulate", "goddard_cops", "--out", str(path))
    assert code == 0 and out.splitlines()[-1] == f"results written to {path}"
    first = path.read_text()
    path.write_text("an older result\n")
    code, out, err = run(capsys, "simulate", "goddard_cops", "--out", str(path))
    assert code == 0 and err == ""
    assert out.splitlines()[-1] == f"results written to {path} (replaced the file that was there)"
    assert path.read_text() == first
    code, out, err = run(capsys, "simulate", "goddard_cops", "--json", "--out", str(path))
    assert code == 0 and json.loads(out)["problem"] == "goddard_cops"  # stdout: JSON alone
    assert err == f"ascent-opt: replaced {path} (--out)\n"


@pytest.mark.parametrize("flag, name", [("--out", "r.json"), ("--plot", "r.png"),
                                        ("--log", "ipopt.log")])
def test_a_fifo_is_refused_not_replaced(tmp_path, capsys, flag, name):
    """Before: the FIFO was replaced by a regular file, without a word."""
    fifo = tmp_path / name
    os.mkfifo(fifo)
    code, out, err = run(capsys, "solve", "goddard_cops", flag, str(fifo))
    assert code == 2 and out == ""
    assert only_error_line(err) == (f"ascent-opt: error: {flag} {str(fifo)!r} is not a "
                                    "regular file (a FIFO, device or socket); give the name "
                                    "of a file")
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


def test_a_device_is_refused(capsys):
    code, _, err = run(capsys, "solve", "goddard_cops", "--log", "/dev/full")
    assert code == 2 and "--log '/dev/full' is not a regular file" in only_error_line(err)


def test_write_errors_name_the_file_asked_for_not_the_temporary_one(tmp_path):
    """Before: ``No such file or directory: '.../missing/.r.json.x1y2z3.tmp'``."""
    target = tmp_path / "missing" / "r.json"
    with pytest.raises(FileNotFoundError) as info:
        write_atomic(target, "{}")
    assert info.value.filename == str(target)
    assert ".tmp" not in str(info.value)
    fifo = tmp_path / "f.json"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="is not a regular file"):
        write_atomic(fifo, "{}")
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="no /proc")
def test_out_in_proc_names_the_users_path(capsys):
    code, out, err = run(capsys, "simulate", "goddard_cops", "--out", "/proc/x.json")
    if code == 0:  # a system that lets one write there
        pytest.skip("/proc is writable here")
    assert code == 3 and out.startswith("goddard_cops:")
    line = only_error_line(err)
    assert line.startswith("ascent-opt: error: --out '/proc/x.json': not written: ")
    assert ".tmp" not in line


@pytest.fixture
def tiny_full_disk(tmp_path):
    """A 16 kB tmpfs, filled (needs root: skipped where it cannot be mounted)."""
    where = tmp_path / "full"
    where.mkdir()
    if shutil.which("mount") is None or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(where)],
            capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        with open(where / "filler", "wb") as f:
            try:
                f.write(b"\0" * 65536)
            except OSError:
                pass
        yield where
    finally:
        subprocess.run(["umount", str(where)], capture_output=True)


def test_a_really_full_disk(tiny_full_disk, capsys):
    """``--out`` and ``--log`` on a filled tmpfs: the report is printed, each file is one
    error line, the status is 3. Before: exit 2 and no report for --out; a silently empty
    log and exit 0 for --log."""
    out_path, log = tiny_full_disk / "r.json", tiny_full_disk / "ipopt.log"
    code, out, err = run(capsys, "solve", "goddard_cops", "--out", str(out_path))
    assert code == 3 and out.startswith("goddard_cops: VERIFIED")
    assert "--out" in only_error_line(err) and "No space left on device" in err
    code, out, err = run(capsys, "solve", "goddard_cops", "--log", str(log))
    assert code == 3 and out.startswith("goddard_cops: VERIFIED")
    assert only_error_line(err) == (f"ascent-opt: error: --log {str(log)!r}: incomplete: "
                                    "IPOPT could not write all of its log (is the disk full?)")


def test_a_whole_log_is_no_error(tmp_path, capsys):
    log = tmp_path / "ipopt.log"
    code, _, err = run(capsys, "solve", "goddard_cops", "--log", str(log))
    assert code == 0 and err == ""
    assert log.read_text().rstrip().splitlines()[-1] == "EXIT: Optimal Solution Found."
