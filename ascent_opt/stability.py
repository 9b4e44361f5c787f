"""Attitude stability along a flight and the thrust-vector attitude loop (Stengel, Princeton
MAE 342, "Attitude Stability": perturbations are stable if dM/d(alpha_dot) < 0 and
dM/d(alpha) < 0; "thrust-vector feedback control normally required").

The rigid-body pitch dynamics, linearized at one instant of the flight, are

    I_yy alpha'' = M_alpha_dot alpha' + M_alpha alpha + M_delta delta

(:mod:`ascent_opt.models.moments` gives the coefficients and their signs). With the attitude law
delta = K_p alpha + K_d alpha' (a PD law on the gimbal, M_delta = -T l < 0) the closed loop
has the characteristic polynomial

    I_yy s^2 + (T l K_d - M_alpha_dot) s + (T l K_p - M_alpha).

A second-order loop needs no control library: its poles are the roots of that quadratic
and its gust response one CVODES integration.
"""

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

#: Default closed-loop natural frequency (rad/s) and damping ratio of the attitude loop,
#: placed at max q: a rigid-body loop of a large launcher, well below its first bending mode.
NATURAL_FREQUENCY = 2.0
DAMPING_RATIO = 0.7


@dataclass(frozen=True)
class Instant:
    """The pitch-plane coefficients at one instant (SI: N m/rad, N m s/rad, kg m^2)."""

    time: float
    M_alpha: float
    M_alpha_dot: float
    M_delta: float
    inertia: float

    @property
    def divergence_rate(self):
        """sqrt(M_alpha / I_yy) (1/s) where statically unstable, else 0."""
        return math.sqrt(self.M_alpha / self.inertia) if self.M_alpha > 0 else 0.0

    @property
    def time_to_double(self):
        """ln 2 / sqrt(M_alpha / I_yy) (s): the time an unstable open loop takes to double
        an angle-of-attack error; inf where statically stable."""
        rate = self.divergence_rate
        return math.log(2.0) / rate if rate > 0 else math.inf


@dataclass(frozen=True)
class StabilityVerdict:
    """The lecture's two conditions along the flight, where q is above ``min_q``."""

    static: str  # "statically stable" or "statically unstable"
    dynamic: str  # "dynamically damped" or "dynamically undamped"
    min_static_margin: float  # calibers (negative: centre of pressure ahead of the cg)
    min_static_margin_time: float  # s
    worst: Instant  # where M_alpha / I_yy is largest
    min_q: float  # Pa

    def as_dict(self):
        """The verdict as a plain dict (calibers, 1/s, s)."""
        return {"static": self.static, "dynamic": self.dynamic,
                "min_static_margin": self.min_static_margin,
                "min_static_margin_time": self.min_static_margin_time,
                "max_divergence_rate": self.worst.divergence_rate,
                "time_to_double": self.worst.time_to_double,
                "worst_time": self.worst.time}


def verdict(time, q, static_margin, M_alpha, M_alpha_dot, M_delta, inertia, min_q_fraction=0.01):
    """The stability verdict from coefficient series along a flight (numpy arrays, SI; NaN
    where the airframe is not known), judged where q exceeds ``min_q_fraction`` of its
    maximum (at q ~ 0 the airframe is neither stable nor unstable)."""
    q = np.asarray(q)
    min_q = float(min_q_fraction * np.max(q))
    where = np.flatnonzero((q > min_q) & np.isfinite(np.asarray(M_alpha, dtype=float)))
    if not where.size:
        raise ValueError("no dynamic pressure along the flight where the airframe is known: "
                         "nothing to judge")
    ratio = np.asarray(M_alpha)[where] / np.asarray(inertia)[where]
    k = int(where[np.argmax(ratio)])
    sm = np.asarray(static_margin)[where]
    j = int(where[np.argmin(sm)])
    worst = Instant(float(time[k]), float(M_alpha[k]), float(M_alpha_dot[k]), float(M_delta[k]),
                    float(inertia[k]))
    unstable = bool(np.any(np.asarray(M_alpha)[where] > 0))
    undamped = bool(np.any(np.asarray(M_alpha_dot)[where] > 0))
    return StabilityVerdict("statically unstable" if unstable else "statically stable",
                            "dynamically undamped" if undamped else "dynamically damped",
                            float(static_margin[j]), float(time[j]), worst, min_q)


