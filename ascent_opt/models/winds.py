"""Design and measured wind profiles as data, turned into the ``(altitude m, east m/s, north
m/s)`` rows of ``Atmosphere(wind=...)``.

Launch vehicles are designed to fly through 95th to 99th percentile winds and wind shears,
and the jet stream peaks at 10-15 km [1]_. `DesignWind` is such a synthetic jet-stream
profile with an embedded discrete gust, blowing in one direction relative to the launch
azimuth; `design_cases` gives its four standard load cases; `MeasuredWind` holds any tabulated
profile; `load_wind_cases` reads both from a TOML file.

References
----------
.. [1] R. F. Stengel, Space System Design (MAE 342) lecture notes, Princeton University:
   design profiles assume 95th-99th percentile worst winds and wind shear; jet-stream
   magnitude typically peaks at 10-15 km altitude.
.. [2] D. L. Johnson (ed.), *Terrestrial Environment (Climatic) Criteria Guidelines for Use in
   Aerospace Vehicle Development, 2008 Revision*, NASA/TM-2008-215633 (supersedes
   NASA-HDBK-1001 and TM X-64757), section 2, winds aloft: synthetic scalar wind profiles
   (build-up to a peak at a limiting shear, back-off above it) with an embedded discrete gust.
.. [3] F. B. Leahy, "Discrete Gust Model for Launch Vehicle Assessments", NASA Marshall Space
   Flight Center, 12th AMS Conference on Aviation, Range and Aerospace Meteorology, 2008: the
   classical discrete gust of the Apollo and Space Shuttle programs, 9 m/s with wavelengths
   from 60 to 300 m, and the "1-cosine" discrete gust shape of the military specification.
"""

import csv
import io
import math
import os
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from ..validation import (
    ProblemError,
    finite,
    non_negative,
    one_of,
    plain_numbers,
    positive,
    read_toml,
    show,
    table_rows,
    text,
)

__all__ = ["DIRECTIONS", "DesignWind", "MeasuredWind", "design_cases", "load_wind_cases"]

#: Directions a design wind can blow in, relative to the launch azimuth.
DIRECTIONS = ("head", "tail", "cross_left", "cross_right")
_OFFSET = {"head": 180.0, "tail": 0.0, "cross_left": -90.0, "cross_right": 90.0}  # [deg]
_MAX_ROWS = 150
_SPACING = 250.0  # row spacing of `DesignWind.rows` while top <= 30 km [m]
#: The fastest wind a profile may hold [m/s]: above any jet stream measured (about 110).
MAX_WIND_SPEED = 200.0


def _wind_rows(field, table):
    rows = table_rows(field, table, 3, "[altitude m, east m/s, north m/s]")
    heights = [r[0] for r in rows]
    if len(rows) < 2:
        raise ProblemError(f"{field} = {show(table)}: give at least 2 rows")
    if any(b <= a for a, b in zip(heights, heights[1:], strict=False)):
        raise ProblemError(f"{field} altitudes {show(heights)} must increase strictly")
    return rows


