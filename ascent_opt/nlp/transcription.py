"""Direct-collocation transcriptions of one phase: how, not what.

A transcription lays out state and control nodes on a phase of normalized time
tau in [0, 1] and turns ``x' = f(x, u)`` into defect constraints. All kinds here
collocate the same model Function and share one interface, so a solve call
takes any of them as an argument:

* :class:`Trapezoidal`: the trapezoidal rule, states and controls at the mesh
  points (as in the COPS models); second order.
* :class:`HermiteSimpson`: separated Hermite-Simpson (Betts 2010, sec. 4.6.6);
  states at mesh points and midpoints, controls linear between mesh points;
  fourth order.
* :class:`Radau`: multi-segment Legendre-Gauss-Radau pseudospectral (flipped
  Radau IIA points, Garg et al. 2010), segments of degree d; order 2d-1 at
  segment ends.

Meshes are uniform by default; ``breaks`` (increasing, from 0 to 1) gives any
mesh, and :meth:`refined` splits chosen intervals, which is how mesh refinement
(:func:`ascent_opt.nlp.optimize.solve` with ``mesh_tolerance``) grows them.
"""

import math
import numbers
from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np

from ..validation import ProblemError, show

#: Most intervals (segments) a uniform mesh may be asked for: far beyond any NLP IPOPT solves.
MAX_INTERVALS = 100_000
#: Highest Radau degree: CasADi tabulates Radau points up to degree 9.
MAX_DEGREE = 9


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
    rates: object  # evaluate() at the points: xdot and the outputs the NLP uses (dict)


def _whole_argument(cls_name, label, value, most):
    """``value`` as an int in [1, most], else a ProblemError naming the argument and value."""
    call = f"{cls_name}({label}={show(value)})"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ProblemError(f"{call}: must be a whole number, at least 1")
    if not isinstance(value, numbers.Integral) and not (math.isfinite(value)
                                                        and value == int(value)):
        raise ProblemError(f"{call}: must be a whole number, at least 1")
    if value < 1:
        raise ProblemError(f"{call}: need at least 1")
    if value > most:
        raise ProblemError(f"{call}: at most {most}")
    return int(value)


class Transcription:
    """The interface every transcription shares: a mesh of intervals of normalized time
    tau in [0, 1] and, per phase,

    * ``state_tau``, ``control_tau``, ``points_tau``: where states and controls are
      decision variables and where the dynamics and path limits are evaluated;
    * ``discretize(X, U, duration, evaluate) -> Discretization``: the defects;
    * ``interpolate_controls(tau, U)``: the controls between nodes, as the re-flight
      flies them;
    * ``costate_weights()``: per point, the weight that turns a defect multiplier into
      a costate (None where the transcription gives no costate estimate);
    * ``refined(split)``: a copy with intervals cut in two.

    Adding a transcription is a subclass implementing these; the NLP uses nothing else.
    """

    label = "intervals"

    def __init__(self, count, breaks):
        name = type(self).__name__
        if breaks is None:
            count = _whole_argument(name, self.label, count, MAX_INTERVALS)
            breaks = np.linspace(0.0, 1.0, count + 1)
        try:
            breaks = np.asarray(breaks, dtype=float)
        except (TypeError, ValueError):
            breaks = None
        if (breaks is None or breaks.ndim != 1 or len(breaks) < 2
                or not np.all(np.isfinite(breaks)) or breaks[0] != 0.0 or breaks[-1] != 1.0
                or np.any(np.diff(breaks) <= 0)):
            raise ProblemError(f"{name}: breaks must increase from 0 to 1")
        self.breaks = breaks
        self.widths = np.diff(breaks)

    @property
    def count(self):
        """Number of intervals (segments)."""
        return len(self.widths)

    @property
    def uniform(self):
        """Whether every mesh interval has the same width."""
        return bool(np.allclose(self.widths, self.widths[0], rtol=1e-12, atol=0))

    def refined(self, split):
        """A copy with each interval in ``split`` (indices) cut in two."""
        mids = 0.5 * (self.breaks[:-1] + self.breaks[1:])[np.asarray(sorted(set(split)), int)]
        return self._with_breaks(np.sort(np.concatenate([self.breaks, mids])))

    def __repr__(self):
        extra = "" if self.uniform else ", non-uniform"
        return f"{type(self).__name__}({self.label}={self.count}{self._repr_extra()}{extra})"

    def _repr_extra(self):
        return ""

    def __eq__(self, other):
        return (type(self) is type(other) and self._repr_extra() == other._repr_extra()
                and np.array_equal(self.breaks, other.breaks))

    def __hash__(self):
        return hash((type(self).__name__, self._repr_extra(), self.breaks.tobytes()))

    def costate_weights(self):
        """Per point, the weight turning a defect multiplier into a costate, or None."""
        return None