@dataclass(frozen=True)
class AttitudeLoop:
    """PD gains of delta = K_p alpha + K_d alpha' (rad/rad, s)."""

    Kp: float
    Kd: float

    def __post_init__(self):
        from .validation import finite

        for name in ("Kp", "Kd"):
            object.__setattr__(self, name, finite(f"AttitudeLoop.{name}", getattr(self, name),
                                                  "rad/rad" if name == "Kp" else "s"))

    def law(self, fmt=".3f"):
        """The control law as text, e.g. ``delta = 1.234 alpha - 0.040 alpha'`` (gains in
        the format ``fmt``)."""
        sign = "-" if self.Kd < 0 else "+"
        return f"delta = {self.Kp:{fmt}} alpha {sign} {abs(self.Kd):{fmt}} alpha'"

    @classmethod
    def placed(cls, at: Instant, natural_frequency=NATURAL_FREQUENCY, damping=DAMPING_RATIO):
        """The gains that put the closed-loop poles at ``at`` on
        s^2 + 2 zeta w s + w^2 = 0."""
        control = -at.M_delta  # T l > 0
        if not control > 0:
            raise ValueError(f"no control moment at t = {at.time:.1f} s (thrust or gimbal "
                             "arm is zero): the attitude loop cannot be closed")
        w, z, inertia = float(natural_frequency), float(damping), at.inertia
        return cls(Kp=(inertia * w * w + at.M_alpha) / control,
                   Kd=(2.0 * z * w * inertia + at.M_alpha_dot) / control)

    def characteristic(self, at: Instant):
        """Coefficients [a2, a1, a0] of the closed-loop characteristic polynomial at ``at``."""
        return [at.inertia, -at.M_delta * self.Kd - at.M_alpha_dot,
                -at.M_delta * self.Kp - at.M_alpha]

    def poles(self, at: Instant):
        """Closed-loop poles (1/s, complex) at ``at``."""
        return np.roots(self.characteristic(at))

    def gust_response(self, at: Instant, time, gust_alpha):
        """The loop's response to a gust-induced angle of attack ``gust_alpha(t)`` (rad,
        sampled at ``time``, s) with the coefficients frozen at ``at``: the attitude error
        e (rad) and gimbal angle delta (rad) against ``time``, from e = e' = 0.

        The aerodynamic moment acts on the total angle e + alpha_gust; the law feeds back
        the attitude error and its rate (what the vehicle's sensors measure)."""
        time = np.asarray(time, dtype=float)
        t, e, de = ca.SX.sym("t"), ca.SX.sym("e"), ca.SX.sym("de")
        gust = ca.interpolant("gust", "linear", [time.tolist()],
                              np.asarray(gust_alpha, dtype=float).tolist())
        delta = self.Kp * e + self.Kd * de
        dde = (at.M_alpha_dot * de + at.M_alpha * (e + gust(t)) + at.M_delta * delta) / at.inertia
        ode = {"t": t, "x": ca.vertcat(e, de), "ode": ca.vertcat(de, dde)}
        # steps no longer than the grid's, so a short gust in calm air is not stepped over
        opts = {"abstol": 1e-12, "reltol": 1e-10, "max_num_steps": 100000,
                "max_step_size": float(np.min(np.diff(time)))}
        sim = ca.integrator("gust", "cvodes", ode, float(time[0]), time[1:].tolist(), opts)
        xs = np.hstack([np.zeros((2, 1)), np.asarray(sim(x0=[0.0, 0.0])["xf"])])
        return xs[0], self.Kp * xs[0] + self.Kd * xs[1]
