"""Input checks shared by the problem dataclasses: each error names field, value and fix."""

import math
import numbers
import os
import reprlib
import stat
import tomllib

import numpy as np


class ProblemError(ValueError):
    """A problem definition is invalid; the message names the field, its value and the fix."""


#: Convert with float() but are not numbers in a problem: True, "1", b"1".
_NOT_NUMBERS = (bool, np.bool_, str, bytes)

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 8
_REPR.maxlevel = 3


def show(value):
    """``repr(value)`` cut to a line: long strings, big integers and deep or long containers
    are elided with ``...``, so a message stays one short line whatever the input."""
    return _REPR.repr(value).replace("\n", " ")


def finite(field, value, unit=""):
    """Return ``value`` as float, or raise ProblemError if it is not a finite number."""
    if isinstance(value, _NOT_NUMBERS) or not _is_number(value):
        raise ProblemError(f"{field} = {show(value)}: must be a number{_in(unit)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise ProblemError(f"{field} = {show(value)}: must be a finite number{_in(unit)}")
    return x


def _is_number(value):
    if isinstance(value, numbers.Number) and not isinstance(value, numbers.Real):
        return False  # complex: float() would refuse it anyway
    try:
        float(value)
    except OverflowError:
        return True
    except (TypeError, ValueError):
        return False
    return True


def text(field, value):
    """A string (names, descriptions, model and objective keywords)."""
    if not isinstance(value, str):
        raise ProblemError(f"{field} = {show(value)}: must be a string (in quotes in TOML)")
    return value


def flag(field, value):
    """``value`` if it is True or False (not 1, "no" or None), else a ProblemError."""
    if not isinstance(value, bool):
        raise ProblemError(f"{field} = {show(value)}: must be True or False")
    return value


def sequence(field, value, what):
    """``value`` as a tuple if it is a list or tuple (or a 1-D array); ``what`` says of what."""
    if isinstance(value, (list, tuple)):
        return tuple(value)
    if hasattr(value, "ndim") and hasattr(value, "tolist") and getattr(value, "ndim", 0) >= 1:
        return tuple(value.tolist())  # numpy arrays
    raise ProblemError(f"{field} = {show(value)}: must be a list of {what}")


def table_rows(field, value, columns, unit_names):
    """Rows of ``columns`` finite numbers, as a tuple of float tuples (``[]`` gives ``()``).

    ``unit_names`` describes one row for the message, e.g. ``"[time s, pitch deg]"``."""
    rows = []
    for i, r in enumerate(sequence(field, value, f"{unit_names} rows")):
        if not _is_row(r) or len(r) != columns:
            raise ProblemError(f"{field} = {show(value)}: rows must be {unit_names} "
                               f"({columns} numbers); {show(r)} is not")
        rows.append(tuple(finite(f"{field}[{i}]", v)
                          for v in (r.tolist() if hasattr(r, "tolist") else r)))
    return tuple(rows)


def _is_row(r):
    return isinstance(r, (list, tuple)) or getattr(r, "ndim", None) == 1


def plain_numbers(obj, names):
    """Store each field of a frozen dataclass that is a number but not a Python int or float
    (numpy scalars, Decimal, Fraction) as a float, so later arithmetic mixes cleanly. Call it
    after the fields are validated; None and (already converted) tuples are left alone."""
    for name in names:
        value = getattr(obj, name)
        if value is not None and type(value) not in (int, float, tuple):
            object.__setattr__(obj, name, float(value))


def positive(field, value, unit=""):
    """A finite number > 0."""
    x = finite(field, value, unit)
    if x <= 0:
        raise ProblemError(f"{field} = {_fmt(x, unit)}: must be positive")
    return x


def non_negative(field, value, unit=""):
    """A finite number >= 0."""
    x = finite(field, value, unit)
    if x < 0:
        raise ProblemError(f"{field} = {_fmt(x, unit)}: must be zero or positive")
    return x


def in_range(field, value, lo, hi, unit=""):
    """A finite number in the closed interval [lo, hi]."""
    x = finite(field, value, unit)
    if not lo <= x <= hi:
        raise ProblemError(f"{field} = {_fmt(x, unit)}: must lie in [{lo:g}, {hi:g}]{_in(unit)}")
    return x


def positive_or_inf(field, value, unit=""):
    """A number > 0, +inf allowed (meaning: no limit; also the string "inf" of JSON)."""
    if isinstance(value, str) and value == "inf":
        return math.inf
    if isinstance(value, _NOT_NUMBERS) or not _is_number(value):
        raise ProblemError(f"{field} = {show(value)}: must be a number{_in(unit)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range: no limit in practice
        x = math.inf
    if math.isnan(x) or x <= 0:
        raise ProblemError(f"{field} = {_fmt(x, unit)}: must be positive (or inf for no limit)")
    return x


def one_of(field, value, allowed):
    """A string among ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        raise ProblemError(
            f"{field} = {show(value)}: must be one of {', '.join(map(repr, allowed))}")
    return value


def _in(unit):
    return f" in {unit}" if unit else ""


def _fmt(x, unit):
    return f"{x:g} {unit}".rstrip()



def angle_or_inf(field, value):
    """``value`` as float: an angle in (0, 90] deg, or inf (none); else ProblemError."""
    x = float(positive_or_inf(field, value, "deg"))
    if math.isfinite(x) and x > 90.0:
        raise ProblemError(f"{field} = {x:g} deg: must lie in (0, 90] deg (or inf: none)")
    return x

#: Largest input file read (bytes): real ones are a few kB; this bounds memory and time.
MAX_FILE_SIZE = 1 << 20


#: Kernel pseudo file systems: what looks like a regular file there (``/proc/self/environ``)
#: is the state of a process or of the system, never an input file.
PSEUDO_FILE_SYSTEMS = ("/proc", "/sys", "/dev")


def read_bytes(path, what, expect="file"):
    """The bytes of the input file at ``path``; any failure is a ProblemError naming the file
    as ``"{what} file"`` and never quoting its contents. Only a regular file of at most
    ``MAX_FILE_SIZE`` bytes outside the kernel's pseudo file systems (``/proc``, ``/sys``,
    ``/dev``) is read; a directory, FIFO or device is refused (a FIFO is never waited on).
    ``expect`` names what the file should be, for the fix (``".toml file"``)."""
    limit = f"{MAX_FILE_SIZE / 2**20:g} MiB"
    try:  # O_NONBLOCK: opening a FIFO must not wait for a writer
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except OSError as e:
        raise ProblemError(f"{what} file '{path}' cannot be read ({e.strerror}); check that it "
                           "exists and is readable") from None
    except (TypeError, ValueError) as e:  # a NUL byte in the name
        raise ProblemError(f"{what} file {show(str(path))} cannot be opened ({e})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                    else "not a regular file")
            raise ProblemError(f"{what} file '{path}' is {kind}: give the path of a regular "
                               f"{expect}")
        pseudo = _pseudo_file_system(path)
        if pseudo:
            raise ProblemError(f"{what} file '{path}' is in {pseudo}, the kernel's view of "
                               f"processes and devices, not a regular file: give the path of a "
                               f"regular {expect}")
        with os.fdopen(fd, "rb", closefd=False) as f:
            raw = f.read(MAX_FILE_SIZE + 1)
    except OSError as e:
        raise ProblemError(f"{what} file '{path}' cannot be read ({e.strerror})") from None
    finally:
        os.close(fd)
    if len(raw) > MAX_FILE_SIZE:
        raise ProblemError(f"{what} file '{path}' is larger than the {limit} limit: a {what} "
                           "file is a few kB; check that this is the right file")
    return raw


def _pseudo_file_system(path):
    """The pseudo file system (``"/proc"``...) the resolved ``path`` lies in, or ``""``."""
    real = os.path.realpath(path)
    return next((root for root in PSEUDO_FILE_SYSTEMS
                 if real == root or real.startswith(root + os.sep)), "")


def referenced_file(source, name, field):
    """The path of a file that the input file ``source`` names (``field`` names the key, for
    the errors): relative to the folder of ``source``, as the file's author sees it, whatever
    the working directory. The file is read with :func:`read_bytes`."""
    if not isinstance(name, str) or not name or "\x00" in name:
        raise ProblemError(f"{field} = {show(name)}: give the path of a file, relative to "
                           f"{os.fspath(source)!r}")
    return os.path.join(os.path.dirname(os.fspath(source)), name)


def read_toml(path, what):
    """The TOML file at ``path`` as a dict; any failure is a ProblemError naming the file as
    ``"{what} file"`` (``what``: "problem", "study", ...). Only a regular file of at most
    ``MAX_FILE_SIZE`` bytes of UTF-8 is read (:func:`read_bytes`: a directory, FIFO, device
    or file of ``/proc`` is refused, and a FIFO is never waited on)."""
    raw = read_bytes(path, what, ".toml file")
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise ProblemError(f"{path}: not valid TOML: 'utf-8' codec cannot decode the byte at "
                           f"position {e.start} ({e.reason})") from None
    except tomllib.TOMLDecodeError as e:
        raise ProblemError(f"{path}: not valid TOML: {e}") from None
    except ValueError:  # int() refuses integers beyond 4300 digits
        raise ProblemError(f"{path}: not valid TOML: an integer of more digits than Python reads "
                           f"(4300); no {what} file needs one, check the numbers") from None
    except (RecursionError, MemoryError):
        raise ProblemError(f"{path}: not valid TOML: nested too deeply to parse; a {what} "
                           "file needs only a few levels of tables and arrays") from None