class Trapezoidal(Transcription):
    """Trapezoidal collocation on ``intervals`` intervals (second order)."""

    name = "trapezoidal"

    def __init__(self, intervals=100, breaks=None):
        super().__init__(intervals, breaks)

    def _with_breaks(self, breaks):
        return Trapezoidal(breaks=breaks)

    @property
    def intervals(self):
        """Number of mesh intervals."""
        return self.count

    @property
    def state_tau(self):
        """Normalized times of the mesh points."""
        return self.breaks

    control_tau = state_tau
    points_tau = state_tau

    def discretize(self, X, U, duration, evaluate):
        """Defects ``x_k+1 - x_k - h_k/2 (f_k + f_k+1)``."""
        res = evaluate(X, U)
        f = res["xdot"]
        h = duration * _row(self.widths, X.shape[0])
        defects = X[:, 1:] - X[:, :-1] - 0.5 * h * (f[:, :-1] + f[:, 1:])
        w = np.zeros(self.count + 1)
        w[:-1] += 0.5 * self.widths
        w[1:] += 0.5 * self.widths
        return Discretization(defects, X, U, self.state_tau, w, res)

    def interpolate_controls(self, tau, U):
        """Controls at ``tau``, linear between mesh points (what the rule integrates)."""
        return _interpolate_linear(self.control_tau, U, tau)


