"""Tests of :mod:`ascent_opt.nlp.transcription`: node layouts, quadrature, differentiation, defects.

No IPOPT: every check calls ``method.discretize(X, U, T, evaluate)`` on known ODEs with the exact
solution (or a linear solve of the defect equations) and compares with analytic answers.

Oracles and sources
-------------------
* Radau IIA nodes and weights (d = 2, 3): Hairer & Wanner, *Solving ODEs II*, 2nd ed. (1996),
  Table IV.5.5/5.6: d = 2: c = (1/3, 1), b = (3/4, 1/4); d = 3: c = ((4 - sqrt 6)/10,
  (4 + sqrt 6)/10, 1), b = ((16 - sqrt 6)/36, (16 + sqrt 6)/36, 1/9). A d-point Radau
  quadrature is exact for polynomials of degree <= 2d - 2 (ibid., sec. IV.5); collocation with
  d points differentiates polynomials of degree <= d exactly; the collocation solution is
  superconvergent, order 2d - 1 at segment ends (ibid., Thm. IV.5.2; Garg et al. 2010).
* Trapezoidal and Hermite-Simpson (Betts, *Practical Methods for Optimal Control*, 2nd ed.,
  2010, sec. 4.6.6): trapezoidal rule exact for linear rates, local defect O(h^3), global
  error O(h^2); Simpson's rule exact for cubic rates; the Hermite cubic interpolation condition
  has a local defect O(h^4) (cubic Hermite midpoint error h^4 x''''/384), the Simpson
  condition O(h^5); global error O(h^4).

Tolerances: "exact" means within 1e-12 of the state scale (roundoff of a few dozen flops);
observed orders p = log2(e(h) / e(h/2)) are asserted within the stated bands, which were set
from the values measured on the asymptotic pairs (see each test).
"""

import math

import casadi as ca
import numpy as np
import pytest

from ascent_opt.nlp.transcription import Discretization, HermiteSimpson, Radau, Trapezoidal

SQ6 = math.sqrt(6.0)
RADAU_IIA = {  # Hairer & Wanner (1996), Table IV.5.5 / IV.5.6
    1: ((1.0,), (1.0,)),
    2: ((1.0 / 3.0, 1.0), (0.75, 0.25)),
    3: (((4 - SQ6) / 10, (4 + SQ6) / 10, 1.0), ((16 - SQ6) / 36, (16 + SQ6) / 36, 1.0 / 9.0)),
}
EXACT = 1e-12


def clock_rhs(k):
    """``evaluate`` for the 2-state system y' = k t^(k-1), t' = 1 (rows y, t)."""

    def evaluate(xs, us):
        n = xs.shape[1]
        t = xs[1, :]
        ydot = k * t ** (k - 1) if k > 0 else ca.DM.zeros(1, n)
        return {"xdot": ca.vertcat(ydot, ca.DM.ones(1, n))}

    return evaluate


def decay_rhs(xs, us):
    """``evaluate`` for x' = -x, t' = 1 (rows x, t): x = exp(-t)."""
    n = xs.shape[1]
    return {"xdot": ca.vertcat(-xs[0, :], ca.DM.ones(1, n))}


def discretize_exact(method, exact, evaluate, duration):
    """Discretization with the exact solution ``exact(t)`` (rows) at the state nodes."""
    t = duration * method.state_tau
    X = ca.DM(np.vstack([exact(t), t]))
    U = ca.DM.zeros(1, len(method.control_tau))
    return method.discretize(X, U, duration, evaluate)


def defects_of(method, exact, evaluate, duration=2.0):
    return np.asarray(discretize_exact(method, exact, evaluate, duration).defects)


def collocated_final_state(method, duration=1.0):
    """Solve the (linear) defect equations of x' = -x, x(0) = 1; return x(T) - exp(-T)."""
    n = len(method.state_tau)
    X = ca.SX.sym("x", 2, n)
    U = ca.DM.zeros(1, len(method.control_tau))
    disc = method.discretize(X, U, duration, decay_rhs)
    g = ca.vertcat(ca.vec(disc.defects), X[:, 0] - ca.DM([1.0, 0.0]))
    jac = ca.Function("defect_jacobian", [X], [ca.jacobian(g, ca.vec(X)), g])
    A, g0 = jac(np.zeros((2, n)))
    x = -np.linalg.solve(np.asarray(A), np.asarray(g0)).ravel()  # column-major: x, t per node
    return x[-2] - math.exp(-duration)


