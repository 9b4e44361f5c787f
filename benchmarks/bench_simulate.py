"""Benchmark: ``ascent_opt.simulation.simulate`` against scipy ``solve_ivp`` on the same flight.

A two-stage flat-earth gravity turn (stage 1: 20 t dry, 230 t propellant, 5.5 MN vacuum /
5.0 MN sea-level thrust, Isp 300 s; stage 2: 4 t dry, 40 t propellant, 0.8 MN, Isp 340 s;
5 t payload; C_D(Mach) table, S = 10 m^2; exponential atmosphere; vertical rise to 60 m/s,
3 deg kick) is flown by

* ``ascent_opt.simulation.simulate`` (CasADi model Function, CVODES Adams,
  rtol = atol = TOL on scaled states, 201 output points per segment, events located by an
  Illinois iteration), and
* ``scipy.integrate.solve_ivp`` (RK45 and LSODA, rtol 1e-8) on a numpy copy of the same
  right-hand side written below, with terminal events for the pitch-over speed, burn-out and
  ground impact and the same output grid (201 points per segment).

The numpy right-hand side is the baseline only; the package never uses it. It reproduces the
model term for term: exponential density and pressure, the smooth US76 speed of sound used
for Mach, the C_D(Mach) table with rounded corners, back-pressure thrust,
the regularized 1/V, the vertical-rise flag and the four loss integrals.

Run: ``python benchmarks/bench_simulate.py [--runs N]``. Prints the agreement on the final
speed and altitude and a table of milliseconds per simulation.
"""

import argparse
import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from ascent_opt.earth import Earth
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.problem import Guidance, Problem
from ascent_opt.simulation.simulate import N_GRID, TOL, simulate
from ascent_opt.vehicle import Stage, Vehicle

CD_TABLE = ((0.0, 0.30), (0.8, 0.32), (1.0, 0.45), (1.2, 0.50), (2.0, 0.38), (4.0, 0.28),
            (8.0, 0.24))
PITCHOVER_SPEED = 60.0  # m/s
PITCHOVER_ANGLE = 3.0  # deg from vertical
RTOL = 1e-8


def benchmark_problem():
    s1 = Stage(dry_mass=20e3, propellant_mass=230e3, thrust_vac=5.5e6, thrust_sl=5.0e6,
               isp_vac=300.0, reference_area=10.0, drag_coefficient=CD_TABLE, name="first")
    s2 = Stage(dry_mass=4e3, propellant_mass=40e3, thrust_vac=0.8e6, isp_vac=340.0,
               reference_area=10.0, drag_coefficient=CD_TABLE, name="second")
    return Problem(vehicle=Vehicle((s1, s2), payload_mass=5e3), model="flat",
                   earth=Earth(), atmosphere=Atmosphere("exponential"),
                   guidance=Guidance(pitchover_speed=PITCHOVER_SPEED,
                                     pitchover_angle=PITCHOVER_ANGLE))


# ---------------------------------------------------------------- numpy baseline

P_SL = 101325.0  # Pa
RHO_SL, H_SCALE = 1.225, 9042.0  # exponential atmosphere
SPEED_EPS = 1e-3  # m/s, the model's 1/V regularization
# US76 layers (geopotential base m, lapse K/m) and the smooth fit's constants
US76_BASE = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0)
US76_LAPSE = (-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3, 0.0)
R0_US76, T_SL, R_AIR, GAMMA_AIR = 6356766.0, 288.15, 287.053, 1.4


def _smooth_max(a, b, w):
    return 0.5 * (a + b + math.sqrt((a - b) ** 2 + w * w))


def _smooth_min(a, b, w):
    return 0.5 * (a + b - math.sqrt((a - b) ** 2 + w * w))