@dataclass(frozen=True)
class DesignWind:
    """Synthetic design (jet-stream) wind: scalar speed against altitude, blowing in one
    direction relative to the launch azimuth, with built-in shear and an embedded discrete
    1-cosine gust.

    Below the peak the speed builds up as ``s0 + (sp - s0) (h / hp)^n`` and above it backs off
    as ``s0 + (sp - s0) ((top - h) / (top - hp))^k``; ``n`` and ``k`` are set so that both
    slopes at the peak are exactly ``shear``, the steepest slope of the profile. At ``top``
    the wind is back to the surface speed, held above (as `Atmosphere` holds its last row).
    The gust ``A/2 (1 - cos(2 pi (h - h0) / d))`` on ``[h0, h0 + d]`` adds to the speed.

    The shape follows the synthetic scalar profiles of the NASA criteria [2]_ (a build-up to
    the peak limited by a shear, a back-off above, an embedded discrete gust), but their
    tables were not consulted here. Taken from sources: the 9 m/s gust and its 60-300 m
    length range, and the 1-cosine shape [3]_; the 95th-99th percentile statistics and the
    10-15 km peak altitude [1]_ (12 km, the middle). Representative choices, not taken from a
    table: the 75 m/s peak (of the order of the 95th-percentile jet-stream speeds over the
    Kennedy Space Center), the 10 m/s surface speed, the 0.025 1/s shear, the 300 m gust
    (the longest of [3]_), the 30 km top and the power-law shapes.

    Parameters
    ----------
    name : str
        ``""`` derives one, e.g. ``"95 % jet stream, head wind"``.
    peak_speed : float
        Scalar wind speed at the peak [m/s], >= ``surface_speed``.
    peak_altitude : float
        Altitude of the peak [m], > 0 and below ``top``.
    percentile : float
        In (0, 100): a label of the statistic the peak represents (it changes no number: give
        the matching ``peak_speed``).
    surface_speed : float
        Speed at the ground [m/s], >= 0; also the speed at and above ``top``.
    shear : float
        Build-up (and back-off) shear just at the peak [1/s], the steepest slope of the
        steady profile; at least ``(peak_speed - surface_speed) / peak_altitude`` and
        ``(peak_speed - surface_speed) / (top - peak_altitude)``, so both are reachable.
    gust_amplitude : float
        ``A`` [m/s], >= 0; 9 m/s [3]_.
    gust_thickness : float
        ``d``, the full length of the 1-cosine gust [m], > 0.
    gust_altitude : float or None
        ``h0``, where the gust starts [m]; None puts it just below the peak, ending at
        ``peak_altitude`` (``h0 = peak_altitude - gust_thickness``). The gust must lie in
        [0, top].
    direction : {"head", "tail", "cross_left", "cross_right"}
        Relative to the launch azimuth: a head wind blows against the flight, a cross_left
        wind toward the left of it.
    top : float
        Altitude where the profile ends [m]; the speed there (``surface_speed``) is held above.
    """

    name: str = ""
    peak_speed: float = 75.0
    peak_altitude: float = 12000.0
    percentile: float = 95.0
    surface_speed: float = 10.0
    shear: float = 0.025
    gust_amplitude: float = 9.0
    gust_thickness: float = 300.0
    gust_altitude: float | None = None
    direction: str = "head"
    top: float = 30000.0

    def __post_init__(self):
        text("wind.name", self.name)
        peak = non_negative("wind.peak_speed", self.peak_speed, "m/s")
        surface = non_negative("wind.surface_speed", self.surface_speed, "m/s")
        hp = positive("wind.peak_altitude", self.peak_altitude, "m")
        percentile = finite("wind.percentile", self.percentile, "%")
        shear = positive("wind.shear", self.shear, "1/s")
        non_negative("wind.gust_amplitude", self.gust_amplitude, "m/s")
        d = positive("wind.gust_thickness", self.gust_thickness, "m")
        top = positive("wind.top", self.top, "m")
        one_of("wind.direction", self.direction, DIRECTIONS)
        if not 0.0 < percentile < 100.0:
            raise ProblemError(f"wind.percentile = {percentile:g}: must lie strictly between "
                               "0 and 100")
        if peak < surface:
            raise ProblemError(f"wind.peak_speed = {peak:g} m/s: must be at least "
                               f"surface_speed = {surface:g} m/s")
        if peak + self.gust_amplitude > MAX_WIND_SPEED:
            raise ProblemError(f"wind.peak_speed = {peak:g} m/s with gust_amplitude = "
                               f"{self.gust_amplitude:g} m/s: above {MAX_WIND_SPEED:g} m/s, "
                               "faster than any jet stream measured")
        if hp >= top:
            raise ProblemError(f"wind.peak_altitude = {hp:g} m: must lie below top = {top:g} m;"
                               " lower the peak or raise top")
        rise = peak - surface
        if shear * hp < rise:
            raise ProblemError(
                f"wind.shear = {shear:g} 1/s: cannot build up from {surface:g} to {peak:g} m/s "
                f"within peak_altitude = {hp:g} m (needs at least {rise / hp:.3g} 1/s)")
        if shear * (top - hp) < rise:
            raise ProblemError(
                f"wind.top = {top:g} m: too close above the peak for the wind to back off at "
                f"shear = {shear:g} 1/s (needs top >= {hp + rise / shear:g} m)")
        if self.gust_altitude is not None:
            finite("wind.gust_altitude", self.gust_altitude, "m")
        h0 = self.gust_start
        if h0 < 0.0 or h0 + d > top:
            how = "" if self.gust_altitude is not None else " (peak_altitude - gust_thickness)"
            raise ProblemError(f"wind.gust_altitude = {h0:g} m{how}: the gust [{h0:g}, "
                               f"{h0 + d:g}] m must lie inside [0, top = {top:g}] m")
        plain_numbers(self, [f.name for f in fields(self) if f.name not in ("name", "direction")])
        if not self.name:
            object.__setattr__(self, "name", self._default_name())

    def _default_name(self):
        steady = ", steady" if self.gust_amplitude == 0 else ""
        return (f"{float(self.percentile):g} % jet stream, "
                f"{self.direction.replace('_', ' ')} wind{steady}")

    @property
    def gust_start(self):
        """``h0`` [m], where the gust starts (``gust_altitude`` or its default)."""
        if self.gust_altitude is None:
            return float(self.peak_altitude) - float(self.gust_thickness)
        return float(self.gust_altitude)

    def gust_only(self, h):
        """The gust's contribution alone [m/s] at altitudes h [m] (0 outside the gust)."""
        x = (np.asarray(h, dtype=float) - self.gust_start) / self.gust_thickness
        g = np.where((x >= 0) & (x <= 1), 0.5 * self.gust_amplitude * (1 - np.cos(2 * np.pi * x)),
                     0.0)
        return g if np.ndim(h) else float(g)

    def speed(self, h):
        """Scalar wind speed [m/s] at altitudes h [m] (float or array), gust included;
        ``surface_speed`` below the ground and at or above ``top``."""
        z = np.asarray(h, dtype=float)
        rise = self.peak_speed - self.surface_speed
        hp, top = self.peak_altitude, self.top
        n, k = (self.shear * hp / rise, self.shear * (top - hp) / rise) if rise else (1, 1)
        below = np.clip(z / hp, 0.0, 1.0) ** n
        above = np.clip((top - z) / (top - hp), 0.0, 1.0) ** k
        s = self.surface_speed + rise * np.where(z <= hp, below, above) + self.gust_only(z)
        return s if np.ndim(h) else float(s)

    def steady(self):
        """The same profile without its gust (the "steady winds" of a thrust-vector budget)."""
        name = "" if self.name == self._default_name() else f"{self.name} (steady)"
        return replace(self, gust_amplitude=0.0, name=name)

    def blowing_toward(self, azimuth):
        """Direction the wind blows toward [deg from North, 0-360] for a launch azimuth [deg]."""
        azimuth = finite("azimuth", azimuth, "deg")
        return (azimuth + _OFFSET[self.direction]) % 360.0

    def rows(self, azimuth):
        """``((h, east, north), ...)`` [m, m/s, m/s] for ``Atmosphere(wind=...)``.

        Rows every 250 m (every top / 120 if top > 30 km), at the peak, and every ``d / 16``
        (at most that spacing) across the gust: about 140 rows at most, from 0 m to ``top``;
        where the build-up to the peak takes less than four spacings (a steep ``shear``),
        97 more rows across six build-up lengths either side of the peak, so the rows flown
        hold the shear the profile has.
        """
        theta = math.radians(self.blowing_toward(azimuth))
        top, d, h0 = self.top, self.gust_thickness, self.gust_start
        spacing = max(_SPACING, top / 120.0)
        special = [0.0, self.peak_altitude, top]
        rise = self.peak_speed - self.surface_speed
        if rise > 0 and rise / self.shear < 4.0 * spacing:  # a build-up sharper than the rows
            band = 6.0 * rise / self.shear
            special += list(np.clip(np.linspace(self.peak_altitude - band,
                                                self.peak_altitude + band, 97), 0.0, top))
        if self.gust_amplitude > 0:
            step = min(d / 16.0, spacing)
            special += list(np.linspace(h0, h0 + d, math.ceil(d / step) + 1))
        gap = min(d / 16.0, spacing / 4.0)
        grid = np.linspace(0.0, top, math.ceil(top / spacing) + 1)
        near = np.min(np.abs(grid[:, None] - np.array(special)[None, :]), axis=1) < gap
        inside = (grid > h0) & (grid < h0 + d) & (self.gust_amplitude > 0)
        h = np.unique(np.concatenate([grid[~near & ~inside], special]))
        h = h[np.concatenate([[True], np.diff(h) > 1e-6])]
        s = self.speed(h)
        return tuple((float(a), float(v * math.sin(theta)), float(v * math.cos(theta)))
                     for a, v in zip(h, s, strict=True))


