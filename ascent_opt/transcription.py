"""Direct-collocation transcriptions of one phase: how, not what.

A transcription lays out state and control nodes on a phase of normalized time
tau in [0, 1] and turns ``x' = f(x, u)`` into defect constraints. Both kinds
here collocate the same model Function and share one interface, so a solve
call takes either as an argument:

* :class:`Trapezoidal`: the trapezoidal rule on N equal intervals, states and
  controls at the N+1 mesh points (as in the COPS models); second order.
* :class:`HermiteSimpson`: separated Hermite-Simpson on N equal intervals
  (Betts 2010, sec. 4.6.6); states and controls at mesh points and midpoints;
  fourth order.
* :class:`Radau`: multi-segment Legendre-Gauss-Radau pseudospectral (flipped
  Radau IIA points, Garg et al. 2010): S equal segments of degree d; order 2d-1
  at segment ends.
"""

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Discretization:
    """What a transcription produces for one phase (physical units).

    ``points_x`` / ``points_u`` are the states and controls at the points where
    the dynamics are evaluated (path constraints are enforced there too), at
    normalized times ``points_tau``; ``weights`` integrate a rate sampled at
    those points over the phase: ``integral = T * weights @ rate``.
    """

    defects: object  # nx x n_defects, in state units
    points_x: object
    points_u: object
    points_tau: np.ndarray
    weights: np.ndarray
    rates: object  # f evaluated at the points (model.f outputs, dict)


class Trapezoidal:
    """Trapezoidal collocation on ``intervals`` equal intervals (second order)."""

    name = "trapezoidal"

    def __init__(self, intervals=100):
        if int(intervals) < 1:
            raise ValueError(f"Trapezoidal(intervals={intervals}): need at least 1 interval")
        self.intervals = int(intervals)

    def __repr__(self):
        return f"Trapezoidal(intervals={self.intervals})"

    @cached_property
    def state_tau(self):
        """Normalized times of the mesh points."""
        return np.linspace(0.0, 1.0, self.intervals + 1)

    @property
    def control_tau(self):
        """Controls share the mesh points."""
        return self.state_tau

    @property
    def points_tau(self):
        """Where dynamics and path limits are evaluated: the mesh points."""
        return self.state_tau

    def discretize(self, X, U, duration, evaluate):
        """Defects ``x_k+1 - x_k - h/2 (f_k + f_k+1)``."""
        n = self.intervals
        res = evaluate(X, U)
        f = res["xdot"]
        defects = X[:, 1:] - X[:, :-1] - duration / (2 * n) * (f[:, :-1] + f[:, 1:])
        w = np.full(n + 1, 1.0 / n)
        w[[0, -1]] = 0.5 / n
        return Discretization(defects, X, U, self.state_tau, w, res)

    def interpolate_controls(self, tau, U):
        """Controls at ``tau``, linear between mesh points (what the rule integrates)."""
        return _interpolate_linear(self.control_tau, U, tau)


class HermiteSimpson:
    """Separated Hermite-Simpson collocation on ``intervals`` equal intervals.

    States live at the mesh points and interval midpoints (2N+1 nodes); controls
    at the mesh points, linear in between (the midpoint control is the mean of
    its neighbours, so controls cannot chatter node to node and a re-flight with
    linear controls integrates what Simpson's rule integrated). Per interval the
    Hermite condition ``x_c = (x_k + x_k+1)/2 + h/8 (f_k - f_k+1)`` and Simpson's
    rule ``x_k+1 - x_k = h/6 (f_k + 4 f_c + f_k+1)`` are the defects (Betts 2010,
    sec. 4.6.6); every dynamics evaluation is on decision variables, which keeps
    the derivatives sparse and cheap to build.
    """

    name = "hs"

    def __init__(self, intervals=100):
        if int(intervals) < 1:
            raise ValueError(f"HermiteSimpson(intervals={intervals}): need at least 1 interval")
        self.intervals = int(intervals)

    def __repr__(self):
        return f"HermiteSimpson(intervals={self.intervals})"

    @cached_property
    def state_tau(self):
        """Normalized times of the state nodes: mesh points and midpoints interleaved."""
        return np.linspace(0.0, 1.0, 2 * self.intervals + 1)

    @cached_property
    def control_tau(self):
        """Normalized times of the control nodes: the mesh points."""
        return np.linspace(0.0, 1.0, self.intervals + 1)

    @property
    def points_tau(self):
        """Where dynamics and path limits are evaluated: every state node."""
        return self.state_tau

    def discretize(self, X, U, duration, evaluate):
        """Defects of ``x' = f`` with ``evaluate(x, u) -> dict(xdot=..., outputs...)``.

        X: states at the 2N+1 nodes; U: controls at the N+1 mesh points;
        duration: phase length (s). Path limits hold at all 2N+1 nodes.
        """
        n = self.intervals
        h = duration / n
        order = np.empty(2 * n + 1, dtype=int)
        order[0::2] = np.arange(n + 1)
        order[1::2] = n + 1 + np.arange(n)
        u_all = ca.horzcat(U, 0.5 * (U[:, :-1] + U[:, 1:]))[:, order.tolist()]
        res = evaluate(X, u_all)
        f = res["xdot"]
        xk, xc, x1 = X[:, 0:-1:2], X[:, 1::2], X[:, 2::2]
        fk, fc, f1 = f[:, 0:-1:2], f[:, 1::2], f[:, 2::2]
        hermite = xc - 0.5 * (xk + x1) - h / 8 * (fk - f1)
        simpson = x1 - xk - h / 6 * (fk + 4 * fc + f1)
        w = np.zeros(2 * n + 1)
        w[0:-1:2] += 1.0
        w[2::2] += 1.0
        w[1::2] = 4.0
        defects = ca.horzcat(hermite, simpson)
        return Discretization(defects, X, u_all, self.state_tau, w / (6 * n), res)

    def interpolate_controls(self, tau, U):
        """Controls at ``tau``, linear between mesh points (as collocated)."""
        return _interpolate_linear(self.control_tau, U, tau)