def speed_of_sound(h):
    """Smooth US76 speed of sound (m/s): tanh-blended lapse-rate corners, 300 m wide."""
    z = h + _smooth_max(-30000.0 - h, 0.0, 1.0)
    geo = R0_US76 * z / (R0_US76 + z)
    temp = T_SL + US76_LAPSE[0] * geo
    for i in range(1, len(US76_BASE)):
        step = 0.5 * (1.0 + math.tanh((geo - US76_BASE[i]) / 300.0))
        temp += step * (US76_LAPSE[i] - US76_LAPSE[i - 1]) * (geo - US76_BASE[i])
    return math.sqrt(GAMMA_AIR * R_AIR * temp)


class DragCoefficient:
    """C_D(Mach): linear through the table with rounded corners, constant beyond its ends."""

    def __init__(self, table):
        mach, cd = np.array(table).T
        slopes = np.concatenate([[0.0], np.diff(cd) / np.diff(mach), [0.0]])
        self.kinks, self.mach, self.cd0 = np.diff(slopes), mach, cd[0]
        self.width = min(0.1 * float(np.min(np.diff(mach))), 0.05)

    def __call__(self, mach):
        x = mach - self.mach
        return float(self.cd0 + np.sum(self.kinks * 0.5 * (x + np.sqrt(x * x + self.width**2))))


def make_rhs(stage, g0, vertical):
    """x = (V, gamma, h, range, m, ideal, gravity, drag, steering) -> x'."""
    thrust_vac = stage.thrust_vac
    exit_area = (stage.thrust_vac - (stage.thrust_sl or stage.thrust_vac)) / P_SL
    mdot = stage.thrust_vac / (stage.isp_vac * g0)
    area = stage.reference_area
    cd = DragCoefficient(stage.drag_coefficient)
    turn = 0.0 if vertical else 1.0

    def rhs(t, x):
        v, gam, h, _, m = x[:5]
        e = math.exp(-h / H_SCALE)
        q = 0.5 * RHO_SL * e * v * v
        drag = cd(v / speed_of_sound(h)) * q * area
        thrust = thrust_vac - exit_area * P_SL * e
        s, c = math.sin(gam), math.cos(gam)
        return [
            (thrust - drag) / m - g0 * s,
            turn * (-g0 * c) * v / (v * v + SPEED_EPS**2),
            v * s,
            v * c,
            -mdot,
            thrust / m,
            g0 * s,
            drag / m,
            0.0,
        ]

    return rhs


def _event(fn):
    fn.terminal = True
    fn.direction = 1
    return fn


def fly_scipy(problem, method, rtol=RTOL, stats=None):
    """The same flight with solve_ivp; returns (t, x) on the output grid (9 x n)."""
    g0 = problem.earth.g0
    s1, s2 = problem.vehicle.stages
    m0 = problem.vehicle.liftoff_mass
    scale = np.array([7.9e3, 1.0, 6.4e5, 6.4e5, m0, 7.9e3, 7.9e3, 7.9e3, 7.9e3])
    opts = {"method": method, "rtol": rtol, "atol": rtol * scale}
    ground = _event(lambda t, x: -x[2])
    ts, xs = [], []

    def segment(rhs, t0, x0, duration, events):
        grid = np.linspace(t0, t0 + duration, N_GRID)
        sol = solve_ivp(rhs, (t0, t0 + 1.01 * duration), x0, t_eval=grid, events=events,
                        **opts)
        if stats is not None:
            stats["nfev"] = stats.get("nfev", 0) + sol.nfev
        hit = next((k for k, te in enumerate(sol.t_events) if te.size), None)
        t_end, x_end = (sol.t_events[hit][0], sol.y_events[hit][0]) if hit is not None else (
            sol.t[-1], sol.y[:, -1])
        keep = sol.t < t_end
        ts.append(np.append(sol.t[keep], t_end))
        xs.append(np.column_stack([sol.y[:, keep], x_end]))
        return hit, t_end, np.array(x_end)

    x0 = np.array([0.0, math.pi / 2, 0.0, 0.0, m0, 0.0, 0.0, 0.0, 0.0])
    t_b1 = s1.burn_time(g0)
    t_b2 = s2.burn_time(g0)
    m_bo1 = m0 - s1.propellant_mass
    pitchover = _event(lambda t, x: x[0] - PITCHOVER_SPEED)
    burnout1 = _event(lambda t, x: m_bo1 - x[4])
    hit, t, x = segment(make_rhs(s1, g0, True), 0.0, x0, t_b1, [pitchover, ground])
    assert hit == 0, "no pitch-over"
    x[1] = math.radians(90.0 - PITCHOVER_ANGLE)
    hit, t, x = segment(make_rhs(s1, g0, False), t, x, t_b1 - t, [burnout1, ground])
    assert hit == 0, "stage 1 did not burn out"
    x[4] -= s1.dry_mass  # staging
    m_bo2 = x[4] - s2.propellant_mass
    burnout2 = _event(lambda t, x: m_bo2 - x[4])
    hit, t, x = segment(make_rhs(s2, g0, False), t, x, t_b2, [burnout2, ground])
    assert hit == 0, "stage 2 did not burn out"
    return np.concatenate(ts), np.hstack(xs)