def orders(errors):
    """Observed orders log2(e_k / e_k+1) for a mesh halved at each step."""
    e = np.abs(np.asarray(errors, dtype=float))
    return np.log2(e[:-1] / e[1:])


def weights_and_points(method):
    X = ca.DM.zeros(1, len(method.state_tau))
    U = ca.DM.zeros(1, len(method.control_tau))
    disc = method.discretize(X, U, 1.0, lambda xs, us: {"xdot": ca.DM.zeros(*xs.shape)})
    return np.asarray(disc.weights), np.asarray(disc.points_tau)


# ---------------------------------------------------------------- node layouts


@pytest.mark.parametrize("segments, degree", [(1, 1), (1, 3), (3, 4), (5, 2)])
def test_radau_layout(segments, degree):
    r = Radau(segments, degree)
    s, c = r.state_tau, r.control_tau
    assert s.shape == (segments * degree + 1,)
    assert c.shape == (segments * degree,)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(s) > 0)
    np.testing.assert_array_equal(c, s[1:])  # controls at the collocation points only
    np.testing.assert_array_equal(r.points_tau, c)
    # every segment ends on a node: tau = j / S at index j d
    np.testing.assert_allclose(s[::degree], np.arange(segments + 1) / segments, atol=1e-15)


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_radau_nodes_and_weights_are_radau_iia(degree):
    nodes, weights = RADAU_IIA[degree]
    r = Radau(1, degree)
    np.testing.assert_allclose(r.control_tau, nodes, atol=1e-14)
    w, pts = weights_and_points(r)
    np.testing.assert_allclose(w, weights, atol=1e-14)
    np.testing.assert_allclose(pts, nodes, atol=1e-14)


@pytest.mark.parametrize("intervals", [1, 4, 7])
def test_hermite_simpson_layout_and_simpson_weights(intervals):
    hs = HermiteSimpson(intervals)
    n = intervals
    np.testing.assert_allclose(hs.state_tau, np.linspace(0, 1, 2 * n + 1), atol=0)
    np.testing.assert_allclose(hs.control_tau, np.linspace(0, 1, n + 1), atol=0)
    np.testing.assert_array_equal(hs.points_tau, hs.state_tau)
    w, pts = weights_and_points(hs)
    simpson = np.zeros(2 * n + 1)
    simpson[0:2 * n:2] += 1.0
    simpson[2::2] += 1.0
    simpson[1::2] = 4.0
    np.testing.assert_allclose(w, simpson / (6 * n), atol=1e-15)
    np.testing.assert_array_equal(pts, hs.state_tau)


@pytest.mark.parametrize("intervals", [1, 4, 7])
def test_trapezoidal_layout_and_weights(intervals):
    tr = Trapezoidal(intervals)
    n = intervals
    grid = np.linspace(0, 1, n + 1)
    for tau in (tr.state_tau, tr.control_tau, tr.points_tau):
        np.testing.assert_allclose(tau, grid, atol=0)
    w, _ = weights_and_points(tr)
    expected = np.full(n + 1, 1.0 / n)
    expected[[0, -1]] = 0.5 / n
    np.testing.assert_allclose(w, expected, atol=1e-15)


@pytest.mark.parametrize("method, n_defects", [
    (Trapezoidal(5), 5), (HermiteSimpson(5), 10), (Radau(3, 4), 12)])
def test_discretize_shapes(method, n_defects):
    disc = discretize_exact(method, lambda t: np.exp(-t), decay_rhs, 1.0)
    assert isinstance(disc, Discretization)
    assert disc.defects.shape == (2, n_defects)
    assert disc.points_x.shape == (2, len(method.points_tau))
    assert disc.points_u.shape[1] == len(method.points_tau)
    assert disc.weights.shape == (len(method.points_tau),)
    assert disc.rates["xdot"].shape == (2, len(method.points_tau))
    assert math.isclose(float(np.sum(disc.weights)), 1.0, abs_tol=1e-14)


@pytest.mark.parametrize("make, message", [
    (lambda: Trapezoidal(0), "Trapezoidal"),
    (lambda: HermiteSimpson(0), "HermiteSimpson"),
    (lambda: Radau(0, 3), "Radau"),
    (lambda: Radau(3, 0), "Radau"),
])
def test_bad_mesh_sizes_raise_with_the_name(make, message):
    with pytest.raises(ValueError, match=message):
        make()


