"""Files named inside problem, study and wind-case files: resolved relative to the naming
file, read only when they are regular files, and never quoted in an error message (a file
that names another may come from someone else, and the named file may be anything)."""

import os
import stat

import pytest

from ascent_opt.models.winds import MeasuredWind, load_wind_cases
from ascent_opt.study import load_study
from ascent_opt.validation import ProblemError

SYSTEM_FILES = ["/etc/passwd", "/etc/shadow", "/proc/self/environ", "/dev/zero"]


def _secrets(path):
    """Pieces of ``path``'s text (and of the environment, for /proc/self/environ) that no
    message may contain: each line or field of 4 characters or more."""
    pieces = set()
    try:
        if stat.S_ISREG(os.stat(path).st_mode):
            with open(path, "rb") as f:
                raw = f.read(1 << 16).decode("utf-8", "replace")
            for line in raw.replace("\0", "\n").splitlines():
                pieces.add(line)
                pieces.update(line.split(":"))
    except OSError:
        pass
    pieces.update(os.environ.values())
    return {p for p in pieces if len(p) >= 4 and p not in path}


def _wind_case_file(folder, name):
    path = folder / "cases.toml"
    path.write_text(f'[[case]]\nkind = "table"\nname = "m"\nfile = "{name}"\n')
    return path


@pytest.mark.parametrize("name", [n for n in SYSTEM_FILES if os.path.exists(n)])
def test_a_wind_file_naming_a_system_file_is_refused_without_quoting_it(tmp_path, name):
    with pytest.raises(ProblemError, match=r"#1 'm'") as info:
        load_wind_cases(_wind_case_file(tmp_path, name))
    message = str(info.value).replace(str(tmp_path), "")
    assert name in message
    leaked = [p for p in _secrets(name) if p in message]
    assert not leaked, f"{message!r} quotes {leaked[:3]!r}"
    assert "root:" not in message and "PATH=" not in message


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_device_is_named_a_device_not_missing(tmp_path):
    with pytest.raises(ProblemError, match=r"'/dev/zero' is a device: give the path of a "
                                           r"regular \.csv file"):
        load_wind_cases(_wind_case_file(tmp_path, "/dev/zero"))


@pytest.mark.skipif(not os.path.exists("/proc/self/environ"), reason="needs /proc")
def test_a_proc_file_is_refused_though_the_kernel_calls_it_regular(tmp_path):
    assert stat.S_ISREG(os.stat("/proc/self/environ").st_mode)
    with pytest.raises(ProblemError, match=r"'/proc/self/environ' is in /proc.*not a regular "
                                           r"file"):
        load_wind_cases(_wind_case_file(tmp_path, "/proc/self/environ"))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_profile_is_refused_without_waiting(tmp_path):
    os.mkfifo(tmp_path / "pipe.csv")
    with pytest.raises(ProblemError, match=r"'.*pipe\.csv' is a FIFO"):
        load_wind_cases(_wind_case_file(tmp_path, "pipe.csv"))


def test_a_directory_profile_is_refused(tmp_path):
    (tmp_path / "folder.csv").mkdir()
    with pytest.raises(ProblemError, match=r"'.*folder\.csv' is a directory"):
        load_wind_cases(_wind_case_file(tmp_path, "folder.csv"))


def test_a_bad_cell_is_named_by_line_and_column_not_quoted(tmp_path):
    (tmp_path / "p.csv").write_text("altitude_m,east_m_s,north_m_s\n0,1,2\n10,s3cr3t-token,2\n")
    with pytest.raises(ProblemError, match=r"'p\.csv' line 3 east_m_s: must be a number") as e:
        load_wind_cases(_wind_case_file(tmp_path, "p.csv"))
    assert "s3cr3t" not in str(e.value)


def test_a_bad_header_is_described_not_quoted(tmp_path):
    (tmp_path / "p.csv").write_text("password=hunter22,altitude_m\n0,1\n")
    with pytest.raises(ProblemError, match=r"its 2 cells lack east_m_s, north_m_s") as e:
        load_wind_cases(_wind_case_file(tmp_path, "p.csv"))
    assert "hunter22" not in str(e.value)


@pytest.mark.parametrize("content, match", [
    (b'altitude_m,east_m_s,north_m_s\n"' + b"x" * 140_000 + b'"\n',
     r"not a CSV file \(field larger than field limit"),
    (b"altitude_m,east_m_s,north_m_s\n0,1,\xff\n", r"not a CSV file of UTF-8 text \(byte at "
                                                   r"position 34 cannot be decoded\)"),
])
def test_a_file_that_is_not_csv_text_is_refused(tmp_path, content, match):
    (tmp_path / "p.csv").write_bytes(content)
    with pytest.raises(ProblemError, match=match):
        load_wind_cases(_wind_case_file(tmp_path, "p.csv"))


def test_a_relative_profile_resolves_beside_the_case_file_and_may_have_a_bom_and_blanks(
        tmp_path, monkeypatch):
    folder = tmp_path / "cases"
    folder.mkdir()
    (folder / "p.csv").write_text("\ufeffnorth_m_s,altitude_m,east_m_s\n2,0,1\n\n-3,5000,20\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "p.csv").write_text("altitude_m,east_m_s,north_m_s\n0,9,9\n1,9,9\n")
    monkeypatch.chdir(elsewhere)
    (case,) = load_wind_cases(_wind_case_file(folder, "p.csv"))
    assert case == MeasuredWind("m", ((0.0, 1.0, 2.0), (5000.0, 20.0, -3.0)))


@pytest.mark.parametrize("name", [n for n in SYSTEM_FILES if os.path.exists(n)])
def test_a_study_naming_a_system_file_as_its_problem_is_refused_without_quoting_it(
        tmp_path, name):
    study = tmp_path / "s.toml"
    study.write_text(f'problem = "{name}"\n[vary]\n"limits.max_dynamic_pressure" = [3e4]\n')
    with pytest.raises(ProblemError, match=r"key problem") as info:
        load_study(study)
    message = str(info.value).replace(str(tmp_path), "")
    leaked = [p for p in _secrets(name) if p in message]
    assert not leaked, f"{message!r} quotes {leaked[:3]!r}"


def test_a_study_problem_resolves_beside_the_study_file_not_the_working_directory(
        tmp_path, monkeypatch):
    """A reference that is neither beside the study file nor a bundled name is refused, even
    when the working directory holds a file of that name."""
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    (elsewhere / "mine").write_text("name = 'x'\n")
    monkeypatch.chdir(elsewhere)
    folder = tmp_path / "studies"
    folder.mkdir()
    study = folder / "s.toml"
    study.write_text('problem = "mine"\n[vary]\n"limits.max_dynamic_pressure" = [3e4]\n')
    with pytest.raises(ProblemError, match=r"key problem: problem '.*studies.mine' is neither "
                                           r"a file nor a bundled problem"):
        load_study(study)
    study.write_text('problem = "ascent200"\n[vary]\n"limits.max_dynamic_pressure" = [3e4]\n')
    assert load_study(study)["problem"].name == "ascent200"
