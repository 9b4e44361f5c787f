"""The linear tangent law: over a flat earth in vacuum with constant gravity, the
minimum-time ascent to an altitude with a horizontal-velocity target steers with
tan(theta) linear in time (Bryson and Ho, Applied Optimal Control, sec. 2.7). The
free-steering optimum must show it, the linear-tangent solve must reach the same final
time, and both must match an independent reference: a hand-written CasADi Opti problem
over (a, b, t_f) whose flight is integrated by CVODES (no collocation at all)."""

import casadi as ca
import numpy as np
import pytest

from ascent_opt import HermiteSimpson, solve
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.problem import Guidance, Problem, Target
from ascent_opt.vehicle import Stage, Vehicle

G0 = 9.80665
THRUST, ISP, M0, PROPELLANT = 30e3, 300.0, 1000.0, 800.0
TARGET = {"altitude": 60e3, "vx": 2500.0, "vy": 0.0}


@pytest.fixture(scope="module")
def problem():
    stage = Stage(name="upper", dry_mass=M0 - PROPELLANT, propellant_mass=PROPELLANT,
                  thrust_vac=THRUST, isp_vac=ISP, reference_area=0.0)
    return Problem(vehicle=Vehicle(stages=(stage,)), name="vacuum_ascent", model="cartesian",
                   atmosphere=Atmosphere(model="none"), target=Target(**TARGET),
                   objective="minimize final_time", steering="free",
                   guidance=Guidance(pitchover_speed=50.0, pitchover_angle=10.0))


def opti_reference():
    """t_f, a, b of the linear tangent ascent, by Opti over (a, b, t_f) with the flight
    integrated by CVODES from rest: x' = vx, y' = vy, vx' = F cos(theta) / m,
    vy' = F sin(theta) / m - g0, m' = -F / (Isp g0), tan(theta) = a + b t."""
    t, tf, a, b = (ca.MX.sym(n) for n in ("t", "tf", "a", "b"))
    s = ca.MX.sym("s", 5)  # x, y, vx, vy, m
    theta = ca.atan(a + b * t * tf)  # t: normalized time in [0, 1]
    rhs = tf * ca.vertcat(s[2], s[3], THRUST * ca.cos(theta) / s[4],
                          THRUST * ca.sin(theta) / s[4] - G0, -THRUST / (ISP * G0))
    flow = ca.integrator("flow", "cvodes", {"x": s, "t": t, "p": ca.vertcat(tf, a, b),
                                            "ode": rhs}, 0.0, 1.0,
                         {"abstol": 1e-12, "reltol": 1e-12})
    opti = ca.Opti()
    z = opti.variable(3)
    end = flow(x0=ca.DM([0, 0, 0, 0, M0]), p=z)["xf"]
    opti.minimize(z[0])
    opti.subject_to([end[1] == TARGET["altitude"], end[2] == TARGET["vx"],
                     end[3] == TARGET["vy"], z[0] >= 1.0, z[0] <= PROPELLANT * ISP * G0 / THRUST])
    opti.set_initial(z, [70.0, 6.0, -0.1])
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-12})
    sol = opti.solve()
    return tuple(float(v) for v in sol.value(z))


@pytest.fixture(scope="module")
def reference():
    return opti_reference()


def test_free_steering_optimum_is_linear_tangent(problem, reference):
    """Measured on HermiteSimpson(100): t_f 76.4142309 s against the reference 76.414230;
    tan(theta) at every node (the first included) within 8.5e-5 of a straight line,
    relative to its largest value."""
    sol = solve(problem, HermiteSimpson(100))
    assert sol.success, sol.verdict.text()
    ph = sol.phases[0]
    tan = np.tan(ph.controls["theta"])
    fit = np.polyfit(ph.control_time, tan, 1)
    residual = np.max(np.abs(tan - np.polyval(fit, ph.control_time))) / np.max(np.abs(tan))
    assert residual < 1e-4
    tf, a, b = reference
    assert sol.final_time == pytest.approx(tf, rel=1e-6)
    assert fit == pytest.approx([b, a], rel=2e-3)


def test_linear_tangent_solve_reaches_the_reference(problem, reference):
    """Measured: t_f 76.4142304 s; (a, b) = (6.00176, -0.105830) against (5.99973,
    -0.105794): the final time is stationary in (a, b), and Hermite-Simpson's midpoint
    controls are the mean of the node values, not the law at the midpoint."""
    sol = solve(problem, HermiteSimpson(100), "linear_tangent")
    assert sol.success, sol.verdict.text()
    tf, a, b = reference
    assert sol.final_time == pytest.approx(tf, rel=1e-6)
    assert sol.linear_tangent == pytest.approx((a, b), rel=1e-3)
    a_, b_ = sol.linear_tangent
    theta = sol.phases[0].controls["theta"]
    np.testing.assert_allclose(np.tan(theta), a_ + b_ * sol.phases[0].control_time,
                               rtol=1e-12)
    assert sol.summary()["linear_tangent"] == [a_, b_]