# ---------------------------------------------------------------- quadrature


@pytest.mark.parametrize("segments", [1, 3])
@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
def test_radau_quadrature_exact_to_degree_2d_minus_2(segments, degree):
    w, tau = weights_and_points(Radau(segments, degree))
    for k in range(2 * degree - 1):  # degree 0 ... 2d - 2
        assert float(w @ tau**k) == pytest.approx(1.0 / (k + 1), abs=EXACT), k
    if segments == 1:  # and not beyond: degree 2d - 1 is integrated with an error
        k = 2 * degree - 1  # error measured 6.3e-6 for d = 5, larger for smaller d
        assert abs(float(w @ tau**k) - 1.0 / (k + 1)) > 1e-8


@pytest.mark.parametrize("method_class, exact_degree", [(Trapezoidal, 1), (HermiteSimpson, 3)])
def test_trapezoidal_and_simpson_quadrature_degree(method_class, exact_degree):
    """One interval: the trapezoidal rule is exact for linear, Simpson's for cubic rates."""
    w, tau = weights_and_points(method_class(1))
    for k in range(exact_degree + 1):
        assert float(w @ tau**k) == pytest.approx(1.0 / (k + 1), abs=EXACT)
    k = exact_degree + 1
    assert abs(float(w @ tau**k) - 1.0 / (k + 1)) > 1e-3


# ---------------------------------------------------------------- exactness on polynomials


@pytest.mark.parametrize("segments", [1, 4])
@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
def test_radau_differentiates_degree_d_exactly(segments, degree):
    """y = t^k with k <= d is in the collocation space: the defects vanish (D is exact)."""
    T = 1.7
    for k in range(degree + 1):
        d = defects_of(Radau(segments, degree), lambda t, k=k: t**k, clock_rhs(k), T)
        assert np.max(np.abs(d)) <= EXACT * max(1.0, T**k), (k, np.max(np.abs(d)))
    k = degree + 1
    d = defects_of(Radau(segments, degree), lambda t: t**k, clock_rhs(k), T)
    assert np.max(np.abs(d)) > 1e-6


@pytest.mark.parametrize("method, exact_degree", [
    (Trapezoidal(4), 2), (HermiteSimpson(4), 3)])
def test_trapezoidal_and_hermite_simpson_polynomial_exactness(method, exact_degree):
    T = 1.7
    for k in range(exact_degree + 1):
        d = defects_of(method, lambda t, k=k: t**k, clock_rhs(k), T)
        assert np.max(np.abs(d)) <= EXACT * max(1.0, T**k), k
    k = exact_degree + 1
    d = defects_of(method, lambda t: t**k, clock_rhs(k), T)
    assert np.max(np.abs(d)) > 1e-6


# ---------------------------------------------------------------- defect and global orders


def test_trapezoidal_local_defect_is_third_order():
    """x' = -x on [0, 2] with x = exp(-t) at the nodes: max defect O(h^3).
    Measured (N = 8, 16, 32): 1.15e-3, 1.53e-4, 1.97e-5, orders 2.91, 2.96."""
    e = [np.max(np.abs(defects_of(Trapezoidal(n), lambda t: np.exp(-t), decay_rhs)))
         for n in (8, 16, 32)]
    p = orders(e)
    assert np.all((p > 2.8) & (p < 3.2)), p


def test_hermite_simpson_defects_fourth_and_fifth_order():
    """Hermite (midpoint) defects O(h^4), Simpson defects O(h^5) per interval.
    Measured (N = 8, 16, 32): Hermite 8.99e-6, 5.97e-7, 3.85e-8 (orders 3.91, 3.96);
    Simpson 2.99e-7, 9.96e-9, 3.21e-10 (orders 4.91, 4.96)."""
    hermite, simpson = [], []
    for n in (8, 16, 32):
        d = defects_of(HermiteSimpson(n), lambda t: np.exp(-t), decay_rhs)
        hermite.append(np.max(np.abs(d[:, :n])))
        simpson.append(np.max(np.abs(d[:, n:])))
    ph, ps = orders(hermite), orders(simpson)
    assert np.all((ph > 3.8) & (ph < 4.2)), ph
    assert np.all((ps > 4.8) & (ps < 5.2)), ps


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
def test_radau_local_defect_order_d_plus_1(degree):
    """Interpolating exp(-t) by degree d on each segment: defects O(h^(d+1)).
    Measured (S = 8 -> 16): orders 1.88, 2.90, 3.90, 4.90, 5.90 for d = 1..5."""
    e = [np.max(np.abs(defects_of(Radau(s, degree), lambda t: np.exp(-t), decay_rhs)))
         for s in (8, 16)]
    p = orders(e)[-1]
    assert degree + 0.7 < p < degree + 1.2, p