class HermiteSimpson(Transcription):
    """Separated Hermite-Simpson collocation on ``intervals`` intervals.

    States live at the mesh points and interval midpoints (2N+1 nodes); controls
    at the mesh points, linear in between (the midpoint control is the mean of
    its neighbours, so controls cannot chatter node to node and a re-flight with
    linear controls integrates what Simpson's rule integrated). With
    ``midpoint_controls=True`` the midpoint controls are free variables, the
    classic form (more accurate for a given mesh where controls are smooth, prone
    to chatter on constrained arcs). Per interval the
    Hermite condition ``x_c = (x_k + x_k+1)/2 + h/8 (f_k - f_k+1)`` and Simpson's
    rule ``x_k+1 - x_k = h/6 (f_k + 4 f_c + f_k+1)`` are the defects (Betts 2010,
    sec. 4.6.6); every dynamics evaluation is on decision variables, which keeps
    the derivatives sparse and cheap to build.
    """

    name = "hs"

    def __init__(self, intervals=100, breaks=None, midpoint_controls=False):
        super().__init__(intervals, breaks)
        if not isinstance(midpoint_controls, (bool, np.bool_)):
            raise ProblemError(f"HermiteSimpson(midpoint_controls={show(midpoint_controls)}): "
                               "must be True or False")
        self.midpoint_controls = bool(midpoint_controls)

    def _with_breaks(self, breaks):
        return HermiteSimpson(breaks=breaks, midpoint_controls=self.midpoint_controls)

    def _repr_extra(self):
        return ", midpoint_controls=True" if self.midpoint_controls else ""

    @property
    def intervals(self):
        """Number of mesh intervals."""
        return self.count

    @cached_property
    def state_tau(self):
        """Normalized times of the state nodes: mesh points and midpoints interleaved."""
        tau = np.empty(2 * self.count + 1)
        tau[0::2] = self.breaks
        tau[1::2] = 0.5 * (self.breaks[:-1] + self.breaks[1:])
        return tau

    @property
    def control_tau(self):
        """Normalized times of the control nodes: the mesh points (and the midpoints with
        ``midpoint_controls=True``, the classic form with free midpoint controls)."""
        return self.state_tau if self.midpoint_controls else self.breaks

    @property
    def points_tau(self):
        """Where dynamics and path limits are evaluated: every state node."""
        return self.state_tau

    def discretize(self, X, U, duration, evaluate):
        """Defects of ``x' = f`` with ``evaluate(x, u) -> dict(xdot=..., outputs...)``.

        X: states at the 2N+1 nodes; U: controls at the N+1 mesh points;
        duration: phase length (s). Path limits hold at all 2N+1 nodes.
        """
        n = self.count
        if self.midpoint_controls:
            u_all = U
        else:
            order = np.empty(2 * n + 1, dtype=int)
            order[0::2] = np.arange(n + 1)
            order[1::2] = n + 1 + np.arange(n)
            u_all = ca.horzcat(U, 0.5 * (U[:, :-1] + U[:, 1:]))[:, order.tolist()]
        res = evaluate(X, u_all)
        f = res["xdot"]
        h = duration * _row(self.widths, X.shape[0])
        even = slice(0, 2 * n, 2)  # not 0:-1:2, which CasADi reads wrongly for one row
        xk, xc, x1 = X[:, even], X[:, 1::2], X[:, 2::2]
        fk, fc, f1 = f[:, even], f[:, 1::2], f[:, 2::2]
        hermite = xc - 0.5 * (xk + x1) - h / 8 * (fk - f1)
        simpson = x1 - xk - h / 6 * (fk + 4 * fc + f1)
        w = np.zeros(2 * n + 1)
        w[0 : 2 * n : 2] += self.widths / 6
        w[2::2] += self.widths / 6
        w[1::2] = 4 * self.widths / 6
        return Discretization(ca.horzcat(hermite, simpson), X, u_all, self.state_tau, w, res)

    def interpolate_controls(self, tau, U):
        """Controls at ``tau``: linear between mesh points (as collocated by default); with
        ``midpoint_controls``, in each interval the parabola through its three control
        values, which is what Simpson's rule integrates."""
        if not self.midpoint_controls:
            return _interpolate_linear(self.control_tau, U, tau)
        U = np.atleast_2d(np.asarray(U, dtype=float))
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        j = np.clip(np.searchsorted(self.breaks, tau, side="right") - 1, 0, self.count - 1)
        s = (tau - self.breaks[j]) / self.widths[j]  # 0 .. 1 across interval j
        u0, uc, u1 = U[:, 2 * j], U[:, 2 * j + 1], U[:, 2 * j + 2]
        return (u0 * (1 - s) * (1 - 2 * s) + uc * 4 * s * (1 - s) + u1 * s * (2 * s - 1))


class Radau(Transcription):
    """Multi-segment LGR collocation: ``segments`` segments of ``degree`` points."""

    name = "lgr"
    label = "segments"

    def __init__(self, segments=20, degree=4, breaks=None):
        degree = _whole_argument("Radau", "degree", degree, MAX_DEGREE)
        super().__init__(segments, breaks)
        self.degree = degree
        self._c, self._D, self._B = _radau_tables(self.degree)

    def _with_breaks(self, breaks):
        return Radau(degree=self.degree, breaks=breaks)

    def _repr_extra(self):
        return f", degree={self.degree}"

    @property
    def segments(self):
        """Number of mesh segments."""
        return self.count

    @cached_property
    def state_tau(self):
        """Normalized times of the state nodes (tau = 0 and every collocation point)."""
        inner = [b + self._c[1:] * w for b, w in zip(self.breaks[:-1], self.widths, strict=True)]
        return np.concatenate([[0.0], *inner])

    @cached_property
    def control_tau(self):
        """Controls live at the collocation points (not at tau = 0)."""
        return self.state_tau[1:]

    @property
    def points_tau(self):
        """Where dynamics and path limits are evaluated: the collocation points."""
        return self.control_tau

    @property
    def point_weights(self):
        """Quadrature weight of each collocation point over tau in [0, 1]."""
        return np.concatenate([self._B * w for w in self.widths])

    def costate_weights(self):
        """The Radau weights of each segment's points: lambda = -nu / w (Garg et al. 2010,
        the costate estimate of Legendre-Gauss-Radau collocation)."""
        return np.tile(self._B, self.segments)

    def discretize(self, X, U, duration, evaluate):
        """Defects ``sum_l D_il x_l - h_j f(x_i, u_i)`` for every segment j."""
        d = self.degree
        res = evaluate(X[:, 1:], U)
        f = res["xdot"]
        D = ca.DM(self._D)
        defects = []
        for j, width in enumerate(self.widths):
            xs = X[:, j * d : (j + 1) * d + 1]
            defects.append(ca.mtimes(xs, D.T) - duration * width * f[:, j * d : (j + 1) * d])
        return Discretization(ca.horzcat(*defects), X[:, 1:], U, self.control_tau,
                              self.point_weights, res)

    def interpolate_controls(self, tau, U):
        """Controls at ``tau``: in each segment the polynomial of degree d-1 through its
        d collocation points (what the Radau quadrature integrates exactly)."""
        d = self.degree
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        # a segment's last collocation point is its end: it belongs to that segment
        j = np.clip(np.searchsorted(self.breaks, tau, side="left") - 1, 0, self.count - 1)
        s = (tau - self.breaks[j]) / self.widths[j]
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