@dataclass(frozen=True)
class MeasuredWind:
    """A measured (or any tabulated) wind profile.

    Parameters
    ----------
    name : str
        Label of the profile.
    table : tuple of (altitude m, east m/s, north m/s)
        At least 2 rows, strictly increasing finite altitudes: the direction the wind blows
        toward, relative to the rotating surface, as in ``Atmosphere(wind=...)``.
    """

    name: str
    table: tuple

    def __post_init__(self):
        text("wind.name", self.name)
        object.__setattr__(self, "table", _wind_rows("wind.table", self.table))
        for h, east, north in self.table:
            if math.hypot(east, north) > MAX_WIND_SPEED:
                raise ProblemError(f"wind.table row at {h:g} m: {math.hypot(east, north):g} m/s, "
                                   f"above {MAX_WIND_SPEED:g} m/s, faster than any jet stream "
                                   "measured")

    def speed(self, h):
        """``|wind|`` [m/s] at altitudes h [m]: east and north interpolated linearly (held
        beyond the rows), then the norm."""
        alt, east, north = (np.array(c) for c in zip(*self.table, strict=True))
        s = np.hypot(np.interp(h, alt, east), np.interp(h, alt, north))
        return s if np.ndim(h) else float(s)

    def rows(self, azimuth=None):
        """The table (the azimuth is ignored: the rows are already east and north)."""
        return self.table


