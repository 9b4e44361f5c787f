"""The path limits, listed once: what the NLP constrains at its points, what the re-flight
check measures between nodes, what summaries, JSON documents and plots report.

Each entry ties a field of :class:`ascent_opt.problem.Limits` (SI) to the model output it
bounds. Adding a path limit is one row here and one field in ``Limits``.
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathLimit:
    """One path limit: ``output <= limit`` (``|output| <= limit`` when two-sided)."""

    field: str  # attribute of Limits, SI
    output: str  # model output it bounds
    symbol: str  # name in messages
    short: str  # name on plots
    unit: str  # display unit
    per_unit: float  # SI value of one display unit
    two_sided: bool = False
    steered_only: bool = False  # enforced by the NLP only where it steers

    def value(self, limits) -> float:
        """The limit in SI (inf: none)."""
        return float(getattr(limits, self.field))

    def excess(self, series, limits):
        """Relative excess ``|output| / limit - 1`` of a series (negative: within)."""
        x = np.abs(series) if self.two_sided else np.asarray(series)
        return x / self.value(limits) - 1.0

    def amount(self, value_si):
        """An SI amount in the display unit, as text (``"12.8 kPa"``)."""
        return f"{value_si / self.per_unit:.3g} {self.unit}".strip()

    @property
    def label(self):
        """Constraint name in diagnoses: ``"q exceeds max_dynamic_pressure"``."""
        return f"{self.symbol} exceeds {self.field}"


PATH_LIMITS = (
    PathLimit("max_dynamic_pressure", "dynamic_pressure", "q", "q_max", "kPa", 1e3),
    PathLimit("max_load_factor", "load_factor", "load factor", "n_max", "g0", 1.0),
    PathLimit("max_axial_load_factor", "load_factor_axial", "axial load factor",
              "axial n_max", "g0", 1.0),
    PathLimit("max_q_alpha", "q_alpha", "q alpha", "(q alpha)_max", "Pa rad", 1.0,
              two_sided=True, steered_only=True),
)


def active(limits):
    """The path limits with a finite value in ``limits``."""
    return tuple(pl for pl in PATH_LIMITS if math.isfinite(pl.value(limits)))


def by_field(name):
    """The path limit of a ``Limits`` field."""
    for pl in PATH_LIMITS:
        if pl.field == name:
            return pl
    raise KeyError(name)


def peaks(limits, flight):
    """Each path limit in force against a flown Trajectory: ``{field: {"limit", "peak",
    "time", "excess"}}`` in SI (excess relative: +0.012 is 1.2 % over)."""
    out = {}
    for pl in active(limits):
        x = np.abs(flight[pl.output]) if pl.two_sided else np.asarray(flight[pl.output])
        k = int(np.argmax(x))
        value = pl.value(limits)
        out[pl.field] = {"limit": value, "peak": float(x[k]), "time": float(flight.time[k]),
                         "excess": float(x[k] / value - 1.0)}
    return out
