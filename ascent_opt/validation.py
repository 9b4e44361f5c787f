"""Input checks shared by the problem dataclasses: each error names field, value and fix."""

import math


class ProblemError(ValueError):
    """A problem definition is invalid; the message names the field, its value and the fix."""


def finite(field, value, unit=""):
    """Return ``value`` as float, or raise ProblemError if it is not a finite number."""
    if isinstance(value, (bool, str)) or not _is_number(value):
        raise ProblemError(f"{field} = {value!r}: must be a number{_in(unit)}")
    x = float(value)
    if not math.isfinite(x):
        raise ProblemError(f"{field} = {value!r}: must be a finite number{_in(unit)}")
    return x


def _is_number(value):
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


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
    if value == "inf":
        return math.inf
    if isinstance(value, (bool, str)) or not _is_number(value):
        raise ProblemError(f"{field} = {value!r}: must be a number{_in(unit)}")
    x = float(value)
    if math.isnan(x) or x <= 0:
        raise ProblemError(f"{field} = {_fmt(x, unit)}: must be positive (or inf for no limit)")
    return x


def one_of(field, value, allowed):
    """A string among ``allowed``."""
    if value not in allowed:
        raise ProblemError(f"{field} = {value!r}: must be one of {', '.join(map(repr, allowed))}")
    return value


def _in(unit):
    return f" in {unit}" if unit else ""


def _fmt(x, unit):
    return f"{x:g} {unit}".rstrip()