@pytest.mark.parametrize("method_class, sizes, order", [
    (Trapezoidal, (4, 8, 16), 2.0),
    (HermiteSimpson, (2, 4, 8, 16), 4.0),
])
def test_global_error_order_trapezoidal_and_hermite_simpson(method_class, sizes, order):
    """Solve the defect equations of x' = -x, x(0) = 1 on [0, 1]; error of x(1).
    Measured: trapezoidal 1.93e-3, 4.80e-4, 1.20e-4 (orders 2.007, 2.002); Hermite-Simpson
    3.24e-5, 2.00e-6, 1.25e-7, 7.80e-9 (orders 4.02, 4.00, 4.00)."""
    e = [collocated_final_state(method_class(n)) for n in sizes]
    p = orders(e)
    assert np.all(np.abs(p - order) < 0.1), p


@pytest.mark.parametrize("degree, segments", [(1, (2, 4, 8)), (2, (1, 2, 4, 8)),
                                              (3, (1, 2, 4, 8)), (4, (1, 2, 4))])
def test_radau_superconvergence_order_2d_minus_1(degree, segments):
    """Radau IIA collocation of x' = -x: x(1) error O(h^(2d-1)) (Hairer & Wanner, Thm. IV.5.2).
    Measured on the finest pair: d = 1: 0.93 (-> 1), d = 2: 2.96, d = 3: 4.97, d = 4: 6.97;
    errors of d = 4: 2.4e-7, 1.9e-9, 1.5e-11 (S = 1, 2, 4), above roundoff."""
    e = [collocated_final_state(Radau(s, degree)) for s in segments]
    p = orders(e)[-1]
    assert abs(p - (2 * degree - 1)) < 0.1, p


BREAKS = (0.0, 0.1, 0.35, 0.4, 0.8, 1.0)


@pytest.mark.parametrize("method", [Trapezoidal(breaks=BREAKS), HermiteSimpson(breaks=BREAKS),
                                    Radau(degree=3, breaks=BREAKS)])
def test_non_uniform_mesh_keeps_exactness(method):
    """On uneven intervals the weights still integrate (Radau d = 3: degree 4; Simpson: 3;
    trapezoid: 1) and the defects still vanish on the collocation space."""
    w, tau = weights_and_points(method)
    quad_degree, ode_degree = {"Trapezoidal": (1, 2), "HermiteSimpson": (3, 3),
                               "Radau": (4, 3)}[type(method).__name__]
    for k in range(quad_degree + 1):
        assert float(w @ tau**k) == pytest.approx(1.0 / (k + 1), abs=EXACT)
    for k in range(ode_degree + 1):
        d = defects_of(method, lambda t, k=k: t**k, clock_rhs(k), 1.3)
        assert np.max(np.abs(d)) <= EXACT * 10
    np.testing.assert_allclose(method.state_tau[0], 0.0, atol=0)
    np.testing.assert_allclose(method.state_tau[-1], 1.0, atol=0)
    assert np.all(np.diff(method.state_tau) > 0)
    for b in BREAKS:
        assert np.min(np.abs(method.state_tau - b)) < 1e-15  # every break is a state node


def test_refined_splits_the_chosen_intervals():
    r = Radau(4, 3).refined([1, 3])
    np.testing.assert_allclose(r.breaks, [0, 0.25, 0.375, 0.5, 0.75, 0.875, 1.0], atol=1e-15)
    assert r.degree == 3 and len(r.state_tau) == 6 * 3 + 1


# ---------------------------------------------------------------- control interpolation