class Radau:
    """Multi-segment LGR collocation: ``segments`` equal segments of ``degree`` points."""

    name = "lgr"

    def __init__(self, segments=20, degree=4):
        if int(segments) < 1 or int(degree) < 1:
            raise ValueError(f"Radau(segments={segments}, degree={degree}): both must be >= 1")
        self.segments, self.degree = int(segments), int(degree)
        c = np.array([0.0] + ca.collocation_points(self.degree, "radau"))
        self._c = c
        # D[i, j] = d/dtau of Lagrange basis j (through all d+1 points) at collocation point i
        self._D = np.array([[_lagrange_derivative(c, j, c[i]) for j in range(len(c))]
                            for i in range(1, len(c))])
        # Radau IIA quadrature weights (basis through the d collocation points only)
        self._B = np.array([_lagrange_integral(c[1:], i) for i in range(self.degree)])

    def __repr__(self):
        return f"Radau(segments={self.segments}, degree={self.degree})"

    @cached_property
    def state_tau(self):
        """Normalized times of the state nodes (tau = 0 and every collocation point)."""
        s = self.segments
        return np.concatenate([[0.0]] + [(j + self._c[1:]) / s for j in range(s)])

    @cached_property
    def control_tau(self):
        """Controls live at the collocation points (not at tau = 0)."""
        return self.state_tau[1:]

    @property
    def points_tau(self):
        """Where dynamics and path limits are evaluated: the collocation points."""
        return self.control_tau

    def discretize(self, X, U, duration, evaluate):
        """Defects ``sum_l D_il x_l - h f(x_i, u_i)`` for every segment (h = T / S)."""
        s, d = self.segments, self.degree
        h = duration / s
        res = evaluate(X[:, 1:], U)
        f = res["xdot"]
        D = ca.DM(self._D)
        defects = []
        for j in range(s):
            xs = X[:, j * d : (j + 1) * d + 1]
            defects.append(ca.mtimes(xs, D.T) - h * f[:, j * d : (j + 1) * d])
        w = np.tile(self._B, s) / s
        return Discretization(ca.horzcat(*defects), X[:, 1:], U, self.control_tau, w, res)

    def interpolate_controls(self, tau, U):
        """Controls at ``tau``: in each segment the polynomial of degree d-1 through its
        d collocation points (what the Radau quadrature integrates exactly)."""
        S, d = self.segments, self.degree
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        j = np.clip(np.floor(tau * S).astype(int), 0, S - 1)
        s = tau * S - j
        U = np.atleast_2d(np.asarray(U, dtype=float))
        c = self._c[1:]
        out = np.zeros((U.shape[0], tau.size))
        for i in range(d):
            basis = np.ones_like(s)
            for k in range(d):
                if k != i:
                    basis *= (s - c[k]) / (c[i] - c[k])
            out += U[:, j * d + i] * basis
        return out


def _lagrange_basis(c, j):
    """Lagrange basis polynomial j on nodes c."""
    poly = np.poly1d([1.0])
    for k, ck in enumerate(c):
        if k != j:
            poly = poly * np.poly1d([1.0, -ck]) / (c[j] - ck)
    return poly


def _lagrange_derivative(c, j, t):
    """d/dt of the Lagrange basis polynomial j on nodes c, at t."""
    return float(np.polyder(_lagrange_basis(c, j))(t))


def _lagrange_integral(c, j):
    """Integral over [0, 1] of the Lagrange basis polynomial j on nodes c."""
    integ = np.polyint(_lagrange_basis(c, j))
    return float(integ(1.0) - integ(0.0))


def _interpolate_linear(nodes, U, tau):
    """Rows of ``U`` (n_u x len(nodes)) interpolated linearly at ``tau``."""
    U = np.atleast_2d(np.asarray(U, dtype=float))
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    return np.array([np.interp(tau, nodes, u) for u in U])