@lru_cache(maxsize=16)
def _radau_tables(degree):
    """Nodes (0 and the Radau points), differentiation matrix and quadrature weights."""
    c = np.array([0.0] + ca.collocation_points(degree, "radau"))
    # D[i, j] = d/dtau of Lagrange basis j (through all d+1 points) at collocation point i
    D = np.array([[_lagrange_derivative(c, j, c[i]) for j in range(len(c))]
                  for i in range(1, len(c))])
    # Radau IIA quadrature weights (basis through the d collocation points only)
    B = np.array([_lagrange_integral(c[1:], i) for i in range(degree)])
    for a in (c, D, B):
        a.setflags(write=False)
    return c, D, B


def _row(values, rows):
    """A DM with ``values`` repeated on ``rows`` rows."""
    return ca.repmat(ca.DM(np.asarray(values, float)).T, rows, 1)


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


#: Names of the transcriptions (command line ``--method``, a study file's ``method.kind``).
METHOD_KINDS = ("hs", "hs-midpoint", "lgr", "trapezoidal")


def transcription(kind, nodes=None, degree=4):
    """The transcription called ``kind`` (:data:`METHOD_KINDS`) on ``nodes`` intervals
    (Hermite-Simpson 100, trapezoidal 400 by default) or Radau segments of ``degree``
    (8 by default); ``hs-midpoint``: Hermite-Simpson with free midpoint controls."""
    if kind not in METHOD_KINDS:
        raise ProblemError(f"method {show(kind)}: must be one of {', '.join(METHOD_KINDS)}")
    if kind in ("hs", "hs-midpoint"):
        return HermiteSimpson(nodes or 100, midpoint_controls=kind == "hs-midpoint")
    if kind == "trapezoidal":
        return Trapezoidal(nodes or 400)
    return Radau(nodes or 8, degree)


#: About this many bytes per collocation node and state or control of an NLP (CasADi's
#: graph, the Hessian and IPOPT's factorization; measured: 0.46 GB for two_stage on
#: Trapezoidal(6000), 1.3 GB by this estimate).
BYTES_PER_NODE_VARIABLE = 3_000


def check_memory(problem, method, what):
    """Refuse (ProblemError naming ``what``, e.g. ``"--nodes 100000"``) a mesh whose NLP
    would need more than half this machine's memory, with the estimate."""
    import os

    from ..models.binding import model_for

    model = model_for(problem)
    phases = len(problem.vehicle.stages) * 2 + 1
    nodes = len(method.state_tau) + len(method.control_tau)
    need = BYTES_PER_NODE_VARIABLE * nodes * (model.nx + model.nu) * phases
    try:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return
    if need > 0.5 * have:
        raise ProblemError(f"{what}: the NLP would need about {need / 2**30:.0f} GiB of "
                           f"memory, this machine has {have / 2**30:.0f} GiB; use fewer nodes "
                           "(the mesh is refined where needed anyway)")