# ---------------------------------------------------------------- timing


def median_ms(fn, runs):
    fn()  # warm-up (builds and caches the CasADi integrators on first use)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20, help="timed runs per method (>= 20)")
    args = parser.parse_args(argv)
    problem = benchmark_problem()

    tr = simulate(problem)
    assert tr.message == "burn-out", tr.message
    ref_v, ref_h = tr["V"][-1], tr["altitude"][-1]
    print(f"ascent_opt: {tr.message} at t = {tr.time[-1]:.3f} s, V = {ref_v:.6f} m/s, "
          f"h = {ref_h:.4f} m, {len(tr.time)} output points, events "
          + ", ".join(f"{e.name} {e.time:.4f} s" for e in tr.events))

    rows = [(f"ascent_opt CVODES {TOL:.0e}", median_ms(lambda: simulate(problem), args.runs), "")]
    # rtol 1e-8 is the comparison asked for; 1e-10 is about the accuracy of simulate
    for method, rtol in (("RK45", RTOL), ("LSODA", RTOL), ("RK45", 1e-10), ("LSODA", 1e-10)):
        stats = {}
        t, x = fly_scipy(problem, method, rtol, stats)
        dv, dh = x[0, -1] - ref_v, x[2, -1] - ref_h
        name = f"scipy {method} rtol {rtol:.0e}"
        print(f"{name:22s}: t_f = {t[-1]:.3f} s, V diff {dv:+.2e} m/s, h diff {dh:+.2e} m "
              f"(rel {dh / ref_h:+.1e}), drag loss diff {x[7, -1] - tr.losses.drag:+.2e} m/s, "
              f"{stats['nfev']} rhs calls")
        assert abs(dv) < 1e-3 * ref_v and abs(dh) < 1e-3 * ref_h, "solutions disagree"
        ms = median_ms(lambda m=method, r=rtol: fly_scipy(problem, m, r), args.runs)
        rows.append((name, ms, f"{stats['nfev']}"))

    base = rows[0][1]
    print(f"\nmedian of {args.runs} runs after a warm-up")
    print(f"{'method':26s} {'ms/simulation':>14s} {'scipy / ascent_opt':>19s} {'rhs calls':>10s}")
    for name, ms, nfev in rows:
        ratio = "" if name.startswith("ascent_opt") else f"{ms / base:.2f}"
        print(f"{name:26s} {ms:14.2f} {ratio:>19s} {nfev:>10s}")
    specified = [ms for name, ms, _ in rows[1:3]]
    fast = min(specified) / base
    print(f"\ntarget: ascent_opt >= 10x faster than scipy (rtol 1e-8) and < 50 ms: "
          f"{base:.1f} ms, {fast:.2f}x the fastest scipy method -> "
          + ("met" if base < 50 and fast >= 10 else "NOT met"))


if __name__ == "__main__":
    main()
