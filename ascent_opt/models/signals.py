"""Names, units and labels of every state, control, parameter and output, and the units
each is shown in at the user surfaces.

Inside, every number is SI with angles in radians (the model's :class:`Signal` tables say
which unit). Every surface (JSON, CSV, text tables, plots) shows it through one function,
:func:`surface_unit`: angles in degrees and load factors in g0, as the problem files write
them, and, for people reading text and plots, km and kPa.
"""

import math
from dataclasses import dataclass

import numpy as np

#: The unit of every quantity with a physical dimension in a nondimensional problem.
NONDIMENSIONAL = "nondimensional"
#: An Earth whose radius (m) is below this is nondimensional: no real planet is smaller
#: than 1 km, so a radius like 1 (the COPS Goddard rocket: R = mu = g0 = 1) is a unit.
NONDIMENSIONAL_RADIUS = 1000.0

_DEG = 180.0 / math.pi
#: SI (radian) units -> the problem's units: angles in degrees (exact, for JSON and CSV).
_PROBLEM_UNITS = {
    "rad": ("deg", _DEG),
    "Pa rad": ("Pa deg", _DEG),
    "1/rad": ("1/deg", 1.0 / _DEG),
    "rad/s": ("deg/s", _DEG),
}
#: Readable prefixes for text tables and plots (applied after the problem's units).
_DISPLAY_UNITS = {"m": ("km", 1e-3), "Pa": ("kPa", 1e-3), "Pa deg": ("kPa deg", 1e-3)}
#: Units a nondimensional problem keeps: angles, load factors and pure numbers.
_PURE = {"", "-", "g0", "deg", "1/deg", "deg/s", "%"}


@dataclass(frozen=True)
class Signal:
    """A named quantity: ``name`` used in code, ``unit`` (SI), ``label`` for plots."""

    name: str
    unit: str
    label: str


def table(*rows):
    """Tuple of Signals from ``(name, unit, label)`` rows."""
    return tuple(Signal(*r) for r in rows)


def names(signals):
    """The names of a tuple of Signals, in order."""
    return tuple(s.name for s in signals)


def surface_unit(name, unit, *, display=False, nondimensional=False, values=None):
    """``(surface unit, factor)`` of the quantity ``name`` held in ``unit``: the value shown
    at a user surface is the held value times ``factor``.

    The one rule for every surface (JSON, CSV, text tables, plots):

    * angles in degrees: ``rad`` -> ``deg``, ``Pa rad`` -> ``Pa deg`` (q alpha),
      ``1/rad`` -> ``1/deg``;
    * load factors (``"-"`` for a name containing ``load_factor``) in ``g0``;
    * every other SI unit as it is. These are the problem's units, as its TOML file
      writes them, and the units of the JSON documents and CSV files;
    * ``display=True`` (text tables, plots) also shows ``m`` as ``km``, ``Pa`` as ``kPa``
      and, when ``values`` reach 10 t, ``kg`` as ``t``;
    * ``nondimensional=True`` (see :func:`nondimensional`): a quantity with a physical
      dimension is a plain number in the problem's own scale, unit ``"nondimensional"``,
      never scaled to km or kPa (angles stay in degrees, load factors in g0).

    A surface unit maps to itself with factor 1, so a document written in surface units
    can be formatted again from its own ``units``.
    """
    unit = unit or ""
    if unit.startswith(NONDIMENSIONAL):
        return unit, 1.0
    unit, factor = _PROBLEM_UNITS.get(unit, (unit, 1.0))
    if unit == "-" and "load_factor" in name:
        unit = "g0"
    if nondimensional and unit not in _PURE:
        return (f"{NONDIMENSIONAL} deg" if "deg" in unit else NONDIMENSIONAL), factor
    if display:
        shown, scale = _DISPLAY_UNITS.get(unit, (unit, 1.0))
        if unit == "kg" and values is not None and _peak(values) >= 1e4:
            shown, scale = "t", 1e-3
        return shown, factor * scale
    return unit, factor


def nondimensional(problem):
    """Whether a problem (or its Earth) is nondimensional: its Earth radius is below
    :data:`NONDIMENSIONAL_RADIUS` (1000 m; no real planet is smaller than 1 km). Then its
    lengths, speeds, times and masses are plain numbers (``goddard_cops``: R = mu = g0 = 1).
    """
    earth = getattr(problem, "earth", problem)
    radius = getattr(earth, "radius", None)
    return radius is not None and float(radius) < NONDIMENSIONAL_RADIUS


def unit_text(unit):
    """A unit after a number in text: ``"km"``, ``"(nondimensional)"``, ``""``."""
    if unit.startswith(NONDIMENSIONAL):
        return f"({unit})"
    return "" if unit == "-" else unit


def _peak(values):
    """Largest finite magnitude in ``values`` (0 when there is none)."""
    a = np.abs(np.asarray(values, dtype=float)).ravel()
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else 0.0