def design_cases(**design_fields) -> tuple["DesignWind", ...]:
    """The four standard load cases, head, tail, cross_left and cross_right, each a
    `DesignWind` with the given fields (e.g. ``peak_speed=95.0, percentile=99``); a
    ``name`` is followed by each case's direction."""
    allowed = [f.name for f in fields(DesignWind) if f.name != "direction"]
    for key in design_fields:
        if key not in allowed:
            raise ProblemError(f"design_cases: unknown field {show(key)} (each case sets its "
                               f"own direction); allowed: {', '.join(allowed)}")
    name = design_fields.pop("name", "")
    return tuple(DesignWind(**design_fields, direction=d,
                            name=f"{name}, {d.replace('_', ' ')} wind" if name else "")
                 for d in DIRECTIONS)


def _csv_table(file, where):
    """The rows of a wind profile CSV file; ProblemError naming the file for one that is
    missing, not a regular file, unreadable, not UTF-8 text or not a CSV table."""
    columns = ("altitude_m", "east_m_s", "north_m_s")
    if file.is_dir():
        raise ProblemError(f"{where}: file = {show(str(file))} is a directory, not a CSV file")
    if not file.exists():
        raise ProblemError(f"{where}: file = {show(str(file))} does not exist")
    if not file.is_file():
        raise ProblemError(f"{where}: file = {show(str(file))} is not a regular file (a "
                           "device or FIFO); give a CSV file")
    try:
        text = file.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ProblemError(f"{where}: {file.name} is not UTF-8 text (byte "
                           f"0x{e.object[e.start]:02x} at offset {e.start}); give a CSV "
                           "file") from None
    except OSError as e:
        raise ProblemError(f"{where}: file = {show(str(file))} cannot be read "
                           f"({e.strerror})") from None
    try:
        return _csv_rows(csv.DictReader(io.StringIO(text, newline="")), columns, file, where)
    except csv.Error as e:
        raise ProblemError(f"{where}: {file.name} is not a CSV table ({e})") from None


