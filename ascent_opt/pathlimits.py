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

    field: str  # attribute of Limits
    output: str  # model output it bounds (SI)
    symbol: str  # name in messages
    short: str  # name on plots
    unit: str  # display unit
    per_unit: float  # SI value of one display unit
    two_sided: bool = False
    steered_only: bool = False  # enforced by the NLP only where it steers
    nlp_row: bool = True  # a path constraint of the NLP (else a bound on its controls)
    field_unit: float = 1.0  # SI value of one unit of the Limits field (deg for angles)
    needs_airflow: bool = False  # undefined at rest in the air: checked where moving
    output_of: object = None  # SI limit -> the output's measure of it (math.sin for angles
    #                           whose sine is the output), None: the same
    output_rate: object = None  # d output_of / d SI limit (None: 1)
    si_of: object = None  # the inverse: output -> SI (for amounts in messages)
    limit_unit: str = ""  # unit of the Limits field as problem files give it

    def value_rate(self, limits) -> float:
        """d value / d field: the output's measure per unit of the Limits field."""
        v = float(getattr(limits, self.field)) * self.field_unit
        return self.field_unit * (self.output_rate(v) if self.output_rate is not None else 1.0)

    def value(self, limits) -> float:
        """The limit in the output's measure (SI; inf: none)."""
        v = float(getattr(limits, self.field)) * self.field_unit
        return self.output_of(v) if self.output_of is not None and math.isfinite(v) else v

    def excess(self, flight, limits):
        """Relative excess ``|output| / limit - 1`` along a flown Trajectory (negative:
        within; -inf where the output is undefined)."""
        x = np.asarray(flight[self.output])
        x = np.abs(x) if self.two_sided else x
        out = x / max(self.value(limits), 1e-12) - 1.0  # a zero limit: any excess is large
        if self.needs_airflow:
            out = np.where(np.asarray(flight["air_speed"]) > MOVING, out, -np.inf)
        return out

    def amount(self, value_si):
        """An amount of the output in the display unit, as text (``"12.8 kPa"``)."""
        if self.si_of is not None:
            value_si = self.si_of(value_si)
        return f"{value_si / self.per_unit:.3g} {self.unit}".strip()

    @property
    def label(self):
        """Constraint name in diagnoses: ``"q exceeds max_dynamic_pressure"``."""
        return f"{self.symbol} exceeds {self.field}"


#: Air speed (m/s) above which an angle of attack is defined.
MOVING = 1.0

PATH_LIMITS = (
    PathLimit("max_dynamic_pressure", "dynamic_pressure", "q", "q_max", "kPa", 1e3,
              limit_unit="Pa"),
    PathLimit("max_load_factor", "load_factor", "load factor", "n_max", "g0", 1.0,
              limit_unit="g0"),
    PathLimit("max_axial_load_factor", "load_factor_axial", "axial load factor",
              "axial n_max", "g0", 1.0, limit_unit="g0"),
    # the industry's load indicator, in Pa deg as problem files and outputs give it
    PathLimit("max_q_alpha", "q_alpha", "q alpha", "(q alpha)_max", "Pa deg", math.pi / 180,
              two_sided=True, steered_only=True, field_unit=math.pi / 180, limit_unit="Pa deg"),
    # flat model: the optimizer's steering control is alpha, bounded by this limit;
    # round model: the re-flight check only (alpha is undefined at rest on the pad)
    PathLimit("max_angle_of_attack", "alpha", "angle of attack", "alpha_max", "deg",
              math.pi / 180, two_sided=True, steered_only=True, nlp_row=False,
              field_unit=math.pi / 180, needs_airflow=True, limit_unit="deg"),
    # the trim gimbal angle of the airframe data (ascent_opt.models.moments): the output is
    # its sine, M_alpha alpha / (T l), smooth and finite where asin would not be
    PathLimit("max_gimbal_angle", "trim_ratio", "trim gimbal angle", "delta_max", "deg",
              math.pi / 180, two_sided=True, steered_only=True, field_unit=math.pi / 180,
              output_of=math.sin, output_rate=math.cos,
              si_of=lambda r: math.asin(min(abs(r), 1.0)), limit_unit="deg"),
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
    "time", "excess"}}`` in SI (excess relative: +0.012 is 1.2 % over). A limit whose
    output is undefined all along the flight (an angle of attack that never moves through
    the air faster than :data:`MOVING`) does not apply and is left out."""
    out = {}
    for pl in active(limits):
        excess = pl.excess(flight, limits)
        if not np.isfinite(excess).any():
            continue
        k = int(np.argmax(excess))
        value = pl.value(limits)
        out[pl.field] = {"limit": value, "peak": float(value * (1.0 + excess[k])),
                         "time": float(flight.time[k]), "excess": float(excess[k])}
    return out
