"""Input checks shared by the problem dataclasses: each error names field, value and fix."""

import math
import numbers
import reprlib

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
    for r in sequence(field, value, f"{unit_names} rows"):
        if not _is_row(r) or len(r) != columns:
            raise ProblemError(f"{field} = {show(value)}: rows must be {unit_names} "
                               f"({columns} numbers); {show(r)} is not")
        rows.append(tuple(finite(field, v) for v in (r.tolist() if hasattr(r, "tolist") else r)))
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