def _csv_rows(reader, columns, file, where):
    """The ``columns`` of every row of ``reader`` (a DictReader of ``file``), as numbers."""
    header = [c.strip() for c in reader.fieldnames or []]
    if sorted(header) != sorted(columns):
        raise ProblemError(f"{where}: {file.name} has columns {show(header)}; the header "
                           f"row must name {', '.join(columns)}")
    reader.fieldnames = header
    rows = []
    for row in reader:
        line = f"{where}: {file.name} line {reader.line_num}"
        if None in row:  # cells beyond the header's three
            raise ProblemError(f"{line}: {3 + len(row[None])} cells under a header of 3")
        rows.append(tuple(_number(f"{line} {c}", row[c]) for c in columns))
    return tuple(rows)


def _number(field, cell):
    try:
        return finite(field, float(cell))
    except (TypeError, ValueError):
        raise ProblemError(f"{field} = {show(cell)}: must be a number") from None


def _case(table, i, path):
    where = f"{path}: [[case]] #{i}"
    if not isinstance(table, dict):
        raise ProblemError(f"{where} must be a table, got {show(table)}")
    case = dict(table)
    kind = one_of(f"{where} kind", case.pop("kind", "design"), ("design", "table"))
    if "name" in case:
        where += f" {show(case['name'])}"
    allowed = ["name", "rows", "file"] if kind == "table" else [f.name for f in
                                                                 fields(DesignWind)]
    unknown = [k for k in case if k not in allowed]
    if unknown:
        raise ProblemError(f"{where}: unknown key {show(unknown[0])} for kind = {kind!r}; "
                           f"allowed keys: kind, {', '.join(allowed)}")
    try:
        if kind == "design":
            return DesignWind(**case)
        if ("rows" in case) == ("file" in case):
            raise ProblemError("give either rows = [[h, east, north], ...] or file = "
                               "\"profile.csv\", not both or neither")
        rows = case["rows"] if "rows" in case else _csv_table(
            path.parent / text("file", case["file"]), where)
        return MeasuredWind(name=case.get("name", f"case {i}"), table=rows)
    except ProblemError as e:
        message = str(e)
        raise ProblemError(message if message.startswith(where) else f"{where}: {message}") \
            from None


def load_wind_cases(path: str | os.PathLike) -> tuple:
    """Wind cases from a TOML file of ``[[case]]`` tables.

    Each case is ``kind = "design"`` (the default) with `DesignWind` fields as keys, or
    ``kind = "table"`` with a ``name`` and either ``rows = [[h, east, north], ...]`` or
    ``file = "profile.csv"``: a CSV file, relative to the TOML file, with a header row naming
    the columns altitude_m, east_m_s, north_m_s. Returns a tuple of `DesignWind` and
    `MeasuredWind`; any error raises ProblemError naming the file, the case and the field.
    """
    path = Path(path)
    data = read_toml(path, "wind-case")
    unknown = [k for k in data if k != "case"]
    if unknown:
        raise ProblemError(f"{path}: unknown key {show(unknown[0])}; give [[case]] tables only")
    cases = data.get("case")
    if not isinstance(cases, list) or not cases:
        raise ProblemError(f"{path}: no [[case]] tables; give at least one")
    return tuple(_case(table, i + 1, path) for i, table in enumerate(cases))