@pytest.mark.parametrize("method", [Trapezoidal(6), HermiteSimpson(6)])
def test_linear_interpolation_reproduces_nodes_and_midpoints(method):
    U = np.random.default_rng(1).normal(size=(2, len(method.control_tau)))
    np.testing.assert_allclose(method.interpolate_controls(method.control_tau, U), U, atol=1e-15)
    mid = 0.5 * (method.control_tau[:-1] + method.control_tau[1:])
    np.testing.assert_allclose(method.interpolate_controls(mid, U),
                               0.5 * (U[:, :-1] + U[:, 1:]), atol=1e-15)


def test_hermite_simpson_midpoint_controls_interpolate_parabolas():
    """With free midpoint controls, the controls between nodes are the parabola through
    each interval's three values: a quadratic is reproduced everywhere, and the control's
    integral over an interval is Simpson's rule of its three values."""
    hs = HermiteSimpson(breaks=[0.0, 0.3, 0.5, 1.0], midpoint_controls=True)
    coef = [2.0, -1.0, 0.5]
    U = np.vstack([np.polyval(coef, hs.control_tau), np.random.default_rng(5).normal(size=7)])
    tau = np.linspace(0.0, 1.0, 201)
    np.testing.assert_allclose(hs.interpolate_controls(tau, U)[0], np.polyval(coef, tau),
                               atol=1e-13)
    np.testing.assert_allclose(hs.interpolate_controls(hs.control_tau, U), U, atol=1e-13)
    fine = np.linspace(0.3, 0.5, 2001)
    u = hs.interpolate_controls(fine, U)[1]
    simpson = 0.2 / 6 * (U[1, 2] + 4 * U[1, 3] + U[1, 4])
    assert np.sum(0.5 * (u[1:] + u[:-1]) * np.diff(fine)) == pytest.approx(simpson, rel=1e-6)


def test_hermite_simpson_midpoint_control_is_the_mean():
    hs = HermiteSimpson(5)
    U = ca.DM(np.random.default_rng(2).normal(size=(2, 6)))
    disc = hs.discretize(ca.DM.zeros(1, 11), U, 1.0,
                         lambda xs, us: {"xdot": ca.DM.zeros(*xs.shape)})
    pu = np.asarray(disc.points_u)
    np.testing.assert_allclose(pu[:, 0::2], np.asarray(U), atol=0)
    np.testing.assert_allclose(pu[:, 1::2], 0.5 * (np.asarray(U)[:, :-1] + np.asarray(U)[:, 1:]),
                               atol=1e-15)


@pytest.mark.parametrize("segments, degree", [(3, 4), (4, 3), (2, 2)])
def test_radau_interpolation_is_exact_for_degree_d_minus_1(segments, degree):
    """A control polynomial of degree d - 1 sampled at the collocation points is reproduced
    everywhere (what the Radau quadrature integrates)."""
    r = Radau(segments, degree)
    coef = np.random.default_rng(3).normal(size=degree)
    U = np.polyval(coef, r.control_tau)[None, :]
    tau = np.linspace(0.0, 1.0, 97)
    np.testing.assert_allclose(r.interpolate_controls(tau, U)[0], np.polyval(coef, tau),
                               atol=1e-12)


def test_radau_interpolation_reproduces_interior_collocation_nodes():
    r = Radau(3, 4)
    U = np.random.default_rng(4).normal(size=(2, 12))
    interior = [i for i in range(12) if (i + 1) % 4 != 0] + [11]  # all but segment ends < 1
    got = r.interpolate_controls(r.control_tau[interior], U)
    np.testing.assert_allclose(got, U[:, interior], atol=1e-12)


def test_radau_interpolation_reproduces_segment_end_nodes():
    r = Radau(3, 4)
    U = np.random.default_rng(4).normal(size=(2, 12))
    ends = [3, 7]  # tau = 1/3, 2/3
    np.testing.assert_allclose(r.interpolate_controls(r.control_tau[ends], U), U[:, ends],
                               atol=1e-12)


def test_hermite_simpson_single_state_defects_are_fourth_order_small():
    """x' = -x as a one-state system, exact solution at the nodes: the defects are O(h^4)
    (about 1e-5 for N = 8, as with two states), not O(1) (measured now: 0.39, 0.79)."""
    hs = HermiteSimpson(8)
    X = ca.DM(np.exp(-2.0 * hs.state_tau)[None, :])
    U = ca.DM.zeros(1, 9)
    d = np.asarray(hs.discretize(X, U, 2.0, lambda xs, us: {"xdot": -xs}).defects)
    assert np.max(np.abs(d)) < 1e-4
